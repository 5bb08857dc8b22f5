"""Arm scenario files in the stiffness-matrix mode: ``[arm.controller] stiffness_matrix``.

The shipped arm-reach-matrix runs bit for bit as the same spec built in Python
(matrix_controller) and as the reaching experiment's "matrix" condition; bad matrices are
refused naming the key path."""

import copy
import dataclasses
import math

import numpy as np
import pytest

import antagonist as ag
from antagonist.control.arm_controller import arm_gains, minimum_jerk_reach
from antagonist.control.arm_matrix import matrix_controller
from antagonist.engine.arm import simulate_arm
from antagonist.engine.arm_results import ArmScenarioResult, simulate_arm_scenario
from antagonist.experiments.arm_reaching import reach_condition
from antagonist.keypaths import with_changes
from antagonist.model.arm import api
from antagonist.model.arm.parameters import li_todorov_arm
from antagonist.scenario.arm import arm_scenario_from_dict, read_arm_scenario
from antagonist.scenario.toml import read_scenario_file

CENTRE = (math.pi / 4, math.pi / 2)
CURL = ((0.0, 13.0), (-13.0, 0.0))
WANT = ((6.0, 2.0), (2.0, 6.0))


@pytest.fixture(scope="module")
def matrix_data():
    return read_scenario_file(ag.bundled_scenario("arm-reach-matrix"))


def test_shipped_matrix_scenario_reads_as_written():
    sc = read_arm_scenario("arm-reach-matrix")
    c = sc.controller
    assert sc.stiffness_matrix == WANT
    assert (c.mode, c.biarticular, c.load_offset) == ("matrix", "mean", False)
    # K*_CNS of the offset (12) is the wanted diagonal
    assert [[p.value for p in r.pieces] for r in c.stiffness] == [[6.0], [6.0]]
    assert all(g.c_s == 0.0 for g in c.gains)
    assert sc.field == CURL
    # the schedule: every 10 ms to the reference's end (0.8 s), each giving K_q = WANT at rest, balanced
    sched = c.coactivation
    np.testing.assert_allclose(sched.t, np.arange(81) * 0.01, atol=1e-12)
    q = np.column_stack([np.interp(sched.t, c.trajectory.t, c.trajectory.q[:, j]) for j in (0, 1)])
    np.testing.assert_allclose(api.arm_joint_stiffness(sc.arm, q, sched.a), np.broadcast_to(WANT, (81, 2, 2)),
                               atol=1e-8)  # fmt: skip
    np.testing.assert_allclose(api.arm_muscle_torques(sc.arm, q, 0.0, sched.a), 0.0, atol=1e-8)


def test_matrix_scenario_runs_bit_for_bit_as_the_python_spec():
    sc = read_arm_scenario("arm-reach-matrix")
    run = simulate_arm_scenario(sc)
    arm = li_todorov_arm()
    traj = minimum_jerk_reach(arm, CENTRE, (0.1, 0.0), 0.5, onset=0.3)
    gains = tuple(dataclasses.replace(g, c_s=0.0) for g in arm_gains(arm, base="sample-sum"))
    spec = matrix_controller(arm, traj, np.array(WANT), gains, biarticular="mean", load_offset=False)
    assert np.array_equal(sc.controller.coactivation.table(), spec.coactivation.table())
    direct = simulate_arm(arm, CENTRE, (0.0, 0.0), duration=1.4, dt=1e-4, controller=spec, hand_field=CURL)
    for key in ("t", "q", "qdot", "activations", "controller"):
        assert np.array_equal(getattr(run, key), getattr(direct, key)), key
    # and the reaching experiment's "matrix" condition towards 0 rad in the field
    assert np.array_equal(reach_condition(arm, "matrix", 0.0, True).run.q, run.q)
    meta = ArmScenarioResult(sc, run).metadata()
    assert meta["controller"]["mode"] == "matrix"
    assert meta["controller"]["stiffness_matrix"] == [[6.0, 2.0], [2.0, 6.0]]


def test_the_matrix_mode_without_biarticular_pair_takes_a_diagonal(matrix_data):
    data = with_changes(copy.deepcopy(matrix_data), {"arm.controller.stiffness_matrix": [[6.0, 0.0], [0.0, 6.0]],
                                                     "arm.controller.biarticular": "none"})  # fmt: skip
    sc = arm_scenario_from_dict(data)
    assert np.all(sc.controller.coactivation.a[:, 4:] == 0.0)
    # the per-joint stiffness may be given when it is the diagonal
    data = with_changes(data, {"arm.controller.stiffness": [6.0, 6.0], "arm.controller.mode": "matrix"})
    assert arm_scenario_from_dict(data).controller.coactivation.table().shape == (81, 7)


def _message(data, changes):
    with pytest.raises(ag.ValidationError) as info:
        arm_scenario_from_dict(with_changes(copy.deepcopy(data), changes))
    return str(info.value)


KEY = "arm.controller.stiffness_matrix"
MATRIX_REFUSALS = [
    ({KEY: [[6.0, 2.0], [1.0, 6.0]]},
     f"{KEY}: must be symmetric (K12 = K21: muscles at rest give a symmetric K_q), got K12 = 2, K21 = 1 [Nm/rad]"),
    ({KEY: [[1.0, 2.0], [2.0, 1.0]]},
     f"{KEY}: must be positive definite (K11 > 0 and K11 K22 - K12² > 0), got K11 = 1 Nm/rad, determinant -3 "
     "(Nm/rad)²"),
    ({KEY: [[-6.0, 0.0], [0.0, -6.0]]},
     f"{KEY}: must be positive definite (K11 > 0 and K11 K22 - K12² > 0), got K11 = -6 Nm/rad, determinant 36 "
     "(Nm/rad)²"),
    ({KEY: [[6.0, 2.0, 0.0], [2.0, 6.0, 0.0]]},
     f"{KEY}[0]: must be a row of 2 numbers [Nm/rad], got [6.0, 2.0, 0.0]"),
    ({KEY: [[6.0, 2.0], [2.0, 6.0], [0.0, 0.0]]},
     f"{KEY}: must be a symmetric 2 x 2 matrix [[K11, K12], [K12, K22]] [Nm/rad], got [[6.0, 2.0], [2.0, 6.0], "
     "[0.0, 0.0]]"),
    ({KEY: 6.0}, f"{KEY}: must be a symmetric 2 x 2 matrix [[K11, K12], [K12, K22]] [Nm/rad], got 6.0"),
    ({KEY: [[6.0, 2.0], [2.0, math.nan]]}, f"{KEY}[1][1]: must be in [-10000, 10000] [Nm/rad], got nan"),
    ({KEY: [[6.0, "2"], [2.0, 6.0]]}, f"{KEY}[0][1]: must be in [-10000, 10000] [Nm/rad], got '2' (not a number)"),
    ({"arm.controller.stiffness": 1.0},
     "arm.controller.stiffness: conflicts with stiffness_matrix: in mode 'matrix' K*_CNS is its diagonal (6, 6) "
     "Nm/rad; leave stiffness out or give that"),
    ({"arm.controller.stiffness": [6.0, 5.0]},
     "arm.controller.stiffness: conflicts with stiffness_matrix: in mode 'matrix' K*_CNS is its diagonal (6, 6) "
     "Nm/rad; leave stiffness out or give that"),
    ({"arm.controller.mode": "joint"}, "arm.controller.mode: stiffness_matrix selects mode 'matrix', got 'joint'"),
    ({"arm.controller.coactivation": {"t": [0.0], "a": [[0.1] * 6]}},
     "arm.controller.coactivation: give at most one of coactivation and stiffness_matrix (the schedule is solved "
     "from the matrix)"),
]  # fmt: skip


@pytest.mark.parametrize(("changes", "message"), MATRIX_REFUSALS)
def test_bad_stiffness_matrices_are_refused_naming_the_key_path(matrix_data, changes, message):
    assert _message(matrix_data, changes) == message


def test_an_unreachable_stiffness_is_refused_naming_the_key_path(matrix_data):
    # K12 needs the biarticular pair; far beyond full co-activation (about 11 Nm/rad on the diagonal)
    for changes, fragment in (
        ({"arm.controller.biarticular": "none"}, "without the biarticular pair"),
        ({KEY: [[60.0, 0.0], [0.0, 60.0]]}, "no activations in [0, 1] hold q = "),
    ):
        message = _message(matrix_data, changes)
        assert message.startswith(f"{KEY}: no activations in [0, 1] hold q = "), message
        assert fragment in message
