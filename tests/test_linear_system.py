"""Linearisation and phase portraits of the declared system (any states a scenario switches on)."""

import numpy as np
import pytest

import antagonist as ag
from antagonist.analysis.linear_system import activation_rate_slopes_kernel
from antagonist.engine.prepare import prepare
from antagonist.engine.system import system_rhs
from antagonist.inputs.schedule import ScheduleDrive
from antagonist.model.activation_dynamics import ActivationDynamics, activation_rate_kernel

FIG3 = ("fig3-low", "fig3-medium", "fig3-high")


def _scenario(name="fig3-high", dynamics="none", **changes):
    sc = ag.load_scenario(f"scenarios/{name}.toml")
    if dynamics != "none":
        sc = sc.replace(plant=sc.plant.replace({"activation_dynamics.model": dynamics}))
    return sc.replace(**changes) if changes else sc


def _rhs(plan, x, u):
    """dx/dt from the engines' own right-hand side, with the plan's loads at t = 0 and u held."""
    drive = ScheduleDrive(np.array([[0.0, u[0], u[1]]]), False)
    dx = np.empty(x.size)
    system_rhs(0.0, 0.0, np.asarray(x, dtype=float), np.asarray(u, dtype=float), plan.run.system, drive,
               plan.run.loads, dx)  # fmt: skip
    return dx


def _central_jacobians(plan, x, u, h=1e-6):
    """∂f/∂x and ∂f/∂u by central differences of system_rhs."""
    n = x.size
    a, b = np.empty((n, n)), np.empty((n, 2))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        a[:, j] = (_rhs(plan, x + e, u) - _rhs(plan, x - e, u)) / (2 * h)
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        b[:, j] = (_rhs(plan, x, u + e) - _rhs(plan, x, u - e)) / (2 * h)
    return a, b


def _relative_error(exact, approx):
    """Largest entry of |exact − approx| relative to the largest entry of |exact|."""
    return float(np.max(np.abs(exact - approx)) / np.max(np.abs(exact)))


# ------------------------------------------------------------------ activation dynamics


@pytest.mark.parametrize("model", ["first_order", "degroote2016"])
def test_activation_slopes_match_central_differences(model):
    ac = ActivationDynamics(model=model).constants()
    h = 1e-6
    worst = 0.0
    for u in np.linspace(0.0, 1.0, 11):
        for a in np.linspace(0.0, 1.0, 11):
            d_a, d_u = activation_rate_slopes_kernel(u, a, ac)
            fd_a = (activation_rate_kernel(u, a + h, ac) - activation_rate_kernel(u, a - h, ac)) / (2 * h)
            fd_u = (activation_rate_kernel(u + h, a, ac) - activation_rate_kernel(u - h, a, ac)) / (2 * h)
            for exact, fd in ((d_a, fd_a), (d_u, fd_u)):
                worst = max(worst, abs(exact - fd) / max(1.0, abs(exact)))
    assert worst < 1e-6


def test_activation_slopes_without_dynamics_are_zero():
    assert activation_rate_slopes_kernel(0.3, 0.7, ActivationDynamics().constants()) == (0.0, 0.0)


# ----------------------------------------------------------------------------- the joint


@pytest.mark.parametrize("name", FIG3)
def test_without_activation_dynamics_equals_linearize(name):
    sc = _scenario(name)
    lin = ag.linearize_system(sc)
    a1, a2 = sc.activation.a1[0], sc.activation.a2[0]
    old = ag.linearize(sc.plant, sc.alpha_star, a1, a2, load_force=-15.0, load_mass=3.0)
    assert lin.state_names == ("alpha", "omega")
    assert lin.state_units == ("rad", "rad/s")
    np.testing.assert_array_equal(lin.x, [sc.alpha_star, 0.0])
    np.testing.assert_array_equal(lin.u, [a1, a2])
    # The same numbers, not merely close: both are built from the same closed forms.
    np.testing.assert_array_equal(lin.jacobian, old.jacobian)
    np.testing.assert_array_equal(lin.jacobian_mean, old.jacobian)
    np.testing.assert_array_equal(lin.jacobian_flexing, old.jacobian_flexing)
    np.testing.assert_array_equal(lin.jacobian_extending, old.jacobian_extending)
    np.testing.assert_allclose(lin.eigenvalues, np.sort_complex(old.eigenvalues)[::-1], rtol=1e-14)
    np.testing.assert_allclose(lin.eigenvalues_flexing, np.sort_complex(old.eigenvalues_flexing)[::-1], rtol=1e-14)
    np.testing.assert_allclose(lin.eigenvalues_extending, np.sort_complex(old.eigenvalues_extending)[::-1], rtol=1e-14)
    # A complex pair: ζ = −Re λ / |λ| is the pair's B / (2 sqrt(K_eff J)), |λ| its sqrt(K_eff / J).
    np.testing.assert_allclose(lin.damping_ratio, old.damping_ratio, rtol=1e-13)
    np.testing.assert_allclose(lin.natural_frequency, old.natural_frequency, rtol=1e-13)
    assert lin.stable == old.stable
    assert lin.residual[1] == pytest.approx(old.residual_acceleration, abs=1e-12)


def test_input_matrix_without_activation_dynamics():
    # a = u: B's joint row is ∂ω̇/∂a, exact because τ is affine in each activation.
    sc = _scenario()
    lin = ag.linearize_system(sc, u=(0.8, 0.6))
    plan = prepare(sc)
    _, fd = _central_jacobians(plan, lin.x, lin.u)
    assert lin.input_matrix[0].tolist() == [0.0, 0.0]
    assert _relative_error(lin.input_matrix, fd) < 1e-8


def test_side_picks_the_headline_jacobian():
    sc = _scenario(dynamics="first_order")
    for side in ("flexing", "extending"):
        lin = ag.linearize_system(sc, side=side)
        np.testing.assert_array_equal(lin.jacobian, getattr(lin, f"jacobian_{side}"))
        np.testing.assert_array_equal(lin.eigenvalues, getattr(lin, f"eigenvalues_{side}"))
    lin = ag.linearize_system(sc)
    assert lin.side == "mean"
    assert lin.jacobian_flexing[1, 1] != lin.jacobian_extending[1, 1]
    np.testing.assert_allclose(lin.jacobian, 0.5 * (lin.jacobian_flexing + lin.jacobian_extending), rtol=1e-14)
    with pytest.raises(ag.ValidationError, match="side"):
        ag.linearize_system(sc, side="up")


# --------------------------------------------------------------- with activation dynamics

# Operating points away from ω = 0 (no one-sided viscosity), activations off their steady state.
POINTS = {
    "near alpha_star": {"alpha": -0.4, "omega": 0.1, "a1": 0.8, "a2": 0.6},
    "past the upper stop": {"alpha": 1.25, "omega": 0.1, "a1": 0.7, "a2": 0.9},
    "on an obstacle": {"alpha": -0.4, "omega": 0.1, "a1": 0.8, "a2": 0.6},
}


@pytest.mark.parametrize("model", ["first_order", "degroote2016"])
@pytest.mark.parametrize("where", list(POINTS))
def test_jacobians_match_central_differences_of_system_rhs(model, where):
    sc = _scenario(dynamics=model)
    if where == "on an obstacle":  # pushing at the point: its spring and damper enter A
        sc = sc.replace(loads=(*sc.loads, ag.Obstacle(angle=-0.45, stiffness=2000.0, damping=10.0)))
    if where == "past the upper stop":
        assert POINTS[where]["alpha"] > sc.plant.joint.alpha_max
    u = np.array([0.9, 0.7])  # inside (0, 1), so that u ± h is a valid excitation
    lin = ag.linearize_system(sc, x=POINTS[where], u=u)
    assert lin.state_names == ("alpha", "omega", "a1", "a2")
    np.testing.assert_array_equal(lin.jacobian_flexing, lin.jacobian_extending)  # ω ≠ 0: one Jacobian
    a, b = _central_jacobians(prepare(sc), lin.x, lin.u)
    assert _relative_error(lin.jacobian, a) < 1e-6
    assert _relative_error(lin.input_matrix, b) < 1e-6
    np.testing.assert_allclose(lin.residual, _rhs(prepare(sc), lin.x, lin.u), rtol=1e-15, atol=0)


@pytest.mark.parametrize("name", FIG3)
def test_activation_modes_are_minus_one_over_tau(name):
    sc = _scenario(name, dynamics="first_order")
    ad = sc.plant.activation_dynamics
    lin = ag.linearize_system(sc)
    u = lin.u
    np.testing.assert_array_equal(lin.x, [sc.alpha_star, 0.0, *u])  # a steady state: a = u
    np.testing.assert_allclose(lin.residual, 0.0, atol=1e-12)
    # First-order law at a = u: ∂ȧ/∂a = −(u/τ_a + (1 − u)/τ_d), so the modes are −1/τ.
    expected = -(u / ad.tau_act + (1.0 - u) / ad.tau_deact)
    np.testing.assert_allclose(np.diag(lin.jacobian)[2:], expected, rtol=1e-15)
    real = np.sort(lin.eigenvalues[lin.eigenvalues.imag == 0].real)
    np.testing.assert_allclose(real, np.sort(expected), rtol=1e-12)
    if u[0] == 1.0:  # full excitation: exactly −1/τ_a
        assert expected[0] == pytest.approx(-1.0 / ad.tau_act, rel=1e-15)
    # Real decaying modes: ζ = 1, |λ| = 1/τ.
    real_modes = lin.eigenvalues.imag == 0
    np.testing.assert_array_equal(lin.damping_ratio[real_modes], 1.0)
    np.testing.assert_allclose(np.sort(lin.natural_frequency[real_modes]), np.sort(-expected), rtol=1e-12)
    # A is block triangular (ȧ does not depend on α, ω): the joint's modes are those of (7).
    old = ag.linearize_system(_scenario(name))
    np.testing.assert_allclose(lin.eigenvalues[:2], old.eigenvalues, rtol=1e-12)
    assert lin.stable


def test_operating_point_arguments():
    sc = _scenario(dynamics="first_order")
    lin = ag.linearize_system(sc, x=[-0.3, 0.2, 0.5, 0.4], u=(0.6, 0.5))
    np.testing.assert_array_equal(lin.x, [-0.3, 0.2, 0.5, 0.4])
    assert lin.input_names == ("u1", "u2")
    lin = ag.linearize_system(sc, x={"omega": 0.5})
    np.testing.assert_array_equal(lin.x, [sc.alpha_star, 0.5, *lin.u])
    with pytest.raises(ag.ValidationError, match="beta"):
        ag.linearize_system(sc, x={"beta": 0.0})
    with pytest.raises(ag.ValidationError, match="one value per state"):
        ag.linearize_system(sc, x=[0.0, 0.0])
    with pytest.raises(ag.ValidationError, match="u2"):
        ag.linearize_system(sc, u=(0.5, 1.5))


def test_controller_scenario_needs_excitations():
    sc = _scenario("fig7")
    with pytest.raises(ag.ValidationError, match="constant schedule"):
        ag.linearize_system(sc)
    lin = ag.linearize_system(sc, u=(0.5, 0.5))
    assert lin.x.tolist() == [sc.initial.alpha, 0.0]
    assert lin.jacobian.shape == (2, 2)
