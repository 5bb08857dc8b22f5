"""The two-joint arm's controller and the centre-out reaches (issue 15, items 5-6)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from antagonist.analysis.arm_control import matrix_controller, stiffness_schedule
from antagonist.control.arm_controller import (
    ArmControllerSpec,
    ArmTrajectory,
    arm_gains,
    gain_scales,
    minimum_jerk_reach,
)
from antagonist.control.spec import ControllerOptions, Reference
from antagonist.engine.arm import simulate_arm
from antagonist.errors import SimulationError, ValidationError
from antagonist.experiments import arm_reaching as ex
from antagonist.model.arm import api
from antagonist.model.arm.parameters import li_todorov_arm

ARM = li_todorov_arm()
CENTRE = np.array([math.pi / 4, math.pi / 2])


def _hold(k_star=5.0, rule="mean", **changes):
    gains = tuple(dataclasses.replace(g, c_s=0.0) for g in arm_gains(ARM))
    spec = ArmControllerSpec(ArmTrajectory.hold(CENTRE), (Reference.constant(k_star),) * 2, gains, biarticular=rule,
                             **changes)  # fmt: skip
    return simulate_arm(ARM, CENTRE, duration=0.6, controller=spec)


def test_gains_are_the_papers_scaled_by_inertia_torque_and_stiffness_range():
    # Li & Todorov's arm at elbow 90°: M11 = I1 + I2 + m2 l1² = 0.025 + 0.045 + 1.0 * 0.3², M22 = I2.
    # Mean torque per unit activation of each mono-articular pair: 0.02 m x mean F_max.
    # The paper's lever: J = 0.06125 kg m², 0.03 m x (800 + 1200) / 2 N.
    s = gain_scales(ARM)
    np.testing.assert_allclose(s["inertia"], [0.16, 0.045], rtol=1e-12)
    np.testing.assert_allclose(s["torque"], [0.02 * (572.4 + 445.2) / 2, 0.02 * (699.6 + 381.6) / 2], rtol=1e-12)
    shoulder, elbow = arm_gains(ARM)
    assert shoulder.c_p_alpha == pytest.approx(50.0 * (0.16 / 0.06125) * (30.0 / 10.176), rel=1e-12)
    assert elbow.c_p_alpha == pytest.approx(50.0 * (0.045 / 0.06125) * (30.0 / 10.812), rel=1e-12)
    # K_q,jj of full co-activation (11.40 and 11.35 Nm/rad, the arm_joint_stiffness doctest) against K_max = 35.
    assert shoulder.c_p_k == pytest.approx(0.05 * 35.0 / 11.4003, rel=1e-4)
    assert shoulder.c_s == pytest.approx(250.0 * 11.4003 / 35.0, rel=1e-4)
    assert (shoulder.c_p, shoulder.c_d, shoulder.c_ff_alpha) == (0.05, 0.001, 0.0)


def test_inverse_kinematics_round_trip_and_reach_reference():
    x = np.array([[0.1, 0.4], [-0.2, 0.3], [0.35, 0.1]])
    np.testing.assert_allclose(api.arm_hand_position(ARM, api.arm_inverse_kinematics(ARM, x)), x, atol=1e-14)
    with pytest.raises(ValueError, match="out of the arm's reach"):
        api.arm_inverse_kinematics(ARM, [1.0, 0.0])
    traj = minimum_jerk_reach(ARM, CENTRE, [0.1, 0.0], 0.5, onset=0.2)
    hand = api.arm_hand_position(ARM, traj.q)
    start = api.arm_hand_position(ARM, CENTRE)
    np.testing.assert_allclose(hand[-1] - start, [0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(hand[:, 1], start[1], atol=1e-12)  # a straight line
    # Peak hand speed of a minimum-jerk movement: 1.875 x distance / duration, at mid-movement.
    speed = np.linalg.norm(np.einsum("nij,nj->ni", api.arm_jacobian(ARM, traj.q), traj.qdot), axis=1)
    assert speed.max() == pytest.approx(1.875 * 0.1 / 0.5, rel=1e-6)
    assert traj.t[np.argmax(speed)] == pytest.approx(0.45, abs=1e-9)


def test_held_posture_stiffness_loop_reaches_its_reference():
    run = _hold(5.0)
    # K_comp against the closed form of the arm (not the controller's own number), at the end.
    k = api.arm_joint_stiffness(ARM, run.q[-1], run.activations[-1], run.qdot[-1])
    np.testing.assert_allclose(np.diag(k), [5.0, 5.0], atol=1e-3)
    assert np.abs(run.q[-1] - CENTRE).max() < 0.06  # the co-activation's torque imbalance, held by the reflex


@pytest.mark.parametrize("rule", ["none", "mean", "coactivation"])
def test_biarticular_rule_switch(rule):
    run = _hold(4.0, rule)
    a = run.activations
    if rule == "none":
        assert np.all(a[:, 4:] == 0.0)
    elif rule == "mean":
        np.testing.assert_allclose(a[:, 4], 0.5 * (a[:, 0] + a[:, 2]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(a[:, 5], 0.5 * (a[:, 1] + a[:, 3]), rtol=0, atol=1e-15)
    else:
        mean_k = 0.5 * (run.signal("a_k", 0) + run.signal("a_k", 1))
        np.testing.assert_allclose(a[:, 4], np.clip(mean_k, 0.0, 1.0), rtol=0, atol=1e-15)
        np.testing.assert_array_equal(a[:, 4], a[:, 5])
    assert a[-1, 4:].max() > 0.1 or rule == "none"


def test_reach_in_free_space_ends_at_its_target():
    reaches = ex.centre_out(ARM, "low", False)
    errors = np.array([r.end_error for r in reaches])
    assert errors.max() < 6e-3  # measured 4.7 mm at K*_CNS = 1 Nm/rad (docs/controller.md)
    matrix = ex.centre_out(ARM, "matrix", False, targets=4)
    assert max(r.end_error for r in matrix) < 1e-3  # balanced co-activation: measured 0.25 mm


def test_curl_field_deviates_to_the_right_and_coactivation_reduces_it():
    low_free, low_field = ex.centre_out(ARM, "low", False), ex.centre_out(ARM, "low", True)
    high_free, high_field = ex.centre_out(ARM, "high", False), ex.centre_out(ARM, "high", True)
    n = round((ex.ONSET + ex.MOVE) / 1e-3)
    for f, c in zip(low_free, low_field, strict=True):
        d = c.perpendicular[:n] - f.perpendicular[:n]
        # F = B v is perpendicular to v, to the right of the movement for B = [[0, 13], [-13, 0]]:
        # the first large deviation (beyond 2 mm) is to the right (negative).
        first = d[np.argmax(np.abs(d) > 2e-3)]
        assert first < -2e-3, (c.direction, first)
    low = np.mean(ex._field_effect(low_free, low_field))
    high = np.mean(ex._field_effect(high_free, high_field))
    assert low > 0.01  # measured 18 mm at K*_CNS = 1 Nm/rad
    assert high < 0.5 * low  # measured 6.3 mm at 6 Nm/rad


def test_stiffness_matrix_mode_schedule_gives_the_wanted_stiffness():
    traj = minimum_jerk_reach(ARM, CENTRE, [0.0, 0.1], 0.5)
    want = np.array([[6.0, 2.0], [2.0, 6.0]])
    schedule = stiffness_schedule(ARM, traj, want, every=0.1)
    q = np.column_stack([np.interp(schedule.t, traj.t, traj.q[:, j]) for j in (0, 1)])
    np.testing.assert_allclose(api.arm_joint_stiffness(ARM, q, schedule.a), np.broadcast_to(want, (len(q), 2, 2)),
                               atol=1e-8)  # fmt: skip
    np.testing.assert_allclose(api.arm_muscle_torques(ARM, q, 0.0, schedule.a), 0.0, atol=1e-8)  # balanced
    gains = arm_gains(ARM)
    with pytest.raises(ValidationError, match="without the biarticular pair"):  # K12 needs the biarticular pair
        matrix_controller(ARM, ArmTrajectory.hold(CENTRE), want, gains, biarticular="none")
    spec = matrix_controller(ARM, ArmTrajectory.hold(CENTRE), np.diag([6.0, 6.0]), gains, biarticular="none")
    run = simulate_arm(ARM, CENTRE, duration=0.2, controller=spec)
    assert np.all(run.activations[:, 4:] == 0.0)
    assert np.all(run.signal("a_k", 0) == 0.0)


def test_divergence_and_refusals():
    gains = tuple(dataclasses.replace(g, c_p_alpha=1e9) for g in arm_gains(ARM))
    spec = ArmControllerSpec(ArmTrajectory.hold(CENTRE + np.array([0.1, 0.0])), (Reference.constant(2.0),) * 2, gains)
    with pytest.raises(SimulationError, match=r"diverged at t = 0\.0000 s: a_alpha2 = .* shoulder: q = 0\.785"):
        simulate_arm(ARM, CENTRE, duration=0.1, controller=spec)
    base = {"trajectory": ArmTrajectory.hold(CENTRE), "stiffness": (Reference.constant(2.0),) * 2,
            "gains": arm_gains(ARM)}  # fmt: skip
    with pytest.raises(ValidationError, match=r"options\.delay_efferent: the arm's controller supports only 0\.0"):
        ArmControllerSpec(**base, options=ControllerOptions(delay_efferent=0.002))
    with pytest.raises(ValidationError, match="biarticular: must be one of 'none', 'mean', 'coactivation'"):
        ArmControllerSpec(**base, biarticular="both")
    with pytest.raises(ValidationError, match="give a schedule exactly when mode = 'matrix'"):
        ArmControllerSpec(**base, mode="matrix")
    with pytest.raises(ValidationError, match=r"trajectory\.t: must start at 0 s"):
        ArmTrajectory(np.array([0.1]), np.zeros((1, 2)), np.zeros((1, 2)))
    spec = ArmControllerSpec(**base)
    with pytest.raises(ValidationError, match=r"dt: must divide the controller's sample period 0\.001 s"):
        simulate_arm(ARM, CENTRE, duration=0.1, controller=spec, dt=3e-4)
    with pytest.raises(ValidationError, match="record_dt: the closed loop records every controller sample"):
        simulate_arm(ARM, CENTRE, duration=0.1, controller=spec, record_dt=0.01)
    with pytest.raises(ValidationError, match="hand_field: a hand force field needs the closed loop"):
        simulate_arm(ARM, CENTRE, duration=0.1, hand_field=ex.CURL_FIELD)


def test_write_arm_reaching(tmp_path):
    numbers = ex.write_arm_reaching(tmp_path, levels=(1.0, 6.0))
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["arm-reach-deviation.png", "arm-reach-ellipses.png", "arm-reach-paths.png", "arm-reach.gif",
                     "arm-reaching.csv"]  # fmt: skip
    header = (tmp_path / "arm-reaching.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["row", "k_star_cns", "adaptive"]
    rows = np.loadtxt(tmp_path / "arm-reaching.csv", delimiter=",", skiprows=1)
    assert rows.shape == (6, len(header))
    effect = rows[:, header.index("field_effect_mean_mm")]
    assert effect[4] > 2 * effect[5]  # K*=1 against K*=6
    assert numbers["adaptive"]["field_effect_mean_mm"] < numbers["low"]["field_effect_mean_mm"]
    from PIL import Image

    with Image.open(tmp_path / "arm-reach.gif") as gif:
        assert gif.n_frames > 50
