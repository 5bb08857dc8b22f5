"""Figures of the arm's centre-out reaches (:mod:`antagonist.experiments.arm_reaching`); they draw computed results.

:func:`draw_hand_paths`: the eight hand paths per condition, free space against the curl
field; :func:`draw_deviation`: the maximum perpendicular deviation against the stiffness
reference and the co-activation it gives; :func:`draw_path_ellipses`: endpoint stiffness
ellipses along the paths; :func:`animate_reach`: a GIF of the arm during one reach.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from antagonist.viz.canvas import subplots

__all__ = ["animate_reach", "draw_deviation", "draw_hand_paths", "draw_path_ellipses"]

_MM = 1e3


def draw_hand_paths(runs: dict):
    """``runs``: condition -> (free reaches, field reaches), each a list of Reach; one panel per condition."""
    fig, axes = subplots(1, len(runs), figsize=(4.2 * len(runs), 4.4), constrained_layout=True, squeeze=False)
    for ax, (name, (free, curl)) in zip(axes[0], runs.items(), strict=True):
        for i, (f, c) in enumerate(zip(free, curl, strict=True)):
            ax.plot(f.hand[:, 0] * _MM, f.hand[:, 1] * _MM, color="tab:blue", lw=1.0,
                    label="free space" if i == 0 else None)  # fmt: skip
            ax.plot(c.hand[:, 0] * _MM, c.hand[:, 1] * _MM, color="tab:red", lw=1.0,
                    label="curl field 13 N s/m" if i == 0 else None)  # fmt: skip
            ax.plot(*(f.target * _MM), "o", mfc="none", mec="k", ms=9)
        ax.plot([0.0], [0.0], "k+", ms=8)
        ax.set_aspect("equal")
        ax.set_xlabel("hand x from start [mm]")
        ax.set_ylabel("hand y from start [mm]")
        ax.set_title(name, fontsize=10)
        ax.legend(loc="lower left", fontsize=7)
    return fig


def draw_deviation(numbers: dict, levels):
    """Maximum perpendicular deviation [mm] (mean over targets) against K*_CNS [Nm/rad] and co-activation."""
    fig, (ax, ax_c) = subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    rows = [numbers[f"K*={lv:g}"] for lv in levels]
    co = [r["coactivation"] for r in rows]
    for key, label, color in (("free_dev_mean_mm", "free space", "tab:blue"),
                              ("field_dev_mean_mm", "curl field", "tab:red"),
                              ("field_effect_mean_mm", "curl field minus free-space path", "tab:purple")):  # fmt: skip
        y = [r[key] for r in rows]
        ax.plot(levels, y, "o-", color=color, label=label)
        ax_c.plot(co, y, "o-", color=color, label=label)
    for name, marker in (("adaptive", "s"), ("matrix", "D")):
        if name in numbers:
            r = numbers[name]
            ax_c.plot([r["coactivation"]], [r["field_effect_mean_mm"]], marker, color="k", mfc="none",
                      label=f"{name}: field effect")  # fmt: skip
    ax.set_xlabel("stiffness reference K*_CNS of both joints [Nm/rad]")
    ax.set_ylabel("max perpendicular deviation, mean of 8 reaches [mm]")
    ax_c.set_xlabel("co-activation: mean activation of the six muscles at rest [-]")
    ax_c.set_ylabel("max perpendicular deviation, mean of 8 reaches [mm]")
    for a in (ax, ax_c):
        a.set_ylim(bottom=0.0)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return fig


def _ellipse(k, n=60):
    t = np.linspace(0.0, 2.0 * np.pi, n)
    return 0.5 * (k + k.T) @ np.stack([np.cos(t), np.sin(t)])


def draw_path_ellipses(paths: dict):
    """``paths``: condition -> list of (hand (m, 2) [m], K_x (m, 2, 2) [N/m]) along each reach; one panel each."""
    fig, axes = subplots(1, len(paths), figsize=(5.0 * len(paths), 5.0), constrained_layout=True, squeeze=False)
    largest = max(float(np.abs(np.linalg.eigvalsh(0.5 * (k + np.swapaxes(k, -1, -2)))).max())
                  for reaches in paths.values() for _, k in reaches)  # fmt: skip
    scale = 0.02 / largest  # the stiffest ellipse's semi-axis: 20 mm on the plot
    for ax, (name, reaches) in zip(axes[0], paths.items(), strict=True):
        for hand, ks in reaches:
            ax.plot(hand[:, 0] * _MM, hand[:, 1] * _MM, color="0.6", lw=0.8)
            for p, k in zip(hand, ks, strict=True):
                ex, ey = _ellipse(k) * scale
                ax.plot((p[0] + ex) * _MM, (p[1] + ey) * _MM, color="tab:green", lw=0.9)
        ax.set_aspect("equal")
        ax.set_xlabel("hand x from start [mm]")
        ax.set_ylabel("hand y from start [mm]")
        ax.set_title(f"{name}: K_x along the paths (20 mm = {largest:.0f} N/m)", fontsize=10)
    return fig


def animate_reach(elbow, hand, target, path, *, dt: float = 1e-3, title: str = "", every: int = 20,
                  fps: int = 25) -> Path:  # fmt: skip
    """A GIF of the arm (shoulder at the origin) over one reach: ``elbow``, ``hand`` (n, 2) [m] every ``dt`` [s],
    ``target`` (2,) [m]; every ``every``-th sample is a frame."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = subplots(figsize=(4.5, 4.5), constrained_layout=True)
    ax.set_xlim(-0.35, 0.45)
    ax.set_ylim(-0.05, 0.75)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    ax.plot(*target, "o", mfc="none", mec="k", ms=10)
    (links,) = ax.plot([], [], "o-", color="tab:blue", lw=3)
    (trace,) = ax.plot([], [], color="tab:red", lw=1)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    frames = list(range(0, hand.shape[0], every))

    def draw(i):
        links.set_data([0.0, elbow[i, 0], hand[i, 0]], [0.0, elbow[i, 1], hand[i, 1]])
        trace.set_data(hand[: i + 1, 0], hand[: i + 1, 1])
        label.set_text(f"t = {i * dt:.2f} s")
        return links, trace, label

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = Path(path)
    with tempfile.TemporaryDirectory(dir=path.parent) as folder:  # Pillow picks the format by the suffix
        tmp = Path(folder) / "reach.gif"
        anim.save(tmp, writer=PillowWriter(fps=fps))
        os.replace(tmp, path)
    return path
