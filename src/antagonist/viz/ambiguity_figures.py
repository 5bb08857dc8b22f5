"""The figures that show the effect of each of the paper's ambiguities and misprints (MODEL.md 5).

Each function draws what :mod:`antagonist.experiments.ambiguities` computed (runs and
curves, passed as arrays) and returns the figure; none simulates or solves. Each takes
a ``footer``, the parameters line (plant preset, gains) drawn under the figure as under
the paper's figures.
:data:`AMBIGUITY_FIGURES` maps each figure's file stem to its function.
"""

from __future__ import annotations

import numpy as np

from antagonist.viz.canvas import subplots
from antagonist.viz.plotting import ALPHA_LABEL, K_LABEL, TIME_LABEL, add_caption

__all__ = [
    "AMBIGUITY_FIGURES",
    "adaptation_gain",
    "algebraic_loop",
    "appendix_b",
    "collision",
    "eq15",
    "joint_limits",
    "offset_sign",
    "table3_load_mass",
    "vmax_fig3c",
]


def _footer(fig, footer):
    if footer:
        add_caption(fig, footer)


def table3_load_mass(a1, printed, with_weight, without_weight, *, footer: str | None = None):
    """Table 3's a2 for each a1: as printed, with the tip mass's weight in τ_G, and without it."""
    fig, ax = subplots(figsize=(6.5, 3.6), constrained_layout=True)
    x = np.arange(3)
    for k, (vals, label) in enumerate(
        (
            (printed, "Table 3 (printed)"),
            (with_weight, "ours: tip mass's weight in τ_G"),
            (without_weight, "ours: no weight (mass only in inertia)"),
        )
    ):
        ax.bar(x + (k - 1) * 0.27, vals, 0.25, label=label)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, [f"a1 = {a:g}" for a in a1])
    ax.set_ylabel("equilibrium a2 [-]")
    ax.legend(fontsize=7)
    ax.set_title("Table 3: a2 at α* = −0.4 rad, F_L = −15 N, M_L = 3 kg", fontsize=9)
    _footer(fig, footer)
    return fig


def vmax_fig3c(runs, alpha_star, *, footer: str | None = None):
    """Fig. 3c per preset: ``runs`` is ``[(preset, V_max, time, alpha), ...]`` (``paper``, ``calibrated``)."""
    fig, ax = subplots(figsize=(6.5, 3.6), constrained_layout=True)
    colours = {"paper": "tab:red", "calibrated": "k"}
    for p, v_max, time, alpha in runs:
        ax.plot(time, alpha, color=colours[p], lw=1.0, label=f"{p} (V_max = {v_max:.4g} m/s)")
    ax.axhline(alpha_star, color="tab:blue", ls="--", lw=0.8, label="α*")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ALPHA_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("V_max: Fig. 3c (high co-activation) with the printed and the calibrated V_max", fontsize=9)
    _footer(fig, footer)
    return fig


def appendix_b(alpha, viscosity, viscosity_as_printed, b_max, *, footer: str | None = None):
    """The joint viscosity over α, ours and Appendix B's as printed, against Table 1's ``b_max``."""
    fig, ax = subplots(figsize=(6.5, 3.6), constrained_layout=True)
    ax.semilogy(alpha, viscosity, color="k", label="B = −∂τ/∂ω (ours, carries r²)")
    ax.semilogy(
        alpha, viscosity_as_printed, color="tab:red", ls="--", label="Appendix B as printed (one r missing: B / r)"
    )
    ax.axhline(b_max, color="tab:blue", ls=":", label="Table 1: B_max = 4 Nms/rad")
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel("joint viscosity B [Nms/rad]")
    ax.legend(fontsize=7)
    ax.set_title("Appendix B: viscosity at full co-activation, ω → 0 (larger side), calibrated plant", fontsize=9)
    _footer(fig, footer)
    return fig


def eq15(time, a_alpha1, a_alpha2, error, *, footer: str | None = None):
    """The two position activations and the error over a stretch of Fig. 7."""
    fig, ax = subplots(figsize=(6.5, 3.2), constrained_layout=True)
    ax.plot(time, a_alpha1, color="tab:red", label="a_α,1 = |drive| · I")
    ax.plot(time, a_alpha2, color="tab:blue", label="a_α,2 = |drive| · (1 − I)")
    ax.plot(time, error * 10, color="0.5", lw=0.8, label="10 · e [rad]")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("activation [-]")
    ax.legend(fontsize=7)
    ax.set_title("Eq. (15) as read: I = 1 when e < 0 (extensor), else the flexor (Fig. 7, 1-2.6 s)", fontsize=9)
    _footer(fig, footer)
    return fig


def adaptation_gain(runs, *, footer: str | None = None):
    """K* over Fig. 8 per gain preset: ``runs`` is ``[(gains, c_S, max K*_S, time, k_star), ...]``."""
    fig, ax = subplots(figsize=(7.5, 3.6), constrained_layout=True)
    colours = {"paper": "tab:red", "sample-sum": "k"}
    for gains, c_s, k_s_max, time, k_star in runs:
        ax.plot(
            time,
            k_star,
            color=colours[gains],
            lw=0.9,
            label=f"K*, gains '{gains}' (c_S = {c_s:g}; max K*_S = {k_s_max:.3g} Nm/rad)",
        )
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(K_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("Adaptation gain (17): literal c_S against a sum of 1 ms samples (Fig. 8)", fontsize=9)
    _footer(fig, footer)
    return fig


def offset_sign(runs, reference, *, footer: str | None = None):
    """α over Fig. 7 per sign of (12): ``runs`` is ``[(sign, time, alpha), ...]``; ``reference`` is α*."""
    fig, ax = subplots(figsize=(6.5, 3.6), constrained_layout=True)
    colours = {"compliant": "k", "printed": "tab:red"}
    for sign, time, alpha in runs:
        label = f"Δα = {'−' if sign == 'compliant' else '+'}τ_L/K* ({sign})"
        ax.plot(time, alpha, color=colours[sign], lw=1.0, label=label)
    ax.axhline(reference, color="tab:blue", ls="--", lw=0.8, label="α*")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ALPHA_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("Sign of the compliant offset (12), Fig. 7", fontsize=9)
    _footer(fig, footer)
    return fig


def algebraic_loop(runs, *, footer: str | None = None):
    """The co-activation a_K over a stretch of Fig. 7 per treatment: ``runs`` is ``[(loop, time, a_k), ...]``."""
    fig, ax = subplots(figsize=(6.5, 3.6), constrained_layout=True)
    colours = {"delay": "tab:red", "solve": "k"}
    for loop, time, a_k in runs:
        ax.plot(time, a_k, color=colours[loop], lw=0.8, label=f"a_K, loop '{loop}'")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("co-activation a_K [-]")
    ax.legend(fontsize=7)
    ax.set_title("The algebraic loop K_comp ← a_K ← e_K: solved, or delayed by one sample (Fig. 7)", fontsize=9)
    _footer(fig, footer)
    return fig


def collision(runs, obstacle, *, footer: str | None = None):
    """α and τ_L around the Fig. 8 collision per variant: ``runs`` is
    ``[(derivative, sample_rate, time, alpha, load_torque), ...]``; ``obstacle`` its angle [rad]."""
    fig, (ax1, ax2) = subplots(2, 1, sharex=True, figsize=(7.5, 5.2), constrained_layout=True)
    colours = {("velocity", 1000.0): "tab:orange", ("velocity", 2000.0): "k", ("backward", 2000.0): "tab:red"}
    for deriv, rate, t, alpha, load_torque in runs:
        c = colours[deriv, rate]
        label = f"{deriv}, {rate / 1000:g} kHz"
        ax1.plot(t, alpha, color=c, lw=0.8, label=label)
        ax2.plot(t, load_torque, color=c, lw=0.6, label=label)
    ax1.axhline(obstacle, color="tab:brown", ls="-.", lw=0.8)
    ax1.set_ylabel(ALPHA_LABEL)
    ax2.set_ylabel("load torque τ_L [Nm]")
    ax2.set_xlabel(TIME_LABEL)
    ax1.legend(fontsize=7)
    ax1.set_title("Fig. 8 collision: the spindle's derivative and the controller's rate", fontsize=9)
    _footer(fig, footer)
    return fig


def joint_limits(free, stops, limits, *, footer: str | None = None):
    """α of Fig. 3a without and with the hard stops: ``free`` and ``stops`` are ``(time, alpha)``;
    ``limits`` the ends of the working range."""
    fig, ax = subplots(figsize=(6.5, 3.6), constrained_layout=True)
    ax.plot(*free, color="tab:red", lw=1.0, label="no stops")
    ax.plot(*stops, color="k", lw=1.0, label="hard stops (ours, default)")
    for lim in limits:
        ax.axhline(lim, color="tab:blue", ls="-.", lw=0.7)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ALPHA_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("Joint limits: Fig. 3a (low co-activation, printed parameters)", fontsize=9)
    _footer(fig, footer)
    return fig


#: File stem of each ambiguity's figure -> the function that draws it.
AMBIGUITY_FIGURES = {
    "ambiguity-table3-load-mass": table3_load_mass,
    "ambiguity-vmax-fig3c": vmax_fig3c,
    "ambiguity-appendix-b": appendix_b,
    "ambiguity-eq15": eq15,
    "ambiguity-adaptation-gain": adaptation_gain,
    "ambiguity-offset-sign": offset_sign,
    "ambiguity-algebraic-loop": algebraic_loop,
    "ambiguity-collision": collision,
    "ambiguity-joint-limits": joint_limits,
}
