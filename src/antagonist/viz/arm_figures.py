"""Figures of the two-joint arm's stiffness; they draw computed results only.

:func:`draw_reachable_ellipses` takes two
:class:`~antagonist.analysis.arm_coactivation.ReachableEllipses` (the same posture with and
without the biarticular pair) and shows which ellipse shapes each can reach.
"""

from __future__ import annotations

import numpy as np

from antagonist.viz.canvas import subplots

__all__ = ["draw_reachable_ellipses"]


def _edges(x, log=False):
    """Cell edges around grid points ``x`` (midpoints; the ends mirrored)."""
    x = np.log(x) if log else np.asarray(x, dtype=float)
    mid = 0.5 * (x[1:] + x[:-1])
    edges = np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
    return np.exp(edges) if log else edges


def _outline(theta, aspect, n=100):
    t = np.linspace(0.0, 2.0 * np.pi, n)
    x, y = np.cos(t), np.sin(t) / aspect
    c, s = np.cos(theta), np.sin(theta)
    return c * x - s * y, s * x + c * y


def draw_reachable_ellipses(with_pair, without_pair, *, footer: str | None = None):
    """Reachable ellipse shapes at one posture with and without the biarticular pair.

    Left: orientation of the major axis [deg] against the aspect ratio (major/minor, log
    scale); shaded cells are the grid shapes reachable with all six muscles, dots the
    shapes of random activations that hold the posture (grey: six muscles, red: the four
    mono-articular ones). Right: a few of those shapes drawn as ellipses of unit major axis.
    """
    unit = "N/m" if with_pair.space == "endpoint" else "Nm/rad"
    what = "endpoint stiffness K_x" if with_pair.space == "endpoint" else "joint stiffness K_q"
    fig, (ax, ax_e) = subplots(1, 2, figsize=(11, 4.6), width_ratios=(1.6, 1.0), constrained_layout=True)
    deg = np.rad2deg(with_pair.orientations)
    ax.pcolormesh(_edges(deg), _edges(with_pair.aspects, log=True), with_pair.reachable.T.astype(float),
                  cmap="Blues", vmin=0.0, vmax=2.0, shading="flat")  # fmt: skip
    ax.scatter(np.rad2deg(with_pair.sample_orientation), with_pair.sample_aspect, s=2, color="0.35", alpha=0.4,
               label=f"six muscles ({100 * with_pair.fraction:.0f}% of the grid)")  # fmt: skip
    ax.scatter(np.rad2deg(without_pair.sample_orientation), without_pair.sample_aspect, s=3, color="tab:red",
               label=f"without the biarticular pair ({100 * without_pair.fraction:.0f}% of the grid)")  # fmt: skip
    ax.set_yscale("log")
    ax.set_ylim(with_pair.aspects[0], with_pair.aspects[-1])
    ax.set_xlim(-90, 90)
    ax.set_xlabel("orientation of the major axis [deg]")
    ax.set_ylabel("aspect ratio major/minor [-]")
    q = np.round(np.rad2deg(with_pair.q), 1)
    ax.set_title(f"reachable shapes of the {what} at q = ({q[0]:g}°, {q[1]:g}°)", fontsize=10)
    ax.legend(loc="best", fontsize=8, markerscale=4, framealpha=0.9)
    picks = (
        np.linspace(0, with_pair.sample_orientation.size - 1, 6).astype(int)
        if with_pair.sample_orientation.size
        else []
    )
    order = np.argsort(with_pair.sample_orientation)
    for n, i in enumerate(picks):
        x, y = _outline(with_pair.sample_orientation[order][i], with_pair.sample_aspect[order][i])
        ax_e.plot(x + 2.2 * (n % 3), y - 2.2 * (n // 3), color="0.3", lw=1.0)
    sub = (
        np.linspace(0, without_pair.sample_orientation.size - 1, 3).astype(int)
        if without_pair.sample_orientation.size
        else []
    )
    for n, i in enumerate(sub):
        x, y = _outline(without_pair.sample_orientation[i], without_pair.sample_aspect[i])
        ax_e.plot(x + 2.2 * n, y - 4.4, color="tab:red", lw=1.0)
    ax_e.set_aspect("equal")
    ax_e.set_xlabel(f"x direction, major axis scaled to 1 (from {unit}) [-]")
    ax_e.set_ylabel("y direction (ellipses offset for display) [-]")
    ax_e.set_title("examples (grey: six muscles, red: four)", fontsize=10)
    if footer:
        fig.text(0.01, 0.005, footer, fontsize=7, color="0.4")
    return fig
