"""What a process of the command line or of ``import antagonist`` loads, and the writers it uses.

The times themselves are measured by ``benchmarks/startup.py``; these tests pin the
behaviour that makes them short: which modules a process imports, that the lazy public
API is the whole API, that the faster CSV writer writes ``np.savetxt``'s bytes, and that
the console entry point ends a process as Python would.
"""

import ast
import io
import json
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import antagonist
from antagonist.engine.results import CSV_BLOCK_ROWS, CSV_FORMAT, SimulationResult, write_csv_rows
from antagonist.viz import figure_worker

PACKAGE = Path(antagonist.__file__).parent


def run_python(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300)


def loaded(code: str, *args: str) -> dict:
    """Run ``code`` in a fresh interpreter; which of the heavy packages it imported."""
    probe = (
        "\nimport json, sys\n"
        "names = ('numpy', 'numba', 'scipy', 'scipy.linalg', 'matplotlib', 'matplotlib.pyplot', 'pandas', 'xarray')\n"
        "print(json.dumps({n: n in sys.modules for n in names}))\n"
    )
    proc = run_python(code + probe, *args)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


# ----------------------------------------------------------------------------- imports


def test_import_antagonist_loads_neither_numpy_nor_numba():
    mods = loaded("import antagonist; antagonist.__version__")
    assert not any(mods.values()), mods


CLI_HELP = """
import contextlib, io, sys
from antagonist.cli.app import main
for argv in (["--help"], ["--version"], *([c, "--help"] for c in sys.argv[1:])):
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            main(argv)
        except SystemExit as stop:
            assert stop.code == 0, (argv, stop.code)
"""


def test_help_and_version_of_every_command_load_no_numpy_and_no_numba():
    commands = ["stiffness", "equilibrium", "run", "reproduce", "sweep", "export", "list"]
    mods = loaded(CLI_HELP, *commands)
    assert not any(mods.values()), mods


def test_run_imports_neither_pyplot_nor_scipy_linalg(tmp_path):
    code = (
        "import contextlib, io, sys\nfrom antagonist.cli.app import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['run', 'fig3-low', '--out', sys.argv[1]]) == 0\n"
    )
    mods = loaded(code, str(tmp_path / "out"))
    assert mods["numba"]
    # With a second core the figure is drawn by a worker process (test_figure_worker.py).
    assert mods["matplotlib"] == (figure_worker.available_cores() < 2)
    assert not mods["matplotlib.pyplot"]
    assert not mods["scipy.linalg"]
    assert (tmp_path / "out" / "fig3-low.png").read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


# ----------------------------------------------------------------------------- the lazy API


def test_every_public_name_is_the_object_of_its_module():
    for module, names in antagonist._HOMES.items():
        home = __import__(module, fromlist=["_"])
        for name in names:
            assert getattr(antagonist, name) is getattr(home, name), name


def test_public_names_are_all_dir_and_star_import():
    assert set(antagonist._HOME_OF) | {"__version__"} == set(antagonist.__all__)
    assert set(antagonist.__all__) <= set(dir(antagonist))
    assert dir(antagonist) == sorted(dir(antagonist))
    namespace: dict = {}
    exec("from antagonist import *", namespace)
    assert set(antagonist.__all__) <= set(namespace)
    assert namespace["simulate"] is antagonist.simulate


def test_the_lazy_table_is_what_type_checkers_and_the_docs_see():
    """The names __getattr__ serves are exactly those the `if TYPE_CHECKING:` block imports."""
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING")
    imported = {node.module: tuple(a.name for a in node.names) for node in block.body}
    assert imported == antagonist._HOMES


def test_simulate_works_in_a_fresh_process():
    proc = run_python(
        "import antagonist as ag\n"
        "res = ag.simulate(ag.load_scenario('fig3-low').replace(duration=0.2))\n"
        "print(res.time[-1], type(res).__name__)"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["0.2", "SimulationResult"]


def test_submodules_are_attributes_and_unknown_names_are_attribute_errors():
    assert isinstance(antagonist.engine, types.ModuleType)
    assert antagonist.viz.__name__ == "antagonist.viz"
    with pytest.raises(AttributeError, match="module 'antagonist' has no attribute 'simulatee'"):
        antagonist.simulatee
    assert not hasattr(antagonist, "numpy")


def test_submodule_names_are_the_package_modules():
    modules = {p.stem for p in PACKAGE.glob("*.py") if not p.stem.startswith("_")}
    modules |= {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert modules == antagonist._SUBMODULES


# ----------------------------------------------------------------------------- numba's start


def test_first_dispatch_skips_scipy_linalg_but_linear_algebra_still_compiles():
    code = (
        "import sys\nimport antagonist as ag\n"
        "ag.joint_stiffness(ag.preset('calibrated'), 0.1, 0.0, 0.5, 0.5)\n"
        "assert 'scipy.linalg' not in sys.modules\n"
        "import numba, numpy as np\nfrom numba.np import arraymath, linalg\n"
        "assert arraymath._HAVE_BLAS is True\n"
        "assert linalg.ensure_blas.__module__ == 'numba.np.linalg' and arraymath.ensure_blas is linalg.ensure_blas\n"
        "f = numba.njit(lambda a, b: np.dot(a, b))\n"
        "print(f(np.array([1.0, 2.0]), np.array([3.0, 4.0])), 'scipy.linalg' in sys.modules)\n"
    )
    proc = run_python(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["11.0", "True"]


# ----------------------------------------------------------------------------- the CSV writer


def savetxt_text(data) -> str:
    buffer = io.StringIO()
    np.savetxt(buffer, data, delimiter=",", fmt="%.12g")
    return buffer.getvalue()


AWKWARD = [
    0.0,
    -0.0,
    1e-300,
    -1e-300,
    5e-324,  # the smallest subnormal
    2.2250738585072014e-308,
    1e300,
    -1.7976931348623157e308,
    np.nan,
    np.inf,
    -np.inf,
    0.1,
    1 / 3,
    -2 / 3,
    123456789012.5,
    999999999999.5,  # 12 significant digits round it up: 1e+12
    1e15 + 1,
    0.000123456789012345,
    1.0,
    -1.0,
]


def test_csv_rows_are_savetxts_bytes_for_awkward_values():
    data = np.array(AWKWARD).reshape(4, 5)
    text = io.StringIO()
    write_csv_rows(text, data)
    assert text.getvalue() == savetxt_text(data)
    assert text.getvalue().splitlines() == [
        "0,-0,1e-300,-1e-300,4.94065645841e-324",
        "2.22507385851e-308,1e+300,-1.79769313486e+308,nan,inf",
        "-inf,0.1,0.333333333333,-0.666666666667,123456789012",
        "1e+12,1e+15,0.000123456789012,1,-1",
    ]


@pytest.mark.parametrize("rows", [0, 1, CSV_BLOCK_ROWS - 1, CSV_BLOCK_ROWS, 2 * CSV_BLOCK_ROWS + 3])
@pytest.mark.parametrize("columns", [1, 7])
def test_csv_rows_are_savetxts_bytes_across_blocks(rows, columns, rng):
    data = rng.standard_normal((rows, columns)) * 10.0 ** rng.integers(-20, 20, (rows, columns))
    k = min(data.size, len(AWKWARD))
    data.flat[-k:] = AWKWARD[:k]  # into the last block
    text = io.StringIO()
    write_csv_rows(text, data)
    assert text.getvalue() == savetxt_text(data)
    assert text.getvalue().count("\n") == rows


def test_csv_rows_refuse_other_shapes():
    with pytest.raises(ValueError, match="2-D"):
        write_csv_rows(io.StringIO(), np.zeros(3))


def test_to_csv_is_the_header_then_savetxts_bytes(tmp_path, rng):
    time = np.linspace(0.0, 1.0, 2 * CSV_BLOCK_ROWS + 5)
    signals = {"alpha": np.sin(time) * 1e-300, "omega": -np.zeros_like(time), "k_star": np.full_like(time, np.nan)}
    signals["alpha"][::7] = rng.standard_normal(signals["alpha"][::7].size) * 1e12
    result = SimulationResult(time=time, signals=signals, units={}, scenario=None)
    path = result.to_csv(tmp_path / "r.csv")
    expected = "time,alpha,omega,k_star\n" + savetxt_text(np.column_stack([time, *signals.values()]))
    assert path.read_bytes() == expected.encode()
    assert CSV_FORMAT == "%.12g"


# ----------------------------------------------------------------------------- the console entry


def console(*argv: str, before: str = "") -> subprocess.CompletedProcess:
    code = (
        f"import sys\n{before}\nsys.argv = ['antagonist', *sys.argv[1:]]\nfrom antagonist.cli import console\nconsole()"
    )
    return run_python(code, *argv)


def test_console_prints_everything_and_exits_with_the_status():
    proc = console("list", "--json")
    assert proc.returncode == 0, proc.stderr
    assert "fig8" in [row["name"] for row in json.loads(proc.stdout)["scenarios"]]
    bad = console("run", "no-such-scenario", "--out", "unused")
    assert bad.returncode == 2
    assert bad.stderr.startswith("antagonist run: error: scenario: no shipped scenario named 'no-such-scenario'")
    assert bad.stderr.count("\n") == 1


def test_console_runs_exit_handlers_and_waits_for_threads():
    # The thread finishes only after the command has returned, so console() has to wait for it.
    before = (
        "import atexit, threading, time\n"
        "import antagonist.cli.app as app\n"
        "returned, command = threading.Event(), app.main\n"
        "def main(argv=None):\n"
        "    try:\n"
        "        return command(argv)\n"
        "    finally:\n"
        "        returned.set()\n"
        "app.main = main\n"
        "def late():\n"
        "    returned.wait()\n"
        "    time.sleep(0.3)\n"
        "    print('thread finished', flush=True)\n"
        "threading.Thread(target=late).start()\n"
        "atexit.register(lambda: print('exit handler ran', flush=True))\n"
    )
    proc = console("--version", before=before)  # argparse's SystemExit: the usual way
    assert proc.stdout.splitlines() == [f"antagonist {antagonist.__version__}", "thread finished", "exit handler ran"]
    proc = console("list", before=before)  # a command that returns: console's own exit
    assert proc.returncode == 0
    assert proc.stdout.splitlines()[-2:] == ["thread finished", "exit handler ran"]


def test_python_dash_m_antagonist_is_the_console():
    proc = subprocess.run([sys.executable, "-m", "antagonist", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0
    assert proc.stdout == f"antagonist {antagonist.__version__}\n"
    proc = subprocess.run([sys.executable, "-m", "antagonist", "list", "--json"], capture_output=True, text=True)
    assert proc.returncode == 0
    assert json.loads(proc.stdout)["sweeps"]
