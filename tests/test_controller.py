"""Controller blocks (section 5) one by one, then the closed loop of Figs. 7 and 8."""

import dataclasses
import math

import numpy as np
import pytest

import antagonist as ag
from antagonist.control import controller as ctl
from antagonist.experiments.runs import closed_loop_scenario

FIXED = ag.SolverOptions(engine="fixed")
GAINS = ("sample-sum", "paper")


# ------------------------------------------------------------------------------- blocks


def test_reference_pieces():
    ref = ctl.Reference(
        (
            ctl.ReferencePiece(value=-0.3, amplitude=-0.4, frequency=np.pi / 2),
            ctl.ReferencePiece(start=6.0, value=-0.3, slope=0.1),
        )
    )
    np.testing.assert_allclose(ref([0.0, 1.0, 3.0, 6.0, 7.0]), [-0.3, -0.7, 0.1, -0.3, -0.2], atol=1e-12)
    steps = ctl.Reference.steps([0.0, 3.0], [5.0, 10.0])
    np.testing.assert_array_equal(steps([0.0, 2.999, 3.0, 9.0]), [5.0, 5.0, 10.0, 10.0])
    # d/dt of -0.3 - 0.4 sin(pi t / 2) at t = 0 is -0.2 pi.
    assert ctl.reference_rate_kernel(0.0, ref.table()) == pytest.approx(-0.2 * np.pi)


def _same_bits(a, b):
    return np.float64(a).tobytes() == np.float64(b).tobytes()


def test_a_reference_without_a_sine_skips_it_and_keeps_every_bit():
    # value + slope s + amplitude sin(...) as one expression, against the kernels, which skip
    # the sin/cos where the term is ±0; -0.0 bases are where a skip could flip a zero's sign.
    rng = np.random.default_rng(3)
    values = [0.0, -0.0, -0.3, 5.0]
    for value in values:
        for slope in (0.0, -0.0, 0.7):
            for amplitude in (0.0, -0.0, 0.4):
                for frequency in (0.0, 2.0):
                    table = np.array([[0.0, value, slope, amplitude, frequency, rng.uniform(-3, 3)]])
                    for t in (0.0, 0.25, 1.5):
                        full = value + slope * t + amplitude * math.sin(frequency * t + table[0, 5])
                        rate = slope + amplitude * frequency * math.cos(frequency * t + table[0, 5])
                        assert _same_bits(ctl.reference_kernel(t, table), full), (table, t)
                        assert _same_bits(ctl.reference_rate_kernel(t, table), rate), (table, t)


def test_compliant_offset_sign_and_bound():
    # tau_L = +2 Nm pushes the lever down: the compliant reading yields downwards by tau_L/K*.
    assert ctl.compliant_reference_kernel(-0.3, 2.0, 5.0, -1.0, 0.0, -1.0, 0.8) == pytest.approx(-0.7)
    assert ctl.compliant_reference_kernel(-0.3, 2.0, 5.0, +1.0, 0.0, -1.0, 0.8) == pytest.approx(0.1)
    # Bounded to the working range: a stiff contact would otherwise throw it far away.
    assert ctl.compliant_reference_kernel(-0.3, 50.0, 3.0, -1.0, 1.0, -1.0, 0.8) == -1.0
    assert ctl.compliant_reference_kernel(-0.3, -50.0, 3.0, -1.0, 1.0, -1.0, 0.8) == 0.8


def test_spindle_and_motor_neurons():
    assert ctl.spindle_kernel(0.1, -2.0, 0.05, 0.001) == pytest.approx(0.005 - 0.002)
    # Lever above the reference (e < 0): inhibition 1, the extensor gets |c_ff r + c_pa a_ms|.
    i = ctl.reciprocal_inhibition_kernel(-0.01)
    a1, a2 = ctl.alpha_motor_neurons_kernel(-0.3, ctl.spindle_kernel(-0.01, 0.0, 0.05, 0.001), i, 0.005, 50.0)
    assert (i, a2) == (1.0, 0.0)
    assert a1 == pytest.approx(abs(0.005 * -0.3 + 50 * 0.05 * -0.01))
    i = ctl.reciprocal_inhibition_kernel(0.0)  # e >= 0: the flexor
    a1, a2 = ctl.alpha_motor_neurons_kernel(-0.3, 0.001, i, 0.005, 50.0)
    assert a1 == 0.0
    assert a2 == pytest.approx(abs(-0.0015 + 0.05))


def test_renshaw_saturation():
    assert ctl.renshaw_kernel(0.7, 0.5) == 1.0
    assert ctl.renshaw_kernel(0.0, -0.2) == 0.0
    assert ctl.renshaw_kernel(0.2, 0.3) == pytest.approx(0.5)


def test_stiffness_pi_and_anti_windup():
    a_k, integral = ctl.stiffness_pi_kernel(2.0, 0.1, 1e-3, 0.05, 6.0, 0.0, 0.0, 1.0)
    assert integral == pytest.approx(0.1 + 2e-3)
    assert a_k == pytest.approx(0.05 * 2.0 + 6.0 * integral)
    # Both muscles saturated high and the error still positive: the integral is frozen.
    a_k, integral = ctl.stiffness_pi_kernel(2.0, 0.5, 1e-3, 0.05, 6.0, 0.2, 0.0, 1.0)
    assert integral == 0.5
    _, wound = ctl.stiffness_pi_kernel(2.0, 0.5, 1e-3, 0.05, 6.0, 0.2, 0.0, 0.0)
    assert wound > 0.5  # without anti-windup it keeps integrating


@pytest.mark.parametrize(
    ("a_alpha1", "a_alpha2", "k_star", "offset"),
    [(0.0, 0.1, 5.0, 0.0), (0.3, 0.0, 12.0, 0.2), (0.0, 0.9, 30.0, 0.5), (0.0, 0.0, 0.5, -0.4)],
)
def test_stiffness_loop_is_solved_exactly(paper, a_alpha1, a_alpha2, k_star, offset):
    pc = paper.constants()
    gain = 0.05 + 6.0 * 1e-3
    a_k = ctl.solve_stiffness_loop_kernel(-0.3, 0.2, a_alpha1, a_alpha2, k_star, gain, offset, pc)
    a1, a2 = np.clip(a_alpha1 + a_k, 0, 1), np.clip(a_alpha2 + a_k, 0, 1)
    k_comp = ag.joint_stiffness(paper, -0.3, 0.2, a1, a2)
    assert a_k == pytest.approx(gain * (k_star - k_comp) + offset, abs=1e-12)


def test_adaptation_window_and_gating(paper):
    spec = closed_loop_scenario("fig7").activation
    cc = spec.constants()
    n = spec.window_samples  # 0.5 s at 1 kHz
    state, ring, out = np.zeros(ctl.STATE_SIZE), np.zeros(n), np.zeros(len(ctl.CONTROLLER_SIGNALS))
    pos, stiff = ctl.Reference.constant(0.0).table(), ctl.Reference.constant(5.0).table()
    errors = np.linspace(0.01, 0.03, n + 200)
    for k, e in enumerate(errors):  # lever below the reference by e; tau_L = 0 at first
        ctl.controller_step_kernel(k * 1e-3, -e, 0.0, 0.0, paper.constants(), cc, pos, stiff, state, ring, out)
        assert out[ctl.CONTROLLER_SIGNALS.index("k_star_s")] == 0.0  # no load: no adaptation
    # With a load, K*_S = c_S * (sum of |e| dt over the last n samples).
    ctl.controller_step_kernel(len(errors) * 1e-3, -0.02, 0.0, 1.0, paper.constants(), cc, pos, stiff, state, ring, out)
    expected = cc.c_s * np.sum(np.abs(errors[-n:])) * 1e-3
    assert out[ctl.CONTROLLER_SIGNALS.index("k_star_s")] == pytest.approx(expected, rel=1e-12)


def test_gain_presets():
    assert ctl.gain_preset("paper").c_s == 0.25
    assert ctl.gain_preset("sample-sum").c_s == pytest.approx(250.0)
    assert dataclasses.replace(ctl.gain_preset("sample-sum"), c_s=0.25) == ctl.gain_preset("paper")
    with pytest.raises(ag.ValidationError, match="gains: unknown gain preset 'fast'"):
        ctl.gain_preset("fast")
    with pytest.raises(ag.ValidationError, match=r"ControllerGains.c_p: must be >= 0"):
        ctl.ControllerGains(c_p=-1.0)


# --------------------------------------------------------------------------- closed loop


@pytest.fixture(scope="module")
def fig7():
    return {g: ag.simulate(closed_loop_scenario("fig7", gains=g).replace(solver=FIXED)) for g in GAINS}


@pytest.fixture(scope="module")
def fig8():
    # Record every controller sample (2 kHz) rather than the default 1 kHz output.
    out = ag.OutputOptions(sample_rate=2000.0)
    return {g: ag.simulate(closed_loop_scenario("fig8", gains=g).replace(solver=FIXED, output=out)) for g in GAINS}


def _check_reciprocal_and_renshaw(res):
    assert not np.any((res.a_alpha1 != 0) & (res.a_alpha2 != 0))
    np.testing.assert_array_equal(res.a1, np.clip(res.a_alpha1 + res.a_k, 0, 1))
    np.testing.assert_array_equal(res.a2, np.clip(res.a_alpha2 + res.a_k, 0, 1))


@pytest.mark.parametrize("gains", ["sample-sum", "paper"])
def test_one_muscle_at_a_time_and_renshaw(fig7, fig8, gains):
    _check_reciprocal_and_renshaw(fig7[gains])
    _check_reciprocal_and_renshaw(fig8[gains])


@pytest.mark.parametrize("gains", ["sample-sum", "paper"])
def test_fig7_before_and_after_the_stiffness_step(fig7, gains):
    res = fig7[gains]
    before = res.time < 1.0
    assert np.abs(res.error[before]).max() < 0.02
    # After the PI's start-up (K_comp starts near K*/2, the integral closes the gap).
    settled = (res.time >= 0.5) & before
    assert np.all(np.abs(res.k_comp[settled] / res.k_star[settled] - 1) < 0.05)
    # The load's effect on alpha shrinks when K* doubles: one period is pi/2 s.
    swing_low = np.ptp(res.alpha[(res.time >= 3.0 - np.pi / 2) & (res.time < 3.0)])
    swing_high = np.ptp(res.alpha[(res.time >= 6.0 - np.pi / 2)])
    assert swing_high < swing_low


def test_fig8_adaptation_with_the_sample_sum_gain(fig8):
    res = fig8["sample-sum"]
    t, k = res.time, res.k_star

    def kmax(a, b):
        return k[(t >= a) & (t < b)].max()

    assert kmax(12, 16) > 2 * kmax(8, 12)  # stiff at high frequency, compliant at low
    k_cns = 3.0
    assert kmax(2, 4) > k_cns + 3  # the collision
    for start in (17.0, 18.5):  # each pulse
        assert kmax(start, start + 0.2) > k_cns + 3
    # Back at K*_CNS within 1 s after each perturbation ends, and staying there.
    for end, until in ((4.0, 8.0), (16.0, 17.0), (17.02, 18.5), (18.52, 20.0)):
        after = (t >= min(end + 1.0, until - 1e-9)) & (t < until)
        np.testing.assert_array_equal(k[after], k_cns)


def test_literal_gain_shows_its_size(fig8, capsys):
    res = fig8["paper"]
    assert 0 < res.k_star_s.max() < 0.1  # MODEL.md 5.3: about 0.1 Nm/rad in Fig. 8
    assert f"K*_S up to {res.k_star_s.max():.4g} Nm/rad" in res.summary().text()
    from antagonist.viz.figures import figure_8

    fig, _ = figure_8(gains="paper", result=res)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any(f"max K*_S = {res.k_star_s.max():.3g} Nm/rad" in s for s in texts)
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.parametrize("name", ["fig3-low", "fig3-medium", "fig3-high", "fig7", "fig8"])
@pytest.mark.parametrize("params", ["paper", "calibrated"])
def test_shipped_scenarios_stay_in_range_and_finite(name, params):
    gain_sets = ("sample-sum", "paper") if name.startswith("fig7") or name.startswith("fig8") else (None,)
    for gains in gain_sets:
        sc = ag.load_scenario(ag.bundled_scenario(name), params=params, gains=gains).replace(solver=FIXED)
        res = ag.simulate(sc)
        for signal, values in res.signals.items():
            assert np.all(np.isfinite(values)), signal
        j = sc.plant.joint
        assert res.alpha.max() < j.alpha_max + 0.05
        assert res.alpha.min() > j.alpha_min - 0.05


@pytest.mark.parametrize("engine", ["fixed", "reference"])
def test_divergent_gain_stops_with_time_and_state(engine):
    sc = closed_loop_scenario("fig7")
    # A spindle gain of 1e6 asks the alpha motor neurons for activations far beyond 1.
    spec = dataclasses.replace(sc.activation, gains=dataclasses.replace(sc.activation.gains, c_p=1e6))
    sc = sc.replace(activation=spec, duration=0.5, solver=ag.SolverOptions(engine=engine))
    with pytest.raises(
        ag.SimulationError,
        match=r"diverged at t = \d+\.\d+ s: a_alpha[12] = .* exceeds 1000 .*"
        r"state alpha = .* rad, omega = .* rad/s",
    ):
        ag.simulate(sc)


def test_high_stiffness_gain_is_tamed_by_the_solved_loop():
    # With the algebraic loop solved, even c_pK = 1e6 just makes K_comp track K*.
    sc = closed_loop_scenario("fig7")
    spec = dataclasses.replace(sc.activation, gains=dataclasses.replace(sc.activation.gains, c_p_k=1e6))
    res = ag.simulate(sc.replace(activation=spec, duration=1.0, solver=FIXED))
    assert np.abs(res.k_comp[res.time > 0.01] - 5.0).max() < 1e-3


def test_run_command_with_gains(tmp_path, capsys):
    from antagonist.cli import main

    assert main(["run", "fig7", "--gains", "paper", "--out", str(tmp_path), "--no-figure"]) == 0
    out = capsys.readouterr().out
    assert "gains paper" in out
    assert "K*_S up to" in out
    header = (tmp_path / "fig7.csv").read_text().splitlines()[0].split(",")
    for name in (
        "alpha",
        "reference",
        "compliant_reference",
        "error",
        "k_star",
        "k_star_s",
        "k_comp",
        "a_alpha1",
        "a_alpha2",
        "a_k",
        "a1",
        "a2",
        "load_torque",
    ):
        assert name in header
    assert main(["run", "fig3-high", "--gains", "paper", "--out", str(tmp_path)]) == 2
    assert "--gains:" in capsys.readouterr().err
