"""Run an arm scenario and write what ``antagonist run`` writes for it: named signals, units, a summary.

:func:`simulate_arm_scenario` is :func:`~antagonist.engine.arm.simulate_arm` called with the
scenario's values (nothing else: the same arrays, bit for bit). :class:`ArmScenarioResult`
holds the run and its signals at the scenario's ``sample_rate``: :data:`ARM_SIGNAL_UNITS`
names them (the joints' state, the hand, the six activations (with activation dynamics the
states a_i, and beside them the excitations ``u_<muscle>``; with compliant tendons the fibre
length deviations ``fibre_<muscle>``), the joint stiffness K_q and
the ellipse of the endpoint stiffness K_x = J⁻ᵀ K_q J⁻¹, both the closed form at rest at the
instantaneous posture and activations, without the hand field's force; with compliant tendons
each muscle's stiffness is its unit's series stiffness at the fibre state,
:func:`~antagonist.model.arm.tendon.arm_tendon_stiffness`), and
:meth:`ArmScenarioResult.summary` gives the final hand error and the maximum deviation from
the straight path.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from antagonist.engine.arm import simulate_arm
from antagonist.engine.results import _jsonable, write_columns
from antagonist.model.arm import api
from antagonist.model.arm.parameters import MUSCLE_NAMES
from antagonist.model.arm.stiffness import stiffness_ellipse
from antagonist.model.arm.tendon import arm_tendon_stiffness
from antagonist.outputs import write_text
from antagonist.scenario.arm import ArmScenario

__all__ = ["ARM_SIGNAL_UNITS", "ARM_SUMMARY_UNITS", "ArmScenarioResult", "simulate_arm_scenario"]

#: Every CSV column of an arm run and its unit ("" for activations).
ARM_SIGNAL_UNITS = {
    "time": "s",
    "q1": "rad",
    "q2": "rad",
    "qdot1": "rad/s",
    "qdot2": "rad/s",
    "hand_x": "m",
    "hand_y": "m",
    **{f"a_{m}": "" for m in MUSCLE_NAMES},
    "k11": "Nm/rad",
    "k12": "Nm/rad",
    "k22": "Nm/rad",
    "ellipse_major": "N/m",
    "ellipse_minor": "N/m",
    "ellipse_orientation": "rad",
}
#: Units of the summary's fields.
ARM_SUMMARY_UNITS = {
    "final_time": "s",
    "final_q1": "rad",
    "final_q2": "rad",
    "final_hand_x": "m",
    "final_hand_y": "m",
    "final_hand_error": "m",
    "max_deviation": "m",
    "max_hand_speed": "m/s",
}


def simulate_arm_scenario(sc: ArmScenario):
    """The scenario's run: an :class:`~antagonist.engine.arm.ArmRun` (open loop, one row per
    output sample) or an :class:`~antagonist.engine.arm_loop.ArmLoopRun` (one row per controller sample)."""
    if sc.controller is None:
        return simulate_arm(sc.arm, sc.q0, sc.qdot0, sc.activations, sc.duration, dt=sc.dt,
                            record_dt=1.0 / sc.sample_rate)  # fmt: skip
    return simulate_arm(sc.arm, sc.q0, sc.qdot0, duration=sc.duration, dt=sc.dt, controller=sc.controller,
                        hand_field=sc.field)  # fmt: skip


@dataclass(frozen=True, eq=False)
class ArmScenarioResult:
    """An arm scenario's run (:func:`simulate_arm_scenario`) and its signals (:data:`ARM_SIGNAL_UNITS`)."""

    scenario: ArmScenario
    run: object

    @classmethod
    def of(cls, sc: ArmScenario) -> ArmScenarioResult:
        """Run ``sc``."""
        return cls(sc, simulate_arm_scenario(sc))

    def activations(self) -> np.ndarray:
        """(n, 6) activations of the run's rows: the states with activation dynamics, else :meth:`excitations`."""
        if self.run.a is not None:
            return self.run.a
        return self.excitations()

    def excitations(self) -> np.ndarray:
        """(n, 6) commands of the run's rows: the controller's, or the held ones (u with activation dynamics)."""
        if hasattr(self.run, "activations"):
            return self.run.activations
        return np.broadcast_to(np.asarray(self.scenario.activations, dtype=float), (self.run.t.size, 6))

    def signal_units(self) -> dict[str, str]:
        """The CSV's columns and units: :data:`ARM_SIGNAL_UNITS`, with the excitations ``u_<muscle>``
        after the activations when the arm has activation dynamics, then the fibre length deviations
        ``fibre_<muscle>`` [m] when it has compliant tendons."""
        names = list(ARM_SIGNAL_UNITS)
        at = names.index(f"a_{MUSCLE_NAMES[-1]}") + 1
        extra = [f"u_{m}" for m in MUSCLE_NAMES] if self.run.a is not None else []
        extra += [f"fibre_{m}" for m in MUSCLE_NAMES] if self.run.fibres is not None else []
        names[at:at] = extra
        return {n: ARM_SIGNAL_UNITS.get(n, "m" if n.startswith("fibre_") else "") for n in names}

    def hand(self) -> np.ndarray:
        """(n, 2) hand position [m] (shoulder at the origin)."""
        return api.arm_hand_position(self.scenario.arm, self.run.q)

    def signals(self) -> dict[str, np.ndarray]:
        """The CSV's columns at the scenario's ``sample_rate`` (:meth:`signal_units`)."""
        r, arm = self.run, self.scenario.arm
        every = 1 if self.scenario.controller is None else round(
            self.scenario.controller.options.sample_rate / self.scenario.sample_rate)  # fmt: skip
        q, qdot, act = r.q[::every], r.qdot[::every], np.ascontiguousarray(self.activations()[::every])
        hand = api.arm_hand_position(arm, q)
        if r.fibres is None:
            k = api.arm_joint_stiffness(arm, q, act)  # at rest, as the endpoint ellipse
            ellipse = stiffness_ellipse(api.arm_endpoint_stiffness(arm, q, act))
        else:  # compliant tendons: each unit's series stiffness at its fibre state
            k, hand_k = arm_tendon_stiffness(arm, q, act, r.fibres[::every])
            ellipse = stiffness_ellipse(hand_k)
        out = {"time": r.t[::every], "q1": q[:, 0], "q2": q[:, 1], "qdot1": qdot[:, 0], "qdot2": qdot[:, 1],
               "hand_x": hand[:, 0], "hand_y": hand[:, 1]}  # fmt: skip
        out.update({f"a_{m}": act[:, i] for i, m in enumerate(MUSCLE_NAMES)})
        if r.a is not None:
            u = self.excitations()[::every]
            out.update({f"u_{m}": u[:, i] for i, m in enumerate(MUSCLE_NAMES)})
        if r.fibres is not None:
            out.update({f"fibre_{m}": r.fibres[::every, i] for i, m in enumerate(MUSCLE_NAMES)})
        out.update({"k11": k[:, 0, 0], "k12": k[:, 0, 1], "k22": k[:, 1, 1]})
        out.update({"ellipse_major": ellipse.major, "ellipse_minor": ellipse.minor,
                    "ellipse_orientation": ellipse.orientation})  # fmt: skip
        return out

    def summary(self) -> dict[str, float | None]:
        """Final state and hand; the hand's final error and maximum deviation (closed loop only, else None).

        ``final_hand_error``: |hand − target| at the end, the target the hand of the reference's
        last posture; ``max_deviation``: the largest distance of the hand from the straight
        segment from its start to the target, over the run (for a held posture, whose target
        is where the hand starts, the largest distance from it).
        """
        sc, r = self.scenario, self.run
        hand = self.hand()
        speed = np.linalg.norm(np.diff(hand, axis=0), axis=1) / np.diff(r.t) if r.t.size > 1 else np.zeros(1)
        out = {"final_time": float(r.t[-1]), "final_q1": float(r.q[-1, 0]), "final_q2": float(r.q[-1, 1]),
               "final_hand_x": float(hand[-1, 0]), "final_hand_y": float(hand[-1, 1]), "final_hand_error": None,
               "max_deviation": None, "max_hand_speed": float(speed.max())}  # fmt: skip
        target = sc.target_hand()
        if target is not None:
            out["final_hand_error"] = float(np.linalg.norm(hand[-1] - target))
            out["max_deviation"] = float(_distance_to_segment(hand, hand[0], target).max())
        return out

    def metadata(self) -> dict:
        """What the JSON holds: the scenario, the solver, units, the summary."""
        sc = self.scenario
        c = sc.controller
        loop = None
        if c is not None:
            loop = {"mode": c.mode, "biarticular": c.biarticular, "sample_rate": c.options.sample_rate,
                    "load_offset": c.load_offset}  # fmt: skip
            if sc.stiffness_matrix is not None:
                loop["stiffness_matrix"] = [list(row) for row in sc.stiffness_matrix]
        return {
            "scenario": sc.name,
            "description": sc.description,
            "kind": "arm",
            "params": sc.params_label,
            "duration": sc.duration,
            "solver": {"method": "rk4", "dt": sc.dt},
            "controller": loop,
            "field": None if sc.field is None else [list(row) for row in sc.field],
            "sample_rate": sc.sample_rate,
            "signal_units": self.signal_units(),
            "summary": self.summary(),
            "units": ARM_SUMMARY_UNITS,
        }

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`signals` as CSV, atomically."""
        return write_columns(Path(path), self.signals())

    def write_metadata(self, path: str | Path) -> Path:
        """Write :meth:`metadata` as indented JSON, atomically."""
        return write_text(path, json.dumps(_jsonable(self.metadata()), indent=2) + "\n")

    def summary_text(self) -> str:
        s = self.summary()
        lines = [f"{self.scenario.name} (two-joint arm, {self.scenario.params_label})",
                 f"  final q         {s['final_q1']:.4f}, {s['final_q2']:.4f} rad at t = {s['final_time']:g} s",
                 f"  final hand      ({s['final_hand_x']:.4f}, {s['final_hand_y']:.4f}) m"]  # fmt: skip
        if s["final_hand_error"] is not None:
            lines.append(f"  hand error      {s['final_hand_error'] * 1e3:.2f} mm at the end, "
                         f"max deviation {s['max_deviation'] * 1e3:.2f} mm")  # fmt: skip
        return "\n".join(lines)


def _distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] of each point of ``p`` (n, 2) from the segment a → b (a point if a = b)."""
    d = b - a
    length2 = float(d @ d)
    s = np.zeros(len(p)) if length2 == 0.0 else np.clip((p - a) @ d / length2, 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * d), axis=1)
