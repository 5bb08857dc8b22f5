"""The reproduction's steps run one after another in this process, or in this one and a pool of workers.

With ``jobs = 1`` every step runs here, in the report's order, writing straight into the
output folder. With more, this process and ``jobs − 1`` spawned worker processes run
them at once: this process walks the steps in the report's order, the workers take the
longest steps left first (:func:`~antagonist.experiments.reproduction_steps.step_cost`),
and each step is run by whichever takes it first. Each keeps its own cache of runs (a
simulation is a few milliseconds; the figures are what take the time).

The steps write into a hidden staging folder in the output folder; a step's files are
moved into place (each with ``os.replace``), and its progress line printed, once every
step before it is done. So the output folder fills in the report's order, as with one
job, and a run that fails or is interrupted leaves the complete files of the steps
before the first unfinished one, and no staging folder: the workers are stopped and the
staging folder removed. The workers ignore Ctrl-C (this process handles it) and end
with this process however it ends.
"""

from __future__ import annotations

import contextlib
import os
import queue
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from antagonist.errors import AntagonistError, ValidationError
from antagonist.keypaths import brief

if TYPE_CHECKING:  # the steps import numba and matplotlib: start_workers runs before they are imported
    from antagonist.experiments.reproduction_steps import Step, StepOutput
    from antagonist.experiments.runs import Runs

__all__ = ["MAX_JOBS", "check_jobs", "discard_workers", "progress_line", "run_steps", "start_workers"]

#: Most processes running steps at once (there are about 30 steps; each worker holds its
#: own compiled kernels and matplotlib, about 200 MB).
MAX_JOBS = 64
_POLL = 0.2  # [s] how often waits look up from their queue (to notice Ctrl-C and the end)


def check_jobs(jobs) -> int:
    """``jobs`` if it is an integer in [1, :data:`MAX_JOBS`]."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= MAX_JOBS:
        raise ValidationError("--jobs", f"must be an integer in [1, {MAX_JOBS}], got {brief(repr(jobs))}")
    return jobs


def progress_line(done: int, total: int, step: Step, output: StepOutput) -> str:
    return f"[{done:2d}/{total}] {step.label:<40} {output.seconds:5.1f} s"


_started: list = []  # the pool start_workers started, until run_steps takes it or discard_workers ends it


def start_workers(workers: int) -> None:
    """Start ``workers`` worker processes now, for the next :func:`run_steps` with ``workers + 1`` jobs.

    A spawned worker takes about a second to import what the steps need; started before
    this process imports the same (the command line does this first), both import at
    once on two cores. :func:`run_steps` takes them if it needs no more (otherwise it ends
    them and starts its own); :func:`discard_workers` ends them if no run follows.
    """
    discard_workers()
    if workers < 1:
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # 'spawn', not a fork: a fork copies this process's other threads (numba's, the
    # BLAS library's) mid-state. The workers start with Ctrl-C ignored (inherited
    # through exec), so that one pressed while they import prints no traceback of
    # theirs; this process handles it.
    with _sigint_ignored():
        pool = ProcessPoolExecutor(
            workers, mp_context=multiprocessing.get_context("spawn"), initializer=_start_worker, initargs=(os.getpid(),)
        )
        for _ in range(workers):  # each submission starts one worker (a task that does nothing)
            pool.submit(int)
    _started.append((pool, workers))


def discard_workers() -> None:
    """End the workers :func:`start_workers` started, if :func:`run_steps` did not take them."""
    while _started:
        _stop(_started.pop()[0], kill=True)


def _take_workers(workers: int):
    """The pool :func:`start_workers` started if it has at least ``workers`` processes (the
    others stay idle), else a new one of ``workers``."""
    if _started and _started[-1][1] >= workers:
        return _started.pop()[0]
    start_workers(workers)  # ends the ones started before
    return _started.pop()[0]


def run_steps(steps: list[Step], out: Path, runs: Runs, jobs: int, say: Callable[[str], None]) -> list[StepOutput]:
    """Run ``steps`` into the folder ``out``; their outputs in the order of ``steps``.

    ``jobs``: processes running steps at once (this one and ``jobs − 1`` workers; at most
    one per step; those :func:`start_workers` started, if enough). ``say`` receives one
    progress line per step, in the order of ``steps``.
    """
    from antagonist.experiments.reproduction_steps import run_step

    workers = min(check_jobs(jobs), len(steps)) - 1
    if workers < 1:
        discard_workers()
        outputs = []
        for i, step in enumerate(steps, 1):
            outputs.append(run_step(step, runs, out))
            say(progress_line(i, len(steps), step, outputs[-1]))
        return outputs
    return _Pool(steps, out, runs, workers, say).run()


class _Pool:
    """One parallel run of the steps (see the module's docstring)."""

    def __init__(self, steps, out: Path, runs: Runs, workers: int, say):
        self.steps, self.out, self.runs, self.workers, self.say = steps, out, runs, workers, say
        self.outputs: list[StepOutput | None] = [None] * len(steps)
        self.committed = 0  # steps before this one are moved into place
        self.untaken = set(range(len(steps)))
        from antagonist.experiments.reproduction_steps import step_cost

        self.by_cost = sorted(range(len(steps)), key=lambda i: -step_cost(steps[i]))
        self.lock = threading.Lock()
        self.finished: queue.Queue = queue.Queue()  # (index, StepOutput or exception) from the workers
        self.stop = threading.Event()

    def take(self, i: int | None = None) -> int | None:
        """Claim step ``i`` (None: the longest left); the step claimed, or None if taken already."""
        with self.lock:
            if i is None:
                i = next((k for k in self.by_cost if k in self.untaken), None)
            if i is None or i not in self.untaken:
                return None
            self.untaken.remove(i)
            return i

    def run(self) -> list[StepOutput]:
        from antagonist.experiments.reproduction_steps import FIGURES, run_step

        self.stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=self.out))
        pool = feeder = None
        try:
            (self.stage / FIGURES).mkdir()
            pool = _take_workers(self.workers)
            first = {}
            for _ in range(self.workers):
                if (i := self.take()) is not None:
                    first[self.submit(pool, i)] = i
            feeder = threading.Thread(target=self.feed, args=(pool, first), name="antagonist-steps", daemon=True)
            feeder.start()
            for i in range(len(self.steps)):
                if self.take(i) is not None:
                    self.outputs[i] = run_step(self.steps[i], self.runs, self.stage)
                self.collect(block=False)
            while self.committed < len(self.steps):
                self.collect(block=True)
                if not feeder.is_alive() and self.finished.empty() and self.committed < len(self.steps):
                    raise AntagonistError("the workers stopped before every step was done; run again with --jobs 1")
            return self.outputs
        finally:
            self.stop.set()
            if pool is not None:
                _stop(pool, kill=self.committed < len(self.steps))
            if feeder is not None:
                feeder.join()
            shutil.rmtree(self.stage, ignore_errors=True)

    def submit(self, pool, i: int):
        return pool.submit(_work, self.steps[i], str(self.stage), self.runs.params)

    def feed(self, pool, running: dict):
        """In a thread: hand the longest step left to each worker that finishes one; report what finished."""
        from concurrent.futures import FIRST_COMPLETED, wait

        try:
            while running and not self.stop.is_set():
                done, _ = wait(running, timeout=_POLL, return_when=FIRST_COMPLETED)
                for future in done:
                    i = running.pop(future)
                    error = future.exception()
                    self.finished.put((i, future.result() if error is None else error))
                    if error is not None:
                        return
                    if not self.stop.is_set() and (j := self.take()) is not None:
                        running[self.submit(pool, j)] = j
        except BaseException as err:  # the pool broke or was shut down under us
            if not self.stop.is_set():
                self.finished.put((None, err))

    def collect(self, block: bool):
        """Take in the workers' finished steps (waiting for one if ``block``) and move the finished prefix
        into place; then raise a worker's error, if one came."""
        from concurrent.futures.process import BrokenProcessPool

        error = None
        while error is None:
            try:
                i, result = self.finished.get(timeout=_POLL) if block else self.finished.get_nowait()
            except queue.Empty:
                break
            if isinstance(result, BaseException):
                error = result
            else:
                self.outputs[i] = result
            block = False
        while self.committed < len(self.steps) and self.outputs[self.committed] is not None:
            output = self.outputs[self.committed]
            for rel in output.files:
                os.replace(self.stage / rel, self.out / rel)
            self.committed += 1
            self.say(progress_line(self.committed, len(self.steps), self.steps[self.committed - 1], output))
        if isinstance(error, BrokenProcessPool):
            raise AntagonistError("a worker process died (killed, or out of memory?); run again, or with --jobs 1")
        if error is not None:
            raise error


@contextlib.contextmanager
def _sigint_ignored():
    """Ctrl-C ignored in the block (only the main thread can change it; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _stop(pool, kill: bool):
    """Shut the pool down; with ``kill``, end the workers at once (their step's files are staged, then removed)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    if kill:
        for process in processes:
            with contextlib.suppress(Exception):
                process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


# ------------------------------------------------------------------- in the workers

_RUNS: dict[tuple, Runs] = {}


def _start_worker(parent: int):
    import atexit

    from antagonist.experiments.sweep.executors import die_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)
    import antagonist.experiments.reproduction_steps  # noqa: F401 - what every step needs, while the parent starts

    # The last exit handler (the first registered): the worker's results have gone through
    # the pipe by then, and its files are closed; skipping the teardown of its modules
    # (numba's, matplotlib's: about 0.3 s of CPU) ends it that much sooner, and the pool's
    # shutdown, which this process waits for before it writes the report, with it.
    atexit.register(_end_now)


def _end_now():
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(0)


def _work(step: Step, stage: str, params: tuple[str, ...]) -> StepOutput:
    """Run ``step`` in a worker, with this worker's cache of runs."""
    from antagonist.experiments.reproduction_steps import run_step
    from antagonist.experiments.runs import Runs

    if params not in _RUNS:
        _RUNS[params] = Runs(params)
    return run_step(step, _RUNS[params], Path(stage))
