"""Running a sweep: the tasks not yet checkpointed, on an executor, then the dataset and its files."""

from __future__ import annotations

import shutil
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from antagonist.errors import ValidationError
from antagonist.experiments.sweep.checkpoints import Checkpoints
from antagonist.experiments.sweep.dataset import assemble, write_outputs
from antagonist.experiments.sweep.executors import run_locally, run_on_dask
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.experiments.sweep.tasks import run_task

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
) -> SweepOutcome:
    """Run a sweep and write ``out/NAME.nc``, ``out/NAME.csv`` and (if it has one) ``out/NAME.png``.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory; checkpoints go to ``out/NAME.checkpoints``.
    workers : int, optional
        Local worker processes (default: one per core). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``) to run the tasks on.
    resume : bool
        Keep the checkpoints of an interrupted run of the same sweep and run only the rest.
    restart : bool
        Discard the checkpoints of an interrupted run and start over. Without ``resume`` or
        ``restart``, finding checkpoints is an error (nothing finished is thrown away silently).
        The checkpoints are deleted once the outputs are written.
    progress : bool
        Show a progress bar (points, rate, ETA) on stderr.
    """
    started = _time.perf_counter()
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValidationError("--out", f"cannot create the output directory ({err})") from None
    if resume and restart:
        raise ValidationError("--restart", "cannot be combined with --resume")
    checkpoints = Checkpoints(out / f"{spec.name}.checkpoints", spec, resume, restart)
    tasks = spec.tasks()
    done = checkpoints.done()
    todo = [k for k in range(len(tasks)) if k not in done]
    bar = _progress_bar(len(spec.points()), sum(len(tasks[k]) for k in done), progress)
    try:
        if todo:
            _warm_up(spec)
            runner = run_on_dask if scheduler else run_locally
            for result in runner(spec, tasks, todo, workers, scheduler):
                checkpoints.save(result)
                bar.update(len(result["errors"]))
                if on_task is not None:
                    on_task(result["index"])
    finally:
        bar.close()
    dataset = assemble(spec, [checkpoints.load(k) for k in range(len(tasks))])
    files = write_outputs(spec, dataset, out, figure=figure)
    shutil.rmtree(checkpoints.folder, ignore_errors=True)  # the dataset now holds every point
    failed = int(np.count_nonzero(dataset["error"].values.astype(str) != ""))
    return SweepOutcome(dataset, files, _time.perf_counter() - started, len(todo), len(done), failed)


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", disable=not enabled, smoothing=0.1, dynamic_ncols=True)


def _warm_up(spec: SweepSpec):
    """Compile (or load from the cache) the kernels once here, before workers start."""
    if spec.simulated:
        run_task(spec, -1, spec.points()[:1])
