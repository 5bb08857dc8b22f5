"""The paper's ambiguities and misprints (MODEL.md 5): the choice made for each, and its effect computed.

:func:`ambiguity_effects` runs what shows each effect (simulations, equilibria, curves)
and returns, per ambiguity, the data its figure draws (:mod:`antagonist.viz.ambiguity_figures`),
the numbers behind it (written as CSV) and the report's caption. :func:`ambiguity_notes`
is the text of the report's ambiguity section, its numbers read from the presets and the
shipped scenarios.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from antagonist.analysis.calibration import max_viscosity
from antagonist.control.controller import GAIN_PRESETS, ControllerOptions
from antagonist.experiments.runs import CASES, SHIPPED_GAINS, TABLE3_LOAD, Runs, closed_loop_scenario, fig3_scenario
from antagonist.model.equilibrium import solve_equilibrium
from antagonist.model.joint import joint_viscosity
from antagonist.model.paper import TABLE_1, TABLE_2, TABLE_3
from antagonist.model.presets import preset
from antagonist.viz.figures import CONVENTIONS, controller_caption, fig8_phases, plant_caption, presets_caption

__all__ = ["EFFECTS", "AmbiguityEffect", "ambiguity_effect", "ambiguity_effects", "ambiguity_notes"]


def _gains_footer(scenario, gains_labels, varied: str) -> str:
    """The footer of a closed-loop ambiguity figure whose runs differ in ``varied`` (the legend says how)."""
    gains = " and ".join(f"{g} (c_S = {GAIN_PRESETS[g].c_s:g})" for g in gains_labels)
    return (
        plant_caption(scenario.plant, scenario.params_label)
        + f" Gains: {gains}. Scenario {scenario.name}; {varied} as in the legend. "
        + CONVENTIONS
    )


@dataclass(frozen=True)
class AmbiguityEffect:
    """One ambiguity's effect, computed.

    ``drawing`` holds the keyword arguments of its figure's function in
    :data:`antagonist.viz.ambiguity_figures.AMBIGUITY_FIGURES` (under ``stem``), among
    them ``footer``, the parameters line under the figure (plant preset, gains),
    ``columns`` the equal-length columns written as ``stem.csv``, ``caption`` the report's
    caption of the figure.
    """

    stem: str
    drawing: dict
    columns: dict
    caption: str


def _table3_load_mass(runs: Runs) -> AmbiguityEffect:
    alpha_star = TABLE_3["alpha_star"]
    a1s = np.array([TABLE_3["cases"][c][0] for c in CASES])
    printed = np.array([TABLE_3["cases"][c][1] for c in CASES])
    with_w = np.array([solve_equilibrium(preset("paper"), alpha_star, a1=a, **TABLE3_LOAD).a2 for a in a1s])
    without = np.array(
        [
            solve_equilibrium(preset("paper"), alpha_star, a1=a, load_force=TABLE_3["load_force"], load_mass=0.0).a2
            for a in a1s
        ]
    )
    return AmbiguityEffect(
        "ambiguity-table3-load-mass",
        {
            "a1": a1s,
            "printed": printed,
            "with_weight": with_w,
            "without_weight": without,
            "footer": plant_caption(preset("paper"), "paper") + " Equilibrium (11) at ω = 0. " + CONVENTIONS,
        },
        {"a1": a1s, "a2_printed": printed, "a2_with_weight": with_w, "a2_without_weight": without},
        "Without the load mass's weight in τ_G, a1 = 0 needs a2 < 0 (infeasible); with it, eq. (11) "
        "gives Table 3's values.",
    )


def _vmax_fig3c(runs: Runs) -> AmbiguityEffect:
    drawn, columns, fig3c = [], {}, {}
    for p in ("paper", "calibrated"):
        res = fig3c[p] = runs.fig3("high", p)
        drawn.append((p, preset(p).extensor.v_max, res.time, res.alpha))
        columns["time"], columns[f"alpha_{p}"] = res.time, res.alpha
    return AmbiguityEffect(
        "ambiguity-vmax-fig3c",
        {
            "runs": drawn,
            "alpha_star": TABLE_3["alpha_star"],
            "footer": presets_caption([(res.scenario.plant, p) for p, res in fig3c.items()])
            + f" Scenario {res.scenario.name}. "
            + CONVENTIONS,
        },
        columns,
        f"With the printed V_max = {TABLE_2['M1']['v_max']:g} m/s the joint's viscosity is "
        f"{TABLE_1['B_max'] / max_viscosity(preset('paper'))[0]:.0f}× below Table 1 and the high case still "
        f"swings at the end of the run; with V_max fitted to B_max = {TABLE_1['B_max']:g} Nms/rad it "
        "settles before the impulse, as the paper describes.",
    )


def _appendix_b(runs: Runs) -> AmbiguityEffect:
    plant = preset("calibrated")
    alpha = np.linspace(plant.joint.alpha_min, plant.joint.alpha_max, 400)
    b = np.maximum(
        joint_viscosity(plant, alpha, 0.0, 1.0, 1.0, side=1.0), joint_viscosity(plant, alpha, 0.0, 1.0, 1.0, side=-1.0)
    )
    printed_b = b / plant.joint.radius
    return AmbiguityEffect(
        "ambiguity-appendix-b",
        {
            "alpha": alpha,
            "viscosity": b,
            "viscosity_as_printed": printed_b,
            "b_max": TABLE_1["B_max"],
            "footer": plant_caption(plant, "calibrated") + " a1 = a2 = 1, ω → 0. " + CONVENTIONS,
        },
        {"alpha": alpha, "viscosity": b, "viscosity_as_printed": printed_b},
        f"The printed expression lacks one factor r = {TABLE_1['r']:g} m: it would be {1 / TABLE_1['r']:.0f}× "
        "too large and in N s. Ours "
        "matches finite differences of the torque to 1e-6 (tests/test_joint.py).",
    )


def _eq15(runs: Runs) -> AmbiguityEffect:
    res = runs.closed("fig7", "calibrated")
    m = (res.time >= 1.0) & (res.time <= 2.6)
    columns = {"time": res.time[m], "a_alpha1": res.a_alpha1[m], "a_alpha2": res.a_alpha2[m], "error": res.error[m]}
    return AmbiguityEffect(
        "ambiguity-eq15",
        {**columns, "footer": controller_caption(res.scenario)},
        columns,
        "The garbled 'I/I' of (15) read as I for M1 and 1 − I for M2: exactly one α-motor neuron fires "
        "at each sample, switching with the sign of the error.",
    )


def _adaptation_gain(runs: Runs) -> AmbiguityEffect:
    drawn, columns, k_s_max = [], {}, {}
    for gains in ("paper", SHIPPED_GAINS):
        r8 = runs.closed("fig8", "calibrated", gains)
        k_s_max[gains] = float(r8.k_star_s.max())
        drawn.append((gains, r8.scenario.activation.gains.c_s, r8.k_star_s.max(), r8.time, r8.k_star))
        columns["time"], columns[f"k_star_{gains}"] = r8.time, r8.k_star
    return AmbiguityEffect(
        "ambiguity-adaptation-gain",
        {"runs": drawn, "footer": _gains_footer(r8.scenario, ("paper", SHIPPED_GAINS), "the gain preset")},
        columns,
        f"Read literally, c_S = {GAIN_PRESETS['paper'].c_s:g} raises K* by at most {k_s_max['paper']:.2g} "
        "Nm/rad anywhere in Fig. 8; with the window integral as a plain sum of 1 ms samples "
        f"(c_S = {GAIN_PRESETS[SHIPPED_GAINS].c_s:g}) K* rises by up to {k_s_max[SHIPPED_GAINS]:.3g} Nm/rad "
        "at the collision, the 40 rad/s load and the pulses, as the paper describes.",
    )


def _offset_sign(runs: Runs) -> AmbiguityEffect:
    drawn, columns = [], {}
    for sign in ("compliant", "printed"):
        r7 = runs.closed("fig7", "calibrated", offset_sign=sign)
        drawn.append((sign, r7.time, r7.alpha))
        columns["time"], columns[f"alpha_{sign}"] = r7.time, r7.alpha
    return AmbiguityEffect(
        "ambiguity-offset-sign",
        {
            "runs": drawn,
            "reference": r7.scenario.activation.position(0.0),
            "footer": _gains_footer(r7.scenario, (SHIPPED_GAINS,), "the sign of the offset Δα"),
        },
        columns,
        "With τ_L signed as in (7), the printed Δα = +τ_L/K* moves the "
        "reference against the load (the joint resists); the compliant reading yields to it.",
    )


def _algebraic_loop(runs: Runs) -> AmbiguityEffect:
    drawn, columns = [], {}
    for loop in ("delay", "solve"):
        r7 = runs.closed("fig7", "calibrated", algebraic_loop=loop)
        m = (r7.time >= 0.5) & (r7.time <= 1.5)
        drawn.append((loop, r7.time[m], r7.a_k[m]))
        columns["time"], columns[f"a_k_{loop}"] = r7.time[m], r7.a_k[m]
    return AmbiguityEffect(
        "ambiguity-algebraic-loop",
        {"runs": drawn, "footer": _gains_footer(r7.scenario, (SHIPPED_GAINS,), "the algebraic loop's treatment")},
        columns,
        "Delaying K_comp by one sample gives the PI a one-sample loop gain c_pK dK/da (0.88 at α = −0.3 rad, "
        "above 1 from α ≈ 0 rad): a_K rings at half the sampling rate after every change, here the load's "
        "onset, and chatters where the gain exceeds 1. Solved exactly at each sample, it is smooth.",
    )


def _collision(runs: Runs) -> AmbiguityEffect:
    drawn, columns = [], {}
    for deriv, rate in (("velocity", 1000.0), ("velocity", 2000.0), ("backward", 2000.0)):
        r8 = runs.closed("fig8", "calibrated", derivative=deriv, sample_rate=rate)
        m = (r8.time >= 2.3) & (r8.time <= 3.2)
        t = r8.time[m]
        drawn.append((deriv, rate, t, r8.alpha[m], r8.load_torque[m]))
        grid = np.linspace(2.3, 3.2, 1801)
        columns["time"] = grid
        columns[f"alpha_{deriv}_{int(rate)}"] = np.interp(grid, t, r8.alpha[m])
        columns[f"tau_load_{deriv}_{int(rate)}"] = np.interp(grid, t, r8.load_torque[m])
    return AmbiguityEffect(
        "ambiguity-collision",
        {
            "runs": drawn,
            "obstacle": fig8_phases(r8.scenario)["collision"][2],
            "footer": _gains_footer(
                r8.scenario, (SHIPPED_GAINS,), "the spindle's derivative and the controller's rate"
            ),
        },
        columns,
        "At 1 kHz, or with the whole error differentiated ('backward'), "
        "the contact bounces (a 1e-12 rad change of the obstacle moves α by 2e-4 rad and more); with the "
        "spindle's rate taken as dα*/dt − ω at 2 kHz the contact settles (docs/controller.md). Data "
        "resampled to a common 0.5 ms grid.",
    )


def _joint_limits(runs: Runs) -> AmbiguityEffect:
    free, stops = runs.fig3_without_stops("low", "paper"), runs.fig3("low", "paper")
    joint = stops.scenario.plant.joint
    return AmbiguityEffect(
        "ambiguity-joint-limits",
        {
            "free": (free.time, free.alpha),
            "stops": (stops.time, stops.alpha),
            "limits": (joint.alpha_min, joint.alpha_max),
            "footer": plant_caption(stops.scenario.plant, stops.scenario.params_label).replace(
                "joint stops on", "joint stops on and off"
            )
            + f" Scenario {stops.scenario.name}. "
            + CONVENTIONS,
        },
        {"time": free.time, "alpha_no_stops": free.alpha, "alpha_stops": stops.alpha},
        f"The paper states a working range but no mechanism; without one the low case swings to "
        f"{free.alpha.max():.2f} rad. Ours: unilateral spring-dampers (5000 Nm/rad, 20 Nms/rad).",
    )


#: Figure stem -> the function computing that ambiguity's effect from the runs, in the report's order.
EFFECTS = {
    "ambiguity-table3-load-mass": _table3_load_mass,
    "ambiguity-vmax-fig3c": _vmax_fig3c,
    "ambiguity-appendix-b": _appendix_b,
    "ambiguity-eq15": _eq15,
    "ambiguity-adaptation-gain": _adaptation_gain,
    "ambiguity-offset-sign": _offset_sign,
    "ambiguity-algebraic-loop": _algebraic_loop,
    "ambiguity-collision": _collision,
    "ambiguity-joint-limits": _joint_limits,
}


def ambiguity_effect(stem: str, runs: Runs) -> AmbiguityEffect:
    """The effect of one ambiguity, named by its figure's stem (a key of :data:`EFFECTS`)."""
    if stem not in EFFECTS:
        raise ValueError(f"stem must be one of {', '.join(EFFECTS)}, got {stem!r}")
    effect = EFFECTS[stem](runs)
    assert effect.stem == stem, (effect.stem, stem)
    return effect


def ambiguity_effects(runs: Runs) -> list[AmbiguityEffect]:
    """The effect of each ambiguity, in the report's order (the runs come from ``runs``)."""
    return [ambiguity_effect(stem, runs) for stem in EFFECTS]


def ambiguity_notes() -> list[tuple[str, str, str, str | None]]:
    """(title, what the paper says, our choice, figure stem): the report's ambiguity section.

    The numbers in the text come from the presets and the shipped scenarios.
    """
    b_paper = max_viscosity(preset("paper"))[0]
    vmax_printed, vmax_fitted = TABLE_2["M1"]["v_max"], preset("calibrated").extensor.v_max
    fig3 = fig3_scenario("high", "calibrated")
    impulse = next(ld for ld in fig3.loads if ld.type_name == "torque_pulses")
    fig8 = closed_loop_scenario("fig8")
    rate8, pulses8 = fig8.activation.options.sample_rate, fig8_phases(fig8)["pulses"]
    ref = fig8.activation.position.pieces
    default_rate = ControllerOptions().sample_rate
    c_s_paper, c_s_sum = GAIN_PRESETS["paper"].c_s, GAIN_PRESETS["sample-sum"].c_s
    return [
        (
            "Gravity and the horizontal plane",
            "The text says the lever moves in the horizontal plane, but (7) has a "
            "gravity torque and Table 3 is reproduced only with it.",
            "Gravity on (`JointParams.gravity`, switchable).",
            None,
        ),
        (
            "The load mass of Table 3",
            f"M_L = {TABLE_3['load_mass']:g} kg, its role unstated.",
            "A point mass at the tip: M_L l² in the inertia and its weight in τ_G (docs/model.md).",
            "ambiguity-table3-load-mass",
        ),
        (
            "V_max of Table 2",
            f"V_max = {vmax_printed:g} m/s gives B_max = {b_paper:.2f} Nms/rad, "
            f"{TABLE_1['B_max'] / b_paper:.0f}× below Table 1's {TABLE_1['B_max']:g}.",
            f"Two presets: `paper` (as printed) and `calibrated` (V_max = {vmax_fitted:.2f} m/s, fitted by `calibrate` "
            f"to B_max = {TABLE_1['B_max']:g}).",
            "ambiguity-vmax-fig3c",
        ),
        (
            "Appendix B",
            "The printed viscosity lacks one factor r.",
            "The exact derivative B = −∂τ/∂ω, checked against "
            "finite differences; B jumps at ω = 0 and both one-sided values are reported.",
            "ambiguity-appendix-b",
        ),
        (
            "Eq. (15)",
            "Garbled ('I/I').",
            "a_α1 = |c_ff (α* + Δα) + c_pα a_ms| I, a_α2 = |...| (1 − I), I = 1 if e < 0.",
            "ambiguity-eq15",
        ),
        (
            "The adaptation gain of (17)",
            f"Read literally, c_S = {c_s_paper:g} has no visible effect.",
            "One equation, two gain "
            f"presets: `paper` ({c_s_paper:g}) and `sample-sum` ({c_s_sum:g}, the integral as a sum of 1 ms samples); "
            f"the shipped Fig. 7 and Fig. 8 scenarios use `{SHIPPED_GAINS}`, and the report shows both.",
            "ambiguity-adaptation-gain",
        ),
        (
            "The sign of (12)",
            "With τ_L signed as in (7), Δα = +τ_L/K* moves the reference against the load.",
            '`offset_sign = "compliant"`: Δα = −τ_L/K*, the compliant reference bounded to the working range.',
            "ambiguity-offset-sign",
        ),
        (
            "The algebraic loop K_comp ← a_K ← e_K",
            "Unstated.",
            'Solved exactly at each controller sample (`algebraic_loop = "solve"`).',
            "ambiguity-algebraic-loop",
        ),
        (
            "The spindle's derivative and the controller's rate",
            "The paper's controller ran in continuous time (Simulink).",
            f"A sampled-data controller, {default_rate / 1e3:g} kHz by default, with de/dt = dα*/dt − ω; Fig. 8 runs "
            f"at {rate8 / 1e3:g} kHz.",
            "ambiguity-collision",
        ),
        ("Joint limits", "A working range, no mechanism.", "Hard stops, switchable.", "ambiguity-joint-limits"),
        (
            "Other details",
            "Unstated: the impulse's direction in Fig. 3, the Fig. 8 reference and pulse times, start-up, "
            "anti-windup, F_V beyond V_max.",
            f"Impulse τ_L = {impulse.amplitude:+g} Nm (pushes down); reference {ref[0].value:g} "
            f"{'−' if ref[0].amplitude < 0 else '+'} {abs(ref[0].amplitude):g} sin({ref[0].frequency:.4g} t) until "
            f"{ref[1].start:g} s; pulses at {' and '.join(f'{s:g}' for s in pulses8)} s; controller states zero at "
            "t = 0; conditional-integration anti-windup (no effect in the shipped scenarios); F_V clamped at 0.",
            None,
        ),
    ]
