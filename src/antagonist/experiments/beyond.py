"""The report's section beyond the paper: what the idealised muscle and instant reflexes leave out.

Each entry of :data:`SECTIONS` is one step of ``antagonist reproduce``
(:mod:`~antagonist.experiments.reproduction_steps`): it runs one experiment of
:mod:`~antagonist.experiments.curve_families`, :mod:`~antagonist.experiments.tendon_comparison`
or :mod:`~antagonist.experiments.delays`, writes its figure and data into the figures
folder and returns a :class:`Section` for the report: a title, a paragraph with the
measured numbers, figures and tables. Nothing here is compared with the paper (it has no
such numbers); the report keeps it apart from the paper's verdicts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["SECTIONS", "Section", "beyond_section"]

#: The plant every section uses.
PLANT = "calibrated"


@dataclass
class Section:
    """One subsection: ``figures`` are (PNG path relative to the output folder, caption);
    ``tables`` are (header, rows); ``files`` every file written, relative to that folder."""

    title: str
    text: str
    figures: list[tuple[Path, str]] = field(default_factory=list)
    tables: list[tuple[list[str], list[list[str]]]] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def _num(x, digits: int = 3) -> str:
    """A number for a table cell: ``digits`` significant digits; "none" for NaN."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "none"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.{digits}g}"


def _ms(x) -> str:
    return "none up to the scan" if isinstance(x, float) and math.isnan(x) else f"{x:g} ms"


def _rel(paths, base: Path) -> list[Path]:
    return [Path(p).relative_to(base) for p in paths]


def _curve_families(base: Path, folder: Path) -> Section:
    from antagonist.experiments.curve_families import FAMILIES, FIGURE_STEM, curve_families_figure

    result = curve_families_figure(folder, PLANT, 0.0)
    rows = []
    for family in FAMILIES:
        n = result.numbers[family]
        lengths = "—" if n["l0_extensor"] is None else f"{n['l0_extensor']:.4g} / {n['l0_flexor']:.4g}"
        rows.append(
            [
                family,
                lengths,
                _num(n["k_relaxed"]),
                _num(n["k_full"]),
                _num(n["k_full_max"]),
                _num(n["alpha_at_k_full_max"]),
            ]
        )
    header = ["family", "L0 extensor / flexor [m]", "K at c = 0", "K at c = 1", "largest K at c = 1", "at α [rad]"]
    text = (
        "The same joint with each muscle curve family (`[params] curves`, docs/model.md): joint stiffness (9) at "
        "α = 0, ω = 0 against co-activation a1 = a2 = c, in Nm/rad. Every family's curves and slopes are checked "
        "against OpenSim 4.6 and `sympy.physics.biomechanics` by the test suite (tests/test_curve_families.py)."
    )
    figure = (Path(folder.name, f"{FIGURE_STEM}.png"), result.caption)
    return Section("Muscle curve families", text, [figure], [(header, rows)], _rel(result.files, base))


def _fig3c(base: Path, folder: Path) -> Section:
    from antagonist.experiments.tendon_comparison import VARIANTS, fig3c_comparison

    found = fig3c_comparison(folder, PLANT)
    rows = [
        [
            VARIANTS[v][1],
            _num(found["final_alpha"][v], 4),
            _num(found["settle_time"][v]),
            _num(found["final_stiffness"][v]),
            _num(found["max_difference"][v]),
        ]
        for v in found["final_alpha"]
    ]
    header = [
        "muscle",
        "final α [rad]",
        "within 0.01 rad from [s]",
        "final K [Nm/rad]",
        "largest |Δα| from rigid [rad]",
    ]
    text = (
        "Fig. 3c (high co-activation, constant activations) with the muscle the paper idealises away: activation "
        "dynamics (`fig3-high-activation`: first order, 15/50 ms, the muscles relaxed at t = 0) and compliant "
        f"tendons (`fig3-high-tendon`: De Groote 2016, slack length 0.1 m; the largest tendon stretch is "
        f"{found['max_tendon_stretch'] * 1e3:.3g} mm). Same excitations and loads; the {PLANT} plant."
    )
    caption = "Fig. 3c as the paper has it, with activation dynamics and with compliant tendons: α(t) and K(t)."
    figure = (Path(folder.name, "fig3c-beyond.png"), caption)
    return Section(
        "Fig. 3c with activation dynamics and compliant tendons",
        text,
        [figure],
        [(header, rows)],
        _rel(found["files"], base),
    )


def _delay_agreement(base: Path, folder: Path) -> Section:
    from antagonist.experiments.delays import delay_agreement

    found = delay_agreement(folder)
    earlier = sum(r["large_pulse_onset_ms"] < r["predicted_critical_ms"] for r in found["points"])
    header = [
        "operating point",
        "sample [ms]",
        "predicted critical",
        "mode [Hz]",
        "simulated onset (0.01 Nm)",
        "onset with 1 Nm",
        "predicted − simulated [samples]",
    ]
    rows = [
        [
            r["point"],
            _num(r["sample_period_ms"]),
            _ms(r["predicted_critical_ms"]),
            _num(r["mode_frequency_hz"]),
            _ms(r["simulated_onset_ms"]),
            _ms(r["large_pulse_onset_ms"]),
            str(r["difference_samples"]),
        ]
        for r in found["points"]
    ]
    text = (
        "The closed loop at rest (α*, loads off) with the same delay d on every afferent path and on the efferent "
        "one (a measurement reaches the muscles 2d later). Predicted: the smallest d at which the linearised "
        "sampled loop (delays as extra states) has spectral radius ≥ 1 (`antagonist stability`). Simulated: the "
        "smallest d at which a 0.01 Nm, 20 ms pulse stops decaying (peak |α − α*| over the last second of 10 s "
        "above half the peak over 4-5 s). The two differ by at most "
        f"{found['max_difference_samples']} controller samples over these points. A 1 Nm pulse (through the "
        f"switches of (15) and the saturations) throws the loop onto a limit cycle at a shorter delay than the "
        f"linear analysis calls unstable at {earlier} of {len(found['points'])} points. Gains `paper`, K_comp from "
        "the command's activations."
    )
    return Section(
        "Reflex delays: predicted against simulated onset of instability",
        text,
        [],
        [(header, rows)],
        _rel(found["files"], base),
    )


def _delay_tolerance(base: Path, folder: Path) -> Section:
    from antagonist.experiments.delays import delay_tolerance

    found = delay_tolerance(folder)
    linear: dict[tuple, dict] = {}
    onsets: dict[tuple, dict] = {}
    for r in found["rows"]:
        key = (r["controller"], r["activation_dynamics"], r["k_comp_activations"])
        linear.setdefault(key, {})[r["paths"]] = r["critical_ms"]
        if r["paths"] == "every path" and r["k_comp_activations"] == "command":
            onsets.setdefault(key, {})[r["gains"]] = (r["simulated_onset_ms"], r["large_pulse_onset_ms"])
    header = [
        "controller",
        "activation dynamics",
        "K_comp uses",
        "every path",
        "afferent only",
        "efferent only",
        "simulated (paper / sample-sum), 0.01 Nm",
        "1 Nm",
    ]
    rows = []
    for key, paths in linear.items():
        sim = onsets.get(key)
        small = " / ".join(_ms(sim[g][0]) for g in ("paper", "sample-sum")) if sim else ""
        large = " / ".join(_ms(sim[g][1]) for g in ("paper", "sample-sum")) if sim else ""
        rows.append(
            [
                key[0],
                _num(key[1]),
                key[2],
                _ms(paths["every path"]),
                _ms(paths["afferent"]),
                _ms(paths["efferent"]),
                small,
                large,
            ]
        )
    text = (
        "The critical delay (the smallest unstable d, predicted by the linearised loop at rest, α* = −0.3 rad, "
        "scanned to 50 ms) of the paper's Fig. 7 (1 kHz) and Fig. 8 (2 kHz) controllers, per delayed path and "
        "per choice of the activations the stiffness estimate K_comp uses under delay (`k_comp_activations`: "
        "the last command, the muscles' now, or the muscles' as delayed by the afferent path), with and "
        "without activation dynamics; the last two columns simulate the pulse test along every path. At rest "
        "the gain sets `paper` and `sample-sum` linearise alike (the adaptation (17) is gated off); a pulse "
        "tells them apart."
    )
    return Section(
        "Reflex delays the paper's controllers tolerate", text, [], [(header, rows)], _rel(found["files"], base)
    )


def _fig8_delay(base: Path, folder: Path) -> Section:
    from antagonist.experiments.delays import fig8_delay

    found = fig8_delay(folder)
    text = (
        f"Fig. 8 with a {found['reflex_delay_ms']:g} ms reflex delay (half afferent, half efferent; scenario "
        f"`fig8-delay`). At the paper's K*_CNS = 3 Nm/rad the loop linearised at rest is "
        f"{'stable' if found['stable_k3'] else 'unstable'} (spectral radius {found['spectral_radius_k3']:.5f}, "
        f"dominant mode {found['mode_frequency_k3_hz']:.2f} Hz); it is stable from K*_CNS = "
        f"{_num(found['k_star_needed_linear'])} Nm/rad, and the simulated Fig. 8 settles after its last pulse "
        f"(peak-to-peak α over 19-20 s below 0.01 rad) from {_num(found['k_star_needed_simulated'])} Nm/rad "
        f"(without delay: {found['tail_ptp_no_delay_rad']:.2g} rad at 3 Nm/rad)."
    )
    caption = (
        f"Fig. 8 without and with a {found['reflex_delay_ms']:g} ms reflex delay, at K*_CNS = 3 Nm/rad and as needed."
    )
    figure = (Path(folder.name, "fig8-delay.png"), caption)
    return Section("Fig. 8 with a reflex delay", text, [figure], [], _rel(found["files"], base))


def _delay_map(base: Path, folder: Path) -> Section:
    from antagonist.experiments.delays import delay_stability_map

    found = delay_stability_map(folder, workers=1)
    header = ["K_comp uses", "K*_CNS [Nm/rad]", "predicted critical", "simulated onset"]
    rows = [
        [r["k_comp_activations"], _num(r["k_star_cns"]), _ms(r["predicted_critical_ms"]), _ms(r["simulated_onset_ms"])]
        for r in found["rows"]
    ]
    text = (
        "The sweep `delay-stability` (`antagonist sweep delay-stability`): the loop of Fig. 8 at rest over K*_CNS × "
        "the delay on every path (0-40 ms), linear prediction against the simulated pulse test at each point; "
        f"the two verdicts agree at {found['agreeing_points']} of {found['points']} points."
    )
    caption = (
        "Delay stability map: where the linearised loop is unstable, and where the simulated pulse response grows."
    )
    figure = (Path(folder.name, "delay-stability.png"), caption)
    return Section("Delay stability map", text, [figure], [(header, rows)], _rel(found["files"], base))


def _arm(base: Path, folder: Path) -> Section:
    import numpy as np

    from antagonist.analysis.arm_coactivation import reachable_ellipses
    from antagonist.experiments.arm_reaching import CENTRE, write_arm_reaching
    from antagonist.model.arm.parameters import li_todorov_arm
    from antagonist.viz.arm_figures import draw_reachable_ellipses
    from antagonist.viz.plotting import save_figure

    found = write_arm_reaching(folder)
    arm = li_todorov_arm()
    with_pair = reachable_ellipses(arm, CENTRE)
    without = reachable_ellipses(arm, CENTRE, biarticular=False)
    files = [*found.pop("files"), *save_figure(draw_reachable_ellipses(with_pair, without), folder / "arm-reachable")]
    rows = []
    for name, n in found.items():
        rows.append(
            [
                name,
                _num(n["coactivation"], 2),
                _num(n["free_end_mean_mm"], 2),
                _num(n["field_effect_mean_mm"], 3) + f" ({_num(n['field_effect_max_mm'], 3)})",
                _num(n["field_dev_mean_mm"], 3),
            ]
        )
    header = ["condition", "mean co-activation", "end error, free [mm]", "field effect, mean (max) [mm]",
              "deviation in the field [mm]"]  # fmt: skip
    shoulder, elbow = np.rad2deg(CENTRE)
    text = (
        "A planar shoulder-elbow arm (Li & Todorov 2004's segments and moment arms) driven by six of the joint's "
        "Hill muscles, mono- and biarticular, under the paper's controller per joint (docs/controller.md, the arm's "
        "controller): eight 10 cm centre-out reaches of 0.5 s (minimum jerk) from shoulder "
        f"{shoulder:g}°, elbow {elbow:g}°, in free space and in a 13 N s/m curl field; conditions `low` and `high` "
        "are K*_CNS = 1 and 6 Nm/rad on both joints, `adaptive` the adaptive set-point from 1, `matrix` the "
        "co-activation solved for K_q = [[6, 2], [2, 6]] Nm/rad, `K*=…` the sweep. The field effect is the largest "
        "sideways distance between a reach in the field and the same reach in free space (mean over the targets). "
        f"At that posture {100 * with_pair.fraction:.0f} % of the endpoint stiffness-ellipse shapes on the grid are "
        f"reachable with all six muscles, {100 * without.fraction:.0f} % without the biarticular pair. An animation "
        "of one reach: `figures/arm-reach.gif`."
    )
    figures = [
        (Path(folder.name, "arm-reach-paths.png"), "Hand paths of the centre-out reaches, free space and curl field."),
        (Path(folder.name, "arm-reach-deviation.png"), "Largest sideways deviation against K*_CNS and co-activation."),
        (Path(folder.name, "arm-reach-ellipses.png"), "Endpoint stiffness ellipses along the paths in the field."),
        (
            Path(folder.name, "arm-reachable.png"),
            "Reachable endpoint ellipse shapes with and without the biarticular pair.",
        ),
    ]
    return Section("A two-joint arm: reaching in a curl field", text, figures, [(header, rows)], _rel(files, base))


#: The sections in the report's order: name -> (progress label, function(base, folder)).
SECTIONS = {
    "curves": ("beyond: muscle curve families", _curve_families),
    "fig3c": ("beyond: Fig. 3c, activation and tendons", _fig3c),
    "delay-agreement": ("beyond: delays, predicted vs simulated", _delay_agreement),
    "delay-tolerance": ("beyond: delays the controllers tolerate", _delay_tolerance),
    "fig8-delay": ("beyond: Fig. 8 with a reflex delay", _fig8_delay),
    "delay-map": ("beyond: delay stability map", _delay_map),
    "arm": ("beyond: two-joint arm reaching", _arm),
}


def beyond_section(name: str, base: Path, folder: Path) -> Section:
    """Run the section ``name`` of :data:`SECTIONS`, writing into ``folder`` (in ``base``)."""
    return SECTIONS[name][1](Path(base), Path(folder))
