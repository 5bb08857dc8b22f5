"""``antagonist reproduce``: every figure and table of the paper, and a report beside its numbers.

:func:`reproduce` runs the paper's experiments (Figs. 2, 3, 7 and 8; Tables 1 and 3) for
the requested parameter sets, writes each figure as PNG and SVG with the numbers behind
it as CSV, evaluates every number and qualitative claim the paper states against our
results (each verdict computed, with a one-line reason), shows the effect of each of the
paper's ambiguities and misprints (MODEL.md 5) in a figure of its own, and writes
``REPORT.md`` and a self-contained ``report.html``. Everything is deterministic: two runs
write byte-identical CSV files.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from antagonist._version import __version__
from antagonist.analysis.calibration import max_viscosity
from antagonist.control.controller import GAIN_PRESETS, ControllerOptions
from antagonist.experiments import paper_figures
from antagonist.experiments.claims import paper_claims
from antagonist.experiments.report import Report
from antagonist.experiments.runs import (
    CASES,
    FIG3_CASES,
    SHIPPED_GAINS,
    TABLE3_LOAD,
    Runs,
    closed_loop_scenario,
    fig3_scenario,
    reference_engine_check,
)
from antagonist.model.equilibrium import solve_equilibrium
from antagonist.model.joint import joint_viscosity
from antagonist.model.paper import TABLE_1, TABLE_2, TABLE_3
from antagonist.model.presets import preset
from antagonist.viz.figures import fig8_phases
from antagonist.viz.plotting import ALPHA_LABEL, K_LABEL, TIME_LABEL, pyplot, save_figure

__all__ = ["PARAMETER_SETS", "ReproductionResult", "reproduce"]

PARAMETER_SETS = ("paper", "calibrated")


@dataclass
class ReproductionResult:
    """What :func:`reproduce` wrote and found."""

    out: Path
    files: list[Path]
    claims: list[dict]
    wall_time: float


def write_columns(path: Path, columns: dict[str, np.ndarray]) -> Path:
    """Equal-length columns as CSV (12 significant digits), written atomically."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(",".join(names) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.12g")
    tmp.replace(path)
    return path


# -------------------------------------------------------------------------------- figures


def _fig_paper(out: Path, name: str, fig, data, caption: str, report_figs: list):
    paths = save_figure(fig, out / name, formats=("png", "svg"))
    write_columns(out / f"{name}.csv", data)
    report_figs.append((out / f"{name}.png", caption))
    return [*paths, out / f"{name}.csv"]


def _ambiguity_figures(run: Runs, figdir: Path) -> list[tuple]:
    """(file stem, figure, data, caption, section) for each ambiguity's effect."""
    plt = pyplot()
    items = []
    alpha_star = TABLE_3["alpha_star"]

    # Table 3: the load mass's weight.
    fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
    a1s = np.array([TABLE_3["cases"][c][0] for c in CASES])
    printed = np.array([TABLE_3["cases"][c][1] for c in CASES])
    with_w = np.array([solve_equilibrium(preset("paper"), alpha_star, a1=a, **TABLE3_LOAD).a2 for a in a1s])
    without = np.array(
        [
            solve_equilibrium(preset("paper"), alpha_star, a1=a, load_force=TABLE_3["load_force"], load_mass=0.0).a2
            for a in a1s
        ]
    )
    x = np.arange(3)
    for k, (vals, label) in enumerate(
        (
            (printed, "Table 3 (printed)"),
            (with_w, "ours: tip mass's weight in τ_G"),
            (without, "ours: no weight (mass only in inertia)"),
        )
    ):
        ax.bar(x + (k - 1) * 0.27, vals, 0.25, label=label)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, [f"a1 = {a:g}" for a in a1s])
    ax.set_ylabel("equilibrium a2 [-]")
    ax.legend(fontsize=7)
    ax.set_title("Table 3: a2 at α* = −0.4 rad, F_L = −15 N, M_L = 3 kg", fontsize=9)
    items.append(
        (
            "ambiguity-table3-load-mass",
            fig,
            {"a1": a1s, "a2_printed": printed, "a2_with_weight": with_w, "a2_without_weight": without},
            "Without the load mass's weight in τ_G, a1 = 0 needs a2 < 0 (infeasible); with it, eq. (11) "
            "gives Table 3's values.",
            "load mass",
        )
    )

    # V_max: Fig. 3c with both presets.
    fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
    data = {}
    for p, c in (("paper", "tab:red"), ("calibrated", "k")):
        res = run.fig3("high", p)
        ax.plot(res.time, res.alpha, color=c, lw=1.0, label=f"{p} (V_max = {preset(p).extensor.v_max:.4g} m/s)")
        data["time"], data[f"alpha_{p}"] = res.time, res.alpha
    ax.axhline(alpha_star, color="tab:blue", ls="--", lw=0.8, label="α*")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ALPHA_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("V_max: Fig. 3c (high co-activation) with the printed and the calibrated V_max", fontsize=9)
    items.append(
        (
            "ambiguity-vmax-fig3c",
            fig,
            data,
            f"With the printed V_max = {TABLE_2['M1']['v_max']:g} m/s the joint's viscosity is "
            f"{TABLE_1['B_max'] / max_viscosity(preset('paper'))[0]:.0f}× below Table 1 and the high case still "
            f"swings at the end of the run; with V_max fitted to B_max = {TABLE_1['B_max']:g} Nms/rad it "
            "settles before the impulse, as the paper describes.",
            "V_max",
        )
    )

    # Appendix B: the missing factor r.
    fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
    plant = preset("calibrated")
    alpha = np.linspace(plant.joint.alpha_min, plant.joint.alpha_max, 400)
    b = np.maximum(
        joint_viscosity(plant, alpha, 0.0, 1.0, 1.0, side=1.0), joint_viscosity(plant, alpha, 0.0, 1.0, 1.0, side=-1.0)
    )
    printed_b = b / plant.joint.radius
    ax.semilogy(alpha, b, color="k", label="B = −∂τ/∂ω (ours, carries r²)")
    ax.semilogy(alpha, printed_b, color="tab:red", ls="--", label="Appendix B as printed (one r missing: B / r)")
    ax.axhline(TABLE_1["B_max"], color="tab:blue", ls=":", label="Table 1: B_max = 4 Nms/rad")
    ax.set_xlabel(ALPHA_LABEL)
    ax.set_ylabel("joint viscosity B [Nms/rad]")
    ax.legend(fontsize=7)
    ax.set_title("Appendix B: viscosity at full co-activation, ω → 0 (larger side), calibrated plant", fontsize=9)
    items.append(
        (
            "ambiguity-appendix-b",
            fig,
            {"alpha": alpha, "viscosity": b, "viscosity_as_printed": printed_b},
            f"The printed expression lacks one factor r = {TABLE_1['r']:g} m: it would be {1 / TABLE_1['r']:.0f}× "
            "too large and in N s. Ours "
            "matches finite differences of the torque to 1e-6 (tests/test_joint.py).",
            "Appendix B",
        )
    )

    # Eq. (15): one muscle at a time.
    res = run.closed("fig7", "calibrated")
    fig, ax = plt.subplots(figsize=(6.5, 3.2), constrained_layout=True)
    m = (res.time >= 1.0) & (res.time <= 2.6)
    ax.plot(res.time[m], res.a_alpha1[m], color="tab:red", label="a_α,1 = |drive| · I")
    ax.plot(res.time[m], res.a_alpha2[m], color="tab:blue", label="a_α,2 = |drive| · (1 − I)")
    ax.plot(res.time[m], res.error[m] * 10, color="0.5", lw=0.8, label="10 · e [rad]")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("activation [-]")
    ax.legend(fontsize=7)
    ax.set_title("Eq. (15) as read: I = 1 when e < 0 (extensor), else the flexor (Fig. 7, 1-2.6 s)", fontsize=9)
    items.append(
        (
            "ambiguity-eq15",
            fig,
            {"time": res.time[m], "a_alpha1": res.a_alpha1[m], "a_alpha2": res.a_alpha2[m], "error": res.error[m]},
            "The garbled 'I/I' of (15) read as I for M1 and 1 − I for M2: exactly one α-motor neuron fires "
            "at each sample, switching with the sign of the error.",
            "eq. (15)",
        )
    )

    # Adaptation gain: literal against sample-sum.
    fig, ax = plt.subplots(figsize=(7.5, 3.6), constrained_layout=True)
    data, k_s_max = {}, {}
    for gains, c in (("paper", "tab:red"), (SHIPPED_GAINS, "k")):
        r8 = run.closed("fig8", "calibrated", gains)
        k_s_max[gains] = float(r8.k_star_s.max())
        ax.plot(
            r8.time,
            r8.k_star,
            color=c,
            lw=0.9,
            label=f"K*, gains '{gains}' (c_S = {r8.scenario.activation.gains.c_s:g}"
            f"; max K*_S = {r8.k_star_s.max():.3g} Nm/rad)",
        )
        data["time"], data[f"k_star_{gains}"] = r8.time, r8.k_star
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(K_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("Adaptation gain (17): literal c_S against a sum of 1 ms samples (Fig. 8)", fontsize=9)
    items.append(
        (
            "ambiguity-adaptation-gain",
            fig,
            data,
            f"Read literally, c_S = {GAIN_PRESETS['paper'].c_s:g} raises K* by at most {k_s_max['paper']:.2g} "
            "Nm/rad anywhere in Fig. 8; with the window integral as a plain sum of 1 ms samples "
            f"(c_S = {GAIN_PRESETS[SHIPPED_GAINS].c_s:g}) K* rises by up to {k_s_max[SHIPPED_GAINS]:.3g} Nm/rad "
            "at the collision, the 40 rad/s load and the pulses, as the paper describes.",
            "adaptation gain",
        )
    )

    # Sign of (12).
    fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
    data = {}
    for sign, c in (("compliant", "k"), ("printed", "tab:red")):
        r7 = run.closed("fig7", "calibrated", offset_sign=sign)
        ax.plot(r7.time, r7.alpha, color=c, lw=1.0, label=f"Δα = {'−' if sign == 'compliant' else '+'}τ_L/K* ({sign})")
        data["time"], data[f"alpha_{sign}"] = r7.time, r7.alpha
    ax.axhline(r7.scenario.activation.position(0.0), color="tab:blue", ls="--", lw=0.8, label="α*")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ALPHA_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("Sign of the compliant offset (12), Fig. 7", fontsize=9)
    items.append(
        (
            "ambiguity-offset-sign",
            fig,
            data,
            "With τ_L signed as in (7), the printed Δα = +τ_L/K* moves the "
            "reference against the load (the joint resists); the compliant reading yields to it.",
            "sign of (12)",
        )
    )

    # Algebraic loop.
    fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
    data = {}
    for loop, c in (("delay", "tab:red"), ("solve", "k")):
        r7 = run.closed("fig7", "calibrated", algebraic_loop=loop)
        m = (r7.time >= 0.5) & (r7.time <= 1.5)
        ax.plot(r7.time[m], r7.a_k[m], color=c, lw=0.8, label=f"a_K, loop '{loop}'")
        data["time"], data[f"a_k_{loop}"] = r7.time[m], r7.a_k[m]
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("co-activation a_K [-]")
    ax.legend(fontsize=7)
    ax.set_title("The algebraic loop K_comp ← a_K ← e_K: solved, or delayed by one sample (Fig. 7)", fontsize=9)
    items.append(
        (
            "ambiguity-algebraic-loop",
            fig,
            data,
            "Delaying K_comp by one sample gives the PI a one-sample loop gain c_pK dK/da (0.88 at α = −0.3 rad, "
            "above 1 from α ≈ 0 rad): a_K rings at half the sampling rate after every change, here the load's "
            "onset, and chatters where the gain exceeds 1. Solved exactly at each sample, it is smooth.",
            "algebraic loop",
        )
    )

    # Spindle derivative and controller rate: the collision.
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.2), constrained_layout=True)
    data = {}
    variants = (("velocity", 1000.0, "tab:orange"), ("velocity", 2000.0, "k"), ("backward", 2000.0, "tab:red"))
    for deriv, rate, c in variants:
        r8 = run.closed("fig8", "calibrated", derivative=deriv, sample_rate=rate)
        m = (r8.time >= 2.3) & (r8.time <= 3.2)
        t = r8.time[m]
        label = f"{deriv}, {rate / 1000:g} kHz"
        ax1.plot(t, r8.alpha[m], color=c, lw=0.8, label=label)
        ax2.plot(t, r8.load_torque[m], color=c, lw=0.6, label=label)
        grid = np.linspace(2.3, 3.2, 1801)
        data["time"] = grid
        data[f"alpha_{deriv}_{int(rate)}"] = np.interp(grid, t, r8.alpha[m])
        data[f"tau_load_{deriv}_{int(rate)}"] = np.interp(grid, t, r8.load_torque[m])
    ax1.axhline(-0.1, color="tab:brown", ls="-.", lw=0.8)
    ax1.set_ylabel(ALPHA_LABEL)
    ax2.set_ylabel("load torque τ_L [Nm]")
    ax2.set_xlabel(TIME_LABEL)
    ax1.legend(fontsize=7)
    ax1.set_title("Fig. 8 collision: the spindle's derivative and the controller's rate", fontsize=9)
    items.append(
        (
            "ambiguity-collision",
            fig,
            data,
            "At 1 kHz, or with the whole error differentiated ('backward'), "
            "the contact bounces (a 1e-12 rad change of the obstacle moves α by 2e-4 rad and more); with the "
            "spindle's rate taken as dα*/dt − ω at 2 kHz the contact settles (docs/controller.md). Data "
            "resampled to a common 0.5 ms grid.",
            "spindle derivative and controller rate",
        )
    )

    # Joint limits.
    fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
    sc = fig3_scenario("low", "paper")
    free = run.fig3_without_stops("low", "paper")
    stops = run.fig3("low", "paper")
    ax.plot(free.time, free.alpha, color="tab:red", lw=1.0, label="no stops")
    ax.plot(stops.time, stops.alpha, color="k", lw=1.0, label="hard stops (ours, default)")
    for lim in (sc.plant.joint.alpha_min, sc.plant.joint.alpha_max):
        ax.axhline(lim, color="tab:blue", ls="-.", lw=0.7)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ALPHA_LABEL)
    ax.legend(fontsize=7)
    ax.set_title("Joint limits: Fig. 3a (low co-activation, printed parameters)", fontsize=9)
    items.append(
        (
            "ambiguity-joint-limits",
            fig,
            {"time": free.time, "alpha_no_stops": free.alpha, "alpha_stops": stops.alpha},
            f"The paper states a working range but no mechanism; without one the low case swings to "
            f"{free.alpha.max():.2f} rad. Ours: unilateral spring-dampers (5000 Nm/rad, 20 Nms/rad).",
            "joint limits",
        )
    )
    return items


# ---------------------------------------------------------------------------------- report


def _ambiguities() -> list[tuple[str, str, str, str | None]]:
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
            "A point mass at the tip: M_L l² in the inertia and its weight in τ_G (MODEL.md 5.1).",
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


def _write_report(out: Path, run: Runs, claims, paper_figs, ambiguity_figs, wall, engine_check) -> list[Path]:
    rep = Report(f"Reproduction of the paper with antagonist {__version__}")
    rep.text(
        "Paper: *Physiologically based control laws featuring antagonistic muscle co-activation for stable "
        "compliant joint drives*. Conventions, the paper's misprints and every choice we made are in "
        "docs/model.md and docs/controller.md of the project. Parameter sets: "
        + ", ".join(f"`{p}`" for p in run.params)
        + f"; the closed-loop experiments use the `{SHIPPED_GAINS}` "
        "gains unless a row says otherwise. Generated by `antagonist reproduce`; every number below is computed "
        "by it."
    )
    rep.heading("The paper's numbers beside ours")
    header = ["source", "quantity", "paper"]
    for p in run.params:
        header += [f"ours ({p})", f"verdict ({p})"]
    header.append("reason")
    rows = []
    for c in claims:
        r = [c["section"], c["quantity"], c["paper"]]
        for p in run.params:
            r += [c["ours"][p], c["verdict"][p]]
        reasons = {c["reason"][p] for p in run.params}
        r.append("; ".join(f"{p}: {c['reason'][p]}" for p in run.params) if len(reasons) > 1 else reasons.pop())
        rows.append(r)
    rep.table(header, rows)
    if engine_check:
        rep.text("Engines: " + engine_check)
    rep.heading("Figures")
    for path, caption in paper_figs:
        rep.figure(path, caption)
    rep.heading("Ambiguities and misprints: the choice made and its effect")
    by_stem = {stem: (caption, out / "figures" / f"{stem}.png") for stem, _, _, caption, _ in ambiguity_figs}
    for title, paper, choice, stem in _ambiguities():
        rep.heading(title, 3)
        rep.text(f"The paper: {paper} Our choice: {choice}")
        if stem is not None:
            caption, path = by_stem[stem]
            rep.figure(path, caption)
    rep.heading("Run")
    rep.text(f"{wall:.1f} s on this machine; antagonist {__version__}.")
    md = out / "REPORT.md"
    html_path = out / "report.html"
    for path, text in ((md, rep.to_markdown(out)), (html_path, rep.to_html())):
        tmp = path.with_name(path.name + ".part")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    return [md, html_path]


# ------------------------------------------------------------------------------- driver


def reproduce(
    out: str | Path,
    params: str = "both",
    *,
    progress: Callable[[str], None] | None = print,
    check_reference: bool = True,
) -> ReproductionResult:
    """Regenerate every figure and table of the paper into ``out`` and write the report.

    Parameters
    ----------
    out : path
        Output directory (created). Figures go to ``out/figures``; ``REPORT.md`` and
        ``report.html`` to ``out``.
    params : {"both", "paper", "calibrated"}
        Parameter sets to reproduce with.
    progress : callable, optional
        Receives one line per step (None: silent).
    check_reference : bool
        Also run the reference engine on Fig. 3c and Fig. 7 and report its agreement
        with the fixed-step engine used for the figures.
    """
    from antagonist.errors import ValidationError

    choices = {"both": PARAMETER_SETS, "paper": ("paper",), "calibrated": ("calibrated",)}
    if params not in choices:
        raise ValidationError("--params", f"must be one of {', '.join(choices)}, got {params!r}")
    started = _time.perf_counter()
    out = Path(out)
    figdir = out / "figures"
    try:
        figdir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValidationError("--out", f"cannot create the output directory ({err})") from None
    run = Runs(choices[params])
    say = progress or (lambda _line: None)
    files: list[Path] = []
    paper_figs: list[tuple] = []
    steps: list[tuple[str, Callable]] = []
    for p in run.params:
        plant = preset(p)
        steps.append(
            (
                f"Fig. 2a ({p})",
                lambda p=p, plant=plant: files.extend(
                    _fig_paper(
                        figdir,
                        f"fig2a-{p}",
                        *paper_figures.figure_2a(plant, p),
                        f"Fig. 2a ({p}): normalised muscle forces over α at full activation.",
                        paper_figs,
                    )
                ),
            )
        )
        steps.append(
            (
                f"Fig. 2b ({p})",
                lambda p=p, plant=plant: files.extend(
                    _fig_paper(
                        figdir,
                        f"fig2b-{p}",
                        *paper_figures.figure_2b(plant, p),
                        f"Fig. 2b ({p}): joint stiffness over α for co-activation 0.2 to 1.",
                        paper_figs,
                    )
                ),
            )
        )
        for letter, case in FIG3_CASES.items():
            steps.append(
                (
                    f"Fig. 3{letter} ({p})",
                    lambda p=p, letter=letter, case=case: files.extend(
                        _fig_paper(
                            figdir,
                            f"fig3{letter}-{p}",
                            *paper_figures.figure_3(case, p, result=run.fig3(case, p)),
                            f"Fig. 3{letter} ({p}): {case} co-activation; α(t), K(t) and the phase portrait.",
                            paper_figs,
                        )
                    ),
                )
            )
        steps.append(
            (
                f"Fig. 7a ({p})",
                lambda p=p: files.extend(
                    _fig_paper(
                        figdir,
                        f"fig7a-{p}",
                        *paper_figures.figure_7a(p, SHIPPED_GAINS, run.closed("fig7", p)),
                        f"Fig. 7a ({p}): position and stiffness under a 4 rad/s load; K* doubles at 3 s.",
                        paper_figs,
                    )
                ),
            )
        )
        steps.append(
            (
                f"Fig. 7b ({p})",
                lambda p=p: files.extend(
                    _fig_paper(
                        figdir,
                        f"fig7b-{p}",
                        *paper_figures.figure_7b(p, SHIPPED_GAINS, run.closed("fig7", p)),
                        f"Fig. 7b ({p}): the activations of Fig. 7a.",
                        paper_figs,
                    )
                ),
            )
        )
        for gains in (SHIPPED_GAINS, "paper"):
            tag = "" if gains == SHIPPED_GAINS else "-literal-gain"
            steps.append(
                (
                    f"Fig. 8 ({p}, gains {gains})",
                    lambda p=p, gains=gains, tag=tag: files.extend(
                        _fig_paper(
                            figdir,
                            f"fig8-{p}{tag}",
                            *paper_figures.figure_8(p, gains, run.closed("fig8", p, gains)),
                            f"Fig. 8 ({p}, gains '{gains}'): compliance adaptation under different perturbations.",
                            paper_figs,
                        )
                    ),
                )
            )
    claims: list[dict] = []
    steps.append(("the paper's numbers and claims", lambda: claims.extend(paper_claims(run))))
    ambiguity: list[tuple] = []

    def draw_ambiguities():
        for stem, fig, data, caption, _ in _ambiguity_figures(run, figdir):
            files.extend(save_figure(fig, figdir / stem, formats=("png", "svg")))
            files.append(write_columns(figdir / f"{stem}.csv", data))
            ambiguity.append((stem, None, None, caption, None))

    steps.append(("the ambiguities' effects", draw_ambiguities))
    engine_note: list[str] = []
    if check_reference:
        steps.append(("reference engine check", lambda: engine_note.append(reference_engine_check())))
    for i, (label, fn) in enumerate(steps, 1):
        t0 = _time.perf_counter()
        fn()
        say(f"[{i:2d}/{len(steps)}] {label:<40} {_time.perf_counter() - t0:5.1f} s")
    wall = _time.perf_counter() - started
    files += _write_report(out, run, claims, paper_figs, ambiguity, wall, engine_note[0] if engine_note else "")
    say(f"wrote {len(files)} files to {out} in {_time.perf_counter() - started:.1f} s")
    return ReproductionResult(out=out, files=files, claims=claims, wall_time=_time.perf_counter() - started)
