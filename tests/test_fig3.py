"""Section 4 / Fig. 3: the three constant-activation cases from their scenario files."""

import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main

CASES = ("low", "medium", "high")


@pytest.fixture(scope="module")
def runs():
    return {
        (case, params): ag.simulate(ag.load_scenario(ag.bundled_scenario(f"fig3-{case}"), params=params))
        for case in CASES
        for params in ("calibrated", "paper")
    }


def test_high_case_settles_before_the_impulse_and_barely_moves(runs):
    res = runs["high", "calibrated"]
    dev = np.abs(res.alpha - (-0.4))
    before = res.time < 2.0
    # "reaches the equilibrium position after 2 seconds": within 0.02 rad from some time
    # before t = 2 s until the impulse.
    outside = np.flatnonzero(dev[before] > 0.02)
    assert res.time[outside[-1] + 1] < 2.0
    # "The impulsive external torque produces a small perturbation".
    assert dev[res.time >= 2.0].max() < 0.1


@pytest.mark.parametrize("params", ["calibrated", "paper"])
def test_oscillation_decreases_with_coactivation(runs, params):
    # RMS distance from alpha* over the whole run and after the impulse.
    for window in ((0.0, 5.0), (2.0, 5.0)):
        rms = []
        for case in CASES:
            res = runs[case, params]
            m = (res.time >= window[0]) & (res.time <= window[1])
            rms.append(np.sqrt(np.mean((res.alpha[m] + 0.4) ** 2)))
        assert rms[0] > rms[1] > rms[2], (params, window, rms)


def test_impulse_perturbs_less_with_more_coactivation(runs):
    peaks = [np.abs(runs[c, "calibrated"].alpha[runs[c, "calibrated"].time >= 2.0] + 0.4).max() for c in CASES]
    assert peaks[0] > peaks[1] > peaks[2]


def test_paper_preset_summary_states_the_remaining_swing(runs):
    res = runs["high", "paper"]
    summary = res.summary()
    last = res.time >= 4.0
    assert summary.final_swing == pytest.approx(np.ptp(res.alpha[last]))
    # MODEL.md 5.2: with the printed V_max the high case still swings by about +-0.4 rad.
    assert summary.final_swing > 0.5


def test_run_command_writes_outputs_and_summary(tmp_path, capsys):
    assert main(["run", str(ag.bundled_scenario("fig3-high")), "--params", "paper", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "final swing" in text
    assert "peak-to-peak alpha over the last 1 s" in text
    for suffix in ("csv", "json", "png"):
        assert (tmp_path / f"fig3-high.{suffix}").stat().st_size > 0
    assert not list(tmp_path.glob("*.part"))


def test_shipped_scenario_by_name(tmp_path, capsys):
    assert main(["run", "fig3-low", "--no-figure", "--json", "--out", str(tmp_path)]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["name"] == "fig3-low"
    assert out["limit_contacts"] > 0  # the low case hits the stops
    assert out["limit_max_penetration"] < 0.05
