"""Drawing functions: they take results and axes and draw; they compute no physics.

Every axis is labelled with its quantity and unit. A function here that makes its own
figure makes it with :func:`~antagonist.viz.canvas.subplots`: pyplot's when pyplot is
loaded, else a bare ``Figure`` on the Agg canvas (:mod:`antagonist.viz.canvas`).
"""

from __future__ import annotations

import numpy as np

from antagonist.viz.canvas import SAVE_STYLE, pyplot, save_figure, subplots

__all__ = [
    "SAVE_STYLE",
    "add_caption",
    "draw_time_series",
    "plot_activations",
    "plot_controller_output",
    "plot_muscle_activations",
    "plot_phase_portrait",
    "plot_position",
    "plot_position_activations",
    "plot_stiffness",
    "plot_time_series",
    "pyplot",
    "save_figure",
    "shade_phases",
    "subplots",
    "time_series_data",
]

ALPHA_LABEL = "joint angle α [rad]"
OMEGA_LABEL = "angular velocity ω [rad/s]"
K_LABEL = "joint stiffness K [Nm/rad]"
TIME_LABEL = "time t [s]"


#: Most switch times marked by a line; a recorded excitation has a knot per sample and gets none.
MAX_SWITCH_LINES = 50


def _switch_lines(ax, times):
    if len(times) <= MAX_SWITCH_LINES:
        for t in times:
            ax.axvline(t, color="0.6", lw=0.6, ls=":", zorder=0)


def time_series_data(result, *, title: str | None = None) -> dict:
    """What :func:`plot_time_series` draws of ``result``, as the keyword arguments of
    :func:`draw_time_series`: plain arrays and numbers (picklable, no scenario object)."""
    sc = result.scenario
    names = ("alpha", "stiffness", "u1", "a1", "u2", "a2") if "u1" in result.signals else ("alpha", "stiffness")
    return {
        "time": result.time,
        "series": {name: result[name] for name in names},
        "alpha_star": sc.alpha_star,
        "limits": (sc.plant.joint.alpha_min, sc.plant.joint.alpha_max),
        "switch_times": list(result.info.get("switch_times", [])),
        "title": title,
    }


def plot_time_series(result, axes=None, *, title: str | None = None):
    """α(t) and K(t) of a run on stacked axes (created if ``axes`` is None).

    Dotted vertical lines mark the switch times of the inputs; a dashed line the target
    angle α* when the scenario has one, and the ends of the working range. A run with
    activation dynamics (signals ``u1``, ``u2``) gets a third axis with the excitations u
    (dashed) and the activations a at the muscles (solid). The drawing itself is
    :func:`draw_time_series` on :func:`time_series_data`.
    """
    return draw_time_series(**time_series_data(result, title=title), axes=axes)


def draw_time_series(time, series, *, alpha_star=None, limits, switch_times=(), title=None, axes=None):
    """:func:`plot_time_series` from plain data: ``series`` maps ``alpha``, ``stiffness`` (and, with
    activation dynamics, ``u1``, ``a1``, ``u2``, ``a2``) to arrays over ``time`` [s]; ``limits`` is
    (α_min, α_max) [rad], ``alpha_star`` the target angle [rad] or None, ``switch_times`` [s]."""
    dynamics = "u1" in series
    if axes is None:
        rows = 3 if dynamics else 2
        _fig, axes = subplots(rows, 1, sharex=True, figsize=(7, 5 + 2 * (rows - 2)), constrained_layout=True)
    ax_a, ax_k = axes[0], axes[1]
    ax_a.plot(time, series["alpha"], color="k", lw=1.2, label="α")
    if alpha_star is not None:
        ax_a.axhline(alpha_star, color="tab:blue", ls="--", lw=0.9, label="α*")
    for i, lim in enumerate(limits):
        ax_a.axhline(lim, color="tab:red", ls="-.", lw=0.7, label="working range" if i == 0 else None)
    ax_a.set_ylabel(ALPHA_LABEL)
    ax_a.legend(loc="upper right", fontsize=8)
    ax_k.plot(time, series["stiffness"], color="tab:green", lw=1.2)
    ax_k.set_ylabel(K_LABEL)
    if dynamics and len(axes) > 2:
        ax_u = axes[2]
        for name, color, muscle in (("1", "tab:red", "M1 (extensor)"), ("2", "tab:blue", "M2 (flexor)")):
            ax_u.plot(time, series[f"u{name}"], color=color, ls="--", lw=0.9, label=f"u{name}, {muscle}")
            ax_u.plot(time, series[f"a{name}"], color=color, lw=1.2, label=f"a{name}, {muscle}")
        ax_u.set_ylabel("excitation u, activation a [-]")
        ax_u.set_ylim(-0.05, 1.05)
        ax_u.legend(loc="upper right", fontsize=7, ncol=2)
    axes[-1].set_xlabel(TIME_LABEL)
    for ax in axes:
        _switch_lines(ax, switch_times)
        ax.grid(alpha=0.3)
    if title:
        ax_a.set_title(title, fontsize=10)
    return axes


def plot_phase_portrait(
    portrait,
    ax=None,
    *,
    trajectories=(),
    working_range=None,
    stops: bool = False,
    equilibrium: float | None = None,
    title: str | None = None,
):
    """The vector field of a :class:`~antagonist.analysis.phase.PhasePortrait` with trajectories on top.

    Arrows show the direction of the field (length normalised); colour its speed on a
    log scale. Each trajectory (a :class:`~antagonist.engine.results.SimulationResult`) is drawn
    from its start (circle) to its end (square). ``working_range`` ``(alpha_min, alpha_max)``
    is shaded, its ends drawn dash-dot and labelled as the joint's hard stops when ``stops``;
    ``equilibrium`` (an angle) is marked by a dashed vertical line. A legend names what is drawn.
    """
    if ax is None:
        _, ax = subplots(figsize=(6, 5), constrained_layout=True)
    aa, ww = np.meshgrid(portrait.alpha, portrait.omega)
    # Normalise in axis units so that arrow directions are true on the plot.
    sa = np.ptp(portrait.alpha)
    sw = np.ptp(portrait.omega)
    u, v = portrait.d_alpha / sa, portrait.d_omega / sw
    speed = np.hypot(u, v)
    norm = np.where(speed > 0, speed, 1.0)
    ax.quiver(
        aa,
        ww,
        u / norm * sa,
        v / norm * sw,
        np.log10(speed + 1e-12),
        cmap="Greys",
        angles="xy",
        scale_units="xy",
        scale=1.0 / (0.6 * sa / portrait.alpha.size),
        width=0.0025,
        alpha=0.8,
    )
    for i, res in enumerate(trajectories):
        first = i == 0
        ax.plot(res.alpha, res.omega, color="tab:blue", lw=1.0, label="trajectory" if first else None)
        ax.plot(res.alpha[0], res.omega[0], "o", color="tab:blue", ms=5, label="start" if first else None)
        ax.plot(res.alpha[-1], res.omega[-1], "s", color="tab:red", ms=5, label="end" if first else None)
    if working_range is not None:
        ax.axvspan(*working_range, color="tab:blue", alpha=0.06, lw=0, label="working range")
        for i, lim in enumerate(working_range):
            label = ("hard stops" if stops else "working range ends") if i == 0 else None
            ax.axvline(lim, color="tab:red", ls="-.", lw=0.7, label=label)
    if equilibrium is not None:
        ax.axvline(equilibrium, color="tab:blue", ls="--", lw=0.9, label=f"α* = {equilibrium:g} rad (equilibrium)")
    ax.set_xlim(portrait.alpha[0], portrait.alpha[-1])
    ax.set_ylim(portrait.omega[0], portrait.omega[-1])
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel(OMEGA_LABEL)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=7, loc="upper left", ncol=2, framealpha=0.9)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def _headroom(ax, fraction=0.35):
    """Extend the y range upwards so the legend and notes sit above the curves."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + fraction * (hi - lo))


def plot_position(result, ax):
    """α with the reference α* and the compliant reference α* + Δα of a closed-loop run."""
    ax.plot(result.time, result.reference, color="tab:blue", ls="--", lw=1.0, label="α* (reference)")
    ax.plot(result.time, result.compliant_reference, color="tab:orange", lw=0.9, label="α* + Δα (compliant)")
    ax.plot(result.time, result.alpha, color="k", lw=1.2, label="α")
    ax.set_ylabel(ALPHA_LABEL)
    _headroom(ax, 0.2)
    ax.legend(fontsize=7, loc="upper right", ncol=3)
    ax.grid(alpha=0.3)
    return ax


def plot_stiffness(result, ax):
    """K* (with K*_CNS) and the computed stiffness K_comp of a closed-loop run.

    A note at the top left gives the adaptation's size (max K*_S, c_S, the gain preset);
    the legend sits on the row below it, so that the two cannot overlap.
    """
    ax.plot(result.time, result.k_comp, color="tab:green", lw=0.8, label="K_comp (9)")
    ax.plot(result.time, result.k_star_cns, color="0.5", ls=":", lw=1.0, label="K*_CNS")
    ax.plot(result.time, result.k_star, color="k", lw=1.2, label="K* = K*_CNS + K*_S")
    spec = result.scenario.activation
    note = ax.text(
        0.01,
        0.97,
        f"adaptation: max K*_S = {result.k_star_s.max():.3g} Nm/rad (c_S = {spec.gains.c_s:g}, "
        f"gains '{spec.gains_label}')",
        transform=ax.transAxes,
        fontsize=7,
        va="top",
        ha="left",
        bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
    )
    ax.set_ylabel(K_LABEL)
    _headroom(ax, 0.55)
    # The legend's top right corner sits one line of the note (7 pt, with its padding) under the
    # note's top, an offset in points that holds whatever size the layout gives the axes.
    from matplotlib.transforms import offset_copy

    below_note = offset_copy(ax.transAxes, fig=ax.get_figure(), y=-12, units="points")
    ax.legend(fontsize=7, loc="upper right", ncol=3, bbox_to_anchor=(1.0, 0.97), bbox_transform=below_note)
    note.set_zorder(5)
    ax.grid(alpha=0.3)
    return ax


def plot_load(result, ax):
    """The load torque τ_L the controller measures."""
    ax.plot(result.time, result.load_torque, color="tab:purple", lw=0.9)
    ax.set_ylabel("load torque τ_L [Nm]")
    ax.grid(alpha=0.3)
    return ax


def plot_activations(result, ax, *, totals: bool = False):
    """a_α1, a_α2 (position) and a_K (stiffness) of a closed-loop run; optionally a1, a2."""
    ax.plot(result.time, result.a_alpha1, color="tab:red", lw=0.9, label="a_α,1 (extensor)")
    ax.plot(result.time, result.a_alpha2, color="tab:blue", lw=0.9, label="a_α,2 (flexor)")
    ax.plot(result.time, result.a_k, color="k", lw=1.1, label="a_K (both)")
    if totals:
        ax.plot(result.time, result.a1, color="tab:red", lw=0.6, ls=":", label="a1 = sat(a_α,1 + a_K)")
        ax.plot(result.time, result.a2, color="tab:blue", lw=0.6, ls=":", label="a2 = sat(a_α,2 + a_K)")
    ax.set_ylabel("activation [-]")
    peak = max(result.a_alpha1.max(), result.a_alpha2.max(), result.a_k.max())
    if peak > 1.5:  # derivative kicks: the muscles saturate at 1 anyway; keep the scale readable
        ax.set_ylim(min(-0.1, result.a_k.min() * 1.1), 1.9)
        ax.text(
            0.01,
            0.97,
            f"axis clipped (a_α peaks at {peak:.3g}; the Renshaw cell saturates a_i at 1)",
            transform=ax.transAxes,
            fontsize=7,
            va="top",
            ha="left",
        )
    else:
        _headroom(ax)
    ax.legend(fontsize=7, loc="upper right", ncol=3)
    ax.grid(alpha=0.3)
    return ax


def _clip_note(ax, peak, what):
    """Clip the y axis of a panel whose derivative kicks would squash the rest, and say so."""
    ax.text(
        0.01,
        0.97,
        f"axis clipped ({what} peaks at {peak:.3g}; the Renshaw cell saturates a_i at 1)",
        transform=ax.transAxes,
        fontsize=7,
        va="top",
        ha="left",
    )


def plot_position_activations(result, ax):
    """The position activations a_α,1 and a_α,2 of a closed-loop run (one muscle at a time)."""
    ax.plot(result.time, result.a_alpha1, color="tab:red", lw=0.9, label="a_α,1 (extensor)")
    ax.plot(result.time, result.a_alpha2, color="tab:blue", lw=0.9, label="a_α,2 (flexor)")
    ax.set_ylabel("position activation a_α [-]")
    peak = max(result.a_alpha1.max(), result.a_alpha2.max())
    if peak > 1.5:
        ax.set_ylim(-0.05, 1.9)
        _clip_note(ax, peak, "a_α")
    else:
        _headroom(ax)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    ax.grid(alpha=0.3)
    return ax


def plot_muscle_activations(result, ax, *, a_k: bool = False):
    """The activations a1, a2 sent to the muscles (saturated to [0, 1]); optionally a_K.

    a_K is drawn as a wide grey band under a1 and a2: each a_i is a_K plus its position
    activation, so the muscle that is not position-activated runs along the band.
    """
    if a_k:
        ax.plot(result.time, result.a_k, color="0.7", lw=3.0, label="a_K (co-activation, both)", zorder=1)
    ax.plot(result.time, result.a1, color="tab:red", lw=1.0, label="a1 = sat(a_α,1 + a_K), M1", zorder=2)
    ax.plot(result.time, result.a2, color="tab:blue", lw=1.0, label="a2 = sat(a_α,2 + a_K), M2", zorder=2)
    ax.set_ylabel("activation a1, a2, a_K [-]" if a_k else "muscle activation a [-]")
    lo = min(0.0, float(result.a_k.min())) if a_k else 0.0
    hi = max(1.0, float(result.a_k.max())) if a_k else 1.0
    ax.set_ylim(lo - 0.05, hi + 0.35)
    ax.legend(fontsize=7, loc="upper right", ncol=3)
    ax.grid(alpha=0.3)
    return ax


def plot_controller_output(result, ax):
    """The stiffness controller's output a_K, before the Renshaw cell saturates a_i = a_α,i + a_K."""
    ax.plot(result.time, result.a_k, color="k", lw=1.0, label="a_K (PI output, both muscles)")
    for i, level in enumerate((0.0, 1.0)):
        label = "0 and 1: where the Renshaw cell saturates a_i" if i == 0 else None
        ax.axhline(level, color="tab:green", ls="--", lw=0.8, label=label)
    ax.set_ylabel("controller output a_K [-]\n(before saturation)")
    _headroom(ax)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    ax.grid(alpha=0.3)
    return ax


def shade_phases(axes, phases):
    """Shade time windows ``[(start, stop, label), ...]`` on every axis, labels on the first."""
    for i, (a, b, label) in enumerate(phases):
        for ax in axes:
            ax.axvspan(a, b, color=f"C{i % 10}", alpha=0.08, lw=0)
        axes[0].text(
            0.5 * (a + b), 1.01, label, transform=axes[0].get_xaxis_transform(), ha="center", va="bottom", fontsize=7
        )


def add_caption(fig, text: str):
    """A small caption under the axes; the constrained layout keeps room for it."""
    import textwrap

    width_in, height_in = fig.get_size_inches()
    lines = textwrap.wrap(text, width=int(width_in * 19))
    room = (len(lines) * 7 * 1.35 + 6) / 72 / height_in
    fig.get_layout_engine().set(rect=(0, room, 1, 1 - room))
    fig.text(0.01, 0.004, "\n".join(lines), fontsize=7, color="0.3", ha="left", va="bottom")
