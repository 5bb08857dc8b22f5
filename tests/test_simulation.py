"""The reference engine: invariants, impulses, convergence, determinism, outputs."""

import numpy as np
import pandas as pd
import pytest

import antagonist as ag

REFERENCE = ag.SolverOptions(engine="reference")
FIXED = ag.SolverOptions(engine="fixed")


def conservative_plant(paper):
    # F_V made identically 1 (V_max huge), stops off: only gravity and passive elasticity
    # act, both conservative.
    return paper.replace({"extensor.v_max": 1e15, "flexor.v_max": 1e15, "joint.limits.enabled": False})


@pytest.mark.parametrize("solver", [REFERENCE, FIXED], ids=["reference", "fixed"])
def test_energy_is_conserved_without_activation_or_damping(paper, solver):
    plant = conservative_plant(paper)
    sc = ag.Scenario(
        plant=plant,
        duration=5.0,
        activation=ag.ActivationSchedule.constant(0.0, 0.0),
        initial=ag.InitialState(alpha=0.5, omega=5.0),
        solver=solver,
    )
    res = ag.simulate(sc)
    energy = 0.5 * plant.joint.inertia * res.omega**2 + ag.potential_energy(plant, res.alpha)
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    assert drift < 1e-6
    # The run does exercise both conservative forces: passive stretch (alpha > 0) and a
    # large gravitational swing.
    assert res.alpha.max() > 0.5
    assert res.alpha.min() < -1.0


def test_potential_energy_is_the_integral_of_the_conservative_torques(paper):
    plant = conservative_plant(paper)
    alpha, h = np.linspace(-1.4, 1.4, 57), 1e-6
    d_u = (ag.potential_energy(plant, alpha + h, 2.0) - ag.potential_energy(plant, alpha - h, 2.0)) / (2 * h)
    torque = ag.net_torque(plant, alpha, 0.0, 0.0, 0.0) - ag.gravity_torque(plant, alpha, 2.0)
    np.testing.assert_allclose(-d_u, torque, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("solver", [REFERENCE, FIXED], ids=["reference", "fixed"])
def test_a_short_pulse_changes_angular_momentum_by_its_impulse(paper, solver):
    # No gravity, no activation, no stops, and alpha in (-1.16, 0) where both muscles are
    # slack: the pulse is the only torque. A 1 ms pulse at an odd time is not stepped over.
    plant = paper.replace({"joint.gravity": False, "joint.limits.enabled": False})
    amplitude, width, start = 3.0, 1e-3, 0.3137
    sc = ag.Scenario(
        plant=plant,
        duration=0.6,
        activation=ag.ActivationSchedule.constant(0.0, 0.0),
        initial=ag.InitialState(alpha=-0.5, omega=0.0),
        loads=(ag.TorquePulses(amplitude, width, (start,)),),
        output=ag.OutputOptions(sample_rate=10.0),
    )
    res = ag.simulate(sc)
    momentum_change = plant.joint.inertia * (res.omega[-1] - res.omega[0])
    # tau_L > 0 pushes the lever down: the impulse is -amplitude * width.
    assert momentum_change == pytest.approx(-amplitude * width, rel=0.01)
    assert start in res.info["switch_times"]
    assert start + width in res.info["switch_times"]


def _fig3_high(rtol, atol):
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    return ag.simulate(sc.replace(solver=ag.SolverOptions(engine="reference", rtol=rtol, atol=atol)))


def test_result_converges_as_tolerances_tighten():
    ref = _fig3_high(1e-12, 1e-12).alpha
    errors = [np.max(np.abs(_fig3_high(tol, tol).alpha - ref)) for tol in (1e-5, 1e-7, 1e-9)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-7
    # The default tolerances sit at the converged end.
    default = ag.simulate(ag.load_scenario(ag.bundled_scenario("fig3-high")).replace(solver=REFERENCE))
    assert np.max(np.abs(default.alpha - ref)) < 1e-7


@pytest.mark.parametrize("solver", [REFERENCE, FIXED], ids=["reference", "fixed"])
def test_same_scenario_same_numbers_bit_for_bit(solver):
    sc = ag.load_scenario(ag.bundled_scenario("fig3-medium")).replace(solver=solver)
    a, b = ag.simulate(sc), ag.simulate(sc)
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name]), name


def test_recorded_signals_agree_with_the_physics_functions():
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    res = ag.simulate(sc)
    plant, idx = sc.plant, slice(None, None, 97)
    args = (res.alpha[idx], res.omega[idx], res.a1[idx], res.a2[idx])
    np.testing.assert_array_equal(res.stiffness[idx], ag.joint_stiffness(plant, *args))
    np.testing.assert_array_equal(res.muscle_torque[idx], ag.net_torque(plant, *args))
    # Load torques: the tip force, and the pulse only inside its window [2, 2.02).
    assert np.all(res.tau_tip_force == pytest.approx(-15 * 0.35))
    in_pulse = (res.time >= 2.0) & (res.time < 2.02)
    assert np.all(res.tau_torque_pulses[in_pulse] == 20.0)
    assert np.all(res.tau_torque_pulses[~in_pulse] == 0.0)
    np.testing.assert_allclose(res.load_torque, res.tau_tip_force + res.tau_torque_pulses)


def test_scheduled_activations(paper):
    sched = ag.ActivationSchedule(times=(0.0, 0.5, 1.0), a1=(0.0, 0.4, 0.4), a2=(0.2, 0.2, 0.8), interpolation="linear")
    sc = ag.Scenario(plant=paper, duration=1.5, activation=sched, initial=ag.InitialState(-0.4, 0.0))
    res = ag.simulate(sc)
    np.testing.assert_allclose(np.interp([0.25, 0.75, 1.2], res.time, res.a1), [0.2, 0.4, 0.4], atol=1e-12)
    np.testing.assert_allclose(np.interp([0.25, 0.75, 1.2], res.time, res.a2), [0.2, 0.5, 0.8], atol=1e-12)
    steps = ag.simulate(sc.replace(activation=ag.ActivationSchedule(times=(0.0, 0.5), a1=(0.0, 0.4), a2=(0.2, 0.2))))
    assert steps.a1[np.searchsorted(steps.time, 0.5)] == 0.4  # a knot is a switch: the new value holds from it
    assert steps.a1[np.searchsorted(steps.time, 0.5) - 1] == 0.0


def test_obstacle_blocks_the_lever(paper):
    # Full flexor activation would lift the lever; an obstacle above -0.1 rad stops it.
    sc = ag.Scenario(
        plant=paper,
        duration=1.0,
        activation=ag.ActivationSchedule.constant(0.0, 0.6),
        initial=ag.InitialState(-0.3, 0.0),
        loads=(ag.Obstacle(angle=-0.1, stiffness=1e4, side="above", damping=50.0),),
    )
    res = ag.simulate(sc)
    free = ag.simulate(sc.replace(loads=()))
    assert free.alpha.max() > 0.2
    # At rest against it, the spring (K_x l^2 = 1225 Nm/rad) carries what the muscles
    # lift beyond gravity, with a small penetration.
    assert abs(res.omega[-1]) < 1e-3
    assert -0.1 < res.alpha[-1] < -0.08
    balance = res.muscle_torque[-1] - res.gravity_torque[-1] - res.tau_obstacle[-1]
    assert balance == pytest.approx(0.0, abs=1e-3)
    assert res.tau_obstacle[-1] == pytest.approx(1e4 * 0.35**2 * (res.alpha[-1] + 0.1), rel=1e-3)
    assert res.tau_obstacle.max() > 0  # it pushes down
    assert res.tau_obstacle.min() == 0.0  # and never pulls


def test_dataframe_and_csv(tmp_path):
    res = ag.simulate(ag.load_scenario(ag.bundled_scenario("fig3-high")))
    df = res.to_dataframe()
    assert list(df.columns) == list(res.signals)
    assert df.attrs["units"]["stiffness"] == "Nm/rad"
    path = res.to_csv(tmp_path / "run.csv")
    back = pd.read_csv(path)
    assert list(back.columns) == res.names
    np.testing.assert_allclose(back["alpha"], res.alpha, rtol=1e-11)
    assert not list(tmp_path.glob("*.part"))


@pytest.mark.parametrize("name", ["fig7", "fig8-activation"])
def test_signals_without_the_muscles_outputs_are_the_others_unchanged(name):
    """Asked for no muscle output (a sweep's metrics), run_variants skips the muscles' curves:
    what it returns equals simulate's signals bit for bit, and no muscle signal is computed."""
    from antagonist.engine.batch import _run_chunk, run_variants
    from antagonist.engine.prepare import prepare
    from antagonist.engine.signals import run_signals
    from antagonist.engine.system import MUSCLE_OUTPUTS, OUTPUT_SIGNALS

    sc = ag.load_scenario(ag.bundled_scenario(name)).replace(duration=0.5)
    full = ag.simulate(sc)
    others = ["alpha", "omega", *(n for n in OUTPUT_SIGNALS if n not in MUSCLE_OUTPUTS)]
    for names in (others, [*others, "stiffness"]):
        ((time, signals, error),) = run_variants([sc], names)  # at the full recording rate
        assert error == ""
        at = np.searchsorted(time, full.time)  # simulate's samples (its output rate)
        np.testing.assert_array_equal(time[at], full.time)
        assert sorted(signals) == sorted(names)
        for n in names:
            assert np.array_equal(signals[n][at], full.signals[n]), n
    plan = prepare(sc)
    states, excitations, control, _, _ = _run_chunk([plan])
    lean = run_signals(plan, plan.samples, states[0], excitations[0], control[0], muscles=False)
    assert set(lean) == set(full.signals) - set(MUSCLE_OUTPUTS)
    for n in lean:
        assert np.array_equal(lean[n][at], full.signals[n]), n
