"""The data behind the paper's Figs. 2a, 2b, 3, 7a, 7b and 8, computed, and each figure drawn from it.

Each ``figure_*`` function computes its data with the physics and simulation API (or takes
a run already made), draws it with :mod:`antagonist.viz.figures`, and returns
``(figure, data)`` where ``data`` is a dict of equal-length columns (written as CSV beside
the figure by the reproduction).
"""

from __future__ import annotations

import numpy as np

from antagonist.analysis.phase import scenario_phase_portrait
from antagonist.engine.simulate import simulate
from antagonist.experiments.runs import FIG3_CASES, SHIPPED_GAINS, closed_loop_scenario, fig3_scenario
from antagonist.inputs.loads import constant_tip_force
from antagonist.model.joint import joint_stiffness, muscle_forces
from antagonist.viz.figures import control_columns, draw_fig2a, draw_fig2b, draw_fig3, draw_fig7a, draw_fig7b, draw_fig8

__all__ = [
    "FIG2B_LEVELS",
    "fig2b_stiffness",
    "fig3_limits",
    "fig3_portrait",
    "figure_2a",
    "figure_2b",
    "figure_3",
    "figure_7a",
    "figure_7b",
    "figure_8",
]

#: The co-activation levels a1 = a2 of Fig. 2b.
FIG2B_LEVELS = (0.2, 0.4, 0.6, 0.8, 1.0)


def figure_2a(plant, label: str = "paper"):
    """Fig. 2a: normalised muscle forces over the joint angle at a1 = a2 = 1, ω = 0 (and their passive parts)."""
    alpha = np.linspace(-np.pi / 2, np.pi / 2, 1201)
    f1, f2 = muscle_forces(plant, alpha, 0.0, 1.0, 1.0)
    f1p, f2p = muscle_forces(plant, alpha, 0.0, 0.0, 0.0)
    n1, n2 = f1 / plant.extensor.f_max, f2 / plant.flexor.f_max
    passive = (f1p / plant.extensor.f_max, f2p / plant.flexor.f_max)
    fig = draw_fig2a(alpha, (n1, n2), passive, plant=plant, label=label)
    return fig, {"alpha": alpha, "force_extensor_normalised": n1, "force_flexor_normalised": n2}


def fig2b_stiffness(plant) -> tuple[np.ndarray, dict[float, np.ndarray]]:
    """α from α_min to 1.0 rad and the stiffness K (9) over it for each level of :data:`FIG2B_LEVELS`, ω = 0.

    The range runs to 1.0 rad to show the jump near 0.83 rad where M2 leaves its active
    force-length curve.
    """
    alpha = np.linspace(plant.joint.alpha_min, 1.0, 2001)
    return alpha, {level: joint_stiffness(plant, alpha, 0.0, level, level) for level in FIG2B_LEVELS}


def figure_2b(plant, label: str = "paper"):
    """Fig. 2b: stiffness K (9) over α for co-activation a1 = a2 in 0.2 ... 1.0, ω = 0."""
    alpha, stiffness = fig2b_stiffness(plant)
    fig = draw_fig2b(alpha, stiffness, plant=plant, label=label)
    return fig, {"alpha": alpha, **{f"stiffness_a{level:g}": k for level, k in stiffness.items()}}


def fig3_portrait(res):
    """The phase portrait of a Fig. 3 run's scenario over the working range and the trajectory, with a margin."""
    scenario = res.scenario
    lo = min(scenario.plant.joint.alpha_min, float(res.alpha.min())) - 0.1
    hi = max(scenario.plant.joint.alpha_max, float(res.alpha.max())) + 0.1
    w = max(8.0, float(np.abs(res.omega).max()) * 1.1)
    return scenario_phase_portrait(scenario, alpha_range=(lo, hi), omega_range=(-w, w), n=(29, 29))


def _padded(lo: float, hi: float, fraction: float = 0.05) -> tuple[float, float]:
    pad = fraction * (hi - lo)
    return lo - pad, hi + pad


def fig3_limits(runs) -> dict[str, tuple[float, float]]:
    """The α and K ranges shared by the top panels of Figs. 3a-c: ``{"alpha": (lo, hi), "k": (lo, hi)}``.

    ``runs`` are the three cases' runs; each range covers every run (and α*) with a 5 %
    margin, so that the panels compare by eye without reading their tick labels.
    """
    alpha = [v for r in runs for v in (float(r.alpha.min()), float(r.alpha.max()), r.scenario.alpha_star)]
    k = [v for r in runs for v in (float(r.stiffness.min()), float(r.stiffness.max()))]
    return {"alpha": _padded(min(alpha), max(alpha)), "k": _padded(min(0.0, min(k)), max(k))}


def figure_3(case: str, params: str = "calibrated", result=None, limits=None):
    """Fig. 3a/b/c: α(t) and K(t) (top) and the phase portrait with the trajectory (bottom).

    Parameters
    ----------
    case : {'low', 'medium', 'high'}
    params : str
        Parameter preset.
    result : SimulationResult, optional
        A run of the case's scenario to draw (simulated if not given).
    limits : dict, optional
        The top panel's ranges, as :func:`fig3_limits` returns. By default those of the
        three cases with ``params``: the other two cases are simulated (a few ms each),
        ``result`` standing for its own, so that Figs. 3a-c share their ranges.
    """
    res = simulate(fig3_scenario(case, params)) if result is None else result
    scenario = res.scenario
    letter = next(k for k, v in FIG3_CASES.items() if v == case)
    tip_force = constant_tip_force(scenario.loads, scenario.plant.joint.length)
    if limits is None:
        runs = [res if c == case else simulate(fig3_scenario(c, params)) for c in FIG3_CASES.values()]
        limits = fig3_limits(runs)
    fig = draw_fig3(
        res,
        fig3_portrait(res),
        case=case,
        letter=letter,
        tip_force=tip_force,
        alpha_limits=limits["alpha"],
        k_limits=limits["k"],
    )
    return fig, {"time": res.time, "alpha": res.alpha, "omega": res.omega, "stiffness": res.stiffness}


def figure_7a(params: str = "calibrated", gains: str = SHIPPED_GAINS, result=None):
    """Fig. 7a: α with its references, K* and K_comp, and the sinusoidal load (simulated if ``result`` is None)."""
    res = simulate(closed_loop_scenario("fig7", params, gains)) if result is None else result
    return draw_fig7a(res), control_columns(res)


def figure_7b(params: str = "calibrated", gains: str = SHIPPED_GAINS, result=None):
    """Fig. 7b: the position activations a_α1, a_α2 and the co-activation a_K (simulated if ``result`` is None)."""
    res = simulate(closed_loop_scenario("fig7", params, gains)) if result is None else result
    return draw_fig7b(res), control_columns(res)


def figure_8(params: str = "calibrated", gains: str = SHIPPED_GAINS, result=None):
    """Fig. 8: the Fig. 7 panels over 20 s, the perturbation phases shaded (simulated if ``result`` is None)."""
    res = simulate(closed_loop_scenario("fig8", params, gains)) if result is None else result
    return draw_fig8(res), control_columns(res)
