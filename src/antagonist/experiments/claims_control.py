"""The paper's claims about its controller (Sections 6.1 and 6.2, Figs. 7 and 8), with verdicts.

Part of :func:`antagonist.experiments.claims.paper_claims` (whose docstring describes the
rows): each claim is evaluated with the shipped gains and again with the paper's literal
adaptation gain.
"""

from __future__ import annotations

import numpy as np

from antagonist.experiments.runs import SHIPPED_GAINS, Runs
from antagonist.viz.figures import fig8_phases

__all__ = ["add_controller_claims"]


def add_controller_claims(add, run: Runs):
    """Add the controller's claims through ``add`` (see ``paper_claims``), for each gain set."""
    for gains in (SHIPPED_GAINS, "paper"):
        tag = "" if gains == SHIPPED_GAINS else " (literal c_S = 0.25)"

        def one_muscle(p, gains=gains):
            res = run.closed("fig7", p, gains)
            both = int(np.count_nonzero((res.a_alpha1 > 0) & (res.a_alpha2 > 0)))
            return f"{both} samples with both > 0", both == 0, "reciprocal inhibition (15)", {"ours": both}

        if gains == SHIPPED_GAINS:
            add(
                "Section 6.1",
                "the position controller activates one muscle at a time",
                "one at a time",
                one_muscle,
                paper_value=0,
                unit="samples",
                tolerance=0,
                tolerance_kind="absolute",
                criterion="no sample of Fig. 7 with both a_α1 > 0 and a_α2 > 0",
            )

            def summed(p):
                res = run.closed("fig7", p)
                err = max(
                    np.abs(res.a1 - np.clip(res.a_alpha1 + res.a_k, 0, 1)).max(),
                    np.abs(res.a2 - np.clip(res.a_alpha2 + res.a_k, 0, 1)).max(),
                )
                return (
                    f"max |a_i − sat(a_αi + a_K)| = {err:.0e}",
                    err == 0,
                    "the Renshaw cell sums and saturates",
                    {"ours": err},
                )

            add(
                "Section 6.1",
                "both muscles receive a_K; a_i = a_αi + a_K",
                "sum",
                summed,
                paper_value=0,
                tolerance=0,
                tolerance_kind="absolute",
                criterion="a_i equals sat(a_αi + a_K) exactly at every sample of Fig. 7",
            )

        def adapts7(p, gains=gains):
            res = run.closed("fig7", p, gains)
            k_s = float(res.k_star_s.max())
            return (
                f"K*_S up to {k_s:.3g} Nm/rad",
                k_s > 0.5,
                ("visible rise of K* under the load" if k_s > 0.5 else "invisible: K*_S < 0.01 (docs/controller.md)"),
                {"ours": k_s, "limit": 0.5},
            )

        add(
            "Section 6.1",
            "the adaptive block raises K* while the error is large" + tag,
            "K* rises",
            adapts7,
            unit="Nm/rad",
            criterion="the adaptive stiffness K*_S of Fig. 7 exceeds 0.5 Nm/rad",
        )

        def reduced(p, gains=gains):
            res = run.closed("fig7", p, gains)
            t = res.time
            before = np.ptp(res.alpha[(t >= 3.0 - np.pi / 2) & (t < 3.0)])
            after = np.ptp(res.alpha[t >= 6.0 - np.pi / 2])
            return (
                f"α peak-to-peak {before:.3f} → {after:.3f} rad",
                after < before,
                "over one load period before and after K* doubles",
                {"ours": after, "before": before},
            )

        add(
            "Section 6.1",
            "doubling K* reduces the load's effect on α" + tag,
            "reduced",
            reduced,
            unit="rad",
            criterion="α peak-to-peak over the last load period is below that before K* doubles at 3 s",
        )

        def kmax(res, lo, hi):
            m = (res.time >= lo) & (res.time < hi)
            return float(res.k_star[m].max())

        def k_cns(res, t):
            return float(res.scenario.activation.stiffness(t))

        def collision(p, gains=gains):
            res = run.closed("fig8", p, gains)
            start, stop, _ = fig8_phases(res.scenario)["collision"]
            k = kmax(res, start, stop)
            later = stop + 1.0
            back = float(res.k_star[np.searchsorted(res.time, later)])
            rises = k > 4.0 / 3.0 * k_cns(res, start)  # "rises": a third above the set-point
            return (
                f"max K* {k:.3g} Nm/rad, {back:.3g} at t = {later:g} s",
                rises and back == k_cns(res, later),
                f"rises in contact, K*_CNS = {k_cns(res, later):g} after"
                if rises
                else "no visible rise (docs/controller.md)",
                {"ours": k, "K_star_after": back, "K_cns_before": k_cns(res, start), "K_cns_after": k_cns(res, later)},
            )

        add(
            "Section 6.2",
            "K* rises at the collision and returns to K*_CNS" + tag,
            "rises, returns",
            collision,
            unit="Nm/rad",
            criterion="max K* in contact exceeds 4/3 of K*_CNS, and K* equals K*_CNS 1 s after the contact",
        )

        def frequency(p, gains=gains):
            res = run.closed("fig8", p, gains)
            (a, b, f_low), (c, d, f_high) = fig8_phases(res.scenario)["sine"]
            low, high = kmax(res, a, b), kmax(res, c, d)
            return (
                f"max K* {low:.3g} ({f_low:g} rad/s) vs {high:.3g} Nm/rad ({f_high:g} rad/s)",
                high > 2 * low,
                "compliant at low, stiff at high frequency" if high > 2 * low else "no contrast",
                {"ours": high, "low_frequency": low, "f_low_rad_s": f_low, "f_high_rad_s": f_high},
            )

        add(
            "Section 6.2",
            "K* stays low at 4 rad/s and rises at 40 rad/s" + tag,
            "low / high",
            frequency,
            unit="Nm/rad",
            criterion="max K* at the high frequency is more than twice that at the low frequency",
        )

        def pulses(p, gains=gains):
            res = run.closed("fig8", p, gains)
            starts = fig8_phases(res.scenario)["pulses"]
            ks = [kmax(res, s, s + 0.2) for s in starts]
            before = k_cns(res, starts[0])
            return (
                "max K* " + ", ".join(f"{k:.3g}" for k in ks) + " Nm/rad",
                min(ks) > 4.0 / 3.0 * before,
                f"K*_CNS = {before:g} before each pulse",
                {"ours": min(ks), "per_pulse": ks, "K_cns_before": before},
            )

        add(
            "Section 6.2",
            "K* rises at each torque pulse" + tag,
            "rises",
            pulses,
            unit="Nm/rad",
            criterion="max K* within 0.2 s of every pulse exceeds 4/3 of K*_CNS",
        )
