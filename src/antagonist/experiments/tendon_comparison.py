"""Fig. 3c with compliant tendons beside the rigid original (beyond the paper).

:func:`fig3c_tendon_comparison` runs ``fig3-high`` (rigid tendons, the paper's model) and
``fig3-high-tendon`` (the same activations and loads, with De Groote 2016 tendons in
series: :mod:`antagonist.model.tendon`), draws α and the joint stiffness of both over
time, writes the figure (PNG) and its data (CSV) into a folder and returns the numbers
the comparison rests on.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from antagonist.engine.simulate import simulate
from antagonist.outputs import atomic_open
from antagonist.scenario.bundled import bundled_scenario
from antagonist.scenario.toml import load_scenario
from antagonist.viz.plotting import pyplot, save_figure

__all__ = ["fig3c_tendon_comparison"]

#: The stem of the files :func:`fig3c_tendon_comparison` writes.
STEM = "fig3c-tendon"


def _write_columns(path: Path, columns: dict[str, np.ndarray]) -> Path:
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with atomic_open(path) as fh:
        fh.write(",".join(names) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.12g")
    return path


def _settle_time(t, alpha, final, band=0.01):
    """The first time after which α stays within ``band`` rad of ``final`` [s]."""
    outside = np.nonzero(np.abs(alpha - final) > band)[0]
    return float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < t.size else float(t[0])


def fig3c_tendon_comparison(folder, params: str = "calibrated") -> dict:
    """Run Fig. 3c rigid and with compliant tendons; write ``fig3c-tendon.png``/``.csv`` into ``folder``.

    Returns a dict: ``files`` (the paths written) and the numbers, each for ``rigid`` and
    ``tendon``: the final α [rad], the time α settles within 0.01 rad of it [s], the final
    joint stiffness [Nm/rad]; and ``max_difference`` (the largest |Δα| over the run [rad])
    and ``max_tendon_stretch`` (the largest tendon stretch of either muscle [m]).
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    rigid = simulate(load_scenario(bundled_scenario("fig3-high"), params=params))
    tendon_scenario = load_scenario(bundled_scenario("fig3-high-tendon"), params=params)
    tendon = simulate(tendon_scenario)
    t = rigid.time
    if not np.allclose(tendon.time, t, rtol=0.0, atol=1e-12):
        raise RuntimeError("the rigid and tendon runs of Fig. 3c were recorded at different times")
    plant = tendon_scenario.plant
    r = plant.joint.radius
    stretch1 = plant.extensor.l_off + r * tendon.alpha - tendon["fibre1"]
    stretch2 = plant.flexor.l_off - r * tendon.alpha - tendon["fibre2"]
    numbers = {
        "final_alpha": {"rigid": float(rigid.alpha[-1]), "tendon": float(tendon.alpha[-1])},
        "settle_time": {
            "rigid": _settle_time(t, rigid.alpha, rigid.alpha[-1]),
            "tendon": _settle_time(t, tendon.alpha, tendon.alpha[-1]),
        },
        "final_stiffness": {"rigid": float(rigid["stiffness"][-1]), "tendon": float(tendon["stiffness"][-1])},
        "max_difference": float(np.max(np.abs(tendon.alpha - rigid.alpha))),
        "max_tendon_stretch": float(max(np.max(stretch1), np.max(stretch2))),
    }
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.0, 5.5), sharex=True)
    ax1.plot(t, rigid.alpha, label="rigid tendons (the paper)")
    ax1.plot(t, tendon.alpha, "--", label="compliant tendons (De Groote 2016)")
    ax1.set_ylabel("joint angle α [rad]")
    ax1.legend(loc="upper right")
    ax1.set_title("Fig. 3c, high co-activation: rigid and compliant tendons")
    ax2.plot(t, rigid["stiffness"], label="rigid: K of eq. (9)")
    ax2.plot(t, tendon["stiffness"], "--", label="compliant: r² Σ k_m k_t / (k_m + k_t)")
    ax2.set_xlabel("time t [s]")
    ax2.set_ylabel("joint stiffness K [Nm/rad]")
    ax2.legend(loc="upper right")
    fig.tight_layout()
    files = save_figure(fig, out / f"{STEM}.png")
    columns = {
        "time": t,
        "alpha_rigid": rigid.alpha,
        "alpha_tendon": tendon.alpha,
        "stiffness_rigid": rigid["stiffness"],
        "stiffness_tendon": tendon["stiffness"],
        "tendon_stretch_extensor": stretch1,
        "tendon_stretch_flexor": stretch2,
    }
    files.append(_write_columns(out / f"{STEM}.csv", columns))
    return {"files": files, **numbers}
