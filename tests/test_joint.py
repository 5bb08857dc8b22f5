"""Net torque (8), stiffness (9) and viscosity (Appendix B, corrected): values and identities."""

import dataclasses

import numpy as np
import pytest

import antagonist as ag
from antagonist.model.paper import TABLE_1


def test_torque_by_hand(paper):
    # alpha = 0, rest, full activation: dL1 = 0 -> F1 = 800 N (no passive force at dL = 0);
    # dL2 = -0.035 -> F2 = 1200 (1 - (0.035/0.06)^2); tau = r (F2 - F1).
    f2 = 1200 * (1 - (0.035 / 0.06) ** 2)
    assert ag.net_torque(paper, 0.0, 0.0, 1.0, 1.0) == pytest.approx(0.03 * (f2 - 800.0))
    f1, f2_model = ag.muscle_forces(paper, 0.0, 0.0, 1.0, 1.0)
    assert (f1, f2_model) == pytest.approx((800.0, f2))


def test_stiffness_by_hand(paper):
    # alpha = 0, a = 1, omega = 0: K = r^2 (F1max * (-2 dL1/w1^2) + F2max * (-2 dL2/w2^2)),
    # dL1 = 0, dL2 = -0.035, no passive stretch in either muscle.
    expected = 0.03**2 * (1200 * 2 * 0.035 / 0.06**2)
    assert ag.joint_stiffness(paper, 0.0, 0.0, 1.0, 1.0) == pytest.approx(expected)


def _random_points(rng, n, plant):
    alpha = rng.uniform(-1.4, 1.4, n)
    omega = rng.uniform(-10.0, 10.0, n)
    a1, a2 = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    # Stay away from the known kinks: |dL| = w_L0 (F_La ends), dL = 0 (passive onset),
    # omega = 0 (F_V slope jump, affects B only).
    r = plant.joint.radius
    dl1 = plant.extensor.l_off + r * alpha
    dl2 = plant.flexor.l_off - r * alpha
    margin = 1e-5
    ok = (
        (np.abs(np.abs(dl1) - plant.extensor.w_l0) > margin)
        & (np.abs(np.abs(dl2) - plant.flexor.w_l0) > margin)
        & (np.abs(dl1) > margin)
        & (np.abs(dl2) > margin)
        & (np.abs(omega) > 1e-3)
    )
    return alpha[ok], omega[ok], a1[ok], a2[ok]


@pytest.mark.parametrize("name", ["paper", "calibrated"])
def test_closed_forms_match_finite_differences(name, rng):
    plant = ag.preset(name)
    alpha, omega, a1, a2 = _random_points(rng, 12_000, plant)
    assert alpha.size >= 10_000
    # tau is piecewise quadratic in alpha, so a central difference is exact there up to
    # rounding; h = 1e-4 keeps rounding (eps * 30 Nm / h ~ 1e-10) far below the tolerance
    # while the kink margins above (1e-5 m in dL, i.e. > r h) keep every stencil on one piece.
    h = 1e-4
    k = ag.joint_stiffness(plant, alpha, omega, a1, a2)
    k_fd = -(ag.net_torque(plant, alpha + h, omega, a1, a2) - ag.net_torque(plant, alpha - h, omega, a1, a2)) / (2 * h)
    b = ag.joint_viscosity(plant, alpha, omega, a1, a2)
    b_fd = -(ag.net_torque(plant, alpha, omega + h, a1, a2) - ag.net_torque(plant, alpha, omega - h, a1, a2)) / (2 * h)
    # The floor of 1e-3 Nm/rad (Nms/rad) keeps "relative" meaningful where K or B nears 0.
    assert np.max(np.abs(k - k_fd) / np.maximum(np.abs(k), 1e-3)) < 1e-6
    assert np.max(np.abs(b - b_fd) / np.maximum(np.abs(b), 1e-3)) < 1e-6


def test_viscosity_one_sided_values_at_rest(paper):
    # One-sided finite differences reproduce each side of the jump at omega = 0.
    alpha, a1, a2, h = -0.2, 0.7, 0.4, 1e-7
    tau0 = ag.net_torque(paper, alpha, 0.0, a1, a2)
    right = -(ag.net_torque(paper, alpha, h, a1, a2) - tau0) / h
    left = -(tau0 - ag.net_torque(paper, alpha, -h, a1, a2)) / h
    assert ag.joint_viscosity(paper, alpha, 0.0, a1, a2, side=1.0) == pytest.approx(right, rel=1e-5)
    assert ag.joint_viscosity(paper, alpha, 0.0, a1, a2, side=-1.0) == pytest.approx(left, rel=1e-5)
    assert left != pytest.approx(right, rel=0.1)


def test_swapping_the_muscles_mirrors_the_torque(paper, rng):
    mirrored = dataclasses.replace(paper, extensor=paper.flexor, flexor=paper.extensor)
    alpha, omega = rng.uniform(-0.8, 0.8, 500), rng.uniform(-5, 5, 500)
    a1, a2 = rng.uniform(0, 1, 500), rng.uniform(0, 1, 500)
    np.testing.assert_allclose(
        ag.net_torque(mirrored, -alpha, -omega, a2, a1),
        -ag.net_torque(paper, alpha, omega, a1, a2),
        rtol=1e-13,
        atol=1e-12,
    )
    np.testing.assert_allclose(
        ag.joint_stiffness(mirrored, -alpha, -omega, a2, a1),
        ag.joint_stiffness(paper, alpha, omega, a1, a2),
        rtol=1e-13,
        atol=1e-12,
    )


def test_velocity_clamp_beyond_v_max(calibrated):
    # Calibrated V_max ~ 9.26 m/s: at omega = -400 rad/s the extensor shortens at 12 m/s.
    f1, _ = ag.muscle_forces(calibrated, 0.0, -400.0, 1.0, 0.0)
    assert f1 == 0.0  # no active force, no passive force at dL1 = 0, never negative


def test_stiffness_discontinuity_near_0833(paper):
    # M2 leaves its active curve where -0.035 - r alpha = -0.06, alpha = 0.8333 rad.
    edge = 0.025 / 0.03
    below = ag.joint_stiffness(paper, edge - 1e-6, 0.0, 1.0, 1.0)
    above = ag.joint_stiffness(paper, edge + 1e-6, 0.0, 1.0, 1.0)
    assert below - above == pytest.approx(0.03**2 * 1200 * 2 * 0.06 / 0.06**2, rel=1e-4)


def test_table1_maximal_stiffness_and_viscosity(paper, calibrated):
    k_max, at = ag.max_stiffness(paper)
    # MODEL.md 5.2: 33.3 Nm/rad at alpha = pi/4 (Table 1 says 35).
    assert k_max == pytest.approx(33.3, abs=0.05)
    assert at == pytest.approx(np.pi / 4)
    assert k_max == pytest.approx(TABLE_1["K_max"], rel=0.06)
    b_paper, _ = ag.max_viscosity(paper)
    b_cal, _ = ag.max_viscosity(calibrated)
    # Printed V_max = 150 m/s gives B_max 0.247, 16x below Table 1; the calibrated preset
    # was fitted to Table 1's 4 Nms/rad.
    assert b_paper == pytest.approx(0.247, abs=0.001)
    assert b_cal == pytest.approx(TABLE_1["B_max"], rel=1e-6)
    # V_max does not change the stiffness at rest.
    assert ag.max_stiffness(calibrated)[0] == pytest.approx(k_max, rel=1e-12)


def test_gravity_and_acceleration(paper):
    # tau_G = (m l/2 + M_L l) g cos(alpha)
    expected = (1.5 * 0.35 / 2 + 3 * 0.35) * 9.81 * np.cos(-0.4)
    assert ag.gravity_torque(paper, -0.4, load_mass=3.0) == pytest.approx(expected)
    no_gravity = paper.replace({"joint.gravity": False})
    assert ag.gravity_torque(no_gravity, -0.4) == 0.0
    acc = ag.angular_acceleration(paper, -0.4, 0.0, 0.0, 0.0, load_torque=1.0, load_mass=3.0)
    tau = ag.net_torque(paper, -0.4, 0.0, 0.0, 0.0)
    assert acc == pytest.approx((tau - expected - 1.0) / (0.06125 + 3 * 0.35**2))


def test_limit_torque_pushes_back_and_never_pulls(paper):
    k, b = paper.joint.limits.stiffness, paper.joint.limits.damping
    top = paper.joint.alpha_max
    assert ag.limit_torque(paper, top - 0.01, 3.0) == 0.0
    assert ag.limit_torque(paper, top + 0.01, 0.0) == pytest.approx(-k * 0.01)
    assert ag.limit_torque(paper, top + 0.01, 1.0) == pytest.approx(-(k * 0.01 + b))
    # Leaving the stop fast: the damper would pull; the stop gives no tension.
    assert ag.limit_torque(paper, top + 0.001, -10.0) == 0.0
    off = paper.replace({"joint.limits.enabled": False})
    assert ag.limit_torque(off, top + 0.5, 0.0) == 0.0


def test_arrays_and_scalars_broadcast(paper):
    alpha = np.linspace(-0.5, 0.5, 7)
    k = ag.joint_stiffness(paper, alpha[:, None], 0.0, np.array([0.2, 0.6]), 0.5)
    assert k.shape == (7, 2)
    assert k[3, 1] == ag.joint_stiffness(paper, alpha[3], 0.0, 0.6, 0.5)
    assert isinstance(ag.net_torque(paper, 0.1, 0.0, 0.5, 0.5), float)
