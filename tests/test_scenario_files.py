"""Malformed scenario files fail with one clear line naming the key path, exit status 2."""

import pytest

import antagonist as ag
from antagonist.cli import main

GOOD = """
duration = 1.0
[params]
preset = "paper"
[initial]
alpha = -0.4
[activation]
a1 = 0.5
a2 = 0.6
[[loads]]
type = "tip_force"
force = -15.0
[[loads]]
type = "torque_pulses"
amplitude = 20.0
duration = 0.02
starts = [0.5]
"""


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_good_file_loads(tmp_path):
    sc = ag.load_scenario(write(tmp_path, GOOD))
    assert sc.name == "case"
    assert sc.duration == 1.0
    assert len(sc.loads) == 2


BAD = [
    ("unknown key", GOOD.replace("duration = 1.0", "duration = 1.0\nspeed = 3"), "speed: unknown key; expected one of"),
    (
        "unknown nested key",
        GOOD.replace("alpha = -0.4", "alpha = -0.4\nomgea = 1"),
        "initial.omgea: unknown key; expected one of: alpha, omega",
    ),
    (
        "wrong type",
        GOOD.replace("duration = 1.0", 'duration = "long"'),
        "duration: must be in (0, 100000] [s], got 'long' (not a number)",
    ),
    (
        "negative duration",
        GOOD.replace("duration = 1.0", "duration = -1.0"),
        "duration: must be in (0, 100000] [s], got -1",
    ),
    ("activation 1.2", GOOD.replace("a1 = 0.5", "a1 = 1.2"), "activation.a1[0]: must be in [0, 1], got 1.2"),
    (
        "negative pulse duration",
        GOOD.replace("duration = 0.02", "duration = -0.02"),
        "loads[1].duration: must be > 0 [s], got -0.02",
    ),
    (
        "unknown load type",
        GOOD.replace('type = "tip_force"', 'type = "spring"'),
        "loads[0].type: must be one of tip_force, torque_step",
    ),
    ("missing load field", GOOD.replace("force = -15.0", ""), "loads[0].force: is required"),
    (
        "unknown preset",
        GOOD.replace('preset = "paper"', 'preset = "fast"'),
        "params.preset: unknown preset 'fast'; choose one of: paper, calibrated",
    ),
    (
        "unknown parameter",
        GOOD.replace('preset = "paper"', 'preset = "paper"\noverrides = { extensor = { vmax = 3 } }'),
        "params.overrides.extensor.vmax: unknown parameter; known here: l_off",
    ),
    (
        "parameter out of range",
        GOOD.replace('preset = "paper"', 'preset = "paper"\noverrides = { "joint.mass" = -1 }'),
        "params.overrides.joint.mass: must be >= 0 [kg], got -1",
    ),
    ("missing duration", GOOD.replace("duration = 1.0", ""), "duration: is required"),
    ("NaN", GOOD.replace("alpha = -0.4", "alpha = nan"), "initial.alpha: must be finite [rad], got nan"),
    (
        "equilibrium without target",
        GOOD.replace("a2 = 0.6", 'a2 = "equilibrium"'),
        "activation.alpha_star: is required",
    ),
    (
        "infeasible equilibrium",
        GOOD.replace("a2 = 0.6", 'a2 = "equilibrium"\nalpha_star = -0.4').replace("force = -15.0", "force = 300.0"),
        "activation: no feasible equilibrium at alpha_star = -0.4",
    ),
    ("loads not a list", 'loads = "none"\n' + GOOD.split("[[loads]]")[0], "loads: must be an array of tables"),
    (
        "schedule length mismatch",
        GOOD.replace("a1 = 0.5", "times = [0, 1]\na1 = [0.5, 0.5, 0.5]"),
        "activation.a1: must have one value per time (2), got 3",
    ),
    ("overlapping pulses", GOOD.replace("starts = [0.5]", "starts = [0.5, 0.51]"), "loads[1].starts: pulses at 0.5 s"),
    ("invalid TOML", "duration = = 1", "invalid TOML"),
    ("path-like name", 'name = "../escape"\n' + GOOD, "name: must be a file-name-like word"),
    ("list-typed name", 'name = ["a", "b"]\n' + GOOD, "name: must be"),
    ("future schema", "schema = 2\n" + GOOD, "schema: unsupported scenario schema 2; this version reads 1"),
    (
        "activation time constant",
        GOOD.replace('preset = "paper"', 'preset = "paper"\nactivation_dynamics = { tau_act = 2 }'),
        "params.activation_dynamics.tau_act: must be in (0, 1] [s], got 2",
    ),
    (
        "initial activation without dynamics",
        GOOD.replace("alpha = -0.4", "alpha = -0.4\na1 = 0.3"),
        "initial.a1: applies only with activation dynamics",
    ),
]


@pytest.mark.parametrize(("label", "text", "message"), BAD, ids=[b[0] for b in BAD])
def test_malformed_scenario(tmp_path, capsys, label, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ag.ValidationError) as err:
        ag.load_scenario(path)
    assert message in str(err.value)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    cap = capsys.readouterr()
    assert message in cap.err
    assert len(cap.err.strip().splitlines()) == 1
    assert "Traceback" not in cap.err
    assert not out.exists()  # nothing written


def test_missing_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "nope.toml: scenario file not found" in capsys.readouterr().err


def test_params_option_is_validated(tmp_path, capsys):
    assert main(["run", str(write(tmp_path, GOOD)), "--params", "fast", "--out", str(tmp_path)]) == 2
    assert "--params: unknown preset 'fast'" in capsys.readouterr().err


def test_unwritable_output_directory(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert main(["run", str(write(tmp_path, GOOD)), "--out", str(blocker / "sub")]) == 2
    assert "--out: cannot create the output directory" in capsys.readouterr().err


def test_checkout_scenarios_folder_is_the_shipped_one():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "scenarios"
    names = sorted(p.stem for p in root.glob("*.toml"))
    assert names == ag.bundled_scenarios()
    for name in names:
        assert (root / f"{name}.toml").read_bytes() == ag.bundled_scenario(name).read_bytes()


CLOSED = """
duration = 1.0
[initial]
alpha = -0.3
[controller]
gains = "sample-sum"
position = -0.3
stiffness = { times = [0.0, 0.5], values = [5.0, 10.0] }
[[loads]]
type = "sine_torque"
amplitude = 2.0
frequency = 4.0
"""

BAD_CLOSED = [
    ("both sources", CLOSED + "[activation]\na1 = 0.1\na2 = 0.1\n", "activation: give exactly one of [activation]"),
    (
        "unknown gain preset",
        CLOSED.replace('gains = "sample-sum"', 'gains = "fast"'),
        "controller.gains: unknown gain preset 'fast'",
    ),
    (
        "negative gain",
        CLOSED.replace('gains = "sample-sum"', 'gains = { preset = "paper", c_s = -1 }'),
        "controller.gains.c_s: must be >= 0",
    ),
    (
        "unknown gain",
        CLOSED.replace('gains = "sample-sum"', "gains = { c_x = 1 }"),
        "controller.gains.c_x: unknown key",
    ),
    ("missing position", CLOSED.replace("position = -0.3\n", ""), "controller.position: is required"),
    (
        "steps mismatch",
        CLOSED.replace("values = [5.0, 10.0]", "values = [5.0]"),
        "controller.stiffness: steps need equally long",
    ),
    (
        "zero rate",
        CLOSED.replace('gains = "sample-sum"', 'gains = "sample-sum"\nsample_rate = 0'),
        "controller.sample_rate: must be in (0, 100000] [Hz], got 0",
    ),
    (
        "bad option",
        CLOSED.replace('gains = "sample-sum"', 'gains = "sample-sum"\nderivative = "forward"'),
        "controller.derivative: must be one of 'velocity', 'backward'",
    ),
    (
        "pieces out of order",
        CLOSED.replace(
            "position = -0.3", "position = { pieces = [{ start = 0.0, value = -0.3 }, { start = 0.0, value = 0.1 }] }"
        ),
        "controller.position.pieces: starts must increase strictly",
    ),
    (
        "duration between controller samples",
        CLOSED.replace("duration = 1.0", "duration = 1.0005"),
        "duration: must be a whole number of controller samples (1/1000 s), got 1.0005 s",
    ),
    (
        "output rate not dividing the controller's",
        CLOSED + "[output]\nsample_rate = 300.0\n",
        "output.sample_rate: must divide the controller's rate 1000 Hz",
    ),
    (
        "stiffness set-point reaching zero",
        CLOSED.replace("values = [5.0, 10.0]", "values = [5.0, 0.0]"),
        "controller.stiffness: must stay > 0 [Nm/rad] over the run; piece 1 (from t = 0.5 s) can reach 0",
    ),
    (
        "sine set-point dipping below zero",
        CLOSED.replace(
            "stiffness = { times = [0.0, 0.5], values = [5.0, 10.0] }",
            "stiffness = { pieces = [{ start = 0.0, value = 5.0, amplitude = 6.0, frequency = 1.0 }] }",
        ),
        "controller.stiffness: must stay > 0 [Nm/rad] over the run; piece 0 (from t = 0 s) can reach -1",
    ),
    (
        "steps with a bad time",
        CLOSED.replace("times = [0.0, 0.5]", 'times = [0.0, "x"]'),
        "controller.stiffness.times[1]: must be >= 0 [s], got 'x' (not a number)",
    ),
]


@pytest.mark.parametrize(("label", "text", "message"), BAD_CLOSED, ids=[b[0] for b in BAD_CLOSED])
def test_malformed_controller_section(tmp_path, capsys, label, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ag.ValidationError) as err:
        ag.load_scenario(path)
    assert message in str(err.value)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err


def test_closed_loop_file_loads(tmp_path):
    sc = ag.load_scenario(write(tmp_path, CLOSED))
    spec = sc.activation
    assert spec.gains.c_s == pytest.approx(250.0)
    assert spec.stiffness(0.75) == 10.0
    assert spec.options.sample_rate == 1000.0
