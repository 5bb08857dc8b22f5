"""The delayed sampled closed loop's linearisation (analysis.delay_stability) against simulation."""

import itertools
import json
import tomllib

import numpy as np
import pytest

import antagonist as ag
from antagonist.analysis import delay_loop
from antagonist.analysis.closed_loop import closed_loop_equilibrium
from antagonist.analysis.delay_check import probe_scenario, pulse_responses
from antagonist.analysis.delay_stability import delay_margin, delay_stability, with_delays
from antagonist.cli import main
from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes

EVERY = ("spindle", "load", "stiffness", "efferent")


@pytest.fixture(scope="module")
def probe():
    return ag.load_scenario(ag.bundled_scenario("delay-probe"))


def _variant(name, **changes):
    return scenario_from_dict(with_changes(read_scenario_file(ag.bundled_scenario(name)), changes))


def test_the_equilibrium_is_where_a_long_run_comes_to_rest(probe):
    eq = closed_loop_equilibrium(probe)
    assert eq.k_comp == pytest.approx(3.0, abs=1e-9)
    assert abs(eq.acceleration) < 1e-9
    # The zero-integral start settles to the same point within 10 s (no delay: a stable loop).
    cold = with_changes(read_scenario_file(ag.bundled_scenario("delay-probe")), {"loads": [], "initial.alpha": -0.3})
    cold["controller"]["integral_start"] = "zero"
    res = ag.simulate(scenario_from_dict(cold))
    assert res.alpha[-1] == pytest.approx(eq.alpha, abs=1e-9)
    assert res.a_k[-1] == pytest.approx(eq.a_k, abs=1e-8)
    # Gravity holds the lever below the reference by the proportional loop's steady error.
    assert eq.error == pytest.approx(-0.3 - eq.alpha)
    assert 0.02 < eq.error < 0.03


def test_no_equilibrium_is_refused_with_the_reason():
    with pytest.raises(ag.ValidationError, match=r"on the switch of \(15\) \(a relay"):
        closed_loop_equilibrium(_variant("fig8", loads=[], **{"controller.position": -0.6, "controller.stiffness": 3}))
    with pytest.raises(ag.ValidationError, match=r"K\* = 20 Nm/rad: K\* out of reach"):
        closed_loop_equilibrium(_variant("fig8", loads=[], **{"controller.stiffness": 20.0}))
    with pytest.raises(ag.ValidationError, match=r"controller: the closed-loop analysis needs a scenario with a"):
        delay_stability(ag.load_scenario(ag.bundled_scenario("fig3-high")))
    with pytest.raises(ag.ValidationError, match=r"controller.position: changes at t = 1 s"):
        delay_stability(ag.load_scenario(ag.bundled_scenario("fig8")), at=1.0)


@pytest.mark.parametrize(
    ("name", "delays", "source"),
    [
        ("delay-probe", (30, 0, 20), "command"),
        ("delay-probe", (7, 11, 13), "delayed"),
        ("delay-probe", (0, 0, 23), "muscles"),
        ("fig8-activation", (12, 12, 12), "delayed"),
        ("fig8-activation", (0, 0, 4), "command"),
    ],
)
def test_the_argument_principle_counts_the_eigenvalues_outside_the_circle(monkeypatch, name, delays, source):
    loop = delay_loop.DelayedLoop(ag.load_scenario(ag.bundled_scenario(name)), at=6.0)
    d = dict(zip(("spindle", "stiffness", "efferent"), delays, strict=True)) | {"load": 0}
    dense = int(np.sum(np.abs(np.linalg.eigvals(loop.matrix(d, source))) >= 1.0))
    monkeypatch.setattr(delay_loop, "DENSE_SIZE", 0)  # force the winding number
    assert loop.unstable_roots(d, source) == dense
    z = np.linalg.eigvals(loop.matrix(d, source))
    z = z[np.argsort(-np.abs(z))[:10]]
    z = z[np.abs(z) > 0.5]  # the dominant ones: det T vanishes there, against its size nearby
    nearby = np.abs(loop.characteristic(d, source, z * 1.001))
    assert np.all(np.abs(loop.characteristic(d, source, z)) < 1e-5 * nearby)


def test_the_dominant_mode_is_the_simulated_one(probe):
    """Just past the critical delay the loop grows at the predicted rate and frequency."""
    scenario = with_delays(probe, dict.fromkeys(EVERY, 0.0125))
    pred = delay_stability(scenario)
    assert not pred.stable
    assert pred.growth_rate == pytest.approx(0.377, abs=0.005)
    # A 1e-4 Nm pulse keeps the response at about 1e-5 rad for the first eight periods:
    # with 1e-2 Nm (2e-3 rad) the growth is 21 % faster already, the model's curvature.
    plan, eq = probe_scenario(scenario, pulse=1e-4)
    res = ag.simulate(plan.replace(output=ag.OutputOptions(sample_rate=2000.0)))
    dev, t = res.alpha - eq.alpha, res.time
    up = np.flatnonzero((dev[:-1] < 0) & (dev[1:] >= 0) & (t[:-1] > 1.1))[:9]  # upward zero crossings
    crossing = t[up] - dev[up] * (t[up + 1] - t[up]) / (dev[up + 1] - dev[up])
    peaks = [dev[a:b].max() for a, b in itertools.pairwise(up)]
    assert 8 / (crossing[8] - crossing[0]) == pytest.approx(pred.frequency, rel=0.002)
    growth = np.log(peaks[-1] / peaks[0]) / (crossing[7] - crossing[0])
    assert growth == pytest.approx(pred.growth_rate, rel=0.03)


def test_the_margin_agrees_with_the_simulated_onset_within_a_sample(probe):
    margin = delay_margin(probe, ["efferent"])
    assert (margin.margin, margin.critical) == pytest.approx((0.024, 0.0245))
    assert margin.at_margin.stable
    assert not margin.at_critical.stable
    assert margin.critical_frequency == pytest.approx(margin.at_critical.frequency)
    period = margin.sample_period
    early, late = pulse_responses(probe, [{"efferent": margin.margin - period}, {"efferent": margin.critical + period}])
    assert early.decays
    assert early.ratio < 0.5
    assert not late.decays
    assert late.ratio > 0.5


def test_which_activations_k_comp_uses_decides_which_delay_is_dangerous(probe):
    command = delay_margin(probe, ["efferent"], k_comp_activations="command")
    delayed = delay_margin(probe, ["efferent"], k_comp_activations="delayed")
    # Through the muscles, the stiffness loop closes through the efferent delay: a fast mode.
    assert delayed.critical < 0.5 * command.critical
    assert delayed.critical_frequency > 5 * command.critical_frequency
    # The stiffness estimate's own afferent delay is harmless with the command's activations.
    afferent = delay_margin(probe, ["stiffness"], k_comp_activations="command", max_delay=0.03)
    assert np.isnan(afferent.critical)
    assert afferent.margin == pytest.approx(0.03)


def test_margin_arguments_are_checked(probe):
    with pytest.raises(ag.ValidationError, match=r"paths: must name some of spindle, load, stiffness, efferent"):
        delay_margin(probe, ["afferent"])
    with pytest.raises(ag.ValidationError, match=r"max_delay: must be in \[0, 0.1\]"):
        delay_margin(probe, max_delay=0.2)
    with pytest.raises(ag.ValidationError, match=r"k_comp_activations: must be one of command, muscles, delayed"):
        delay_margin(probe, k_comp_activations="now")


def cli(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_cli_reports_the_prediction(capsys):
    code, out, _ = cli(capsys, "stability", "delay-probe", "--delay", "0.0125", "--json")
    assert code == 0
    record = json.loads(out)
    assert record["stable"] is False
    assert record["spectral_radius"] > 1.0
    assert record["delay_efferent"] == 0.0125
    assert record["units"]["frequency"] == "Hz"
    code, _, err = cli(capsys, "stability", "delay-probe", "--delay", "0.0123")
    assert code == 2
    assert err.strip().splitlines() == [
        "antagonist stability: error: --delay: must be a whole number of controller samples (1/2000 Hz = 0.5 ms), "
        "got 0.0123 s (24.6 samples); the nearest valid values are 0.012 and 0.0125 s"
    ]
    code, _, err = cli(capsys, "stability", "fig3-high")
    assert code == 2
    assert "has no [controller]" in err


def test_the_map_sweep_puts_prediction_and_pulse_test_side_by_side(tmp_path):
    from antagonist.experiments.sweep import run_sweep, sweep_from_dict
    from antagonist.scenario.bundled import bundled_sweep

    data = tomllib.loads(bundled_sweep("delay-stability").read_text(encoding="utf-8"))
    data["axes"][0]["values"] = [3.0]
    data["axes"][1] = {**data["axes"][1], "range": {"start": 0.012, "stop": 0.013, "num": 3}}
    spec = sweep_from_dict(data, bundled_sweep("delay-stability").parent)
    outcome = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert sorted(p.name for p in outcome.files) == ["delay-stability.csv", "delay-stability.nc", "delay-stability.png"]
    command = outcome.dataset.sel(stiffness=3.0, k_comp="command")
    # Every path 12, 12.5, 13 ms: stable, then unstable from the critical 12.5 ms, in both verdicts.
    assert (command["delay_spectral_radius"].values >= 1.0).tolist() == [False, True, True]
    assert (command["pulse_response_ratio"].values > 0.5).tolist() == [False, True, True]
    probe = ag.load_scenario(ag.bundled_scenario("delay-probe"))
    direct = delay_stability(with_delays(probe, dict.fromkeys(EVERY, 0.013)))
    assert command["delay_spectral_radius"].values[-1] == pytest.approx(direct.spectral_radius, rel=1e-12)


def test_the_report_measurement_of_one_operating_point(tmp_path):
    from antagonist.experiments.delays import AGREEMENT_POINTS, delay_agreement

    fig7 = next(p for p in AGREEMENT_POINTS if p[1] == "fig7")
    result = delay_agreement(tmp_path, points=(fig7,))
    (row,) = result["points"]
    assert row["predicted_critical_ms"] == pytest.approx(15.0)
    assert row["simulated_onset_ms"] == pytest.approx(15.0)
    assert row["large_pulse_onset_ms"] < row["predicted_critical_ms"]  # the switches of (15) and saturations
    assert result["max_difference_samples"] <= 1
    header = (tmp_path / "delay-agreement.csv").read_text(encoding="utf-8").splitlines()[0]
    assert header.startswith("point,alpha_star,k_star_cns,")
