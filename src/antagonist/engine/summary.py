"""A run's one-screen summary: :class:`RunSummary` and its :class:`PhaseSummary` phases."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from antagonist.inputs.loads import load_onsets

if TYPE_CHECKING:
    from antagonist.engine.results import SimulationResult

__all__ = ["SETTLING_BAND", "SUMMARY_UNITS", "PhaseSummary", "RunSummary", "limit_excursions", "settling_time"]

#: Unit of each field of :meth:`RunSummary.as_dict` and of its phases (those without one
#: are dimensionless or text).
SUMMARY_UNITS = {
    "duration": "s",
    "final_alpha": "rad",
    "final_omega": "rad/s",
    "alpha_min": "rad",
    "alpha_min_time": "s",
    "alpha_max": "rad",
    "alpha_max_time": "s",
    "omega_max_abs": "rad/s",
    "target": "rad",
    "band": "rad",
    "final_swing": "rad",
    "final_swing_window": "s",
    "limit_max_penetration": "rad",
    "limit_contact_time": "s",
    "stiffness_min": "Nm/rad",
    "stiffness_max": "Nm/rad",
    "adaptation_max": "Nm/rad",
    "start": "s",
    "end": "s",
    "settled_at": "s",
    "peak_deviation": "rad",
    "k_star_max": "Nm/rad",
    "k_star_s_max": "Nm/rad",
}

#: Band around the target angle used for settling [rad].
SETTLING_BAND = 0.02
#: How long the deviation must stay in the band before the end of the record to count as settled [s].
SETTLING_DWELL = 0.2


def limit_excursions(alpha: np.ndarray, joint) -> tuple[int, np.ndarray]:
    """Entries into a joint stop, and the penetration past the working range [rad] at each sample."""
    pen = np.maximum(alpha - joint.alpha_max, 0) + np.maximum(joint.alpha_min - alpha, 0)
    touching = pen > 0
    return int(np.count_nonzero(touching[1:] & ~touching[:-1]) + int(touching[0])), pen


def settling_time(
    time: np.ndarray, deviation: np.ndarray, band: float = SETTLING_BAND, dwell: float = SETTLING_DWELL
) -> float | None:
    """The first time from which |deviation| stays within ``band`` to the end of the record.

    None if it never does, or only in the last ``dwell`` seconds (too short to call settled).
    """
    outside = np.flatnonzero(np.abs(deviation) > band)
    if outside.size == 0:
        return float(time[0])
    if outside[-1] == deviation.size - 1:
        return None
    settled = float(time[outside[-1] + 1])
    return settled if time[-1] - settled >= dwell else None


@dataclass(frozen=True)
class PhaseSummary:
    """One phase of a run, from one load onset to the next.

    ``settled_at`` is the first time from which the deviation stays within the settling
    band until the phase ends (None: never); ``peak_deviation`` the largest deviation. The
    deviation is |α − α*| in open loop and the controller's |e| in closed loop, where the
    phase also reports the largest K* and K*_S [Nm/rad].
    """

    start: float
    end: float
    settled_at: float | None
    peak_deviation: float
    k_star_max: float | None = None
    k_star_s_max: float | None = None


@dataclass(frozen=True)
class RunSummary:
    """The numbers a user wants first from a run."""

    name: str
    description: str
    params: str
    duration: float
    closed_loop: bool
    final_alpha: float
    final_omega: float
    alpha_min: float
    alpha_min_time: float
    alpha_max: float
    alpha_max_time: float
    omega_max_abs: float
    target: float | None
    band: float
    phases: tuple[PhaseSummary, ...]
    final_swing: float
    final_swing_window: float
    limit_contacts: int
    limit_max_penetration: float
    limit_contact_time: float
    stiffness_min: float
    stiffness_max: float
    gains: str | None
    adaptation_gain: float | None
    adaptation_max: float | None
    saturated_fraction: float
    wall_time: float

    @classmethod
    def of(cls, res: SimulationResult, band: float = SETTLING_BAND) -> RunSummary:
        sc = res.scenario
        t, alpha = res.time, res.alpha
        closed = "error" in res.signals
        target = sc.alpha_star
        dev = np.abs(res.error) if closed else np.abs(alpha - (target if target is not None else alpha[-1]))
        onsets = set(load_onsets(sc.loads))
        if closed:  # reference changes start phases too (Fig. 7's stiffness step, Fig. 8's hold)
            onsets |= {p.start for ref in (sc.activation.position, sc.activation.stiffness) for p in ref.pieces}
        edges = [0.0, *sorted(s for s in onsets if 0 < s < sc.duration), sc.duration]
        phases = []
        for a, b in itertools.pairwise(edges):
            m = (t >= a) & ((t < b) if b < sc.duration else (t <= b))
            if not m.any():
                continue
            tt, dd = t[m], dev[m]
            settled = settling_time(tt, dd, band)
            extra = (
                {"k_star_max": float(res.k_star[m].max()), "k_star_s_max": float(res.k_star_s[m].max())}
                if (closed)
                else {}
            )
            phases.append(PhaseSummary(float(a), float(b), settled, float(dd.max()), **extra))
        window = min(1.0, sc.duration / 5)
        last = t >= t[-1] - window
        pj = sc.plant.joint
        contacts, pen = limit_excursions(alpha, pj)
        touching = pen > 0
        dt = np.diff(t, append=t[-1])
        saturated = (res.a1 >= 1.0) | (res.a2 >= 1.0)
        spec = sc.activation if closed else None
        return cls(
            name=sc.name,
            description=sc.description,
            params=sc.params_label,
            duration=sc.duration,
            closed_loop=closed,
            final_alpha=float(alpha[-1]),
            final_omega=float(res.omega[-1]),
            alpha_min=float(alpha.min()),
            alpha_min_time=float(t[np.argmin(alpha)]),
            alpha_max=float(alpha.max()),
            alpha_max_time=float(t[np.argmax(alpha)]),
            omega_max_abs=float(np.abs(res.omega).max()),
            target=target,
            band=band,
            phases=tuple(phases),
            final_swing=float(np.ptp(alpha[last])),
            final_swing_window=float(window),
            limit_contacts=contacts if pj.limits.enabled else 0,
            limit_max_penetration=float(pen.max()),
            limit_contact_time=float(dt[touching].sum()),
            stiffness_min=float(res.stiffness.min()),
            stiffness_max=float(res.stiffness.max()),
            gains=spec.gains_label if spec else None,
            adaptation_gain=spec.gains.c_s if spec else None,
            adaptation_max=float(res.k_star_s.max()) if closed else None,
            saturated_fraction=float(np.mean(saturated)),
            wall_time=float(res.info.get("wall_time", float("nan"))),
        )

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in ("phases", "wall_time")}
        d["phases"] = [vars(p) for p in self.phases]
        return d

    def text(self) -> str:
        """A one-screen plain-text summary."""
        row = "  {:<15} {}".format
        lines = [
            f"{self.name}: {self.description}" if self.description else self.name,
            row(
                "parameters",
                f"{self.params}"
                + (f"; gains {self.gains}" if self.gains else "")
                + f"; {self.duration:g} s simulated in {self.wall_time:.2f} s",
            ),
            row("final state", f"alpha = {self.final_alpha:+.4f} rad, omega = {self.final_omega:+.4f} rad/s"),
            row(
                "alpha range",
                f"{self.alpha_min:+.4f} rad (t = {self.alpha_min_time:.3f} s) to "
                f"{self.alpha_max:+.4f} rad (t = {self.alpha_max_time:.3f} s)",
            ),
            row("max |omega|", f"{self.omega_max_abs:.3f} rad/s"),
            row("stiffness K", f"{self.stiffness_min:.3f} to {self.stiffness_max:.3f} Nm/rad"),
        ]
        if self.closed_loop:
            lines.append(
                row(
                    "adaptation",
                    f"K*_S up to {self.adaptation_max:.4g} Nm/rad (c_S = {self.adaptation_gain:g}"
                    f", gains '{self.gains}')",
                )
            )
            lines.append(row("saturation", f"a1 or a2 at 1 in {100 * self.saturated_fraction:.1f} % of the samples"))
            lines.append(row("phases", f"position error |e| (settled: within ±{self.band:g} rad for good):"))
        else:
            ref = f"{self.target:+.4f} rad (alpha_star)" if self.target is not None else "the final angle"
            lines.append(row("settling", f"within ±{self.band:g} rad of {ref}:"))
        for p in self.phases:
            when = f"settled at t = {p.settled_at:.3f} s" if p.settled_at is not None else "not settled"
            what = "|e|" if self.closed_loop else "|alpha - target|"
            text = f"    {p.start:7.3f}-{p.end:<7.3f} s  {when:<26} peak {what} = {p.peak_deviation:.4f} rad"
            if p.k_star_max is not None:
                text += f", max K* = {p.k_star_max:.3f} Nm/rad"
            lines.append(text)
        lines.append(
            row(
                "final swing",
                f"peak-to-peak alpha over the last {self.final_swing_window:g} s: {self.final_swing:.4f} rad",
            )
        )
        if self.limit_contacts:
            limits = (
                f"{self.limit_contacts} contact(s), {self.limit_contact_time:.3f} s in contact, "
                f"deepest {self.limit_max_penetration:.4f} rad past the range"
            )
        elif self.limit_max_penetration > 0:
            limits = f"off; the lever left the range by up to {self.limit_max_penetration:.4f} rad"
        else:
            limits = "no contact"
        lines.append(row("joint limits", limits))
        return "\n".join(lines)
