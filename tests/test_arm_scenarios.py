"""Arm scenario files (a top-level [arm] table): reading, every refusal, `antagonist run` on them,
and a scenario's run equal to the direct simulate_arm call bit for bit."""

import copy
import csv
import dataclasses
import json
import math

import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main
from antagonist.control.arm_controller import ArmControllerSpec, arm_gains, minimum_jerk_reach
from antagonist.control.spec import Reference
from antagonist.engine.arm import simulate_arm
from antagonist.engine.arm_results import ARM_SIGNAL_UNITS, ArmScenarioResult, simulate_arm_scenario
from antagonist.experiments.arm_reaching import reach_condition
from antagonist.keypaths import with_changes
from antagonist.model.arm import api
from antagonist.model.arm.parameters import li_todorov_arm
from antagonist.scenario.arm import arm_scenario_from_dict, is_arm_scenario, read_arm_scenario
from antagonist.scenario.toml import read_scenario_file

CENTRE = (math.pi / 4, math.pi / 2)
CURL = ((0.0, 13.0), (-13.0, 0.0))


@pytest.fixture(scope="module")
def reach_data():
    return read_scenario_file(ag.bundled_scenario("arm-reach"))


def _direct_spec(arm):
    """The shipped reach's controller, written out by hand: the experiment's 'low' condition."""
    traj = minimum_jerk_reach(arm, CENTRE, (0.1, 0.0), 0.5, onset=0.3)
    gains = tuple(dataclasses.replace(g, c_s=0.0) for g in arm_gains(arm, base="sample-sum"))
    return ArmControllerSpec(traj, (Reference.constant(1.0),) * 2, gains, biarticular="mean", load_offset=False)


def test_shipped_arm_scenarios_read_as_written():
    assert {"arm-reach", "arm-reach-curl"} <= set(ag.bundled_scenarios())
    free, curl = read_arm_scenario("arm-reach"), read_arm_scenario("arm-reach-curl")
    for sc in (free, curl):
        assert sc.q0 == CENTRE
        assert sc.qdot0 == (0.0, 0.0)
        assert sc.duration == 1.4
        assert sc.sample_rate == 1000.0
        assert sc.dt == 1e-4
        assert sc.activations is None
        assert (sc.reach.target, sc.reach.start, sc.reach.duration) == ((0.1, 0.0), 0.3, 0.5)
        c = sc.controller
        assert (c.mode, c.biarticular, c.load_offset, c.options.sample_rate) == ("joint", "mean", False, 1000.0)
        assert [[p.value for p in r.pieces] for r in c.stiffness] == [[1.0], [1.0]]
        assert all(g.c_s == 0.0 for g in c.gains)
        assert sc.params_label == "li-todorov"
    assert free.name == "arm-reach"
    assert free.field is None
    assert curl.name == "arm-reach-curl"
    assert curl.field == CURL
    # the target: 10 cm along +x from the hand at the central posture
    start = api.arm_hand_position(free.arm, np.array(CENTRE))
    np.testing.assert_allclose(free.target_hand(), start + np.array([0.1, 0.0]), atol=1e-12)


def test_one_joint_files_are_not_arm_scenarios():
    assert not is_arm_scenario(read_scenario_file(ag.bundled_scenario("fig7")))
    assert is_arm_scenario(read_scenario_file(ag.bundled_scenario("arm-reach")))


@pytest.mark.parametrize(("name", "field"), [("arm-reach", None), ("arm-reach-curl", CURL)])
def test_scenario_run_equals_the_direct_call_bit_for_bit(name, field):
    sc = read_arm_scenario(name)
    run = simulate_arm_scenario(sc)
    arm = li_todorov_arm()
    direct = simulate_arm(arm, CENTRE, (0.0, 0.0), duration=1.4, dt=1e-4, controller=_direct_spec(arm),
                          hand_field=field)  # fmt: skip
    for key in ("t", "q", "qdot", "activations", "controller"):
        assert np.array_equal(getattr(run, key), getattr(direct, key)), key
    # and the reaching experiment's own reach of the 'low' condition towards 0 rad
    exp = reach_condition(arm, "low", 0.0, field is not None)
    assert np.array_equal(exp.run.q, run.q)


def test_open_loop_scenario_equals_the_direct_call(reach_data):
    data = copy.deepcopy(reach_data)
    del data["arm"]["controller"]
    data["arm"]["activation"] = {"shoulder_flexor": 0.2, "elbow_extensor": 0.1}
    data["arm"]["initial"]["qdot"] = [0.5, -0.2]
    data["arm"]["params"] = {"segments": {"upper_mass": 1.5}, "muscles": {"elbow_flexor": {"f_max": 600.0}}}
    data["duration"] = 0.05
    data["output"] = {"sample_rate": 2000.0}
    sc = arm_scenario_from_dict(data)
    assert sc.activations == (0.2, 0.0, 0.0, 0.1, 0.0, 0.0)
    assert sc.arm.segments.upper_mass == 1.5
    assert sc.params_label == "li-todorov + overrides"
    assert [m.f_max for m in sc.arm.muscles] == [572.4, 445.2, 600.0, 381.6, 159.0, 318.0]
    arm = li_todorov_arm()
    arm = dataclasses.replace(arm, segments=dataclasses.replace(arm.segments, upper_mass=1.5))
    muscles = list(arm.muscles)
    muscles[2] = dataclasses.replace(muscles[2], f_max=600.0)
    arm = dataclasses.replace(arm, muscles=tuple(muscles))
    run = simulate_arm_scenario(sc)
    direct = simulate_arm(arm, CENTRE, (0.5, -0.2), (0.2, 0.0, 0.0, 0.1, 0.0, 0.0), 0.05, dt=1e-4, record_dt=5e-4)
    assert run.t.size == 101
    assert run.t[-1] == pytest.approx(0.05)
    assert np.array_equal(run.q, direct.q)
    assert np.array_equal(run.qdot, direct.qdot)
    signals = ArmScenarioResult(sc, run).signals()
    assert list(signals) == list(ARM_SIGNAL_UNITS)
    assert np.all(signals["a_shoulder_flexor"] == 0.2)
    assert np.all(signals["a_biarticular_flexor"] == 0.0)
    assert ArmScenarioResult(sc, run).summary()["final_hand_error"] is None


def _refused(data, changes, drop=()):
    data = with_changes(copy.deepcopy(data), changes)
    for path in drop:
        table = data
        *head, last = path.split(".")
        for part in head:
            table = table[part]
        del table[last]
    with pytest.raises(ag.ValidationError) as info:
        arm_scenario_from_dict(data)
    return str(info.value)


REFUSALS = [
    ({"arm.controller.biarticular": "x"}, (),
     "arm.controller.biarticular: must be one of 'none', 'mean', 'coactivation', got 'x'"),
    ({"arm.controller.mode": "y"}, (), "arm.controller.mode: must be one of 'joint', 'matrix', got 'y'"),
    ({"arm.controller.mode": "matrix"}, (),
     "arm.controller.coactivation: give a schedule exactly when mode = 'matrix'"),
    ({"foo": 1}, (), "foo: unknown key; expected one of: schema, name, description, duration, arm, output"),
    ({"arm.bar": 1}, (),
     "arm.bar: unknown key; expected one of: params, initial, activation, controller, field, solver"),
    ({"arm.controller.zzz": 1}, (),
     "arm.controller.zzz: unknown key; expected one of: mode, biarticular, stiffness, stiffness_matrix, gains, "
     "adaptation, load_offset, sample_rate, reach, reference, coactivation, feed_forward_origin"),
    ({"arm.initial.q": [0.7, 3.5]}, (), "arm.initial.q[1]: must be in [0, 2.79253] [rad], got 3.5"),
    ({"arm.initial.qdot": [0.0]}, (),
     "arm.initial.qdot: must be a list of 2 numbers (shoulder, elbow) [rad/s], got [0.0]"),
    ({"arm.initial.alpha": 0.0}, (), "arm.initial.alpha: unknown key; expected one of: q, qdot"),
    ({"arm.params.segments.upper_mass": -1.0}, (), "arm.params.segments.upper_mass: must be > 0 [kg], got -1"),
    ({"arm.params.segments.foo": 1.0}, (),
     "arm.params.segments.foo: unknown parameter; known here: upper_length, forearm_length, upper_mass, "
     "forearm_mass, upper_com, forearm_com, upper_inertia, forearm_inertia, gravity, g"),
    ({"arm.params.muscles.wrist.f_max": 1.0}, (),
     "arm.params.muscles.wrist: set one muscle's field as muscles.<name>.<field>, <name> one of: shoulder_flexor, "
     "shoulder_extensor, elbow_flexor, elbow_extensor, biarticular_flexor, biarticular_extensor"),
    ({"arm.params.muscles.elbow_flexor.f_max": -5.0}, (),
     "arm.params.muscles.elbow_flexor.f_max: must be > 0 [N], got -5"),
    ({"arm.params.segments.upper_com": 0.4}, (),
     "arm.params.segments.upper_com: must be <= upper_length = 0.3 [m], got 0.4"),
    ({"arm.controller.gains": "fast"}, (),
     "arm.controller.gains: unknown gain preset 'fast'; choose one of: paper, sample-sum"),
    ({"arm.controller.adaptation": "yes"}, (), "arm.controller.adaptation: must be true or false, got 'yes'"),
    ({"arm.controller.load_offset": 1}, (), "arm.controller.load_offset: must be true or false, got 1"),
    ({"arm.controller.sample_rate": -1.0}, (), "arm.controller.sample_rate: must be in (0, 100000] [Hz], got -1"),
    ({"arm.controller.stiffness": [1.0, 2.0, 3.0]}, (),
     "arm.controller.stiffness: must be one reference or 2 (shoulder, elbow), got 3"),
    ({}, ("arm.controller.stiffness",),
     "arm.controller.stiffness: is required (K*_CNS [Nm/rad]: a number, or one per joint; or give "
     "stiffness_matrix)"),
    ({"arm.controller.reach.target": [1.0, 0.0]}, (),
     "arm.controller.reach.target: a point out of the arm's reach (|x| must lie in [0.03, 0.63] m)"),
    ({"arm.controller.reach.target": [0.1]}, (),
     "arm.controller.reach.target: must be a list of 2 numbers (dx, dy) [m], got [0.1]"),
    ({"arm.controller.reach.duration": 0.0}, (), "arm.controller.reach.duration: must be in [0.001, 100] [s], got 0"),
    ({"arm.controller.reach.start": -0.1}, (), "arm.controller.reach.start: must be >= 0 [s], got -0.1"),
    ({"arm.controller.reach.foo": 0.0}, (),
     "arm.controller.reach.foo: unknown key; expected one of: target, start, duration"),
    ({"arm.controller.reference": [0.5, 1.0]}, (), "arm.controller.reach: give at most one of reach and reference"),
    ({"arm.field.matrix": [[0.0, 1.0]]}, (),
     "arm.field.matrix: must be a 2 x 2 matrix [[B11, B12], [B21, B22]] [N s/m], got [[0.0, 1.0]]"),
    ({"arm.field.matrix": [[0.0, 1.0], [1.0, 2e4]]}, (),
     "arm.field.matrix[1][1]: must be in [-10000, 10000] [N s/m], got 20000"),
    ({"arm.field.foo": 1}, (), "arm.field.foo: unknown key; expected one of: matrix, curl"),
    ({"output.sample_rate": 300.0}, (),
     "output.sample_rate: must divide the controller's sample rate 1000 Hz, got 300"),
    ({"output.sample_rate": 2000.0}, (), "output.sample_rate: must be in (0, 1000] [Hz], got 2000"),
    ({"output.foo": 1}, (), "output.foo: unknown key; expected one of: sample_rate"),
    ({"duration": -1.0}, (), "duration: must be in (0, 10000] [s], got -1"),
    ({}, ("duration",), "duration: is required (length of the run [s])"),
    ({"schema": 2}, (), "schema: unsupported scenario schema 2; this version reads 1"),
    ({"name": "../x"}, (),
     "name: must be a file-name-like word: letters, digits, '.', '_' or '-', not starting with '.', at most 100 "
     "characters; got '../x'"),
    ({"arm.activation.elbow_flexor": 0.5}, (),
     "arm.activation: give exactly one of [arm.activation] (open loop) and [arm.controller] (closed loop)"),
    ({}, ("arm.controller",),
     "arm.activation: give exactly one of [arm.activation] (open loop) and [arm.controller] (closed loop)"),
]  # fmt: skip


@pytest.mark.parametrize(("changes", "drop", "message"), REFUSALS)
def test_every_refusal_names_the_key_path_and_what_is_allowed(reach_data, changes, drop, message):
    assert _refused(reach_data, changes, drop) == message


@pytest.mark.parametrize(
    ("activation", "field", "message"),
    [
        ({"elbow_flexor": 1.5}, None, "arm.activation.elbow_flexor: must be in [0, 1], got 1.5"),
        ({"wrist": 0.1}, None, "arm.activation.wrist: unknown key; expected one of: shoulder_flexor, "
         "shoulder_extensor, elbow_flexor, elbow_extensor, biarticular_flexor, biarticular_extensor"),
        ({}, {"matrix": CURL}, "arm.field: a hand force field needs the closed loop ([arm.controller])"),
    ],
)  # fmt: skip
def test_open_loop_refusals(reach_data, activation, field, message):
    data = copy.deepcopy(reach_data)
    del data["arm"]["controller"]
    data["arm"]["activation"] = activation
    if field is not None:
        data["arm"]["field"] = {"matrix": [list(r) for r in field]}
    with pytest.raises(ag.ValidationError) as info:
        arm_scenario_from_dict(data)
    assert str(info.value) == message


def _csv(path):
    with path.open() as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def test_run_writes_the_arm_signals_summary_and_figure(tmp_path, capsys):
    results = {}
    for name in ("arm-reach", "arm-reach-curl"):
        assert main(["run", name, "--out", str(tmp_path), "--json"]) == 0
        record = json.loads(capsys.readouterr().out)
        assert sorted(p.rsplit("/", 1)[1] for p in record["files"]) == [f"{name}.{e}" for e in ("csv", "json", "png")]
        header, data = _csv(tmp_path / f"{name}.csv")
        assert header == ["time", "q1", "q2", "qdot1", "qdot2", "hand_x", "hand_y", "a_shoulder_flexor",
                          "a_shoulder_extensor", "a_elbow_flexor", "a_elbow_extensor", "a_biarticular_flexor",
                          "a_biarticular_extensor", "k11", "k12", "k22", "ellipse_major", "ellipse_minor",
                          "ellipse_orientation"]  # fmt: skip
        assert data.shape == (1400, 19)
        assert data[0, 0] == 0.0
        assert data[-1, 0] == pytest.approx(1.399)
        np.testing.assert_allclose(data[0, 1:3], CENTRE, rtol=1e-11)
        # the hand at the central posture: l1 (cos 45°, sin 45°) + l2 (cos 135°, sin 135°)
        l1, l2 = 0.30, 0.33
        np.testing.assert_allclose(data[0, 5:7], [(l1 - l2) / math.sqrt(2), (l1 + l2) / math.sqrt(2)], rtol=1e-10)
        # the ellipse's axes are the eigenvalues of the endpoint stiffness J^-T K_q J^-1 (no load, at rest)
        row = data[700]
        k = np.array([[row[13], row[14]], [row[14], row[15]]])
        q1, q2 = row[1], row[2]
        jac = np.array([[-l1 * math.sin(q1) - l2 * math.sin(q1 + q2), -l2 * math.sin(q1 + q2)],
                        [l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l2 * math.cos(q1 + q2)]])  # fmt: skip
        inv = np.linalg.inv(jac)
        np.testing.assert_allclose(sorted(np.linalg.eigvalsh(inv.T @ k @ inv)), [row[17], row[16]], rtol=1e-6)
        meta = json.loads((tmp_path / f"{name}.json").read_text())
        assert meta["kind"] == "arm"
        assert meta["signal_units"]["ellipse_major"] == "N/m"
        assert meta["units"]["final_hand_error"] == "m"
        target = np.array([(l1 - l2) / math.sqrt(2) + 0.1, (l1 + l2) / math.sqrt(2)])
        error = float(np.linalg.norm(data[-1, 5:7] - target))
        assert meta["summary"]["final_hand_error"] == pytest.approx(error, rel=1e-8)
        assert record["final_hand_error"] == meta["summary"]["final_hand_error"]
        deviation = np.abs(data[:, 6] - data[0, 6]).max()  # the straight path runs along +x
        assert meta["summary"]["max_deviation"] == pytest.approx(deviation, abs=2e-4)
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        results[name] = meta["summary"]
    # the hand ends within 5 mm of the target in both; the curl field pushes it off the path
    assert results["arm-reach"]["final_hand_error"] < 5e-3
    assert results["arm-reach-curl"]["final_hand_error"] < 5e-3
    assert results["arm-reach-curl"]["max_deviation"] > 2 * results["arm-reach"]["max_deviation"]


@pytest.mark.parametrize(
    ("text", "args", "message"),
    [
        ("[arm.controller]\nbiarticular = 'x'\nstiffness = 1.0\n", [],
         "arm.controller.biarticular: must be one of 'none', 'mean', 'coactivation', got 'x'"),
        ("[arm.controller]\nstiffness = 1.0\n", ["--params", "paper"],
         "--params: applies to one-joint scenarios; an arm scenario sets its own ([arm.params], [arm.controller] "
         "gains)"),
        ("[arm.controller]\nstiffness = 1.0\n", ["--gains", "paper"],
         "--gains: applies to one-joint scenarios; an arm scenario sets its own ([arm.params], [arm.controller] "
         "gains)"),
    ],
)  # fmt: skip
def test_bad_arm_input_is_one_line_and_writes_nothing(tmp_path, capsys, text, args, message):
    path = tmp_path / "bad.toml"
    path.write_text("duration = 0.1\n" + text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"antagonist run: error: {message}"
    assert not out.exists()


def test_a_diverging_arm_run_exits_1_and_writes_nothing(tmp_path, capsys):
    path = tmp_path / "diverges.toml"
    path.write_text("duration = 0.5\n[arm.controller]\nstiffness = 1e6\n")  # K*_CNS far beyond the arm's range
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("antagonist run: error: the run diverged at t = 0.0000 s: a_K = ")
    assert "\n" not in err
    assert "exceeds 1000 in magnitude" in err
    assert not out.exists()


def test_matrix_mode_and_a_sampled_joint_reference_are_read():
    schedule = {"t": [0.0, 0.1], "a": [[0.1, 0.1, 0.1, 0.1, 0.05, 0.05], [0.2, 0.2, 0.2, 0.2, 0.1, 0.1]]}
    reference = {"t": [0.0, 0.3], "q": [[0.7, 1.5], [0.8, 1.4]]}
    ctl = {"mode": "matrix", "stiffness": [6.0, 5.0], "coactivation": schedule, "reference": reference}
    sc = arm_scenario_from_dict({"duration": 0.3, "arm": {"controller": ctl}, "output": {"sample_rate": 100.0}})
    c = sc.controller
    assert c.mode == "matrix"
    assert c.coactivation.table().tolist() == [
        [0.0, 0.1, 0.1, 0.1, 0.1, 0.05, 0.05],
        [0.1, 0.2, 0.2, 0.2, 0.2, 0.1, 0.1],
    ]
    assert c.trajectory.table().tolist() == [[0.0, 0.7, 1.5, 0.0, 0.0], [0.3, 0.8, 1.4, 0.0, 0.0]]
    assert [r.pieces[0].value for r in c.stiffness] == [6.0, 5.0]
    assert sc.reach is None
    np.testing.assert_allclose(sc.target_hand(), api.arm_hand_position(sc.arm, np.array([0.8, 1.4])))
    signals = ArmScenarioResult.of(sc).signals()
    assert signals["time"].tolist() == pytest.approx([0.01 * i for i in range(30)])


@pytest.mark.parametrize(
    ("controller", "message"),
    [
        ({"reference": {"t": [0.1, 0.3], "q": [[0.7, 1.5], [0.8, 1.5]]}},
         "arm.controller.reference.t: must start at 0 s and increase strictly"),
        ({"reference": {"t": [0.0, 0.3], "q": [[0.7, 1.5]]}},
         "arm.controller.reference.q: must have shape (2, 2), got (1, 2)"),
        ({"reference": {"q": [[0.7, 1.5]]}},
         "arm.controller.reference.t: is required (sample times [s] and postures [rad])"),
        ({"mode": "matrix", "coactivation": {"t": [0.0], "a": [[1.5] * 6]}},
         "arm.controller.coactivation.a: must lie in [0, 1]"),
        ({"mode": "matrix", "coactivation": {"t": [0.0], "a": [[0.5] * 5]}},
         "arm.controller.coactivation.a: must have shape (1, 6), got (1, 5)"),
        ({"feed_forward_origin": [0.1]}, "arm.controller.feed_forward_origin: must hold 2 entries (shoulder, elbow)"),
    ],
)  # fmt: skip
def test_controller_table_refusals(controller, message):
    with pytest.raises(ag.ValidationError) as info:
        arm_scenario_from_dict({"duration": 1.0, "arm": {"controller": {"stiffness": 1.0, **controller}}})
    assert str(info.value) == message


def test_the_one_joint_readers_say_an_arm_file_is_an_arm_scenario(tmp_path, capsys):
    with pytest.raises(ag.ValidationError, match=r"^arm: this is an arm scenario \(a top-level \[arm\] table\)"):
        ag.load_scenario("arm-reach")
    assert main(["stability", "arm-reach"]) == 2
    assert capsys.readouterr().err.startswith("antagonist stability: error: arm: this is an arm scenario")


@pytest.mark.parametrize(("stiffness", "key"), [(-2.0, "[0]"), ([3.0, 0.0], "[1]")])
def test_a_stiffness_reference_must_stay_positive(stiffness, key):
    """K*_CNS divides the compliant offset (12), as in the one-joint controller."""
    from antagonist.scenario.arm import arm_scenario_from_dict
    from antagonist.scenario.toml import read_scenario_file

    data = read_scenario_file(ag.bundled_scenario("arm-reach"))
    data["arm"]["controller"]["stiffness"] = stiffness
    with pytest.raises(ag.ValidationError) as err:
        arm_scenario_from_dict(data)
    assert err.value.key == f"arm.controller.stiffness{key}"
    assert "must stay > 0 [Nm/rad] over the run" in err.value.message
