"""Running a sweep: the tasks not yet checkpointed, on an executor, then the dataset and its files.

Everything that can be refused is refused before anything is computed or written: the
options (workers, scheduler address, timeout), the output folder, the checkpoints found
(another sweep's, a malformed manifest, checkpoints without ``--resume``) and the Dask
connection. Only then is the output folder created and the sweep run.
"""

from __future__ import annotations

import contextlib
import sys
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from antagonist.errors import ValidationError
from antagonist.experiments.sweep.checkpoints import Checkpoints
from antagonist.experiments.sweep.dataset import assemble, write_outputs
from antagonist.experiments.sweep.executors import (
    CONNECT_TIMEOUT,
    check_scheduler,
    check_timeout,
    check_workers,
    connect,
    run_locally,
    run_on_dask,
)
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.experiments.sweep.tasks import run_task
from antagonist.scenario.tables import check_file_name

__all__ = ["SweepOutcome", "run_sweep"]


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` produced."""

    dataset: Any
    files: list[Path]
    wall_time: float
    ran_tasks: int
    resumed_tasks: int
    failed_points: int


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    restart: bool = False,
    progress: bool = True,
    figure: bool = True,
    on_task: Callable[[int], None] | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
    security=None,
    report: Callable[[str], None] | None = None,
    on_start: Callable[[], None] | None = None,
) -> SweepOutcome:
    """Run a sweep and write ``out/NAME.nc``, ``out/NAME.csv`` and (if it has one) ``out/NAME.png``.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory; checkpoints go to ``out/NAME.checkpoints``.
    workers : int, optional
        Local worker processes, 1 to 256 (default: one per core; never more than tasks).
        Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``, ``tls://host:port``)
        to run the tasks on. Only use a scheduler you trust: see ``docs/sweeps.md``.
    resume : bool
        Keep the checkpoints of an interrupted run of the same sweep and run only the rest.
    restart : bool
        Discard the checkpoints of an interrupted run and start over. Without ``resume`` or
        ``restart``, finding checkpoints is an error (nothing finished is thrown away silently).
        The checkpoints are deleted once the outputs are written.
    progress : bool
        Show a progress bar (points, rate, ETA) on stderr.
    connect_timeout : float
        Seconds to wait for the scheduler to answer, in (0, 600] (default 10).
    security : distributed.security.Security, optional
        TLS settings for the scheduler connection (default: Dask's configuration).
    report : callable, optional
        Called with one line per checkpoint that fails verification (default: print it on stderr).
    on_start : callable, optional
        Called once everything that can be refused has passed, just before the progress bar
        starts (the command line prints its log line there, on stderr, so that a refused
        sweep prints only its error).
    """
    started = _time.perf_counter()
    if resume and restart:
        raise ValidationError("--restart", "cannot be combined with --resume")
    workers = check_workers(workers)
    if scheduler is not None:
        scheduler, connect_timeout = check_scheduler(scheduler), check_timeout(connect_timeout)
    check_file_name("sweep.name", spec.name)  # a SweepSpec made in Python skips load_sweep's checks
    if "\0" in str(out):
        raise ValidationError("--out", "must be a directory path without NUL characters")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValidationError("--out", f"{out} exists and is not a directory")
    checkpoints = Checkpoints(out / f"{spec.name}.checkpoints", spec, resume, restart, report)
    done = checkpoints.done()
    todo = [k for k in range(spec.n_tasks) if k not in done]
    with contextlib.ExitStack() as stack:
        client = None
        if scheduler is not None and todo:
            client = connect(scheduler, connect_timeout, security)
            stack.callback(_close, client)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ValidationError("--out", f"cannot create the output directory ({err})") from None
        checkpoints.prepare()
        if on_start is not None:
            on_start()
        bar = stack.enter_context(
            _progress_bar(spec.n_points, sum(len(checkpoints.load(k)["errors"]) for k in done), progress)
        )
        if todo:
            _warm_up(spec)
            results = run_on_dask(client, spec, todo) if client is not None else run_locally(spec, todo, workers)
            with contextlib.closing(results):
                for result in results:
                    checkpoints.save(result)
                    bar.update(len(result["errors"]))
                    if on_task is not None:
                        on_task(result["index"])
    dataset = assemble(spec, [checkpoints.load(k) for k in range(spec.n_tasks)])
    files = write_outputs(spec, dataset, out, figure=figure)
    checkpoints.remove()  # the dataset now holds every point
    failed = int(np.count_nonzero(dataset["error"].values.astype(str) != ""))
    return SweepOutcome(dataset, files, _time.perf_counter() - started, len(todo), len(done), failed)


def _close(client):
    with contextlib.suppress(Exception):
        client.close()


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit="run",
        disable=not enabled,
        smoothing=0.1,
        dynamic_ncols=True,
        file=sys.stderr,  # stdout is the command's output (one JSON document with --json)
    )


def _warm_up(spec: SweepSpec):
    """Compile (or load from the cache) the kernels once here, before workers start."""
    if spec.simulated:
        run_task(spec, -1, spec.task(0)[:1])
