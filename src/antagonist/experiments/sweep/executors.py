"""Where the tasks of a sweep run: local processes (default) or a Dask cluster.

Each executor yields the task results as they finish, in any order; the dataset is
assembled from the checkpoints in point order, so the order does not matter.

Local worker processes die with the process that started them, even when it is killed
outright (SIGKILL, where no clean-up runs): on Linux the kernel kills them
(``prctl(PR_SET_PDEATHSIG)``), elsewhere a thread in each worker sees its parent gone
within a second. The Dask scheduler's address is checked before anything runs, and the
connection is made before anything is written (:func:`connect`).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import signal
import sys
import threading
import time

from antagonist.errors import AntagonistError, ValidationError
from antagonist.experiments.sweep.tasks import run_task
from antagonist.keypaths import brief

__all__ = ["MAX_WORKERS", "check_scheduler", "check_workers", "connect", "run_locally", "run_on_dask"]

#: Most local worker processes (each holds its own compiled kernels: about 200 MB).
MAX_WORKERS = 256
#: Longest wait for a Dask scheduler to answer [s], and the default.
MAX_CONNECT_TIMEOUT, CONNECT_TIMEOUT = 600.0, 10.0

_SCHEMES = ("tcp", "tls", "ucx", "ws", "wss")
_HOST_PORT = re.compile(r"(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9._-]{0,252}):(\d{1,5})")
_INPROC = re.compile(r"inproc://[A-Za-z0-9._:-]+/\d+/\d+")
_PR_SET_PDEATHSIG = 1
_CONNECT_SLACK = 2.0  # [s] beyond the timeout for the client to set up before it is given up


def check_workers(workers) -> int | None:
    """``workers`` if it is None or an integer in [1, :data:`MAX_WORKERS`]."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ValidationError("--workers", f"must be an integer in [1, {MAX_WORKERS}], got {brief(repr(workers))}")
    return workers


def check_scheduler(address) -> str:
    """A Dask scheduler address: ``[tcp|tls|ucx|ws|wss]://host:port``, ``host:port`` (tcp),
    or an ``inproc://`` address; host a name, an IPv4 address or ``[IPv6]``, port 1-65535."""
    rule = "must look like tcp://host:port or tls://host:port (port 1-65535)"
    if not isinstance(address, str) or len(address) > 300:
        raise ValidationError("--scheduler", f"{rule}, got {brief(repr(address))}")
    if _INPROC.fullmatch(address):
        return address
    scheme, sep, rest = address.rpartition("://")
    if (sep and scheme not in _SCHEMES) or not (m := _HOST_PORT.fullmatch(rest)):
        known = ", ".join(f"{s}://" for s in _SCHEMES)
        raise ValidationError("--scheduler", f"{rule} (schemes: {known}), got {brief(repr(address))}")
    if not 1 <= int(m.group(2)) <= 65535:
        raise ValidationError("--scheduler", f"port must be in [1, 65535], got {m.group(2)}")
    return address


def check_timeout(seconds) -> float:
    ok = isinstance(seconds, int | float) and not isinstance(seconds, bool) and math.isfinite(seconds)
    if not ok or not 0 < seconds <= MAX_CONNECT_TIMEOUT:
        raise ValidationError(
            "--connect-timeout", f"must be in (0, {MAX_CONNECT_TIMEOUT:g}] [s], got {brief(repr(seconds))}"
        )
    return float(seconds)


def connect(address: str, timeout: float = CONNECT_TIMEOUT, security=None):
    """A ``distributed.Client`` connected to the scheduler at ``address``, within ``timeout`` seconds.

    ``security``: a ``distributed.security.Security`` (TLS certificates), passed on to
    the client; None takes Dask's configuration (``distributed.comm.tls.*``).

    Raises
    ------
    ValidationError
        If ``distributed`` is missing, or the scheduler cannot be reached or does not
        answer as one (whatever the reason: refused, timed out, not a Dask scheduler).
    """
    address, timeout = check_scheduler(address), check_timeout(timeout)
    try:
        from distributed import Client
    except ImportError:
        raise ValidationError("--scheduler", "needs dask.distributed: pip install 'antagonist[cluster]'") from None
    import dask

    # Client's own timeout does not bound the handshake: a server that accepts the TCP
    # connection and never answers kept it waiting for ever. So the connection is made in
    # a daemon thread, given up after the timeout (and a little slack for the set-up).
    outcome: dict = {}

    def attempt():
        try:
            with dask.config.set({"distributed.comm.timeouts.connect": f"{timeout}s"}):
                outcome["client"] = Client(address, timeout=f"{timeout}s", security=security)
        except BaseException as err:  # refused, timed out, TLS refused, garbage from a server that is not Dask
            outcome["error"] = err
        if outcome.get("abandoned") and "client" in outcome:  # connected after all, too late
            with contextlib.suppress(Exception):
                outcome["client"].close(timeout=1)

    thread = threading.Thread(target=attempt, name="antagonist-connect", daemon=True)
    thread.start()
    thread.join(timeout + _CONNECT_SLACK)
    if thread.is_alive():
        outcome["abandoned"] = True
        err = TimeoutError("no answer to the handshake")
    elif "client" in outcome:
        return outcome["client"]
    else:
        err = outcome.get("error")
    raise ValidationError(
        "--scheduler",
        f"cannot connect to a Dask scheduler at {address} within {timeout:g} s "
        f"({type(err).__name__}: {brief(str(err), 160)})",
    )


def run_locally(spec, todo: list[int], workers: int | None):
    """The results of the tasks ``todo``, in this process (one worker) or in a pool of
    ``workers`` spawned processes (default: one per core; never more than tasks)."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    workers = min(check_workers(workers) or os.cpu_count() or 1, len(todo), MAX_WORKERS)
    if workers <= 1:
        for k in todo:
            yield run_task(spec, k, spec.task(k))
        return
    # 'spawn': the parent has started numba's threads; forking after that is unsafe.
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=die_with_parent,
        initargs=(os.getpid(),),
    )
    try:
        pending = {pool.submit(run_task, spec, k, spec.task(k)) for k in todo}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                try:
                    result = f.result()
                except BrokenProcessPool:
                    raise AntagonistError(
                        "a worker process died (killed, or out of memory?); the finished tasks are kept: "
                        "continue with --resume"
                    ) from None
                yield result
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def die_with_parent(parent: int):
    """In a worker process: end when the process ``parent`` ends, however it ends."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # it ended before the line above took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="antagonist-watch-parent", daemon=True).start()


def _watch_parent(parent: int):
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def run_on_dask(client, spec, todo: list[int]):
    """The results of the tasks ``todo``, run on the cluster of ``client`` (see :func:`connect`)."""
    from distributed import as_completed

    futures = {client.submit(run_task, spec, k, spec.task(k), pure=False): k for k in todo}
    for future in as_completed(futures):
        try:
            result = future.result()
        except Exception as err:  # a worker lost again and again, the scheduler gone, ...
            raise AntagonistError(
                f"task {futures[future]} failed on the Dask cluster ({type(err).__name__}: {brief(str(err), 160)}); "
                "the finished tasks are kept: continue with --resume"
            ) from None
        yield result
