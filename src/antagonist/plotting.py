"""Drawing functions: they take results and axes and draw; they compute no physics.

Every axis is labelled with its quantity and unit. Matplotlib is imported lazily, with
the non-interactive Agg backend unless another backend was chosen already.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_phase_portrait", "plot_time_series", "pyplot", "save_figure"]

ALPHA_LABEL = "joint angle α [rad]"
OMEGA_LABEL = "angular velocity ω [rad/s]"
K_LABEL = "joint stiffness K [Nm/rad]"
TIME_LABEL = "time t [s]"


def pyplot():
    """matplotlib.pyplot, on the Agg backend if none was selected."""
    import matplotlib

    if "matplotlib.pyplot" not in __import__("sys").modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _switch_lines(ax, result):
    for t in result.info.get("switch_times", []):
        ax.axvline(t, color="0.6", lw=0.6, ls=":", zorder=0)


def plot_time_series(result, axes=None, *, title: str | None = None):
    """α(t) and K(t) of a run on two stacked axes (created if ``axes`` is None).

    Dotted vertical lines mark the switch times of the inputs; a dashed line the target
    angle α* when the scenario has one, and the ends of the working range.
    """
    plt = pyplot()
    if axes is None:
        _fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5), constrained_layout=True)
    ax_a, ax_k = axes
    sc = result.scenario
    ax_a.plot(result.time, result.alpha, color="k", lw=1.2, label="α")
    if sc.alpha_star is not None:
        ax_a.axhline(sc.alpha_star, color="tab:blue", ls="--", lw=0.9, label="α*")
    for i, lim in enumerate((sc.plant.joint.alpha_min, sc.plant.joint.alpha_max)):
        ax_a.axhline(lim, color="tab:red", ls="-.", lw=0.7, label="working range" if i == 0 else None)
    ax_a.set_ylabel(ALPHA_LABEL)
    ax_a.legend(loc="upper right", fontsize=8)
    ax_k.plot(result.time, result.stiffness, color="tab:green", lw=1.2)
    ax_k.set_ylabel(K_LABEL)
    ax_k.set_xlabel(TIME_LABEL)
    for ax in axes:
        _switch_lines(ax, result)
        ax.grid(alpha=0.3)
    if title:
        ax_a.set_title(title, fontsize=10)
    return axes


def plot_phase_portrait(portrait, ax=None, *, trajectories=(), working_range=None, title: str | None = None):
    """The vector field of a :class:`~antagonist.phase.PhasePortrait` with trajectories on top.

    Arrows show the direction of the field (length normalised); colour its speed on a
    log scale. Each trajectory (a :class:`~antagonist.results.SimulationResult`) is drawn
    from its start (circle) to its end (square).
    """
    plt = pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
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
    for res in trajectories:
        ax.plot(res.alpha, res.omega, color="tab:blue", lw=1.0)
        ax.plot(res.alpha[0], res.omega[0], "o", color="tab:blue", ms=5)
        ax.plot(res.alpha[-1], res.omega[-1], "s", color="tab:red", ms=5)
    if working_range is not None:
        for lim in working_range:
            ax.axvline(lim, color="tab:red", ls="-.", lw=0.7)
    ax.set_xlim(portrait.alpha[0], portrait.alpha[-1])
    ax.set_ylim(portrait.omega[0], portrait.omega[-1])
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel(OMEGA_LABEL)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def save_figure(fig, path: str | Path, *, formats=("png",), dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``path`` with each suffix in ``formats``, atomically, then close it.

    Metadata that would change between runs (creation date, software version) is left
    out so that repeated runs give identical files.
    """
    plt = pyplot()
    base = Path(path)
    written = []
    for fmt in formats:
        target = base.with_suffix("." + fmt)
        tmp = target.with_name(target.name + ".part")
        meta = {"Software": None} if fmt == "png" else {"Date": None, "Creator": None} if fmt == "svg" else {}
        if fmt == "svg":
            plt.rcParams["svg.hashsalt"] = "antagonist"
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=meta)
        tmp.replace(target)
        written.append(target)
    plt.close(fig)
    return written
