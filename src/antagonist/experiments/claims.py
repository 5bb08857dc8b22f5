"""The paper's numbers and claims, each beside ours for every parameter set, with a verdict.

:func:`paper_claims` evaluates every number (Tables 1 and 3) and qualitative claim
(Sections 4 and 6, Fig. 2b) the paper states against our results; each verdict is
computed, with a one-line reason. The controller's claims (Section 6) are evaluated in
:mod:`~antagonist.experiments.claims_control`.

Each row is a dict. The text columns of the report: ``section``, ``quantity``, ``paper``
(the paper's value as printed), and per parameter set ``ours``, ``verdict`` (one of
:data:`VERDICTS`) and ``reason``. The same comparison as numbers: ``id`` (a stable slug),
``paper_value`` (the paper's number, None for a qualitative claim), ``unit`` (of
``paper_value`` and of ``numbers[p]["ours"]``; None when dimensionless), ``tolerance`` and
``tolerance_kind`` (``"relative"``: ``|ours / paper − 1| ≤ tolerance``; ``"absolute"``:
``|ours − paper| ≤ tolerance``; both None where the verdict is a comparison of our own
numbers), ``criterion`` (what "agrees" means, in words), and per parameter set
``numbers[p]``: ``ours`` (the number compared with ``paper_value``, or None), ``deviation``
(``ours − paper_value``, or None), and the other numbers the verdict was computed from, each
under its own name.
"""

from __future__ import annotations

import re

import numpy as np

from antagonist.analysis.calibration import max_stiffness, max_viscosity
from antagonist.analysis.metrics import METRICS
from antagonist.analysis.stability import linearize
from antagonist.experiments.claims_control import add_controller_claims
from antagonist.experiments.paper_figures import fig2b_stiffness
from antagonist.experiments.runs import CASES, TABLE3_LOAD, Runs
from antagonist.model.equilibrium import solve_equilibrium
from antagonist.model.joint import joint_stiffness
from antagonist.model.paper import TABLE_1, TABLE_3
from antagonist.model.presets import preset

__all__ = ["VERDICTS", "paper_claims", "slug"]

#: The verdicts a row can carry, each with what it means.
VERDICTS = {
    "agrees": "our result matches the paper's value or claim within the stated tolerance",
    "differs": "our result does not match; the reason column says why",
}


def _fmt(x, digits=3) -> str:
    return f"{x:.{digits}g}"


def slug(text: str) -> str:
    """Lower-case letters, digits, hyphens and the dots of numbers: an id and an HTML anchor.

    >>> slug("Section 6.1: K* rises, Fig. 8")
    'section-6.1-k-rises-fig-8'
    """
    return re.sub(r"(?:[^a-z0-9.]|(?<![0-9])\.|\.(?![0-9]))+", "-", text.lower()).strip("-")


def _number(x):
    """Plain Python numbers (None, and lists and dicts of them kept) for JSON."""
    if x is None:
        return None
    if isinstance(x, dict):
        return {k: _number(v) for k, v in x.items()}
    if isinstance(x, list | tuple | np.ndarray):
        return [_number(v) for v in x]
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    return float(x)


def paper_claims(run: Runs) -> list[dict]:
    """Every number and claim the paper states, with ours for each parameter set and a verdict."""
    rows = []

    def add(
        section,
        quantity,
        paper,
        evaluate,
        *,
        criterion,
        paper_value=None,
        unit=None,
        tolerance=None,
        tolerance_kind=None,
    ):
        row = {
            "id": slug(f"{section} {quantity}"),
            "section": section,
            "quantity": quantity,
            "paper": paper,
            "paper_value": _number(paper_value),
            "unit": unit,
            "tolerance": _number(tolerance),
            "tolerance_kind": tolerance_kind,
            "criterion": criterion,
            "ours": {},
            "verdict": {},
            "reason": {},
            "numbers": {},
        }
        for p in run.params:
            value, ok, reason, numbers = evaluate(p)
            row["ours"][p], row["verdict"][p], row["reason"][p] = value, "agrees" if ok else "differs", reason
            ours = numbers.pop("ours", None)
            deviation = None if ours is None or paper_value is None else ours - paper_value
            row["numbers"][p] = {"ours": _number(ours), "deviation": _number(deviation)} | {
                k: _number(v) for k, v in numbers.items()
            }
        assert len({r["id"] for r in rows} | {row["id"]}) == len(rows) + 1, row["id"]
        rows.append(row)

    def k_max(p):
        plant = preset(p)
        k, at = max_stiffness(plant)
        rel = k / TABLE_1["K_max"] - 1
        wide = np.linspace(-np.pi / 2, np.pi / 2, 200_001)
        k_wide = joint_stiffness(plant, wide, 0.0, 1.0, 1.0)
        i = int(np.nanargmax(k_wide))
        return (
            f"{k:.1f} Nm/rad at α = {at:.3f} rad",
            abs(rel) <= 0.02,
            f"{100 * rel:+.1f} %; not traced to a misprint (over [−π/2, π/2] the largest K is "
            f"{k_wide[i]:.1f} at {wide[i]:.3f} rad, outside the working range)",
            {"ours": k, "relative_deviation": rel, "alpha": at, "K_max_wide": k_wide[i], "alpha_wide": wide[i]},
        )

    add(
        "Table 1",
        "K_max, max co-activation, low velocity",
        "35 Nm/rad",
        k_max,
        paper_value=TABLE_1["K_max"],
        unit="Nm/rad",
        tolerance=0.02,
        tolerance_kind="relative",
        criterion="within 2 % of the paper's value",
    )

    def b_max(p):
        b, at = max_viscosity(preset(p))
        rel = b / TABLE_1["B_max"] - 1
        ok = abs(rel) <= 0.02
        reason = (
            "V_max fitted to this value (the calibrated preset)"
            if p == "calibrated"
            else f"{TABLE_1['B_max'] / b:.1f}× lower: the printed V_max = 150 m/s (docs/model.md)"
        )
        return (f"{b:.3g} Nms/rad at α = {at:.3f} rad", ok, reason, {"ours": b, "relative_deviation": rel, "alpha": at})

    add(
        "Table 1",
        "B_max, max co-activation, low velocity",
        "4 Nms/rad",
        b_max,
        paper_value=TABLE_1["B_max"],
        unit="Nms/rad",
        tolerance=0.02,
        tolerance_kind="relative",
        criterion="within 2 % of the paper's value",
    )

    for case in CASES:
        a1, a2_paper = TABLE_3["cases"][case]

        def a2_eval(p, a1=a1, a2_paper=a2_paper):
            eq = solve_equilibrium(preset(p), TABLE_3["alpha_star"], a1=a1, **TABLE3_LOAD)
            d = eq.a2 - a2_paper
            return (
                f"{eq.a2:.3f}",
                eq.feasible and abs(d) <= 0.01,
                f"{d:+.3f}: the paper rounds; needs the load mass's weight in τ_G (docs/model.md)",
                {"ours": eq.a2, "a1": a1, "feasible": eq.feasible},
            )

        add(
            "Table 3",
            f"a2 for a1 = {a1:g} ({case})",
            f"{a2_paper:g}",
            a2_eval,
            paper_value=a2_paper,
            tolerance=0.01,
            tolerance_kind="absolute",
            criterion="a feasible equilibrium with a2 within 0.01 of the paper's value",
        )

    def stable_all(p):
        ok = []
        for case in CASES:
            eq = solve_equilibrium(preset(p), TABLE_3["alpha_star"], a1=TABLE_3["cases"][case][0], **TABLE3_LOAD)
            ok.append(linearize(preset(p), eq.alpha, eq.a1, eq.a2, **TABLE3_LOAD))
        zetas = ", ".join(f"{lin.damping_ratio:.3f}" for lin in ok)
        return (
            f"stable in all three (ζ = {zetas})",
            all(lin.stable for lin in ok),
            "linearisation at α* (both one-sided Jacobians)",
            {
                "damping_ratio": {c: lin.damping_ratio for c, lin in zip(CASES, ok, strict=True)},
                "stable": {c: lin.stable for c, lin in zip(CASES, ok, strict=True)},
            },
        )

    add(
        "Section 4",
        "α* is a stable equilibrium in all analysed cases",
        "stable",
        stable_all,
        criterion="the linearisation at α* is stable for low, medium and high co-activation",
    )

    def rms(res, lo=0.0, hi=5.0):
        m = (res.time >= lo) & (res.time <= hi)
        return float(np.sqrt(np.mean((res.alpha[m] - TABLE_3["alpha_star"]) ** 2)))

    def ordering(p):
        r = [rms(run.fig3(c, p)) for c in CASES]
        return (
            f"RMS |α − α*| = {', '.join(_fmt(x) for x in r)} rad",
            r[0] > r[1] > r[2],
            "low > medium > high over the 5 s" if r[0] > r[1] > r[2] else "order broken",
            {"rms_rad": dict(zip(CASES, r, strict=True))},
        )

    add(
        "Section 4",
        "oscillations decrease with co-activation (Fig. 3a-c)",
        "low > medium > high",
        ordering,
        criterion="RMS |α − α*| over 0 to 5 s: low > medium > high",
    )

    def peak(res, lo, hi):
        m = (res.time >= lo) & (res.time < hi)
        return float(np.abs(res.alpha[m] - TABLE_3["alpha_star"]).max())

    def low_impulse(p):
        # Against the same run without the impulse: are the oscillations after t = 2 s larger?
        res, free = run.fig3("low", p), run.fig3_without_impulse("low", p)
        with_i, without = peak(res, 2.0, 5.0), peak(free, 2.0, 5.0)
        return (
            f"peak |α − α*| after 2 s: {with_i:.3f} rad with the impulse, {without:.3f} without",
            with_i > without,
            "against the same run without the impulse",
            {"ours": with_i, "without_impulse": without},
        )

    add(
        "Section 4",
        "low: the impulse makes the oscillations higher",
        "higher",
        low_impulse,
        unit="rad",
        criterion="peak |α − α*| after 2 s is larger than in the same run without the impulse",
    )

    def medium_impulse(p):
        lo, med = peak(run.fig3("low", p), 2.0, 5.0), peak(run.fig3("medium", p), 2.0, 5.0)
        return (
            f"max |α − α*| after 2 s: {med:.3f} rad (low: {lo:.3f})",
            med < lo,
            "medium against low",
            {"ours": med, "low": lo},
        )

    add(
        "Section 4",
        "medium: the impulse has a slighter effect",
        "slighter than low",
        medium_impulse,
        unit="rad",
        criterion="peak |α − α*| after 2 s is smaller than with low co-activation",
    )

    def settles(p):
        res = run.fig3("high", p)
        phase = res.summary().phases[0]
        ok = phase.settled_at is not None and phase.settled_at < TABLE_3["impulse_time"]
        text = f"within ±0.02 rad from t = {phase.settled_at:.2f} s" if ok else "not settled by t = 2 s"
        zeta = METRICS["damping_ratio_linear"].compute(res.scenario)
        reason = (
            f"linearised damping ratio {zeta:.2f}"
            if ok
            else f"barely damped (linearised ζ = {zeta:.3f}): still swinging {res.summary().final_swing:.2f} rad "
            f"p-p over the last {res.summary().final_swing_window:g} s"
        )
        numbers = {
            "ours": phase.settled_at,
            "limit": TABLE_3["impulse_time"],
            "damping_ratio": zeta,
            "final_swing_rad": res.summary().final_swing,
        }
        return text, ok, reason, numbers

    add(
        "Section 4",
        "high: reaches the equilibrium after 2 s",
        "settled by 2 s",
        settles,
        unit="s",
        criterion="within ±0.02 rad of α* before the impulse at 2 s",
    )

    def small_perturbation(p):
        d = peak(run.fig3("high", p), 2.0, 5.0)
        return f"max |α − α*| after 2 s: {d:.3f} rad", d < 0.1, "small: below 0.1 rad", {"ours": d, "limit": 0.1}

    add(
        "Section 4",
        "high: the impulse produces a small perturbation",
        "small",
        small_perturbation,
        unit="rad",
        criterion="peak |α − α*| after 2 s below 0.1 rad",
    )

    def jump(p):
        alpha, stiffness = fig2b_stiffness(preset(p))
        k = stiffness[1.0]
        i = int(np.argmax(np.abs(np.diff(k))))
        at = 0.5 * (alpha[i] + alpha[i + 1])
        return (
            f"jump at α = {at:.3f} rad",
            abs(at - 0.8) < 0.05,
            "where M2 leaves its active force-length curve",
            {"ours": at},
        )

    add(
        "Fig. 2b",
        "stiffness jumps near α ≈ 0.8 rad",
        "≈ 0.8 rad",
        jump,
        paper_value=0.8,
        unit="rad",
        tolerance=0.05,
        tolerance_kind="absolute",
        criterion="the largest step of K(α) at full co-activation lies within 0.05 rad of 0.8 rad",
    )

    add_controller_claims(add, run)
    return rows
