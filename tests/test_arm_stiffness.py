"""The arm's closed-form stiffness and viscosity against finite differences (issue 15, item 3).

10,000 random postures (shoulder in its range, elbow in [0.2, π − 0.2] rad, away from the
straight-arm singularity) and random activations; central differences with h = 1e-5
(truncation ~ h² ≈ 1e-10, rounding ~ 1e-16 · |τ| / h ≈ 1e-10, both far below the 1e-6
asked). Points within 1e-5 m of a curve's jump (the ends of the active curve |ΔL| = w_L0,
the passive onset ΔL = 0) or within 1e-4 m/s of V = 0 (the F-V slope's jump), where a
difference straddles a kink, are left out; the tests check that most points remain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from antagonist.model.arm import api
from antagonist.model.arm.parameters import LI_TODOROV_F_MAX, MomentArms, arm_muscle, li_todorov_arm
from antagonist.model.arm.stiffness import stiffness_ellipse

N = 10_000
H = 1e-5
VARYING_ARMS = MomentArms(
    shoulder_cos=(0.005, -0.004, 0.0, 0.0, 0.003, -0.004), elbow_cos=(0.0, 0.0, 0.006, -0.005, 0.004, -0.003)
)
#: Muscles whose passive curves engage in part of the workspace (L_off = 0 at the reference posture).
ARMS = {
    "constant": li_todorov_arm(),
    "varying": li_todorov_arm(
        moment_arms=VARYING_ARMS, muscles=tuple(arm_muscle(f, l_off=0.0) for f in LI_TODOROV_F_MAX)
    ),
    "gaussian": li_todorov_arm(moment_arms=VARYING_ARMS, curves="gaussian"),
}


def _states(arm, seed, moving):
    rng = np.random.default_rng(seed)
    lim = arm.limits
    q = np.column_stack([rng.uniform(lim.shoulder_min, lim.shoulder_max, N), rng.uniform(0.2, math.pi - 0.2, N)])
    w = rng.uniform(-2.0, 2.0, (N, 2)) if moving else np.zeros((N, 2))
    a = rng.uniform(0.0, 1.0, (N, 6))
    return q, w, a


def _smooth(arm, q, w):
    """Points whose differences stay on one piece of every curve."""
    dl = api.arm_muscle_lengths(arm, q)
    w_l0 = np.array([m.w_l0 for m in arm.muscles])
    ok = (np.abs(np.abs(dl) - w_l0) > 1e-5).all(axis=1) & (np.abs(dl) > 1e-5).all(axis=1)
    if np.any(w):
        ok &= (np.abs(api.arm_shortening_velocities(arm, q, w)) > 1e-4).all(axis=1)
    return ok


def _relative_error(closed, fd):
    return np.linalg.norm(closed - fd, axis=(1, 2)) / np.linalg.norm(closed, axis=(1, 2))


def _fd_joint(fn, x, *rest):
    """−∂fn/∂x by central differences, fn returning (N, 2); x (N, 2); result (N, 2, 2)."""
    cols = []
    for k in range(2):
        step = np.zeros(2)
        step[k] = H
        cols.append(-(fn(x + step, *rest) - fn(x - step, *rest)) / (2 * H))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("name", list(ARMS))
@pytest.mark.parametrize("moving", [False, True])
def test_joint_stiffness_equals_finite_differences(name, moving):
    arm = ARMS[name]
    q, w, a = _states(arm, 1, moving)
    ok = _smooth(arm, q, w)
    assert ok.mean() > 0.8
    closed = api.arm_joint_stiffness(arm, q, a, w)[ok]
    fd = _fd_joint(lambda x: api.arm_muscle_torques(arm, x, w, a), q)[ok]
    assert _relative_error(closed, fd).max() < 1e-6
    if not moving:  # at rest K_q is symmetric
        np.testing.assert_array_equal(closed[:, 0, 1], closed[:, 1, 0])


@pytest.mark.parametrize("name", list(ARMS))
def test_joint_viscosity_equals_finite_differences(name):
    arm = ARMS[name]
    q, w, a = _states(arm, 2, True)
    ok = _smooth(arm, q, w)
    assert ok.mean() > 0.8
    closed = api.arm_joint_viscosity(arm, q, a, w)[ok]
    fd = _fd_joint(lambda v: api.arm_muscle_torques(arm, q, v, a), w)[ok]
    assert _relative_error(closed, fd).max() < 1e-6
    assert (np.linalg.eigvalsh(closed) >= -1e-12).all()  # a muscle only damps


@pytest.mark.parametrize("name", list(ARMS))
def test_endpoint_stiffness_equals_finite_differences(name):
    # The hand's force on the environment F_h = J⁻ᵀ τ; K_x = −∂F_h/∂x = −(∂F_h/∂q) J⁻¹,
    # with the posture held against the external force F = −F_h.
    arm = ARMS[name]
    q, w, a = _states(arm, 3, False)
    ok = _smooth(arm, q, w)
    q, a = q[ok], a[ok]

    def hand_force(x):
        return np.linalg.solve(
            np.swapaxes(api.arm_jacobian(arm, x), -1, -2), api.arm_muscle_torques(arm, x, 0.0, a)[..., None]
        )[..., 0]

    jac = api.arm_jacobian(arm, q)
    fd = _fd_joint(hand_force, q) @ np.linalg.inv(jac)
    closed = api.arm_endpoint_stiffness(arm, q, a, -hand_force(q))
    assert _relative_error(closed, fd).max() < 1e-6
    # The load term matters: without it the answer is off by much more than the tolerance.
    assert _relative_error(api.arm_endpoint_stiffness(arm, q, a), fd).max() > 1e-2


def test_endpoint_viscosity_maps_joint_viscosity_through_the_jacobian():
    arm = ARMS["varying"]
    q, _, a = _states(arm, 4, False)
    jinv = np.linalg.inv(api.arm_jacobian(arm, q))
    for side in (1.0, -1.0):
        b_q = api.arm_joint_viscosity(arm, q, a, side=side)
        expected = np.swapaxes(jinv, -1, -2) @ b_q @ jinv
        np.testing.assert_allclose(api.arm_endpoint_viscosity(arm, q, a, side=side), expected, rtol=1e-12, atol=1e-9)


def test_typical_joint_stiffness_is_of_human_order():
    # At the reference posture (45°, 90°) every muscle sits at ΔL = L_off = −w_L0/2 on its
    # ascending limb, where dF/dΔL = −2 ΔL/w_L0² · a · F_max = F_max / w_L0 at full activation;
    # so K_q = Σ_i R_i R_iᵀ F_max,i / w_L0 with the cited R and F_max.
    arm = li_todorov_arm()
    r = np.array([[0.02, -0.02, 0, 0, 0.015, -0.02], [0, 0, 0.02, -0.02, 0.02, -0.015]])
    f_max = np.array([572.4, 445.2, 699.6, 381.6, 159.0, 318.0])
    expected = (r * (f_max / 0.05)) @ r.T
    k = api.arm_joint_stiffness(arm, [math.pi / 4, math.pi / 2], np.ones(6))
    np.testing.assert_allclose(k, expected, rtol=1e-12)
    # Of the order of human joint stiffness ([[15, 6], [6, 16]] Nm/rad in force-field studies).
    assert 10.0 < k[0, 0] < 40.0
    assert 10.0 < k[1, 1] < 40.0
    assert 0.0 < k[0, 1] < k[0, 0]


def _rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def test_stiffness_ellipse_of_known_eigen_decompositions():
    rng = np.random.default_rng(5)
    theta = rng.uniform(-math.pi / 2, math.pi / 2, 1000)
    minor = rng.uniform(1.0, 50.0, 1000)
    major = minor * rng.uniform(1.01, 10.0, 1000)
    rot = _rotation(theta)
    k = rot @ (np.eye(2) * np.stack([major, minor], -1)[..., None, :]) @ np.swapaxes(rot, -1, -2)
    e = stiffness_ellipse(k)
    np.testing.assert_allclose(e.major, major, rtol=1e-12)
    np.testing.assert_allclose(e.minor, minor, rtol=1e-10)
    np.testing.assert_allclose(e.area, math.pi * major * minor, rtol=1e-10)
    np.testing.assert_allclose(e.aspect, major / minor, rtol=1e-10)
    # Orientation is that of the major axis, modulo π.
    diff = np.angle(np.exp(2j * (e.orientation - theta))) / 2
    np.testing.assert_allclose(diff, 0.0, atol=1e-10)
    assert ((e.orientation > -math.pi / 2) & (e.orientation <= math.pi / 2)).all()
    # A matrix's antisymmetric part is ignored: only the symmetric part stores energy.
    skew = np.array([[0.0, 3.0], [-3.0, 0.0]])
    assert stiffness_ellipse(k[0] + skew) == pytest.approx(stiffness_ellipse(k[0]), rel=1e-12)
    # Hand-checked: the axes of diag(1, 4) lie along y, the larger first.
    assert stiffness_ellipse(np.diag([1.0, 4.0])) == pytest.approx((math.pi / 2, 4.0, 1.0, 4 * math.pi, 4.0))
