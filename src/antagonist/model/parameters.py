"""Parameters of the plant: muscles (Table 2), joint (Table 1) and joint limits.

Each component is a frozen dataclass whose fields carry their unit, their source and
their allowed range; construction validates every field and raises
:class:`~antagonist.errors.ValidationError` naming the field::

    >>> MuscleParams(l_off=0.0, w_l0=-0.08, f_max=800, k_p=2, p_l0=0.14,
    ...              v_max=150, n_n=1.8, k_v=5)
    Traceback (most recent call last):
    ...
    antagonist.errors.ValidationError: MuscleParams.w_l0: must be > 0 [m], got -0.08

Nested fields are addressed by key paths such as ``"extensor.v_max"`` or
``"joint.limits.stiffness"`` (:func:`replace_path`). Named parameter sets live in
:mod:`antagonist.model.presets`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from antagonist.errors import ValidationError
from antagonist.keypaths import parse_path
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.constants import MuscleConstants, PlantConstants
from antagonist.model.curves import FAMILIES, muscle_record
from antagonist.model.paper import TABLE_1, WORKING_RANGE
from antagonist.model.tendon import Tendon
from antagonist.validation import Bounds, Validated, check_number, param

__all__ = ["JointParams", "LimitParams", "MuscleParams", "PlantParams", "get_path", "replace_path"]

_POSITIVE = Bounds(gt=0.0)
_NON_NEGATIVE = Bounds(ge=0.0)


@dataclass(frozen=True)
class MuscleParams(Validated):
    """A Hill-type muscle, eqs. (2)-(5); values of Table 2.

    Eq. (2): F = (F_La(ΔL) · F_V(V) · a + F_Lp(ΔL)) · F_max.
    """

    l_off: float = param(unit="m", source="Table 2", doc="pre-stretch L_off", bounds=Bounds(gt=-1.0, lt=1.0))
    w_l0: float = param(unit="m", source="Table 2", doc="half width of the active F-L curve", bounds=_POSITIVE)
    f_max: float = param(unit="N", source="Table 2", doc="maximal isometric force", bounds=_POSITIVE)
    k_p: float = param(unit="", source="Table 2", doc="passive curve constant K_p", bounds=_NON_NEGATIVE)
    p_l0: float = param(unit="m", source="Table 2", doc="passive length scaling factor", bounds=_POSITIVE)
    v_max: float = param(
        unit="m/s", source="Table 2 (see MODEL.md 5.2)", doc="maximal shortening velocity", bounds=_POSITIVE
    )
    n_n: float = param(unit="", source="Table 2", doc="normalised force at V = -V_max", bounds=Bounds(ge=1.0))
    k_v: float = param(unit="", source="Table 2", doc="curvature constant of the F-V curve", bounds=_POSITIVE)
    optimal_fiber_length: float | None = param(
        None,
        unit="m",
        source="docs/model.md, curve families",
        doc="optimal fibre length L0 of the normalised curve families (l̃ = 1 + ΔL/L0); unset: "
        "√2 w_L0 over the width of the family's active curve at half force",
        bounds=_POSITIVE,
    )

    def constants(self) -> MuscleConstants:
        """The kernel record of the paper's curves (``PlantParams.curves = "paper"``)."""
        return MuscleConstants(self.l_off, self.w_l0, self.f_max, self.k_p, self.p_l0, self.v_max, self.n_n, self.k_v)


@dataclass(frozen=True)
class LimitParams(Validated):
    """Hard stops at the ends of the working range (MODEL.md 1; not in the paper).

    Outside [alpha_min, alpha_max] a unilateral spring-damper pushes the lever back:
    τ_stop = max(0, k·p + b·dp/dt) towards the range, p the penetration [rad]. It never
    pulls. With the defaults a 3 kg tip load hitting a stop at 5 rad/s penetrates about
    0.05 rad and rebounds with about half its speed.
    """

    enabled: bool = param(True, doc="model the joint stops at all")
    stiffness: float = param(
        5000.0, unit="Nm/rad", source="our choice (MODEL.md 1)", doc="stop stiffness k", bounds=_POSITIVE
    )
    damping: float = param(
        20.0, unit="Nms/rad", source="our choice (MODEL.md 1)", doc="stop damping b", bounds=_NON_NEGATIVE
    )


@dataclass(frozen=True)
class JointParams(Validated):
    """The lever on a pulley, Table 1 and section 2.1.

    Angle α = 0 with the lever horizontal, positive = flexion (up).
    """

    radius: float = param(TABLE_1["r"], unit="m", source="Table 1", doc="pulley radius r", bounds=_POSITIVE)
    inertia: float = param(
        TABLE_1["J"],
        unit="kg m^2",
        source="Table 1, Appendix A (m l²/3)",
        doc="moment of inertia J of the lever about the joint",
        bounds=_POSITIVE,
    )
    mass: float = param(TABLE_1["m"], unit="kg", source="Table 1", doc="lever mass m (at l/2)", bounds=_NON_NEGATIVE)
    length: float = param(TABLE_1["l"], unit="m", source="Table 1", doc="lever length l", bounds=_POSITIVE)
    g: float = param(9.81, unit="m/s^2", source="section 3", doc="gravitational acceleration", bounds=_NON_NEGATIVE)
    gravity: bool = param(True, source="MODEL.md 1", doc="include the gravity torque of eq. (7)")
    alpha_min: float = param(
        WORKING_RANGE[0], unit="rad", source="section 2.1", doc="lower end of the working range", bounds=Bounds()
    )
    alpha_max: float = param(
        WORKING_RANGE[1], unit="rad", source="section 2.1", doc="upper end of the working range", bounds=Bounds()
    )
    limits: LimitParams = param(LimitParams(), doc="hard stops at the ends of the working range")

    def _check(self):
        if not self.alpha_min < self.alpha_max:
            raise ValidationError(
                "JointParams.alpha_max", f"must be > alpha_min = {self.alpha_min:g} [rad], got {self.alpha_max:g}"
            )


@dataclass(frozen=True)
class PlantParams(Validated):
    """The whole plant: the joint, the extensor M1 and the flexor M2 (Fig. 1b)."""

    joint: JointParams = param(doc="lever, pulley and working range")
    extensor: MuscleParams = param(doc="muscle 1 (M1), lengthens as α grows")
    flexor: MuscleParams = param(doc="muscle 2 (M2), shortens as α grows")
    tip_mass: float = param(
        0.0,
        unit="kg",
        source="Table 3 (M_L; MODEL.md 5.1)",
        doc="point mass M_L at the lever tip: adds M_L l² to the inertia and its weight to τ_G",
        bounds=_NON_NEGATIVE,
    )
    activation_dynamics: ActivationDynamics = param(
        ActivationDynamics(), doc="excitation -> activation of both muscles (off: a = u, as in the paper)"
    )
    curves: str = param(
        "paper",
        source="docs/model.md, curve families",
        doc="muscle curve family of both muscles: 'paper' (eqs. 3-5), 'gaussian' (Thelen 2003), "
        "'millard2012' (OpenSim 4.6 defaults), 'degroote2016' (the 2016 paper's constants) or "
        "'degroote2016_opensim' (OpenSim 4.6's)",
        choices=tuple(FAMILIES),
    )
    tendon: Tendon = param(Tendon(), doc="the tendons in series with both muscles (rigid: as in the paper)")

    def constants(self, load_mass: float = 0.0) -> PlantConstants:
        """The kernel record for this plant; ``load_mass`` [kg] is added to its :attr:`tip_mass`.

        (``load_mass`` is the older spelling of a tip mass carried by a scenario's
        :class:`~antagonist.LoadMass` load; both add up.)
        """
        m_l = self.tip_mass + check_number("load_mass", load_mass, _NON_NEGATIVE, "kg")
        j = self.joint
        g = j.g if j.gravity else 0.0
        return PlantConstants(
            r=j.radius,
            extensor=muscle_record(self.curves, self.extensor),
            flexor=muscle_record(self.curves, self.flexor),
            inertia=j.inertia + m_l * j.length**2,
            gravity_moment=(j.mass * j.length / 2 + m_l * j.length) * g,
            length=j.length,
            alpha_min=j.alpha_min,
            alpha_max=j.alpha_max,
            limits_on=1.0 if j.limits.enabled else 0.0,
            limit_stiffness=j.limits.stiffness,
            limit_damping=j.limits.damping,
        )

    def replace(self, changes: dict[str, Any]) -> PlantParams:
        """A copy with the fields at the given key paths replaced (:func:`replace_path`)."""
        out = self
        for key, value in changes.items():
            out = replace_path(out, key, value)
        return out


def _split(path: str) -> list[str]:
    """The names of a dotted key path (:mod:`antagonist.keypaths`); parameter records have no lists."""
    if not isinstance(path, str) or not path:
        raise ValidationError(str(path) or "<empty>", "is not a key path like 'extensor.v_max'")
    try:
        parts = parse_path(path)
    except ValidationError:
        raise ValidationError(path, "is not a key path like 'extensor.v_max'") from None
    if any(isinstance(p, int) for p in parts):
        raise ValidationError(path, "parameters have no list indices; use a path like 'extensor.v_max'")
    return parts


def get_path(obj, path: str):
    """The value at a dotted key path inside nested parameter dataclasses."""
    value = obj
    for i, name in enumerate(_split(path)):
        if not dataclasses.is_dataclass(value) or name not in {f.name for f in dataclasses.fields(value)}:
            raise _unknown(value, path, i)
        value = getattr(value, name)
    return value


def replace_path(obj, path: str, value):
    """A copy of ``obj`` with the field at ``path`` set to ``value``, validated again.

    Raises
    ------
    ValidationError
        If the path names no field (the message lists the known ones) or the new value
        is out of range (the message names the full key path).
    """
    parts = _split(path)

    def rec(node, i):
        name = parts[i]
        if not dataclasses.is_dataclass(node) or name not in {f.name for f in dataclasses.fields(node)}:
            raise _unknown(node, path, i)
        current = getattr(node, name)
        if i < len(parts) - 1:
            new = rec(current, i + 1)
        elif dataclasses.is_dataclass(current) and not isinstance(value, type(current)):
            first = dataclasses.fields(current)[0].name
            raise ValidationError(path, f"names a group of parameters; set one of its fields, e.g. '{path}.{first}'")
        else:
            new = value
        try:
            return dataclasses.replace(node, **{name: new})
        except ValidationError as err:
            owner = f"{type(node).__name__}."
            if err.key.startswith(owner):  # this field, or a cross-field check of its group
                parent = ".".join(parts[:i])
                field = err.key[len(owner) :]
                raise ValidationError(f"{parent}.{field}" if parent else field, err.message) from None
            raise

    return rec(obj, 0)


def _unknown(node, path: str, i: int) -> ValidationError:
    parts = path.split(".")
    where = ".".join(parts[: i + 1])
    if dataclasses.is_dataclass(node):
        known = ", ".join(f.name for f in dataclasses.fields(node))
        return ValidationError(where, f"unknown parameter; known here: {known}")
    return ValidationError(where, "unknown parameter: its parent is a number, not a group")
