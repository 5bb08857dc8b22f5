"""Muscle activation dynamics: the first part plugged into the system core."""

import math

import numpy as np
import pytest

import antagonist as ag
from antagonist.model.activation_dynamics import ActivationDynamics, activation_rate_kernel

TAU_A, TAU_D = 0.015, 0.050


def _with_dynamics(scenario, model="first_order", **params):
    changes = {"activation_dynamics.model": model}
    changes.update({f"activation_dynamics.{k}": v for k, v in params.items()})
    return scenario.replace(plant=scenario.plant.replace(changes))


def _step_scenario(calibrated, dt):
    # u steps 0 -> 1 at t = 0.5 s and back to 0 at t = 1.5 s; a(0) starts at u(0) = 0.
    schedule = ag.ActivationSchedule(times=(0.0, 0.5, 1.5), a1=(0.0, 1.0, 0.0), a2=(0.0, 1.0, 0.0))
    sc = ag.Scenario(
        plant=calibrated,
        duration=2.5,
        activation=schedule,
        initial=ag.InitialState(alpha=-0.4),
        solver=ag.SolverOptions(dt=dt),
    )
    return _with_dynamics(sc, tau_act=TAU_A, tau_deact=TAU_D)


def test_step_response_matches_the_analytic_exponentials(calibrated):
    # With u constant, the first-order law is linear in a: a step 0 -> 1 gives exactly
    # a = 1 - exp(-t/tau_a), a step 1 -> 0 gives a = a(t1) exp(-(t - t1)/tau_d). RK4's local
    # error at dt = 1e-4 s is ~(dt/tau_a)^5/120 ~ 1e-13 per step, so 1e-9 is a real check.
    res = ag.simulate(_step_scenario(calibrated, 1e-4))
    t, a1, u1 = res.time, res.a1, res.u1
    on = (t >= 0.5) & (t <= 1.5)
    expected_on = 1.0 - np.exp(-(t[on] - 0.5) / TAU_A)
    assert np.max(np.abs(a1[on] - expected_on)) < 1e-9
    peak = 1.0 - math.exp(-1.0 / TAU_A)
    off = t >= 1.5
    expected_off = peak * np.exp(-(t[off] - 1.5) / TAU_D)
    assert np.max(np.abs(a1[off] - expected_off)) < 1e-9
    assert np.all(a1[t < 0.5] == 0.0)
    assert np.array_equal(res.a2, a1)  # same law, same excitation
    assert u1[(t >= 0.5) & (t < 1.5)].min() == 1.0
    assert u1[t >= 1.5].max() == 0.0
    assert res.info["states"] == ["alpha", "omega", "a1", "a2"]


def test_fixed_step_agrees_with_the_reference_engine(calibrated):
    sc = _step_scenario(calibrated, 1e-3)
    fixed = ag.simulate(sc)
    ref = ag.simulate(sc.replace(solver=ag.SolverOptions(engine="reference")))
    assert np.max(np.abs(fixed.a1 - ref.a1)) < 1e-6
    # With no activation the lever falls onto the lower stop (5000 Nm/rad) at t = 0.19 s,
    # which a 1 ms step resolves coarsely; before it gets there the engines agree closely.
    before = fixed.time < 0.15
    assert np.max(np.abs(fixed.alpha[before] - ref.alpha[before])) < 1e-8
    assert np.max(np.abs(fixed.alpha - ref.alpha)) < 1e-4


def test_activation_dynamics_off_is_the_paper_model(calibrated):
    sc = ag.load_scenario("scenarios/fig3-high.toml")
    off = ag.simulate(sc)
    assert "u1" not in off.signals
    assert off.info["states"] == ["alpha", "omega"]
    # Very fast dynamics converge to the paper's instant activation.
    fast = ag.simulate(_with_dynamics(sc, tau_act=1e-4, tau_deact=1e-4).replace(solver=ag.SolverOptions(dt=1e-5)))
    assert np.max(np.abs(fast.alpha - off.alpha)) < 2e-3


@pytest.mark.parametrize("model", ["first_order", "degroote2016"])
def test_fig3c_and_fig8_run_with_activation_dynamics(model):
    fig3 = ag.simulate(_with_dynamics(ag.load_scenario("scenarios/fig3-high.toml"), model))
    # Constant excitations from t = 0: a(0) = u(0), so a = u throughout.
    assert np.array_equal(fig3.a1, fig3.u1)
    assert abs(fig3.alpha[-1] - (-0.4)) < 0.01
    fig8 = ag.simulate(_with_dynamics(ag.load_scenario("scenarios/fig8.toml"), model))
    lag = fig8.u1 - fig8.a1
    assert np.max(np.abs(lag)) > 0.01  # the activation lags the controller's command
    assert np.all((fig8.a1 >= 0) & (fig8.a1 <= 1) & (fig8.a2 >= 0) & (fig8.a2 <= 1))
    assert np.isfinite(fig8.alpha).all()


def test_degroote_law_and_steady_state():
    ac = ActivationDynamics(model="degroote2016").constants()
    for u in (0.0, 0.3, 1.0):
        assert activation_rate_kernel(u, u, ac) == 0.0  # steady state a = u
    # Far from the steady state the tanh blend picks the activation (u > a) or the
    # deactivation (u < a) rate of De Groote et al. (2016), eq. (1).
    rate = activation_rate_kernel(1.0, 0.0, ac)
    assert rate == pytest.approx(1.0 / (0.015 * 0.5), rel=1e-8)
    rate = activation_rate_kernel(0.0, 1.0, ac)
    assert rate == pytest.approx(-2.0 / 0.05, rel=1e-8)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"activation_dynamics.model": "hill"}, r"activation_dynamics\.model: must be one of"),
        ({"activation_dynamics.tau_act": 0.0}, r"activation_dynamics\.tau_act: must be in \(0, 1\] \[s\], got 0"),
        ({"activation_dynamics.tau_deact": 2.0}, r"activation_dynamics\.tau_deact: must be in \(0, 1\] \[s\], got 2"),
        ({"activation_dynamics.smoothing": math.nan}, r"activation_dynamics\.smoothing: must be"),
    ],
)
def test_bad_activation_dynamics_parameters(calibrated, change, message):
    with pytest.raises(ag.ValidationError, match=message):
        calibrated.replace(change)


def test_bundled_activation_scenarios_and_their_figure():
    from antagonist.viz.plotting import plot_time_series

    fig3 = ag.load_scenario("fig3-high-activation")
    assert fig3.plant.activation_dynamics.model == "first_order"
    res = ag.simulate(fig3)
    assert res.a1[0] == 0.0  # the muscles start relaxed ...
    assert res.u1[0] == 1.0  # ... while the excitation is Table 3's a1 = 1
    assert res.a1[100] == pytest.approx(1.0 - math.exp(-0.1 / 0.015), abs=1e-6)  # u = 1 from t = 0
    axes = plot_time_series(res)
    assert len(axes) == 3
    assert axes[2].get_ylabel() == "excitation u, activation a [-]"
    assert [line.get_label() for line in axes[2].get_lines()][:2] == ["u1, M1 (extensor)", "a1, M1 (extensor)"]
    fig8 = ag.load_scenario("fig8-activation")
    base = ag.load_scenario("fig8")
    assert fig8.activation == base.activation
    assert fig8.loads == base.loads
