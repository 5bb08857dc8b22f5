"""Reflex-loop delays (docs/controller.md, "Reflex-loop delays"): each delayed signal is the
undelayed one shifted by exactly d samples; delays off the sample grid are refused."""

import dataclasses

import numpy as np
import pytest

import antagonist as ag
from antagonist.control import controller as ctl
from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes

FIXED = ag.SolverOptions(engine="fixed")
SIGNAL = {name: i for i, name in enumerate(ctl.CONTROLLER_SIGNALS)}
RATE = 1000.0  # Hz


def _spec(**options):
    """A controller at 1 kHz, alpha* = -0.3 rad, K*_CNS = 5 Nm/rad, with the given options."""
    return ctl.ControllerSpec(
        position=ctl.Reference.constant(-0.3),
        stiffness=ctl.Reference.constant(5.0),
        gains=ctl.ControllerGains(c_s=0.0),  # no adaptation: K* stays K*_CNS
        options=ctl.ControllerOptions(sample_rate=RATE, **options),
    )


def _drive(spec, alpha, omega, tau, acts=None, plant=None):
    """Run the controller's sample on given measurement sequences; returns (rows, held, states)."""
    pc = (plant or ag.preset("calibrated")).constants()
    drive, memory = spec.record(), np.zeros(spec.memory_size)
    rows, held = np.zeros((alpha.size, len(ctl.CONTROLLER_SIGNALS))), np.zeros((alpha.size, 2))
    hold = np.zeros(2)
    for k in range(alpha.size):
        x = np.array([alpha[k], omega[k]] if acts is None else [alpha[k], omega[k], *acts[k]])
        assert ctl.controller_sample(drive, k / RATE, x, tau[k], pc, memory, rows[k], hold) == 0
        held[k] = hold
    return rows, held


@pytest.fixture(scope="module")
def inputs():
    rng = np.random.default_rng(6)
    n = 60
    alpha = -0.32 + 0.02 * rng.standard_normal(n)
    omega = 0.3 * rng.standard_normal(n)
    tau = 0.5 + 0.2 * rng.standard_normal(n)  # never 0: the load path always acts
    return alpha, omega, tau


def _shifted(signal, d):
    """signal[max(k - d, 0)]: before t = 0 the loop rested in its first sample."""
    return signal[np.maximum(np.arange(signal.shape[0]) - d, 0)]


@pytest.mark.parametrize("d", [1, 4, 9])
def test_spindle_delay_shifts_the_spindle_signals_by_exactly_d(inputs, d):
    alpha, omega, tau = inputs
    zero = np.zeros_like(tau)  # no load: the reference is alpha*, so e and a_alpha depend on the spindle only
    base, _ = _drive(_spec(), alpha, omega, zero)
    late, _ = _drive(_spec(delay_spindle=d / RATE), alpha, omega, zero)
    for name in ("error", "a_alpha1", "a_alpha2"):  # a_alpha reads e and de/dt = -omega
        np.testing.assert_array_equal(late[:, SIGNAL[name]], _shifted(base[:, SIGNAL[name]], d), err_msg=name)
    assert not np.array_equal(late[:, SIGNAL["error"]], base[:, SIGNAL["error"]])


@pytest.mark.parametrize("d", [1, 5])
def test_load_delay_shifts_the_compliant_offset_by_exactly_d(inputs, d):
    alpha, omega, tau = inputs
    base, _ = _drive(_spec(), alpha, omega, tau)
    late, _ = _drive(_spec(delay_load=d / RATE), alpha, omega, tau)
    np.testing.assert_array_equal(
        late[:, SIGNAL["compliant_reference"]], _shifted(base[:, SIGNAL["compliant_reference"]], d)
    )
    # Δα = −τ_L / K*: the reference minus α* is the delayed torque over K* = 5 Nm/rad.
    np.testing.assert_allclose(late[:, SIGNAL["compliant_reference"]] + 0.3, -_shifted(tau, d) / 5.0, rtol=1e-12)


@pytest.mark.parametrize("d", [1, 3, 8])
def test_efferent_delay_shifts_the_command_by_exactly_d(inputs, d):
    alpha, omega, tau = inputs
    base_rows, base = _drive(_spec(), alpha, omega, tau)
    late_rows, late = _drive(_spec(delay_efferent=d / RATE), alpha, omega, tau)
    np.testing.assert_array_equal(late_rows, base_rows)  # the controller computes the same commands
    np.testing.assert_array_equal(late, _shifted(base, d))
    command = np.clip(late_rows[:, [SIGNAL["a_alpha1"], SIGNAL["a_alpha2"]]] + late_rows[:, [SIGNAL["a_k"]]], 0, 1)
    np.testing.assert_array_equal(late, _shifted(command, d))


@pytest.mark.parametrize(("source", "d_k", "d_e"), [("command", 3, 0), ("muscles", 2, 4), ("delayed", 3, 2)])
def test_stiffness_estimate_reads_its_inputs_delayed(inputs, source, d_k, d_e):
    alpha, omega, tau = inputs
    spec = _spec(delay_stiffness=d_k / RATE, delay_efferent=d_e / RATE, k_comp_activations=source)
    rows, held = _drive(spec, alpha, omega, tau)
    command = np.clip(rows[:, [SIGNAL["a_alpha1"], SIGNAL["a_alpha2"]]] + rows[:, [SIGNAL["a_k"]]], 0, 1)
    acts = {"command": command, "muscles": held, "delayed": _shifted(held, d_k)}[source]
    acts[0] = command[0]  # at the first sample there is nothing to measure: K_comp uses the command
    plant = ag.preset("calibrated")
    expected = ag.joint_stiffness(plant, _shifted(alpha, d_k), _shifted(omega, d_k), acts[:, 0], acts[:, 1])
    np.testing.assert_allclose(rows[:, SIGNAL["k_comp"]], expected, rtol=1e-12, atol=1e-12)


def test_with_activation_states_the_muscles_activations_are_measured(inputs):
    alpha, omega, tau = inputs
    acts = np.random.default_rng(2).uniform(0.1, 0.6, (alpha.size, 2))
    rows, _ = _drive(_spec(k_comp_activations="muscles"), alpha, omega, tau, acts=acts)
    expected = ag.joint_stiffness(ag.preset("calibrated"), alpha[1:], omega[1:], acts[1:, 0], acts[1:, 1])
    np.testing.assert_allclose(rows[1:, SIGNAL["k_comp"]], expected, rtol=1e-12)
    rows, _ = _drive(_spec(k_comp_activations="delayed", delay_stiffness=2 / RATE), alpha, omega, tau, acts=acts)
    expected = ag.joint_stiffness(ag.preset("calibrated"), _shifted(alpha, 2), _shifted(omega, 2), *_shifted(acts, 2).T)
    np.testing.assert_allclose(rows[1:, SIGNAL["k_comp"]], expected[1:], rtol=1e-12)


@pytest.fixture(scope="module")
def fig7_delayed():
    base = read_scenario_file(ag.bundled_scenario("fig7"))
    changes = {"duration": 2.0, "controller.delay_spindle": 0.004, "controller.delay_efferent": 0.007}
    return ag.simulate(scenario_from_dict(with_changes(base, changes)).replace(solver=FIXED))


def test_a_simulated_run_sees_its_delays_exactly(fig7_delayed):
    res = fig7_delayed  # 1 kHz controller, recorded at every sample
    command = np.clip(np.column_stack([res.a_alpha1, res.a_alpha2]) + res.a_k[:, None], 0, 1)
    np.testing.assert_array_equal(np.column_stack([res.a1, res.a2]), _shifted(command, 7))
    np.testing.assert_array_equal(res.error, res.compliant_reference - _shifted(res.alpha, 4))


def test_a_delay_off_the_sample_grid_is_refused_with_the_nearest_valid_values():
    with pytest.raises(ag.ValidationError, match=r"ControllerOptions.delay_efferent: must be a whole number") as err:
        ctl.ControllerOptions(delay_efferent=0.0055)
    assert "1/1000 Hz = 1 ms" in str(err.value)
    assert "got 0.0055 s (5.5 samples); the nearest valid values are 0.005 and 0.006 s" in str(err.value)
    with pytest.raises(ag.ValidationError, match=r"nearest valid values are 0.012 and 0.0125 s"):
        ctl.ControllerOptions(sample_rate=2000.0, delay_spindle=0.01225)
    with pytest.raises(ag.ValidationError, match=r"the nearest valid value is 0 s"):
        ctl.ControllerOptions(sample_rate=7.0, delay_load=0.05)  # 1/7 s would exceed 0.1 s
    with pytest.raises(ag.ValidationError, match=r"delay_stiffness: must be in \[0, 0.1\] \[s\], got 0.2"):
        ctl.ControllerOptions(delay_stiffness=0.2)
    with pytest.raises(ag.ValidationError, match=r"delay_spindle: must be in \[0, 0.1\] \[s\], got -0.001"):
        ctl.ControllerOptions(delay_spindle=-0.001)
    with pytest.raises(ag.ValidationError, match=r"k_comp_activations: must be one of 'command', 'muscles'"):
        ctl.ControllerOptions(k_comp_activations="now")
    assert ctl.ControllerOptions(sample_rate=2000.0, delay_efferent=0.0125).delay_samples("delay_efferent") == 25


def test_a_scenario_file_names_the_key_of_a_bad_delay():
    base = read_scenario_file(ag.bundled_scenario("fig8"))
    with pytest.raises(ag.ValidationError, match=r"^controller.delay_efferent: must be a whole number .* 0.0255 s"):
        scenario_from_dict(with_changes(base, {"controller.delay_efferent": 0.02525}))
    # A valid delay at 2 kHz becomes invalid when the rate is halved.
    with pytest.raises(ag.ValidationError, match=r"controller.delay_load: .*valid values are 0.012 and 0.013 s"):
        scenario_from_dict(with_changes(base, {"controller.delay_load": 0.0125, "controller.sample_rate": 1000.0}))


def test_memory_holds_one_ring_row_per_sample_of_the_longest_delay():
    spec = _spec(delay_spindle=0.003, delay_efferent=0.011)
    assert spec.history_samples == 12
    assert spec.memory_size == ctl.STATE_SIZE + spec.window_samples + 12 * ctl.HISTORY_ROW


def test_steady_integral_start_begins_at_rest():
    probe = ag.load_scenario(ag.bundled_scenario("delay-probe"))
    quiet = probe.replace(loads=(), duration=1.0, solver=FIXED)
    res = ag.simulate(quiet)  # from the equilibrium's alpha, the PI integral set so that K_comp = K*
    assert res.k_comp[0] == pytest.approx(3.0, abs=1e-9)
    assert np.abs(res.alpha - res.alpha[0]).max() < 1e-12
    cold = quiet.replace(
        activation=dataclasses.replace(
            probe.activation, options=dataclasses.replace(probe.activation.options, integral_start="zero")
        )
    )
    assert np.abs(ag.simulate(cold).alpha - res.alpha[0]).max() > 1e-4  # the PI's start-up transient
