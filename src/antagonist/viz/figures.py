"""The paper's figures (Figs. 2a, 2b, 3, 7a, 7b and 8), drawn from computed data.

Each ``draw_*`` function takes what :mod:`antagonist.experiments.paper_figures` computed
(curves over α, a run, a phase portrait) and returns the figure; none simulates or
solves anything. Every figure carries a caption line naming the parameter set and the
conventions used.
"""

from __future__ import annotations

import numpy as np

from antagonist.viz.canvas import subplots
from antagonist.viz.plotting import (
    ALPHA_LABEL,
    K_LABEL,
    TIME_LABEL,
    add_caption,
    plot_controller_output,
    plot_load,
    plot_muscle_activations,
    plot_phase_portrait,
    plot_position,
    plot_position_activations,
    plot_stiffness,
    shade_phases,
)

__all__ = [
    "CONVENTIONS",
    "control_columns",
    "controller_caption",
    "draw_fig2a",
    "draw_fig2b",
    "draw_fig3",
    "draw_fig7a",
    "draw_fig7b",
    "draw_fig8",
    "fig8_phases",
    "figure_8",
    "plant_caption",
    "presets_caption",
]

CONVENTIONS = "α = 0 horizontal, α > 0 flexion; τ_L > 0 pushes the lever down."


def plant_caption(plant, label: str) -> str:
    v = plant.extensor.v_max
    stops = "on" if plant.joint.limits.enabled else "off"
    gravity = "on" if plant.joint.gravity else "off"
    return f"Parameters: {label} (V_max = {v:.4g} m/s); gravity {gravity}; joint stops {stops}."


def presets_caption(plants) -> str:
    """:func:`plant_caption` for several plants ``[(plant, label), ...]`` compared in one figure.

    Gravity and the stops are read from the first plant; the others must agree.
    """
    (first, label), *others = plants
    if not others:
        return plant_caption(first, label)
    for plant, other in others:
        same = plant.joint.gravity == first.joint.gravity and plant.joint.limits.enabled == first.joint.limits.enabled
        if not same:
            raise ValueError(f"presets_caption: {other!r} differs from {label!r} in gravity or joint stops")
    names = " and ".join(f"{lb} (V_max = {pl.extensor.v_max:.4g} m/s)" for pl, lb in plants)
    rest = plant_caption(first, label).split(";", 1)[1]
    return f"Parameters: {names};{rest}"


def _break_jumps(x, y, tol):
    """Insert NaN where y jumps by more than ``tol`` so a line plot shows the discontinuity."""
    jump = np.flatnonzero(np.abs(np.diff(y)) > tol)
    return np.insert(x, jump + 1, np.nan), np.insert(y, jump + 1, np.nan)


def draw_fig2a(alpha, forces, passive, *, plant, label: str):
    """Fig. 2a: normalised muscle forces over the joint angle at a1 = a2 = 1, ω = 0.

    ``forces`` and ``passive`` are the (extensor, flexor) forces over ``alpha`` divided by
    their F_max, at full activation and their passive parts. M1 (black) and M2 (grey) are
    both plotted against α; M2's curve is the mirror image of its force-length curve
    because ΔL_2 = L_off,2 − r α (eq. 1). Dashed verticals at α_min, 0 and α_max mark the
    contributions at three joint positions.
    """
    n1, n2 = forces
    fig, ax = subplots(figsize=(6.5, 4.2), constrained_layout=True)
    ax.plot(alpha, n1, color="k", lw=1.6, label="M1 (extensor), a1 = 1")
    ax.plot(alpha, n2, color="0.55", lw=1.6, label="M2 (flexor), a2 = 1")
    ax.plot(alpha, passive[0], color="k", lw=0.8, ls=":", label="M1 passive part")
    ax.plot(alpha, passive[1], color="0.55", lw=0.8, ls=":", label="M2 passive part")
    j = plant.joint
    ax.axvspan(j.alpha_min, j.alpha_max, color="tab:blue", alpha=0.06, label="working range")
    for x in (j.alpha_min, 0.0, j.alpha_max):
        ax.axvline(x, color="0.3", ls="--", lw=0.8)
        for y, c in ((np.interp(x, alpha, n1), "k"), (np.interp(x, alpha, n2), "0.55")):
            ax.plot(x, y, "o", color=c, ms=4)
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel("normalised muscle force F / F_max [-]")
    ax.set_xlim(alpha[0], alpha[-1])
    ax.set_ylim(0, max(1.15, float(np.nanmax([n1, n2])) * 1.05))
    # Lower left, lifted off the passive curves: the upper left would hide M2's marker at α_min.
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 0.08))
    ax.set_title("Fig. 2a: muscle forces at full activation, ω = 0", fontsize=10)
    ax.grid(alpha=0.3)
    add_caption(fig, plant_caption(plant, label) + " " + CONVENTIONS)
    return fig


def draw_fig2b(alpha, stiffness, *, plant, label: str):
    """Fig. 2b: stiffness K (9) over α, one line per co-activation level a1 = a2, ω = 0.

    ``stiffness`` maps each level to K over ``alpha``. A range up to 1.0 rad shows the
    jump near 0.83 rad where M2 leaves its active force-length curve; maximal
    co-activation is black.
    """
    j = plant.joint
    fig, ax = subplots(figsize=(6.5, 4.2), constrained_layout=True)
    for level, k in stiffness.items():
        x, y = _break_jumps(alpha, k, tol=1.0)
        grey = "k" if level == 1.0 else str(0.75 - 0.6 * level)
        ax.plot(x, y, color=grey, lw=1.8 if level == 1.0 else 1.1, label=f"a1 = a2 = {level:g}")
    ax.axvspan(j.alpha_min, j.alpha_max, color="tab:blue", alpha=0.06, label="working range")
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel(K_LABEL)
    ax.set_xlim(alpha[0], alpha[-1])
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Fig. 2b: joint stiffness under co-activation, ω = 0", fontsize=10)
    ax.grid(alpha=0.3)
    add_caption(fig, plant_caption(plant, label) + " " + CONVENTIONS)
    return fig


def draw_fig3(res, portrait, *, case: str, letter: str, tip_force: float, alpha_limits=None, k_limits=None):
    """Fig. 3a/b/c: α(t) and K(t) (top) and the phase portrait with the trajectory (bottom).

    Parameters
    ----------
    res : SimulationResult
        A run of the case's scenario.
    portrait : PhasePortrait
        The vector field around the trajectory (constant loads).
    case, letter : str
        The activation case ('low', 'medium', 'high') and its panel letter, for the title.
    tip_force : float
        The constant tip force of the scenario [N], for the caption.
    alpha_limits, k_limits : (float, float), optional
        The y ranges of α and K in the top panel. Figs. 3a-c are drawn with the same
        ranges (:func:`antagonist.experiments.paper_figures.fig3_limits`) so that their
        oscillations compare at a glance; by default matplotlib's own.
    """
    scenario = res.scenario
    fig, (ax_t, ax_p) = subplots(
        2, 1, figsize=(6.2, 7.8), constrained_layout=True, gridspec_kw={"height_ratios": [1, 1.3]}
    )
    ax_t.plot(res.time, res.alpha, color="k", lw=1.2, label="α")
    ax_t.axhline(
        scenario.alpha_star, color="tab:blue", ls="--", lw=0.9, label=f"α* = {scenario.alpha_star:g} rad (equilibrium)"
    )
    ax_t.annotate(
        "α*",
        (1.0, scenario.alpha_star),
        xycoords=("axes fraction", "data"),
        xytext=(-3, 2),
        textcoords="offset points",
        ha="right",
        va="bottom",
        color="tab:blue",
        fontsize=8,
    )
    ax_t.set_xlabel(TIME_LABEL)
    ax_t.set_ylabel(ALPHA_LABEL)
    ax_k = ax_t.twinx()
    ax_k.plot(res.time, res.stiffness, color="tab:green", lw=1.0, label="K (9)")
    ax_k.set_ylabel(K_LABEL, color="tab:green")
    ax_k.tick_params(axis="y", colors="tab:green")
    if alpha_limits is not None:
        ax_t.set_ylim(*alpha_limits)
    if k_limits is not None:
        ax_k.set_ylim(*k_limits)
    for i, t in enumerate(res.info["switch_times"]):
        ax_t.axvline(t, color="tab:orange", lw=0.8, ls=":", label="impulse" if i == 0 else None)
    lines = [ln for ln in ax_t.get_lines() if not ln.get_label().startswith("_")] + ax_k.get_lines()
    ax_t.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="upper right", ncol=2)
    ax_t.grid(alpha=0.3)
    a1, a2 = scenario.activation.a1[0], scenario.activation.a2[0]
    ax_t.set_title(f"Fig. 3{letter}: {case} co-activation, a1 = {a1:.3g}, a2 = {a2:.3f}", fontsize=10)
    plot_phase_portrait(
        portrait,
        ax_p,
        trajectories=[res],
        working_range=(scenario.plant.joint.alpha_min, scenario.plant.joint.alpha_max),
        stops=scenario.plant.joint.limits.enabled,
        equilibrium=scenario.alpha_star,
    )
    start = scenario.initial
    ax_p.set_title(
        f"vector field (constant loads) and trajectory from ({start.alpha:g} rad, {start.omega:g} rad/s)", fontsize=9
    )
    pulses = [ld for ld in scenario.loads if ld.type_name == "torque_pulses"]
    impulse = "".join(
        f" impulse τ_L = {p.amplitude:g} Nm for {p.duration * 1e3:g} ms at t = "
        + ", ".join(f"{s:g}" for s in p.starts)
        + " s (dotted);"
        for p in pulses
    )
    shared = " The top panels of Figs. 3a-c share their α and K ranges." if alpha_limits is not None else ""
    add_caption(
        fig,
        plant_caption(scenario.plant, scenario.params_label)
        + f" α* = {scenario.alpha_star:g} rad, F_L = {tip_force:g} N, M_L = {scenario.load_mass:g} kg;"
        + impulse
        + " "
        + CONVENTIONS
        + shared,
    )
    return fig


def controller_caption(scenario) -> str:
    """The footer of a closed-loop figure: the plant, the gain preset and the controller's options."""
    spec = scenario.activation
    o = spec.options
    return (
        plant_caption(scenario.plant, scenario.params_label)
        + f" Gains: {spec.gains_label} (c_S = {spec.gains.c_s:g}); controller sampled at {o.sample_rate:g} Hz;"
        f" Δα = {'−' if o.offset_sign == 'compliant' else '+'}τ_L/K*"
        f"{', bounded to the working range' if o.bound_reference else ''}. " + CONVENTIONS
    )


def control_columns(res) -> dict:
    """The signals Figs. 7 and 8 show, as equal-length columns (the numbers behind the figures)."""
    names = (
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
    )
    return {"time": res.time, **{n: res[n] for n in names}}


def draw_fig7a(res):
    """Fig. 7a from a run of the Fig. 7 scenario: α with its references, K* and K_comp, and the sinusoidal load."""
    fig, axes = subplots(
        3, 1, sharex=True, figsize=(7.5, 7.0), constrained_layout=True, gridspec_kw={"height_ratios": [1.3, 1.1, 0.7]}
    )
    plot_position(res, axes[0])
    plot_stiffness(res, axes[1])
    plot_load(res, axes[2])
    axes[2].set_xlabel(TIME_LABEL)
    axes[0].set_title(
        "Fig. 7a: position/stiffness control under a 2 Nm, 4 rad/s load (K*_CNS: 5 -> 10 Nm/rad at t = 3 s)", fontsize=9
    )
    add_caption(fig, controller_caption(res.scenario))
    return fig


def draw_fig7b(res):
    """Fig. 7b from a run of the Fig. 7 scenario, on two stacked panels: the position
    activations a_α1, a_α2 (one muscle at a time; top), and the co-activation a_K with the
    activations a1, a2 the muscles receive (bottom)."""
    fig, (ax_p, ax_m) = subplots(2, 1, sharex=True, figsize=(7.5, 5.6), constrained_layout=True)
    plot_position_activations(res, ax_p)
    plot_muscle_activations(res, ax_m, a_k=True)
    ax_m.set_xlabel(TIME_LABEL)
    ax_p.set_title("Fig. 7b: reciprocal activation (a_α,1 or a_α,2) and co-activation a_K", fontsize=9)
    add_caption(fig, controller_caption(res.scenario))
    return fig


def fig8_phases(scenario) -> dict:
    """The perturbation windows of a Fig. 8 scenario, read from its loads.

    Returns ``{"collision": (start, stop, angle), "sine": [(start, stop, frequency), ...]
    (slowest first), "pulses": (start, ...)}``; a kind the scenario lacks is missing.
    """
    out: dict = {}
    sines = []
    for ld in scenario.loads:
        stop = scenario.duration if getattr(ld, "stop", None) is None else ld.stop
        if ld.type_name == "obstacle":
            out["collision"] = (ld.start, stop, ld.angle)
        elif ld.type_name == "sine_torque":
            sines.append((ld.start, stop, ld.frequency))
        elif ld.type_name == "torque_pulses":
            out["pulses"] = tuple(ld.starts)
    if sines:
        out["sine"] = sorted(sines, key=lambda s: s[2])
    return out


def _fig8_shading(scenario) -> list[tuple[float, float, str]]:
    phases = fig8_phases(scenario)
    shading = []
    if "collision" in phases:
        shading.append((*phases["collision"][:2], "collision"))
    shading += [(a, b, f"{f:g} rad/s load") for a, b, f in phases.get("sine", [])]
    if "pulses" in phases:
        shading.append((max(0.0, min(phases["pulses"]) - 1.0), scenario.duration, "pulses"))
    return shading


def draw_fig8(res):
    """Fig. 8 from a run of the Fig. 8 scenario: the Fig. 7 panels over 20 s, with the perturbation phases shaded.

    The activation panels show what the muscles receive, a1 and a2 in [0, 1], and the
    stiffness controller's output a_K before the Renshaw cell's saturation; the obstacle
    is drawn over the window in which it exists. The title names the gain preset.
    """
    fig, axes = subplots(
        5,
        1,
        sharex=True,
        figsize=(8.5, 11.0),
        constrained_layout=True,
        gridspec_kw={"height_ratios": [1.3, 1.1, 0.7, 0.9, 0.8]},
    )
    plot_position(res, axes[0])
    collision = fig8_phases(res.scenario).get("collision")
    if collision is not None:
        start, stop, angle = collision
        axes[0].plot([start, stop], [angle, angle], color="tab:brown", lw=1.0, ls="-.", label="obstacle")
        axes[0].legend(fontsize=7, loc="upper right", ncol=4)
    plot_stiffness(res, axes[1])
    plot_load(res, axes[2])
    plot_muscle_activations(res, axes[3])
    plot_controller_output(res, axes[4])
    axes[4].set_xlabel(TIME_LABEL)
    shade_phases(axes, _fig8_shading(res.scenario))
    spec = res.scenario.activation
    fig.suptitle(
        "Fig. 8: position control and compliance adaptation under different perturbations\n"
        f"gains '{spec.gains_label}' (c_S = {spec.gains.c_s:g}"
        + ("; Table 4 read literally)" if spec.gains_label == "paper" else ")"),
        fontsize=10,
    )
    obstacle = (
        f" Obstacle at {collision[2]:g} rad (dash-dot) from {collision[0]:g} to {collision[1]:g} s."
        if collision is not None
        else ""
    )
    add_caption(fig, controller_caption(res.scenario) + obstacle)
    return fig


# ------------------------------------------------------------------------- former names
# Kept for code that imports them from here (tests/test_controller.py does), from when this
# module also computed its figures. The scenario helpers now live in
# antagonist.experiments.runs and the compute-and-draw figure_* functions in
# antagonist.experiments.paper_figures; viz does not import experiments, so the scenario
# helper below is a one-line copy over the scenario layer, not a re-export.


def figure_8(params: str | None = None, gains: str | None = None, result=None):
    """Fig. 8 drawn from ``result``, a run of the Fig. 8 scenario: ``(figure, columns)``.

    ``params`` and ``gains`` are ignored (the run carries its presets); drawing needs the
    run, which :func:`antagonist.experiments.paper_figures.figure_8` simulates when not given.
    """
    if result is None:
        raise TypeError(
            "figure_8 draws a computed run: pass result= (antagonist.experiments.paper_figures.figure_8 simulates one)"
        )
    return draw_fig8(result), control_columns(result)
