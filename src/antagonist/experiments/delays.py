"""Reflex-loop delays, beyond the paper: the measurements behind docs/controller.md's delay section.

Each function writes its CSV (and figure) into a given folder and returns the numbers:

* :func:`delay_agreement`: the linear prediction of the critical delay against the delay
  at which the simulated pulse response stops decaying, at five operating points, and
  the onset with a large pulse;
* :func:`delay_tolerance`: what the paper's Fig. 7 and Fig. 8 controllers tolerate, with
  gains ``paper`` and ``sample-sum`` and with activation dynamics on, per path and per
  choice of the activations K_comp uses;
* :func:`fig8_delay`: Fig. 8 with a 25 ms reflex delay, and the K*_CNS it needs;
* :func:`delay_stability_map`: the sweep ``delay-stability`` (its NetCDF, CSV and figure).

"Every path d" means the three afferent paths and the efferent one each delayed by d:
a measurement reaches the muscles 2d after it was taken. All runs are at rest at the
closed loop's equilibrium with the loads off (:mod:`antagonist.analysis.delay_check`).
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np

from antagonist.analysis.delay_check import simulated_onset
from antagonist.analysis.delay_stability import delay_margin, delay_stability
from antagonist.control.controller import Reference
from antagonist.engine.results import write_columns
from antagonist.engine.simulate import simulate
from antagonist.errors import ValidationError
from antagonist.experiments.runs import closed_loop_scenario
from antagonist.outputs import atomic_open
from antagonist.scenario.bundled import bundled_scenario, bundled_sweep
from antagonist.scenario.core import load_scenario, scenario_from_dict, with_changes
from antagonist.scenario.toml import read_scenario_file

__all__ = ["delay_agreement", "delay_stability_map", "delay_tolerance", "fig8_delay"]

EVERY_PATH = ("spindle", "load", "stiffness", "efferent")
AFFERENT = ("spindle", "load", "stiffness")
_ACTIVATION = {"model": "first_order", "tau_act": 0.015, "tau_deact": 0.050}  # as fig8-activation.toml

#: The five operating points of :func:`delay_agreement`: (label, base file, α* [rad], K*_CNS [Nm/rad], dynamics).
AGREEMENT_POINTS = (
    ("fig8 K*=3", "fig8", -0.3, 3.0, False),
    ("fig8 K*=10", "fig8", -0.3, 10.0, False),
    ("fig8 alpha*=0.3 K*=10", "fig8", 0.3, 10.0, False),
    ("fig7 K*=5 (1 kHz)", "fig7", -0.3, 5.0, False),
    ("fig8 K*=10 activation dynamics", "fig8", -0.3, 10.0, True),
)


def _at_rest(base: str, alpha_star: float, k_star: float, dynamics: bool, gains: str = "paper"):
    """The shipped closed loop ``base`` with constant references and the loads off."""
    data = read_scenario_file(bundled_scenario(base))
    changes = {
        "loads": [],
        "controller.position": alpha_star,
        "controller.stiffness": k_star,
        "controller.gains": gains,
    }
    if dynamics:
        changes["params.activation_dynamics"] = dict(_ACTIVATION)
    return scenario_from_dict(with_changes(data, changes))


def _write_rows(path: Path, rows: list[dict]) -> Path:
    with atomic_open(path) as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return path


def _ms(seconds: float) -> float:
    return float(seconds) * 1e3


def delay_agreement(out, *, points=AGREEMENT_POINTS, large_pulse: float = 1.0) -> dict:
    """Predicted critical delay against the simulated onset at each operating point (every path d).

    Gains ``paper``: at rest they linearise as ``sample-sum`` does, but their adaptation (17),
    which the pulse switches on, stays small, so that the 0.01 Nm pulse stays in the linear
    range (:func:`delay_tolerance` shows ``sample-sum`` too).

    Writes ``out/delay-agreement.csv``. Returns ``{"points": [row, ...], "max_difference_samples":
    int, "files": [...]}``; each row: the point, the sample period, the predicted margin and
    critical delay [ms], the dominant mode's frequency there [Hz], the simulated onsets with a
    0.01 Nm and a ``large_pulse`` Nm pulse of 20 ms [ms], and the difference predicted − simulated
    in samples.
    """
    out = Path(out)
    rows = []
    for label, base, alpha_star, k_star, dynamics in points:
        sc = _at_rest(base, alpha_star, k_star, dynamics)
        margin = delay_margin(sc, EVERY_PATH)
        small, _ = simulated_onset(sc, EVERY_PATH)
        large, _ = simulated_onset(sc, EVERY_PATH, pulse=large_pulse)
        period = margin.sample_period
        rows.append(
            {
                "point": label,
                "alpha_star": alpha_star,
                "k_star_cns": k_star,
                "activation_dynamics": dynamics,
                "sample_period_ms": _ms(period),
                "predicted_margin_ms": _ms(margin.margin),
                "predicted_critical_ms": _ms(margin.critical),
                "mode_frequency_hz": margin.critical_frequency,
                "simulated_onset_ms": _ms(small),
                "large_pulse_onset_ms": _ms(large),
                "difference_samples": round((margin.critical - small) / period),
            }
        )
    path = _write_rows(out / "delay-agreement.csv", rows)
    worst = max(abs(r["difference_samples"]) for r in rows)
    return {"points": rows, "max_difference_samples": worst, "files": [path]}


#: The controllers of :func:`delay_tolerance`: (label, base file, K*_CNS [Nm/rad]).
TOLERANCE_CONTROLLERS = (("fig7 K*=5", "fig7", 5.0), ("fig7 K*=10", "fig7", 10.0), ("fig8 K*=3", "fig8", 3.0))
_PATH_SETS = {"every path": EVERY_PATH, "afferent": AFFERENT, "efferent": ("efferent",)}


def delay_tolerance(out, *, max_delay: float = 0.05, simulate_onsets: bool = True) -> dict:
    """The delay margins of the paper's controllers at rest (α* = −0.3 rad), per path and K_comp choice.

    For Fig. 7 (1 kHz; K*_CNS = 5 and 10 Nm/rad, its two levels) and Fig. 8 (2 kHz, K*_CNS
    = 3), with and without activation dynamics (first order, 15/50 ms), with gains
    ``paper`` and ``sample-sum``: the linear margin along every path, the afferent paths
    and the efferent path, for K_comp at the command, at the muscles' activations and at
    the delayed ones (scanned up to ``max_delay``; NaN critical = none up to there), and,
    along every path with K_comp at the command, the simulated onsets with a 0.01 Nm and a
    1 Nm pulse. At rest the adaptation (17) is gated off, so the two gain sets have the
    same linearisation; they differ only once a pulse loads the joint.

    Writes ``out/delay-tolerance.csv``; returns ``{"rows": [...], "files": [...]}``.
    """
    out = Path(out)
    rows = []
    for label, base, k_star in TOLERANCE_CONTROLLERS:
        for dynamics in (False, True):
            linear = {}
            for gains in ("paper", "sample-sum"):
                sc = _at_rest(base, -0.3, k_star, dynamics, gains)
                for paths_label, paths in _PATH_SETS.items():
                    for source in ("command", "muscles", "delayed"):
                        key = (paths_label, source)
                        if key not in linear:  # the gains do not change the linearisation at rest
                            linear[key] = delay_margin(sc, paths, k_comp_activations=source, max_delay=max_delay)
                        m = linear[key]
                        row = {
                            "controller": label,
                            "activation_dynamics": dynamics,
                            "gains": gains,
                            "paths": paths_label,
                            "k_comp_activations": source,
                            "sample_period_ms": _ms(m.sample_period),
                            "margin_ms": _ms(m.margin),
                            "critical_ms": _ms(m.critical),
                            "mode_frequency_hz": m.critical_frequency,
                            "simulated_onset_ms": float("nan"),
                            "large_pulse_onset_ms": float("nan"),
                        }
                        if simulate_onsets and paths_label == "every path" and source == "command":
                            row["simulated_onset_ms"] = _ms(simulated_onset(sc, paths, max_delay=max_delay)[0])
                            large = simulated_onset(sc, paths, max_delay=max_delay, pulse=1.0)[0]
                            row["large_pulse_onset_ms"] = _ms(large)
                        rows.append(row)
    return {"rows": rows, "files": [_write_rows(out / "delay-tolerance.csv", rows)]}


#: Settled: α's peak-to-peak over the last second of Fig. 8 (after the last pulse) below this [rad].
SETTLED = 0.01


def _with_stiffness(scenario, k_star: float):
    return scenario.replace(activation=dataclasses.replace(scenario.activation, stiffness=Reference.constant(k_star)))


def _linear_needed(scenario, grid) -> float:
    """The smallest K*_CNS on ``grid`` from which on the loop at rest (α* at t = 6 s) is linearly stable."""
    stable = []
    for k in grid:
        try:
            stable.append(delay_stability(_with_stiffness(scenario, float(k)), at=6.0).stable)
        except ValidationError:  # no equilibrium at rest at this K*
            stable.append(False)
    return next((float(grid[i]) for i in range(len(grid)) if all(stable[i:])), float("nan"))


def _tail_ptp(res) -> float:
    """Peak-to-peak α over the last second [rad]."""
    return float(np.ptp(res.alpha[res.time >= res.time[-1] - 1.0]))


#: The K*_CNS [Nm/rad] :func:`fig8_delay` tries: linearised, and simulated.
LINEAR_GRID = tuple(np.arange(3.0, 16.01, 0.5))
SIMULATED_GRID = tuple(np.arange(3.0, 17.0))


def fig8_delay(out, *, linear_grid=LINEAR_GRID, simulated_grid=SIMULATED_GRID) -> dict:
    """Fig. 8 with a 25 ms reflex delay (12.5 ms on every path): stable or not, and the K*_CNS it needs.

    Two answers to "needs": the smallest K*_CNS on ``linear_grid`` from which the loop
    linearised at rest (α* = −0.3 rad) is stable, and the smallest on ``simulated_grid``
    at which the simulated Fig. 8 has settled after its last pulse (α's peak-to-peak over
    19-20 s below :data:`SETTLED`). Writes ``out/fig8-delay.png`` (α of Fig. 8 without
    delay, and with the delay at K*_CNS = 3 and at both answers) and ``out/fig8-delay.csv``
    (time and those α); returns the numbers.
    """
    from antagonist.viz.delay_figures import plot_delayed_runs
    from antagonist.viz.plotting import save_figure

    out = Path(out)
    delayed = load_scenario(bundled_scenario("fig8-delay"))
    per_path = delayed.activation.options.delay_spindle
    loop_ms = _ms(2 * per_path)
    at_3 = delay_stability(delayed, at=6.0)
    k_linear = _linear_needed(delayed, linear_grid)
    tails = {}
    for k in simulated_grid:
        tails[float(k)] = _tail_ptp(simulate(_with_stiffness(delayed, float(k))))
    k_simulated = next((k for k, ptp in tails.items() if ptp < SETTLED), float("nan"))
    runs = {"no delay, K*_CNS = 3 Nm/rad": simulate(closed_loop_scenario("fig8"))}
    for k in dict.fromkeys((3.0, k_linear, k_simulated)):
        if np.isfinite(k):
            runs[f"{loop_ms:g} ms delay, K*_CNS = {k:g} Nm/rad"] = simulate(_with_stiffness(delayed, k))
    fig = plot_delayed_runs(
        runs,
        f"Fig. 8 with a {loop_ms:g} ms reflex delay ({_ms(per_path):g} ms afferent + {_ms(per_path):g} ms efferent)",
        f"Linearised at rest: K*_CNS = 3 Nm/rad is unstable (rho = {at_3.spectral_radius:.5f}, "
        f"{at_3.frequency:.2f} Hz), stable from {k_linear:g}. Simulated: settled after the last pulse "
        f"(peak-to-peak < {SETTLED:g} rad over 19-20 s) from {k_simulated:g}. Calibrated plant, sample-sum, 2 kHz.",
    )
    files = save_figure(fig, out / "fig8-delay.png")
    columns = {"time": next(iter(runs.values())).time}
    for i, res in enumerate(runs.values()):
        columns[f"alpha_{i}"] = res.alpha
    files.append(write_columns(out / "fig8-delay.csv", columns))
    return {
        "reflex_delay_ms": loop_ms,
        "spectral_radius_k3": at_3.spectral_radius,
        "stable_k3": at_3.stable,
        "mode_frequency_k3_hz": at_3.frequency,
        "k_star_needed_linear": k_linear,
        "k_star_needed_simulated": k_simulated,
        "tail_ptp_rad": tails,
        "tail_ptp_no_delay_rad": _tail_ptp(next(iter(runs.values()))),
        "runs": list(runs),
        "files": files,
    }


def delay_stability_map(out, *, workers: int | None = None) -> dict:
    """Run the shipped sweep ``delay-stability`` into ``out`` (its .nc, .csv and .png).

    Returns, per K_comp choice and K*_CNS, the smallest delay on every path the linear
    prediction calls unstable and the smallest at which the simulated response does not
    decay [ms] (NaN: none on the grid), and how many grid points the two verdicts agree on.
    """
    from antagonist.experiments.sweep import load_sweep, run_sweep

    outcome = run_sweep(load_sweep(bundled_sweep("delay-stability")), out, workers=workers, progress=False)
    ds = outcome.dataset
    delays = ds["delay"].values
    summary, agree, total = [], 0, 0
    for choice in ds["k_comp"].values:
        for k in ds["stiffness"].values:
            sel = ds.sel(k_comp=choice, stiffness=k)
            rho, ratio = sel["delay_spectral_radius"].values, sel["pulse_response_ratio"].values
            unstable, grows = rho >= 1.0, ratio > 0.5
            known = np.isfinite(rho) & np.isfinite(ratio)
            agree += int(np.sum((unstable == grows) & known))
            total += int(np.sum(known))
            summary.append(
                {
                    "k_comp_activations": str(choice),
                    "k_star_cns": float(k),
                    "predicted_critical_ms": _ms(delays[unstable][0]) if unstable.any() else float("nan"),
                    "simulated_onset_ms": _ms(delays[grows][0]) if grows.any() else float("nan"),
                }
            )
    return {"rows": summary, "agreeing_points": agree, "points": total, "files": outcome.files}
