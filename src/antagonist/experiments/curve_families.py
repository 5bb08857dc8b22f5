"""Joint stiffness against co-activation for each muscle curve family (docs/model.md, curve families).

:func:`curve_family_stiffness` computes it: K (9) at ω = 0 for a1 = a2 = c from 0 to 1 at
one angle, and at full co-activation over the working range, for every family of
:data:`~antagonist.model.curves.FAMILIES` on the same plant. K is affine in each
activation for every family (F = (a f_a f_v + f_p) F_max), so against co-activation it is
a straight line: its value at c = 0 (the passive stiffness) and its slope (the active
stiffness per unit of co-activation) are what the families change.
:func:`curve_families_figure` writes the figure (PNG) and its numbers (CSV) and returns
the measured numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from antagonist.engine.results import write_columns
from antagonist.model.curves import FAMILIES, optimal_fiber_length
from antagonist.model.joint import joint_stiffness
from antagonist.model.presets import preset
from antagonist.outputs import output_folder
from antagonist.viz.curve_figures import draw_curve_families
from antagonist.viz.figures import CONVENTIONS, plant_caption
from antagonist.viz.plotting import save_figure

__all__ = ["FIGURE_STEM", "CurveFamiliesResult", "curve_families_figure", "curve_family_stiffness"]

#: The file stem of the figure and its CSV.
FIGURE_STEM = "curve-families-stiffness"


@dataclass(frozen=True)
class CurveFamiliesResult:
    """What :func:`curve_families_figure` wrote and measured.

    ``numbers`` has one dict per family: ``l0_extensor``/``l0_flexor`` the optimal fibre
    lengths used [m] (None for the paper's curves), and at ω = 0 ``k_relaxed`` (K at
    c = 0) and ``k_full`` (c = 1) at the angle ``alpha`` [Nm/rad], ``k_per_coactivation``
    their difference (the slope of K against c), ``k_full_max`` the largest K at c = 1 over
    the working range and ``alpha_at_k_full_max`` where [rad].
    """

    files: list[Path]
    alpha: float
    params: str
    numbers: dict[str, dict]
    caption: str


def curve_family_stiffness(params: str = "calibrated", alpha: float = 0.0, n: int = 201) -> dict:
    """The figure's data: columns ``coactivation``, ``alpha`` (n points each) and, per family,
    ``k_<family>`` (K against co-activation at ``alpha`` [rad]) and ``k_full_<family>`` (K at
    a1 = a2 = 1 over the working range), all at ω = 0 [Nm/rad], for the preset ``params``."""
    base = preset(params)
    c = np.linspace(0.0, 1.0, n)
    angles = np.linspace(base.joint.alpha_min, base.joint.alpha_max, n)
    columns = {"coactivation": c, "alpha": angles}
    for family in FAMILIES:
        plant = base.replace({"curves": family})
        columns[f"k_{family}"] = joint_stiffness(plant, alpha, 0.0, c, c)
        columns[f"k_full_{family}"] = joint_stiffness(plant, angles, 0.0, 1.0, 1.0)
    return columns


def _numbers(params: str, columns: dict) -> dict[str, dict]:
    base, out = preset(params), {}
    for family in FAMILIES:
        k, full = columns[f"k_{family}"], columns[f"k_full_{family}"]
        i = int(np.argmax(full))
        out[family] = {
            "l0_extensor": optimal_fiber_length(family, base.extensor),
            "l0_flexor": optimal_fiber_length(family, base.flexor),
            "k_relaxed": float(k[0]),
            "k_full": float(k[-1]),
            "k_per_coactivation": float(k[-1] - k[0]),
            "k_full_max": float(full[i]),
            "alpha_at_k_full_max": float(columns["alpha"][i]),
        }
    return out


def curve_families_figure(out, params: str = "calibrated", alpha: float = 0.0) -> CurveFamiliesResult:
    """Write ``curve-families-stiffness.png`` and ``.csv`` into the folder ``out`` (created if
    missing) and return the measured numbers (:class:`CurveFamiliesResult`)."""
    columns = curve_family_stiffness(params, alpha)
    numbers = _numbers(params, columns)
    plant = preset(params)
    footer = (
        plant_caption(plant, params) + " L0 unset: √2 w_L0 over the width of each family's active curve at half "
        "force (docs/model.md). " + CONVENTIONS
    )
    fig = draw_curve_families(
        columns["coactivation"],
        {f: columns[f"k_{f}"] for f in FAMILIES},
        columns["alpha"],
        {f: columns[f"k_full_{f}"] for f in FAMILIES},
        alpha0=alpha,
        footer=footer,
    )
    with output_folder(out) as folder:
        files = [*save_figure(fig, folder / FIGURE_STEM, formats=("png",))]
        files.append(write_columns(folder / f"{FIGURE_STEM}.csv", columns))
    spread = [numbers[f]["k_full"] for f in FAMILIES]
    caption = (
        f"Joint stiffness K (9) against co-activation a1 = a2 at α = {alpha:g} rad for each muscle curve family: "
        f"at full co-activation K ranges from {min(spread):.1f} to {max(spread):.1f} Nm/rad across the families "
        f"(paper's curves: {numbers['paper']['k_full']:.1f})."
    )
    return CurveFamiliesResult(files, alpha, params, numbers, caption)
