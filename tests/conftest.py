"""Shared fixtures.

Compiled kernels: this process and the subprocesses tests start (the CLI, sweep workers,
cache checks) all use one per-hash folder of compiled code (see :mod:`antagonist._jit`).
The folder is named by a digest of the sources, so it is never stale, and it is left in
place between runs of the suite, which therefore compiles only after an edit. Its root is
the one this process resolved when antagonist was imported: ``NUMBA_CACHE_DIR`` if set,
else the user cache folder. :func:`compile_cache` pins ``NUMBA_CACHE_DIR`` to that root
for the session, so a subprocess cannot resolve it differently (a relative path, another
working folder) and compile everything again. ``tests/test_compile_cache.py`` runs copies
of the package with cache folders of its own.
"""

import contextlib
import importlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import antagonist as ag
from antagonist._jit import compile_cache_folder
from antagonist.cli import main

#: Test modules that share the session's reproduction (:func:`reproduction_dir`): one group.
REPRODUCTION_MODULES = {"test_reproduce", "test_regression", "test_reproduce_parallel", "test_report_browser"}


def pytest_collection_modifyitems(items):
    """Under pytest-xdist (``-n``, ``--dist loadgroup``: pyproject.toml), each module's tests run
    in one worker, so that a module-scoped fixture (a compilation, a site build) runs once; the
    modules sharing the session's reproduction run in one worker together, so it runs once too."""
    for item in items:
        module = Path(item.nodeid.split("::")[0]).stem  # doctest items too
        item.add_marker(pytest.mark.xdist_group("reproduction" if module in REPRODUCTION_MODULES else module))


# The kernels most test modules share, compiled before pytest-xdist starts its workers, in
# two processes side by side (about 95 s on 2 cores with a cold cache, 3 s when warm):
# otherwise each worker compiles them as its first test needs them, often both at once.
WARM_UP = (
    """
    import antagonist as ag
    ag.simulate(ag.load_scenario(ag.bundled_scenario("fig3-high")))
    ag.simulate(ag.load_scenario(ag.bundled_scenario("fig8")))
    ag.simulate_batch([ag.load_scenario(ag.bundled_scenario("fig7"))] * 2)
    """,
    """
    import antagonist as ag
    from antagonist.engine.arm_results import simulate_arm_scenario
    from antagonist.scenario.arm import read_arm_scenario
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    ag.simulate_batch([sc] * 33)
    ag.simulate(sc.replace(solver=ag.SolverOptions(engine="reference")))
    simulate_arm_scenario(read_arm_scenario("arm-reach"))
    """,
)


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    """For the whole suite with workers (plain ``pytest``, as ``.ci/run``), compile
    :data:`WARM_UP` first, in this process's cache root; not for a selection (paths, ``-k``,
    ``-m``), which may need none of it.

    A warm-up that fails only prints why: the tests that run the same code then fail with
    the full story."""
    config, option = session.config, session.config.option
    whole = config.args_source == pytest.Config.ArgsSource.TESTPATHS and not (option.keyword or option.markexpr)
    if hasattr(config, "workerinput") or option.collectonly or not getattr(option, "numprocesses", 0) or not whole:
        return
    start = time.perf_counter()
    procs = [
        subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], stderr=subprocess.PIPE, text=True)
        for code in WARM_UP
    ]
    for proc in procs:
        _, err = proc.communicate()
        if proc.returncode != 0:
            sys.stderr.write(f"compiling the shared kernels first failed (the tests will show it):\n{err}\n")
    # Said, because pytest's own clock starts after this and leaves it out.
    seconds = time.perf_counter() - start
    sys.stderr.write(f"tests/conftest.py: the shared kernels compiled or loaded in {seconds:.1f} s\n")


@pytest.fixture(scope="session", autouse=True)
def compile_cache():
    """This process's compiled-code folder (None: in memory); subprocesses inherit its root."""
    folder = compile_cache_folder()
    previous = os.environ.get("NUMBA_CACHE_DIR")
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(folder.parent)
    yield folder
    if previous is None:
        os.environ.pop("NUMBA_CACHE_DIR", None)
    else:
        os.environ["NUMBA_CACHE_DIR"] = previous


@pytest.fixture(scope="session")
def paper():
    return ag.preset("paper")


@pytest.fixture(scope="session")
def calibrated():
    return ag.preset("calibrated")


@pytest.fixture
def rng():
    # Fixed seed: every test run draws the same points.
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def reproduction_dir(tmp_path_factory):
    """One `antagonist reproduce` run, shared by the :data:`REPRODUCTION_MODULES` (one worker:
    it takes a minute warm, two with a cold compiled-code cache); tests only read it."""
    out = tmp_path_factory.mktemp("reproduction")
    assert main(["reproduce", "--out", str(out)]) == 0
    return out


@contextlib.contextmanager
def fail_if_blocked(seconds: int):
    """Raise TimeoutError in the test (instead of hanging the suite) if it blocks for ``seconds``."""

    def expired(*_):
        raise TimeoutError(f"blocked for {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def optional_module(name: str, *, in_ci: bool = True):
    """Import the optional test dependency ``name``, or skip the test without it.

    In CI (``CI=true``) the test extra installs it wherever ``in_ci`` is true (a platform
    marker may leave it out elsewhere): there a skip would hide untested code, so it fails.
    """
    try:
        return importlib.import_module(name)
    except ImportError:
        if os.environ.get("CI") == "true" and in_ci:
            pytest.fail(f"the test extra installs {name} here, yet it is missing", pytrace=False)
        pytest.skip(f"the optional dependency {name} is not installed")
