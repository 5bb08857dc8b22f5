"""The command line: outputs, JSON keys and error handling."""

import json
import subprocess
import sys

import pytest

from antagonist.cli import main


def run_json(capsys, *argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize(("a1", "a2"), [(0, 0.215), (0.5, 0.597), (1, 0.979)])
def test_equilibrium_reproduces_table3(capsys, a1, a2):
    out = run_json(capsys, "equilibrium", "--alpha", "-0.4", "--a1", str(a1), "--load-force", "-15", "--load-mass", "3")
    assert out["a2"] == pytest.approx(a2, abs=0.002)
    assert out["feasible"] is True
    assert out["stable"] is True
    for key in ("eigenvalues", "natural_frequency", "damping_ratio", "stiffness"):
        assert out[key] is not None
    assert set(out["eigenvalues"][0]) == {"real", "imag"}
    assert out["units"]["natural_frequency"] == "rad/s"


def test_equilibrium_infeasible_is_reported_not_clipped(capsys):
    # Exit status 3: no feasible equilibrium, printed all the same.
    assert main(["equilibrium", "--alpha", "-0.4", "--a1", "0", "--load-force", "-15", "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is False
    assert out["a2"] < 0
    assert out["eigenvalues"] is None


def test_equilibrium_for_a_wanted_stiffness(capsys):
    out = run_json(
        capsys, "equilibrium", "--alpha", "-0.4", "--stiffness", "15", "--load-force", "-15", "--load-mass", "3"
    )
    assert out["stiffness"] == pytest.approx(15.0)
    assert out["feasible"] is True


def test_stiffness_command_keys(capsys):
    out = run_json(capsys, "stiffness", "--alpha", "0.785398", "--a1", "1", "--a2", "1")
    assert out["stiffness"] == pytest.approx(33.3, abs=0.05)
    assert out["viscosity"] is None  # omega = 0: see the one-sided values
    assert out["viscosity_flexing"] > 0
    # B jumps at omega = 0: the lengthening muscle's F_V slope is ~5x steeper.
    assert out["viscosity_extending"] != pytest.approx(out["viscosity_flexing"], rel=0.1)
    moving = run_json(
        capsys, "stiffness", "--alpha", "0.2", "--omega", "1", "--a1", "1", "--a2", "1", "--params", "calibrated"
    )
    assert moving["viscosity"] == moving["viscosity_flexing"] == moving["viscosity_extending"]
    assert moving["params"] == "calibrated"


def test_human_readable_output(capsys):
    assert main(["stiffness", "--alpha", "0", "--a1", "0.5", "--a2", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "stiffness" in text
    assert "[Nm/rad]" in text


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["stiffness", "--alpha", "0", "--a1", "1.5", "--a2", "0"], "--a1: must be in [0, 1], got 1.5"),
        (["stiffness", "--alpha", "nan", "--a1", "1", "--a2", "0"], "--alpha: must be finite [rad], got nan"),
        (["stiffness", "--alpha", "abc", "--a1", "1", "--a2", "0"], "--alpha: must be a number, got 'abc'"),
        (["equilibrium", "--alpha", "0", "--a1", "1", "--load-mass", "-3"], "--load-mass: must be >= 0 [kg], got -3"),
        (["equilibrium", "--alpha", "0", "--a1", "1", "--params", "fast"], "--params: invalid choice: 'fast'"),
        (["equilibrium", "--alpha", "0"], "one of the arguments --a1 --a2 --stiffness is required"),
        (["equilibrium", "--alpha", "0", "--a1", "1", "--a2", "1"], "not allowed with argument"),
        (["stiffness", "--alpha", "0", "--a1", "1", "--a2", "1", "--bogus"], "unrecognized arguments: --bogus"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(capsys, argv, fragment):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert fragment in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_console_script_exit_status_and_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "antagonist", "stiffness", "--alpha", "0", "--a1", "2", "--a2", "0"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == "antagonist stiffness: error: --a1: must be in [0, 1], got 2 (see --help)"
    assert proc.stdout == ""


# Run in a fresh interpreter with `antagonist` registered as a bare namespace, so that only
# what antagonist.cli itself imports is loaded (antagonist/__init__.py imports its public
# API lazily anyway: tests/test_startup.py checks the real package the same way).
CLI_IMPORTS = """
import contextlib, importlib.util, io, json, sys, types
spec = importlib.util.find_spec("antagonist")
package = types.ModuleType("antagonist")
package.__path__ = list(spec.submodule_search_locations)
sys.modules["antagonist"] = package
from antagonist.cli import main
codes = []
for argv in (["--help"], ["--version"], *([c, "--help"] for c in sys.argv[1:])):
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            main(argv)
        except SystemExit as stop:
            codes.append(stop.code)
heavy = [m for m in ("numba", "matplotlib", "scipy", "xarray", "dask") if m in sys.modules]
print(json.dumps({"codes": codes, "heavy": heavy}))
"""


def test_help_and_version_import_no_numba_matplotlib_or_scipy():
    commands = ["stiffness", "equilibrium", "run", "reproduce", "sweep"]
    proc = subprocess.run([sys.executable, "-c", CLI_IMPORTS, *commands], capture_output=True, text=True, check=True)
    out = json.loads(proc.stdout)
    assert out["codes"] == [0] * (2 + len(commands))
    assert out["heavy"] == []


def test_preset_names_of_the_parser_are_the_presets():
    from antagonist.cli.common import PRESET_NAMES
    from antagonist.model.presets import PRESETS

    assert list(PRESET_NAMES) == list(PRESETS)


def test_python_dash_m_antagonist_cli():
    proc = subprocess.run([sys.executable, "-m", "antagonist.cli", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0
    assert proc.stdout.startswith("antagonist ")
