"""A command's figure drawn by a second process while the first one simulates.

``antagonist run`` spends over a third of its time importing matplotlib, drawing and
encoding the PNG (``run fig8``: 1.05 s with the figure, 0.66 s without, on the machine of
the benchmarks), and most of the rest importing numba, loading the compiled kernels and
simulating; the figure needs the run's data, nothing else. So, on a machine with a second
core, the command starts a :class:`FigureWorker` before it imports numba: a fresh
interpreter that imports numpy and matplotlib while this process simulates, then takes
the data (one pickle through a pipe), draws the figure with the same function this
process would call, :data:`DRAWERS`, and saves it with :func:`~antagonist.viz.canvas.save_figure`
while this process writes the CSV and JSON. The file is the one this process would have
written (same function, same data, same matplotlib): a test compares the bytes.

Whatever goes wrong in the worker (it cannot start, import, draw or write), it answers
with an error, or not at all, and :meth:`FigureWorker.draw_or_none` returns None: the
caller then draws in this process as before, which reports a real error the usual way.
The worker runs in a session of its own, so a Ctrl-C at the terminal reaches this
process only; it reads its one request from a pipe and ends at the end of that pipe, so
it ends with this process however that ends; :meth:`FigureWorker.close` (and leaving the
``with`` block) stops it and waits for it, so no file is written after that.

Not used (:func:`worker_pays`) where matplotlib is loaded already (a Python session,
whose rcParams or pyplot a worker would not share) or where only one core is free.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

__all__ = ["DRAWERS", "FigureWorker", "draw_and_save", "serve", "worker_pays"]

#: The worker's program: this process's module search path, then :func:`serve`.
_BOOT = (
    "import sys, json; sys.path[:] = json.loads(sys.argv[1]); from antagonist.viz.figure_worker import serve; serve()"
)
_OK = b"ok\n"


def _time_series(**kwargs):
    from antagonist.viz.plotting import draw_time_series

    return draw_time_series(**kwargs)[0].figure


def _arm_run(**kwargs):
    from antagonist.viz.arm_run_figure import draw_arm_run

    return draw_arm_run(**kwargs)


#: Figures a worker can draw, by name: each makes a figure from picklable keyword arguments.
DRAWERS = {"time_series": _time_series, "arm_run": _arm_run}


def draw_and_save(drawer: str, kwargs: dict, path: str | Path) -> list[Path]:
    """Draw ``DRAWERS[drawer](**kwargs)`` and save it as the PNG ``path``; the files written."""
    from antagonist.viz.canvas import save_figure

    return save_figure(DRAWERS[drawer](**kwargs), path)


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def worker_pays() -> bool:
    """Whether a worker would finish sooner: a second core free, and matplotlib not loaded here."""
    return "matplotlib" not in sys.modules and available_cores() >= 2


class FigureWorker:
    """A worker process drawing one figure (module doc); a context manager that stops it on leaving."""

    def __init__(self):
        import subprocess

        self._sender = self._path = None
        self.process = subprocess.Popen(
            [sys.executable, "-c", _BOOT, _json_path()],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            # A Ctrl-C at the terminal goes to this process alone (POSIX; a process group of its own on Windows).
            start_new_session=True,
            creationflags=getattr(subprocess, "CREATE_NEW_PROCESS_GROUP", 0),
        )

    @classmethod
    def start(cls) -> FigureWorker | None:
        """A new worker if one pays (:func:`worker_pays`) and can be started, else None."""
        import subprocess

        if not worker_pays() or not sys.executable:
            return None
        try:
            return cls()
        except (OSError, ValueError, subprocess.SubprocessError):
            return None

    def submit(self, drawer: str, kwargs: dict, path: str | Path) -> None:
        """Send the worker its figure: ``DRAWERS[drawer](**kwargs)`` saved as ``path`` (a PNG).

        The pipe is written by a thread, so that this process goes on while the worker
        is still importing; :meth:`draw_or_none` waits for the answer.
        """
        import pickle
        import threading

        self._path = Path(path)
        payload = pickle.dumps({"drawer": drawer, "kwargs": kwargs, "path": str(path)}, pickle.HIGHEST_PROTOCOL)
        self._sender = threading.Thread(target=self._send, args=(payload,), name="antagonist-figure", daemon=True)
        self._sender.start()

    def _send(self, payload: bytes):
        with contextlib.suppress(OSError, ValueError):  # the worker is gone: draw_or_none says so
            self.process.stdin.write(payload)
            self.process.stdin.close()

    def draw_or_none(self) -> list[Path] | None:
        """Wait for the submitted figure; the files written, or None if the worker did not write it."""
        if self._sender is None:
            return None
        self._sender.join()
        try:
            reply = self.process.stdout.readline()
        except (OSError, ValueError):
            reply = b""
        if reply != _OK:
            self.close()
            return None
        self.process.wait()  # it ends right after answering
        self.close()
        return [self._path]

    def close(self) -> None:
        """Stop the worker (if it still runs) and wait for it: no file is written after this returns."""
        process = self.process
        if process.poll() is None:
            process.kill()
        process.wait()
        for stream in (process.stdin, process.stdout):
            with contextlib.suppress(OSError, ValueError):
                stream.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _json_path() -> str:
    import json

    return json.dumps([p for p in sys.path if isinstance(p, str)])


# ------------------------------------------------------------------- in the worker


def serve() -> None:
    """The worker's main: import what drawing needs, take one request from stdin, draw, answer ``ok``."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    reply = os.fdopen(os.dup(1), "wb")
    sys.stdout = sys.stderr  # nothing but the answer goes through the pipe
    with contextlib.suppress(Exception):  # while the other process simulates; errors come back below
        import matplotlib.figure  # noqa: F401
        from matplotlib.backends import backend_agg  # noqa: F401

        from antagonist.viz import canvas, plotting  # noqa: F401
    import pickle

    try:
        request = pickle.load(sys.stdin.buffer)
    except Exception:
        return
    try:
        draw_and_save(request["drawer"], request["kwargs"], request["path"])
    except BaseException as err:
        reply.write(f"error: {type(err).__name__}: {err}\n".encode(errors="replace"))
    else:
        reply.write(_OK)
    reply.flush()
    sys.stderr.flush()
    os._exit(0)  # without the interpreter's teardown (a tenth of a second): the file is closed
