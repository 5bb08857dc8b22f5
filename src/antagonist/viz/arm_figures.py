"""Figures of the two-joint arm's stiffness; they draw computed results only.

:func:`draw_reachable_ellipses` takes two
:class:`~antagonist.analysis.arm_coactivation.ReachableEllipses` (the same posture with and
without the biarticular pair) and shows which ellipse shapes each can reach;
:func:`draw_workspace_ellipses` takes a
:class:`~antagonist.analysis.arm_workspace.WorkspaceStiffness` and draws the hand's
stiffness ellipses across the workspace, with the joint stiffness beside human values.
"""

from __future__ import annotations

import numpy as np

from antagonist.viz.canvas import subplots

__all__ = ["HUMAN_JOINT_STIFFNESS", "draw_reachable_ellipses", "draw_workspace_ellipses"]

#: A joint stiffness [Nm/rad] widely used in force-field simulations of the human arm.
HUMAN_JOINT_STIFFNESS = ((15.0, 6.0), (6.0, 16.0))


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


def _ellipse_points(k, n=80):
    """Points F = K d of unit displacements d (the stiffness ellipse of the symmetric part of K)."""
    t = np.linspace(0.0, 2.0 * np.pi, n)
    d = np.stack([np.cos(t), np.sin(t)])
    sym = 0.5 * (k + k.T)
    return sym @ d


def draw_workspace_ellipses(ws, *, reference=HUMAN_JOINT_STIFFNESS, footer: str | None = None):
    """The hand's stiffness ellipses across the workspace, and K_q beside a human reference.

    Left: the arm at each posture (grey) and the ellipse of K_x at its hand for each
    co-activation level, scaled to the plot (the legend gives the scale). Right: the entries
    K11, K12, K22 of K_q [Nm/rad] at every posture and level, against ``reference``.
    """
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    fig, (ax, ax_k) = subplots(1, 2, figsize=(11, 5), width_ratios=(1.5, 1.0), constrained_layout=True)
    for (hx, hy), (ex, ey) in zip(ws.hand, ws.elbow, strict=True):
        ax.plot([0.0, ex, hx], [0.0, ey, hy], color="0.8", lw=0.8, zorder=0)
    largest = max(float(np.abs(np.linalg.eigvalsh(0.5 * (k + k.T))).max()) for k in ws.endpoint.reshape(-1, 2, 2))
    reach = float(np.hypot(*ws.hand.T).max() - np.hypot(*ws.hand.T).min()) or 0.1
    scale = 0.04 * max(reach, 0.1) / largest * 4  # the stiffest ellipse's major axis ~ 16 % of the spread
    for m, level in enumerate(ws.levels):
        for n, (hx, hy) in enumerate(ws.hand):
            px, py = _ellipse_points(ws.endpoint[m, n]) * scale
            ax.plot(hx + px, hy + py, color=colors[m % len(colors)], lw=1.0,
                    label=f"co-activation {level:g}" if n == 0 else None)  # fmt: skip
    ax.plot([0.0], [0.0], "ko", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("hand x [m]")
    ax.set_ylabel("hand y [m]")
    ax.set_title(f"endpoint stiffness K_x (0.1 m on the plot = {0.1 / scale:.3g} N/m)", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    names = ("K11", "K12", "K22")
    entries = np.stack([ws.joint[..., 0, 0], ws.joint[..., 0, 1], ws.joint[..., 1, 1]], axis=-1)
    for m, level in enumerate(ws.levels):
        for e in range(3):
            x = e + 0.25 * (m - (len(ws.levels) - 1) / 2)
            ax_k.plot(np.full(entries.shape[1], x), entries[m, :, e], "o", ms=3, color=colors[m % len(colors)],
                      alpha=0.6, label=f"co-activation {level:g}" if e == 0 else None)  # fmt: skip
    ref = np.asarray(reference, dtype=float)
    for e, value in enumerate((ref[0, 0], ref[0, 1], ref[1, 1])):
        ax_k.plot([e - 0.4, e + 0.4], [value, value], color="k", lw=1.5, label="human reference" if e == 0 else None)
    ax_k.set_xticks(range(3), names)
    ax_k.set_xlabel("entry of the joint stiffness matrix [-]")
    ax_k.set_ylabel("joint stiffness K_q [Nm/rad]")
    ax_k.set_title("K_q at these postures against [[15, 6], [6, 16]] Nm/rad", fontsize=10)
    ax_k.legend(loc="best", fontsize=8)
    if footer:
        fig.text(0.01, 0.005, footer, fontsize=7, color="0.4")
    return fig
