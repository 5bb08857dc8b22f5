"""Linearisation of (7) at an equilibrium with constant activations."""

import numpy as np
import pytest

import antagonist as ag
from antagonist.model.paper import TABLE_3

LOAD = {"load_force": TABLE_3["load_force"], "load_mass": TABLE_3["load_mass"]}


def _fd_jacobian(plant, alpha, a1, a2, side):
    """Jacobian of (omega, domega/dt) by finite differences; one-sided in omega."""
    h = 1e-6
    tau_l = LOAD["load_force"] * plant.joint.length

    def acc(x, w):
        return ag.angular_acceleration(plant, x, w, a1, a2, tau_l, LOAD["load_mass"])

    d_alpha = (acc(alpha + h, 0.0) - acc(alpha - h, 0.0)) / (2 * h)
    d_omega = (acc(alpha, side * h) - acc(alpha, 0.0)) / (side * h)
    return np.array([[0.0, 1.0], [d_alpha, d_omega]])


@pytest.mark.parametrize("case", ["low", "medium", "high"])
@pytest.mark.parametrize("name", ["paper", "calibrated"])
def test_jacobians_match_finite_differences(name, case):
    plant = ag.preset(name)
    a1 = TABLE_3["cases"][case][0]
    eq = ag.solve_equilibrium(plant, TABLE_3["alpha_star"], a1=a1, **LOAD)
    lin = ag.linearize(plant, eq.alpha, eq.a1, eq.a2, **LOAD)
    assert lin.residual_acceleration == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(
        lin.jacobian_flexing, _fd_jacobian(plant, eq.alpha, eq.a1, eq.a2, 1.0), rtol=1e-5, atol=1e-8
    )
    np.testing.assert_allclose(
        lin.jacobian_extending, _fd_jacobian(plant, eq.alpha, eq.a1, eq.a2, -1.0), rtol=1e-5, atol=1e-8
    )
    # Section 4: "alpha* corresponds to a stable equilibrium in all analyzed cases".
    assert lin.stable


def test_damping_grows_with_coactivation(calibrated):
    zetas = []
    for case in ("low", "medium", "high"):
        eq = ag.solve_equilibrium(calibrated, -0.4, a1=TABLE_3["cases"][case][0], **LOAD)
        zetas.append(ag.linearize(calibrated, -0.4, eq.a1, eq.a2, **LOAD).damping_ratio)
    assert zetas[0] < zetas[1] < zetas[2]


def test_eigenvalues_of_the_mean_jacobian(paper):
    eq = ag.solve_equilibrium(paper, -0.4, a1=1.0, **LOAD)
    lin = ag.linearize(paper, -0.4, eq.a1, eq.a2, **LOAD)
    j = lin.inertia
    # Characteristic polynomial s^2 + (B/J) s + K_eff/J.
    roots = np.roots([1.0, lin.viscosity / j, lin.effective_stiffness / j])
    np.testing.assert_allclose(np.sort_complex(lin.eigenvalues), np.sort_complex(roots), rtol=1e-12)
    assert lin.natural_frequency == pytest.approx(np.sqrt(lin.effective_stiffness / j))
    # MODEL.md 5.2: with the printed V_max the high case is barely damped (zeta ~ 0.03).
    assert lin.damping_ratio == pytest.approx(0.03, abs=0.005)


def test_gravity_stiffens_below_horizontal(paper):
    lin_on = ag.linearize(paper, -0.4, 0.5, 0.5)
    lin_off = ag.linearize(paper.replace({"joint.gravity": False}), -0.4, 0.5, 0.5)
    g_moment = 1.5 * 0.35 / 2 * 9.81
    assert lin_off.effective_stiffness == pytest.approx(lin_off.stiffness)
    assert lin_on.effective_stiffness - lin_on.stiffness == pytest.approx(-g_moment * np.sin(-0.4))


def test_unactuated_joint_is_not_asymptotically_stable(paper):
    # No activation: no viscosity, eigenvalues on the imaginary axis (or a saddle).
    lin = ag.linearize(paper.replace({"joint.gravity": False}), 0.0, 0.0, 0.0)
    assert not lin.stable
