"""Fig. 3c with activation dynamics and with compliant tendons beside the rigid original (beyond the paper).

:func:`fig3c_comparison` runs ``fig3-high`` (the paper's muscle: rigid tendons, a = u) and
any of its variants beyond the paper, each a bundled scenario with the same excitations
and loads: ``fig3-high-activation`` (first-order activation dynamics from relaxed muscles,
a(0) = 0: :mod:`antagonist.model.activation_dynamics`) and ``fig3-high-tendon`` (De Groote
2016 tendons in series: :mod:`antagonist.model.tendon`). It draws α and the joint stiffness
of each over time, writes the figure (PNG) and its data (CSV) into a folder and returns
the numbers the comparison rests on. :func:`fig3c_tendon_comparison` is the rigid/tendon
pair alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from antagonist.engine.results import write_columns
from antagonist.engine.simulate import simulate
from antagonist.scenario.bundled import bundled_scenario
from antagonist.scenario.toml import load_scenario
from antagonist.viz.plotting import pyplot, save_figure

__all__ = ["VARIANTS", "fig3c_comparison", "fig3c_tendon_comparison"]

#: The stem of the files :func:`fig3c_tendon_comparison` writes.
STEM = "fig3c-tendon"

#: The runs a comparison can hold: name -> (bundled scenario, legend label, stiffness label).
VARIANTS = {
    "rigid": ("fig3-high", "the paper's muscle (rigid tendons, a = u)", "K of eq. (9)"),
    "activation": ("fig3-high-activation", "activation dynamics from a(0) = 0 (15/50 ms)", "K of eq. (9) at a"),
    "tendon": ("fig3-high-tendon", "compliant tendons (De Groote 2016)", "r² Σ k_m k_t / (k_m + k_t)"),
}
_STYLES = ("-", "--", ":")


def _settle_time(t, alpha, final, band=0.01):
    """The first time after which α stays within ``band`` of ``final`` [s]."""
    outside = np.flatnonzero(np.abs(alpha - final) > band)
    return float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < t.size else float(t[0])


def fig3c_comparison(folder, params="calibrated", variants=("rigid", "activation", "tendon"), stem="fig3c-beyond"):
    """Run Fig. 3c as the paper has it and its ``variants``; write ``<stem>.png``/``.csv`` into ``folder``.

    ``variants``: names of :data:`VARIANTS`, the first ``"rigid"`` (the others are compared
    with it). Returns a dict: ``files`` (the paths written) and the numbers, each a dict by
    variant: ``final_alpha`` [rad], ``settle_time`` (when α stays within 0.01 rad of its final
    value [s]), ``final_stiffness`` [Nm/rad], ``max_difference`` (the largest |Δα| from the
    rigid run [rad]); with ``"tendon"``, ``max_tendon_stretch`` (either muscle's largest [m]).
    """
    if not variants or variants[0] != "rigid" or not set(variants) <= set(VARIANTS):
        raise ValueError(f"variants must start with 'rigid' and name some of {', '.join(VARIANTS)}, got {variants!r}")
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    scenarios = {v: load_scenario(bundled_scenario(VARIANTS[v][0]), params=params) for v in variants}
    runs = {v: simulate(sc) for v, sc in scenarios.items()}
    rigid = runs["rigid"]
    t = rigid.time
    for v, res in runs.items():
        if not np.allclose(res.time, t, rtol=0.0, atol=1e-12):
            raise RuntimeError(f"the runs 'rigid' and {v!r} of Fig. 3c were recorded at different times")
    numbers = {
        "final_alpha": {v: float(r.alpha[-1]) for v, r in runs.items()},
        "settle_time": {v: _settle_time(t, r.alpha, r.alpha[-1]) for v, r in runs.items()},
        "final_stiffness": {v: float(r["stiffness"][-1]) for v, r in runs.items()},
        "max_difference": {v: float(np.max(np.abs(r.alpha - rigid.alpha))) for v, r in runs.items()},
    }
    columns = {"time": t}
    for v, res in runs.items():
        columns[f"alpha_{v}"] = res.alpha
    for v, res in runs.items():
        columns[f"stiffness_{v}"] = res["stiffness"]
    if "tendon" in runs:
        plant, res = scenarios["tendon"].plant, runs["tendon"]
        r = plant.joint.radius
        columns["tendon_stretch_extensor"] = plant.extensor.l_off + r * res.alpha - res["fibre1"]
        columns["tendon_stretch_flexor"] = plant.flexor.l_off - r * res.alpha - res["fibre2"]
        numbers["max_tendon_stretch"] = float(
            max(np.max(columns["tendon_stretch_extensor"]), np.max(columns["tendon_stretch_flexor"]))
        )
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.0, 5.5), sharex=True)
    for style, (v, res) in zip(_STYLES, runs.items(), strict=False):
        ax1.plot(t, res.alpha, style, label=VARIANTS[v][1])
        ax2.plot(t, res["stiffness"], style, label=f"{v}: {VARIANTS[v][2]}")
    ax1.set_ylabel("joint angle α [rad]")
    ax1.legend(loc="upper right", fontsize="small")
    ax1.set_title("Fig. 3c, high co-activation: " + ", ".join(v for v in runs) + f" ({params} plant)")
    ax2.set_xlabel("time t [s]")
    ax2.set_ylabel("joint stiffness K [Nm/rad]")
    ax2.legend(loc="lower right", fontsize="small")
    fig.tight_layout()
    files = save_figure(fig, out / f"{stem}.png")
    files.append(write_columns(out / f"{stem}.csv", columns))
    return {"files": files, **numbers}


def fig3c_tendon_comparison(folder, params: str = "calibrated") -> dict:
    """Fig. 3c rigid and with compliant tendons (:func:`fig3c_comparison`), into ``fig3c-tendon.png``/``.csv``.

    The numbers are those of :func:`fig3c_comparison` with ``max_difference`` the tendon
    run's (a number, not a dict).
    """
    numbers = fig3c_comparison(folder, params, ("rigid", "tendon"), STEM)
    numbers["max_difference"] = numbers["max_difference"]["tendon"]
    return numbers
