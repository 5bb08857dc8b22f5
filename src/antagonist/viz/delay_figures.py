"""Figures of the reflex-loop delays: the stability map (a sweep figure) and Fig. 8 with a delay.

Both take computed data and draw; neither computes physics.
"""

from __future__ import annotations

import numpy as np

from antagonist.viz.canvas import subplots
from antagonist.viz.plotting import TIME_LABEL, add_caption

__all__ = ["delay_stability_map", "plot_delayed_runs"]


def delay_stability_map(ds, spec):
    """Where the linearised delayed loop is unstable (shaded, ρ = 1 drawn), and where the simulated response grows.

    Needs a grid over ``stiffness`` (K*_CNS), ``delay`` (each path's delay [s]) and
    ``k_comp`` (``k_comp_activations``), with the metrics ``delay_spectral_radius`` and
    ``pulse_response_ratio``.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    choices = [str(v) for v in ds["k_comp"].values]
    fig, axes = subplots(
        1, len(choices), sharey=True, figsize=(4.2 * len(choices) + 2.6, 4.8), constrained_layout=True, squeeze=False
    )
    k = ds["stiffness"].values
    delay_ms = ds["delay"].values * 1e3
    shade = ListedColormap(["#e8f1fa", "#f9dcdc"])
    for ax, choice in zip(axes[0], choices, strict=True):
        sel = ds.sel(k_comp=choice)
        rho = sel["delay_spectral_radius"].transpose("delay", "stiffness").values
        ratio = sel["pulse_response_ratio"].transpose("delay", "stiffness").values
        unstable = np.where(np.isfinite(rho), (rho >= 1.0).astype(float), np.nan)
        ax.pcolormesh(k, delay_ms, unstable, shading="nearest", cmap=shade, vmin=0.0, vmax=1.0)
        if min(rho.shape) >= 2 and np.nanmin(rho) < 1.0 < np.nanmax(rho):  # a contour needs a 2 x 2 grid
            ax.contour(k, delay_ms, rho, levels=[1.0], colors="tab:red", linewidths=1.2)
        kk, dd = np.meshgrid(k, delay_ms)
        grows = ratio > 0.5
        decays = ratio <= 0.5
        ax.plot(kk[decays], dd[decays], "o", ms=2.5, color="tab:blue", alpha=0.6, ls="none")
        ax.plot(kk[grows], dd[grows], "x", ms=5, color="black", mew=1.2, ls="none")
        ax.set_title(f"K_comp from the activations: '{choice}'", fontsize=9)
        ax.set_xlabel("K*_CNS [Nm/rad]")
        ax.set_xlim(k.min() - 0.5, k.max() + 0.5)
        ax.grid(alpha=0.25)
    axes[0, 0].set_ylabel("delay on every path [ms]\n(afferent + efferent: twice as long)")
    handles = [
        Rectangle((0, 0), 1, 1, color="#f9dcdc", label="linear prediction: unstable (ρ ≥ 1)"),
        Line2D([], [], color="tab:red", lw=1.2, label="ρ = 1"),
        Line2D([], [], marker="x", color="black", ls="none", label="simulated: does not decay"),
        Line2D([], [], marker="o", ms=3, color="tab:blue", ls="none", label="simulated: decays"),
    ]
    fig.legend(handles=handles, fontsize=7, loc="outside right upper")
    fig.suptitle("Delay stability map: linear prediction and simulated pulse response", fontsize=10)
    add_caption(
        fig,
        "Closed loop at rest at its equilibrium, loads off; every afferent path and the efferent path "
        "delayed by the same d. Shading: the spectral radius ρ of the linearised sampled loop. Markers: "
        "a 0.01 Nm, 20 ms pulse; 'does not decay' = the peak |α − α_eq| over the last second of 10 s "
        f"exceeds half its peak over 4-5 s. Sweep '{ds.attrs.get('sweep')}' on '{ds.attrs.get('base')}' "
        f"(antagonist {ds.attrs.get('antagonist_version')}).",
    )
    return fig


def plot_delayed_runs(runs: dict, title: str, note: str = ""):
    """α(t) of closed-loop runs, one panel each with its reference: ``runs`` maps a label to a result."""
    fig, axes = subplots(
        len(runs), 1, sharex=True, sharey=True, figsize=(8.0, 1.7 * len(runs) + 1.2), constrained_layout=True
    )
    axes = np.atleast_1d(axes)
    for i, (ax, (label, res)) in enumerate(zip(axes, runs.items(), strict=True)):
        ax.plot(res.time, res.reference, color="0.5", lw=0.8, ls="--", label="reference α*")
        ax.plot(res.time, res.alpha, color=f"C{i}", lw=0.8, label="α")
        ax.set_title(label, fontsize=8, loc="left")
        ax.set_ylabel("α [rad]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel(TIME_LABEL)
    fig.suptitle(title, fontsize=10)
    if note:
        add_caption(fig, note)
    return fig
