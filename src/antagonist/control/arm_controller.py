"""The two-joint arm's controller: its parameters, references and gains (docs/controller.md, "The arm's controller").

:class:`ArmControllerSpec` is what :func:`~antagonist.engine.arm.simulate_arm` takes as
``controller``; the compiled sample is :func:`~antagonist.control.arm_kernels.arm_controller_step_kernel`.
The references are a sampled joint trajectory (:class:`ArmTrajectory`, e.g. a minimum-jerk
reach mapped to the joints by inverse kinematics, :func:`minimum_jerk_reach`) and one
stiffness reference K*_CNS(t) per joint. Gains come from :func:`arm_gains` (the paper's
scaled per joint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from antagonist.control.arm_kernels import BIARTICULAR_RULES, ArmLoopConstants
from antagonist.control.spec import ControllerGains, ControllerOptions, ControllerSpec, Reference, gain_preset
from antagonist.errors import ValidationError
from antagonist.model.arm import api
from antagonist.model.arm.parameters import ArmParams
from antagonist.model.paper import TABLE_1, TABLE_2
from antagonist.validation import Bounds, Validated, check_array, check_number, param

__all__ = [
    "ARM_MODES",
    "ArmControllerSpec",
    "ArmTrajectory",
    "CoactivationSchedule",
    "arm_gains",
    "gain_scales",
    "minimum_jerk_reach",
]

#: ``"joint"``: co-activation by each joint's stiffness PI; ``"matrix"``: from a schedule (wanted K_q).
ARM_MODES = ("joint", "matrix")
_CENTRE = (math.pi / 4, math.pi / 2)
_ANY = Bounds()


def _table(key, t, columns, width, unit):
    t = check_array(f"{key}.t", t, Bounds(ge=0.0), "s").reshape(-1)
    cols = [check_array(f"{key}.{name}", v, _ANY, unit) for name, v in columns]
    if t.size == 0 or t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
        raise ValidationError(f"{key}.t", "must start at 0 s and increase strictly")
    for (name, _), c in zip(columns, cols, strict=True):
        if c.shape != (t.size, width):
            raise ValidationError(f"{key}.{name}", f"must have shape ({t.size}, {width}), got {c.shape}")
    return np.ascontiguousarray(np.column_stack([t, *cols]))


@dataclass(frozen=True, eq=False)
class ArmTrajectory:
    """A sampled joint reference: times ``t`` (n,) [s] from 0, ``q`` (n, 2) [rad], ``qdot`` (n, 2) [rad/s].

    Interpolated linearly between samples, held after the last.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray

    def __post_init__(self):
        table = _table("trajectory", self.t, [("q", self.q), ("qdot", self.qdot)], 2, "rad")
        object.__setattr__(self, "_rows", table)

    @classmethod
    def hold(cls, q) -> ArmTrajectory:
        """Hold posture ``q`` (2,) [rad]."""
        return cls(np.zeros(1), np.reshape(np.asarray(q, dtype=float), (1, 2)), np.zeros((1, 2)))

    def table(self) -> np.ndarray:
        """Kernel table (n, 5): t, q1*, q2*, q̇1*, q̇2*."""
        return self._rows


@dataclass(frozen=True, eq=False)
class CoactivationSchedule:
    """Co-activations of the six muscles over time for the stiffness-matrix mode: ``t`` (n,) [s], ``a`` (n, 6)."""

    t: np.ndarray
    a: np.ndarray

    def __post_init__(self):
        table = _table("coactivation", self.t, [("a", self.a)], 6, "")
        if np.any(table[:, 1:] < 0.0) or np.any(table[:, 1:] > 1.0):
            raise ValidationError("coactivation.a", "must lie in [0, 1]")
        object.__setattr__(self, "_rows", table)

    def table(self) -> np.ndarray:
        """Kernel table (n, 7): t, c_0..c_5."""
        return self._rows


def minimum_jerk_reach(arm: ArmParams, start, offset, duration: float = 0.5, *, onset: float = 0.0,
                       dt: float = 1e-3) -> ArmTrajectory:  # fmt: skip
    """A straight hand movement from posture ``start`` [rad] by ``offset`` (2,) [m] with a minimum-jerk profile.

    x(t) = x0 + Δx (10 s³ − 15 s⁴ + 6 s⁵), s = (t − onset)/duration clipped to [0, 1] (Flash &
    Hogan 1985), sampled every ``dt`` [s] to the end; q(t) by inverse kinematics
    (:func:`~antagonist.model.arm.api.arm_inverse_kinematics`), q̇ = J⁻¹ ẋ.
    """
    duration = check_number("duration", duration, Bounds(gt=0.0), "s")
    onset = check_number("onset", onset, Bounds(ge=0.0), "s")
    dt = check_number("dt", dt, Bounds(gt=0.0, le=duration), "s")
    q0 = check_array("start", start, _ANY, "rad")
    dx = check_array("offset", offset, _ANY, "m")
    t = np.arange(round((onset + duration) / dt) + 1) * dt
    s = np.clip((t - onset) / duration, 0.0, 1.0)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    x = api.arm_hand_position(arm, q0) + shape[:, None] * dx
    q = api.arm_inverse_kinematics(arm, x)
    q[0] = q0
    xdot = rate[:, None] * dx
    qdot = np.linalg.solve(api.arm_jacobian(arm, q), xdot[..., None])[..., 0]
    return ArmTrajectory(t, q, qdot)


@dataclass(frozen=True)
class ArmControllerSpec(Validated):
    """The arm's controller: references, per-joint gains, the biarticular rule and the mode."""

    trajectory: ArmTrajectory = param(doc="joint reference q*(t), q̇*(t) [rad, rad/s]")
    stiffness: tuple[Reference, ...] = param(doc="K*_CNS(t) [Nm/rad] of the shoulder and the elbow")
    gains: tuple[ControllerGains, ...] = param(doc="Table 4's gains per joint (shoulder, elbow), e.g. arm_gains()")
    options: ControllerOptions = param(ControllerOptions(), doc="sample rate, offset sign, anti-windup, limit")
    biarticular: str = param(
        "mean",
        doc="what drives the biarticular pair: 'none' (held at 0), 'mean' (the mean of the two joints' "
        "commands to the muscles on its side) or 'coactivation' (both get the mean co-activation)",
        source="our choice (docs/controller.md, the arm's controller)",
        choices=BIARTICULAR_RULES,
    )
    mode: str = param(
        "joint",
        doc="'joint': co-activation by each joint's stiffness PI; 'matrix': from the schedule `coactivation`",
        choices=ARM_MODES,
    )
    coactivation: CoactivationSchedule | None = param(None, doc="co-activations over time (mode 'matrix')")
    load_offset: bool = param(
        True,
        doc="the compliant offset (12) acts on the measured load; false: the load only gates the adaptation (17) "
        "(a velocity-dependent load such as a curl field turns the offset into positive feedback)",
        source="docs/controller.md, the arm's controller",
    )
    feed_forward_origin: tuple[float, ...] = param(
        _CENTRE, unit="rad", doc="angles where the feed-forward c_ff (α* + Δα − origin) vanishes", bounds=_ANY
    )

    def _check(self):
        for name in ("stiffness", "gains", "feed_forward_origin"):
            if len(getattr(self, name)) != 2:
                raise ValidationError(f"ArmControllerSpec.{name}", "must hold 2 entries (shoulder, elbow)")
        if self.gains[0].window != self.gains[1].window:
            raise ValidationError("ArmControllerSpec.gains", "both joints must have the same adaptation window")
        o, default = self.options, ControllerOptions(sample_rate=self.options.sample_rate)
        for name in ("derivative", "algebraic_loop", "load_filter", "integral_start", "k_comp_activations",
                     "delay_spindle", "delay_load", "delay_stiffness", "delay_efferent"):  # fmt: skip
            if getattr(o, name) != getattr(default, name):
                raise ValidationError(
                    f"ArmControllerSpec.options.{name}",
                    f"the arm's controller supports only {getattr(default, name)!r}, got {getattr(o, name)!r}",
                )
        if (self.mode == "matrix") != (self.coactivation is not None):
            raise ValidationError("ArmControllerSpec.coactivation", "give a schedule exactly when mode = 'matrix'")
        for g in self.gains:
            ControllerSpec(Reference.constant(0.0), Reference.constant(0.0), gains=g, options=o)  # window vs rate

    def constants(self):
        """(per-joint ControllerConstants, ArmLoopConstants) as the kernels see them."""
        ccs = tuple(ControllerSpec(Reference.constant(0.0), Reference.constant(0.0), gains=g,
                                   options=self.options).constants() for g in self.gains)  # fmt: skip
        lc = ArmLoopConstants(float(BIARTICULAR_RULES.index(self.biarticular)), 1.0 if self.mode == "matrix" else 0.0,
                              *self.feed_forward_origin, 1.0 if self.load_offset else 0.0)  # fmt: skip
        return ccs, lc

    @property
    def window_samples(self) -> int:
        """Samples in the adaptation window T."""
        return max(1, round(self.gains[0].window * self.options.sample_rate))

    def coactivation_table(self) -> np.ndarray:
        return self.coactivation.table() if self.coactivation is not None else np.zeros((1, 7))


#: The paper's lever: inertia [kg m²] (Table 1), torque per unit activation [Nm] (pulley radius
#: times the mean F_max of M1 and M2, Table 2) and stiffness range [Nm/rad] (K_max, Table 1).
PAPER_LEVER = {
    "inertia": TABLE_1["J"],
    "torque": TABLE_1["r"] * 0.5 * (TABLE_2["M1"]["f_max"] + TABLE_2["M2"]["f_max"]),
    "stiffness": TABLE_1["K_max"],
}


def gain_scales(arm: ArmParams, posture=_CENTRE) -> dict[str, np.ndarray]:
    """The per-joint ratios :func:`arm_gains` scales by, at ``posture`` [rad].

    ``inertia``: M_jj(q) [kg m²]; ``torque``: mean |R_ji| F_max,i over joint j's mono-articular
    pair [Nm per unit activation]; ``stiffness``: K_q,jj with every muscle at full activation
    minus at rest [Nm/rad]; ``position``, ``pi``, ``adaptation``: the factors applied to c_pα, to
    c_pK and c_iK, and to c_S.
    """
    q = check_array("posture", posture, _ANY, "rad")
    m = api.arm_mass_matrix(arm, q)
    r = api.arm_moment_arms(arm, q)
    f = np.array([mu.f_max for mu in arm.muscles])
    torque = np.array([0.5 * (abs(r[j, 2 * j]) * f[2 * j] + abs(r[j, 2 * j + 1]) * f[2 * j + 1]) for j in (0, 1)])
    k = api.arm_joint_stiffness(arm, q, np.ones(6)) - api.arm_joint_stiffness(arm, q, np.zeros(6))
    inertia, stiffness = np.diag(m).copy(), np.diag(k).copy()
    p = PAPER_LEVER
    return {
        "inertia": inertia,
        "torque": torque,
        "stiffness": stiffness,
        "position": (inertia / p["inertia"]) * (p["torque"] / torque),
        "pi": p["stiffness"] / stiffness,
        "adaptation": stiffness / p["stiffness"],
    }


def arm_gains(arm: ArmParams, posture=_CENTRE, base: str = "sample-sum", *, c_ff_alpha: float = 0.0):
    """Per-joint gains (shoulder, elbow): the preset ``base``'s Table 4 gains scaled to each joint.

    Procedure (docs/controller.md, the arm's controller), at ``posture`` [rad]: c_pα times
    (M_jj / J_paper) (G_paper / G_j), so that the position loop has the paper's natural
    frequency and damping ratio on each joint (its stiffness c_pα c_p G over the inertia);
    c_pK and c_iK times S_paper / S_j, so that the stiffness PI has the paper's loop gain
    (S: the stiffness range of full co-activation); c_S times S_j / S_paper, so that the same
    error asks for the same share of the range; the spindle's c_p, c_d and the window as
    they are. ``c_ff_alpha`` [1/rad] replaces the feed-forward (0: the horizontal arm has no
    gravity to feed forward).
    """
    g = gain_preset(base)
    s = gain_scales(arm, posture)
    return tuple(
        ControllerGains(
            c_p=g.c_p,
            c_d=g.c_d,
            c_p_alpha=g.c_p_alpha * float(s["position"][j]),
            c_ff_alpha=c_ff_alpha,
            c_p_k=g.c_p_k * float(s["pi"][j]),
            c_i_k=g.c_i_k * float(s["pi"][j]),
            c_s=g.c_s * float(s["adaptation"][j]),
            window=g.window,
        )
        for j in (0, 1)
    )
