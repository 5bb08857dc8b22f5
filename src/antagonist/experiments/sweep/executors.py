"""Where the tasks of a sweep run: local processes (default) or a Dask cluster.

Each executor yields the task results as they finish, in any order; the dataset is
assembled from the checkpoints in point order, so the order does not matter.
"""

from __future__ import annotations

import contextlib
import os

from antagonist.errors import ValidationError
from antagonist.experiments.sweep.tasks import run_task

__all__ = ["run_locally", "run_on_dask"]


def run_locally(spec, tasks, todo, workers, _scheduler):
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    workers = max(1, int(workers or os.cpu_count() or 1))
    if workers == 1:
        for k in todo:
            yield run_task(spec, k, tasks[k])
        return
    # 'spawn': the parent has started numba's threads; forking after that is unsafe.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        pending = {pool.submit(run_task, spec, k, tasks[k]) for k in todo}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def run_on_dask(spec, tasks, todo, _workers, scheduler):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ValidationError("--scheduler", "needs dask.distributed: pip install 'antagonist[cluster]'") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as err:
        raise ValidationError("--scheduler", f"cannot reach the Dask scheduler at {scheduler!r} ({err})") from None
    try:
        futures = [client.submit(run_task, spec, k, tasks[k], pure=False) for k in todo]
        for future in as_completed(futures):
            yield future.result()
    finally:
        with contextlib.suppress(Exception):
            client.close()
