"""Figures of sweeps: the generic one, and the built-in analyses (``figure = "..."`` in a sweep file).

Each takes the sweep's Dataset and spec and draws; none computes physics. Each built-in
figure declares the axes and metrics it reads, and
:func:`antagonist.experiments.sweep.spec.sweep_from_dict` checks a sweep file against them,
so a mismatch is an error when the file is read, not after the run.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from antagonist._version import __version__
from antagonist.viz.canvas import subplots
from antagonist.viz.delay_figures import delay_stability_map
from antagonist.viz.plotting import ALPHA_LABEL, K_LABEL, add_caption

__all__ = ["SWEEP_FIGURES", "SweepFigure", "plot_sweep"]


class SweepFigure(NamedTuple):
    """A built-in sweep figure and what it needs: a grid over exactly ``axes``, and ``metrics``."""

    draw: Callable
    axes: tuple[str, ...]
    metrics: tuple[str, ...]


def plot_sweep(ds, spec):
    """The generic figure: each metric against the first axis, one line per value of the second;
    a colour map over the first two axes when the second has more than 8 values."""
    metrics = [m.name for m in spec.metrics]
    x_axis = spec.axes[0]
    heat = spec.mode == "grid" and len(spec.axes) == 2 and len(spec.axes[1].values) > 8
    fig, axes = subplots(
        len(metrics), 1, figsize=(7, (3.2 if heat else 2.6) * len(metrics)), squeeze=False, constrained_layout=True
    )
    for ax, name in zip(axes[:, 0], metrics, strict=True):
        da = ds[name]
        unit = da.attrs.get("units", "")
        label = f"{name}" + (f" [{unit}]" if unit else " [-]")
        if heat:
            y_axis = spec.axes[1]
            mesh = ax.pcolormesh(
                ds[x_axis.name].values,
                ds[y_axis.name].values,
                da.transpose(y_axis.name, x_axis.name).values,
                shading="nearest",
                cmap="viridis",
            )
            fig.colorbar(mesh, ax=ax, label=label)
            ax.set_ylabel(f"{y_axis.name}" + (f" [{y_axis.unit}]" if y_axis.unit else ""))
        elif spec.mode == "zip" or len(spec.axes) == 1:
            xs = ds[x_axis.name].values
            order = np.argsort(xs) if not isinstance(xs[0], str) else np.arange(xs.size)
            ax.plot(xs[order], da.values.reshape(-1)[order], "o-", ms=3)
            ax.set_ylabel(label)
        else:
            other = [d for d in da.dims if d != x_axis.name]
            flat = da.transpose(x_axis.name, *other).values.reshape(len(x_axis.values), -1)
            combos = list(itertools.product(*(ds[d].values for d in other)))
            for j in range(flat.shape[1]):
                ax.plot(
                    ds[x_axis.name].values,
                    flat[:, j],
                    "o-",
                    ms=3,
                    label=", ".join(f"{d} = {v}" for d, v in zip(other, combos[j], strict=True)),
                )
            if flat.shape[1] <= 8:
                ax.legend(fontsize=7)
            ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(f"{x_axis.name}" + (f" [{x_axis.unit}]" if x_axis.unit else ""))
    axes[0, 0].set_title(spec.description or spec.name, fontsize=9)
    add_caption(
        fig,
        f"Sweep '{spec.name}' on the base scenario '{spec.base_source}' (antagonist {__version__}); "
        "NaN (blank) where a point failed: see the dataset's 'error' variable.",
    )
    return fig


def _caption(fig, ds, note: str = ""):
    add_caption(
        fig,
        (note + " " if note else "") + f"Sweep '{ds.attrs.get('sweep')}' on the base scenario "
        f"'{ds.attrs.get('base')}' (antagonist {ds.attrs.get('antagonist_version')}); the data are in the "
        "sweep's NetCDF and CSV files.",
    )


def adaptive_frequency(ds, spec):
    """K* (peak and mean under the load) and the position error against load frequency, per amplitude."""
    fig, axes = subplots(3, 1, sharex=True, figsize=(7.5, 8.0), constrained_layout=True)
    freq = ds["frequency"].values
    for amp in ds["amplitude"].values:
        sel = ds.sel(amplitude=amp)
        axes[0].semilogx(freq, sel["peak_k_star"], "o-", ms=3, label=f"{amp:g} Nm")
        axes[1].semilogx(freq, sel["mean_k_star"], "o-", ms=3, label=f"{amp:g} Nm")
        axes[2].semilogx(freq, sel["rms_error_under_load"], "o-", ms=3, label=f"{amp:g} Nm")
    k_cns = spec.base.get("controller", {}).get("stiffness")
    constant = isinstance(k_cns, int | float) and not isinstance(k_cns, bool)
    if constant:
        for ax in axes[:2]:
            ax.axhline(k_cns, color="0.5", ls=":", lw=0.8)
    axes[0].set_ylabel("peak K* under the load\n" + K_LABEL)
    axes[1].set_ylabel("mean K* under the load\n" + K_LABEL)
    axes[2].set_ylabel("RMS error under the load\n[rad]")
    axes[2].set_xlabel("load frequency [rad/s]")
    for f, label in ((4.0, "Fig. 8: 4 rad/s"), (40.0, "Fig. 8: 40 rad/s")):
        for ax in axes:
            ax.axvline(f, color="tab:red", lw=0.7, ls="--")
        axes[0].text(f, 1.01, label, transform=axes[0].get_xaxis_transform(), fontsize=7, ha="center")
    axes[0].legend(title="load amplitude", fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(
        "Adaptive stiffness against the frequency of a sinusoidal load"
        + (f" (K*_CNS = {k_cns:g} Nm/rad, dotted)" if constant else ""),
        fontsize=10,
    )
    _caption(fig, ds)
    return fig


def damping(ds, spec):
    """Damping ratio (linearisation and simulation) and settling time against co-activation a1."""
    fig, axes = subplots(3, 1, sharex=True, figsize=(7.0, 8.0), constrained_layout=True)
    a1 = ds["a1"].values
    for i, params in enumerate(ds["params"].values):
        sel = ds.sel(params=params)
        c = f"C{i}"
        axes[0].plot(a1, sel["damping_ratio_linear"], "-", color=c, label=f"{params}: linearisation")
        axes[0].plot(a1, sel["damping_ratio_simulated"], "o", color=c, ms=4, label=f"{params}: simulation")
        axes[1].plot(a1, sel["natural_frequency_linear"], "-o", color=c, ms=3, label=params)
        axes[2].plot(a1, sel["settling_time"], "-o", color=c, ms=3, label=f"{params}: from the start")
        axes[2].plot(a1, sel["settling_after_impulse"], "--s", color=c, ms=3, label=f"{params}: after the impulse")
    axes[0].set_ylabel("damping ratio ζ [-]")
    axes[1].set_ylabel("natural frequency [rad/s]")
    axes[2].set_ylabel("settling time to ±0.02 rad [s]")
    axes[2].set_xlabel("extensor activation a1 [-] (a2 from eq. 11 at α* = −0.4 rad)")
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("Fig. 3 generalised: damping and settling against co-activation", fontsize=10)
    _caption(fig, ds, "Missing settling points did not settle (±0.02 rad held for 0.2 s) within their window.")
    return fig


def stiffness_range(ds, spec):
    """The band of reachable stiffness over the joint angle, per load."""
    fig, ax = subplots(figsize=(7.0, 4.5), constrained_layout=True)
    alpha = ds["alpha_star"].values
    for i, force in enumerate(ds["load_force"].values):
        sel = ds.sel(load_force=force)
        lo, hi = sel["k_min_reachable"].values, sel["k_max_reachable"].values
        ax.fill_between(alpha, lo, hi, color=f"C{i}", alpha=0.25, lw=0)
        ax.plot(alpha, hi, color=f"C{i}", lw=1.2, label=f"F_L = {force:g} N: max")
        ax.plot(alpha, lo, color=f"C{i}", lw=0.8, ls="--", label=f"F_L = {force:g} N: min")
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel(K_LABEL)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    ax.set_title("Stiffness reachable while holding the angle (3 kg tip mass)", fontsize=9)
    _caption(fig, ds, "Where a band ends, no activations in [0, 1] balance gravity and the load at that angle.")
    return fig


def arm_coactivation(ds, spec):
    """The arm reach's maximum deviation and final hand error against K*_CNS, per curl field."""
    fig, axes = subplots(2, 1, sharex=True, figsize=(7.0, 6.0), constrained_layout=True)
    k = ds["stiffness"].values
    for i, b in enumerate(ds["field"].values):
        sel = ds.sel(field=b)
        label = "free space (b = 0)" if b == 0 else f"curl field b = {b:g} N s/m"
        axes[0].plot(k, sel["max_deviation"].values * 1e3, "o-", color=f"C{i}", ms=4, label=label)
        axes[1].plot(k, sel["final_hand_error"].values * 1e3, "o-", color=f"C{i}", ms=4, label=label)
    axes[0].set_ylabel("max deviation from the\nstraight path [mm]")
    axes[1].set_ylabel("final hand error [mm]")
    axes[1].set_xlabel("K*_CNS of both joints [Nm/rad]")
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("Two-joint arm, 10 cm reach: co-activation against the curl field", fontsize=10)
    _caption(fig, ds, "B = [[0, b], [-b, 0]] acts on the hand (F = B v).")
    return fig


SWEEP_FIGURES = {
    "adaptive-frequency": SweepFigure(
        adaptive_frequency, ("frequency", "amplitude"), ("peak_k_star", "mean_k_star", "rms_error_under_load")
    ),
    "damping": SweepFigure(
        damping,
        ("a1", "params"),
        (
            "damping_ratio_linear",
            "damping_ratio_simulated",
            "natural_frequency_linear",
            "settling_time",
            "settling_after_impulse",
        ),
    ),
    "stiffness-range": SweepFigure(
        stiffness_range, ("alpha_star", "load_force"), ("k_min_reachable", "k_max_reachable")
    ),
    "arm-coactivation": SweepFigure(arm_coactivation, ("stiffness", "field"), ("max_deviation", "final_hand_error")),
    "delay-stability": SweepFigure(
        delay_stability_map, ("stiffness", "delay", "k_comp"), ("delay_spectral_radius", "pulse_response_ratio")
    ),
}
