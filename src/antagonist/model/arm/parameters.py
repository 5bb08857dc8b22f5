"""Parameters of the two-joint arm: segments, joint stops, moment arms, the six muscles.

Source of the default arm: W. Li and E. Todorov (2004), "Iterative linear quadratic
regulator design for nonlinear biological movement systems", Proc. 1st Int. Conf. on
Informatics in Control, Automation and Robotics (ICINCO), pp. 222-229, section 4 (the
arm model, which takes its values from the force-field literature):

=====================  ==============  ===============  =======
segment                upper arm (1)   forearm (2)      unit
=====================  ==============  ===============  =======
length l               0.30            0.33             m
mass m                 1.4             1.0              kg
centre of mass s       0.11            0.16             m (from the proximal joint)
inertia I              0.025           0.045            kg m²
=====================  ==============  ===============  =======

Li & Todorov's mass matrix has a1 = I1 + I2 + m2 l1², a2 = m2 l1 s2, a3 = I2, which is the
exact two-link mass matrix when I1, I2 are the inertias about the proximal joints (the
shoulder and the elbow); we read them so (the inertias about the centres of mass are then
I − m s² = 0.00806 and 0.0194 kg m², both positive).

Muscles, in this order (:data:`MUSCLE_NAMES`): shoulder flexor, shoulder extensor, elbow
flexor, elbow extensor, biarticular flexor, biarticular extensor. Their maximal forces are
Li & Todorov's PCSA (18, 14, 22, 12, 5, 10 cm²) times 31.8 N/cm²: 572.4, 445.2, 699.6,
381.6, 159.0, 318.0 N (the same values as the six-muscle arm model of Van Wouwe et al.
2022, PLoS Comput Biol 18(6):e1009338, whose code carries them as ``Fiso``). Their
constant moment arms (Li & Todorov 2004) are, in cm, shoulder row (2.0, −2.0, 0, 0, 1.5,
−2.0) and elbow row (0, 0, 2.0, −2.0, 2.0, −1.5).

The muscles' curve constants are not Li & Todorov's (their curves are Brown et al.'s); the
arm uses the project's Hill muscle with our choices, stated at :func:`arm_muscle`.

Sign convention for muscle lengths (docs/model.md, "The two-joint arm"): with R_ji the
moment arm of muscle i about joint j (positive for a flexor), muscle i's length deviation
is ΔL_i(q) = L_off,i − Σ_j ∫_{q_ref,j}^{q_j} R_ji(s) ds, so that R_ji = −∂ΔL_i/∂q_j (virtual
work: τ_j = Σ_i R_ji F_i) and its shortening velocity is V_i = Σ_j R_ji q̇_j. The one-joint
model is the case R = (−r, +r): ΔL_1 = L_off,1 + r α, ΔL_2 = L_off,2 − r α (eq. 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from antagonist.errors import ValidationError
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.arm.kernels import ArmConstants
from antagonist.model.curves import FAMILIES, muscle_record
from antagonist.model.parameters import LimitParams, MuscleParams
from antagonist.model.tendon import Tendon
from antagonist.validation import Bounds, Validated, param

__all__ = ["MUSCLE_NAMES", "ArmLimits", "ArmParams", "ArmSegments", "MomentArms", "arm_muscle", "li_todorov_arm"]

_POSITIVE = Bounds(gt=0.0)
_SOURCE = "Li & Todorov 2004, section 4"

#: The six muscles, in the order of the moment-arm matrix's columns and of every activation vector.
MUSCLE_NAMES = (
    "shoulder_flexor",
    "shoulder_extensor",
    "elbow_flexor",
    "elbow_extensor",
    "biarticular_flexor",
    "biarticular_extensor",
)

#: Maximal isometric forces [N]: PCSA [cm²] x 31.8 N/cm² (Li & Todorov 2004).
LI_TODOROV_F_MAX = tuple(round(p * 31.8, 1) for p in (18.0, 14.0, 22.0, 12.0, 5.0, 10.0))
#: Constant moment arms [m] about the shoulder and the elbow (Li & Todorov 2004).
LI_TODOROV_MOMENT_ARMS = ((0.020, -0.020, 0.0, 0.0, 0.015, -0.020), (0.0, 0.0, 0.020, -0.020, 0.020, -0.015))


@dataclass(frozen=True)
class ArmSegments(Validated):
    """The two rigid links (upper arm 1, forearm 2) and gravity; values of Li & Todorov 2004."""

    upper_length: float = param(0.30, unit="m", source=_SOURCE, doc="upper-arm length l1", bounds=_POSITIVE)
    forearm_length: float = param(0.33, unit="m", source=_SOURCE, doc="forearm-and-hand length l2", bounds=_POSITIVE)
    upper_mass: float = param(1.4, unit="kg", source=_SOURCE, doc="upper-arm mass m1", bounds=_POSITIVE)
    forearm_mass: float = param(1.0, unit="kg", source=_SOURCE, doc="forearm-and-hand mass m2", bounds=_POSITIVE)
    upper_com: float = param(
        0.11, unit="m", source=_SOURCE, doc="shoulder to upper-arm centre of mass s1", bounds=_POSITIVE
    )
    forearm_com: float = param(
        0.16, unit="m", source=_SOURCE, doc="elbow to forearm centre of mass s2", bounds=_POSITIVE
    )
    upper_inertia: float = param(
        0.025, unit="kg m^2", source=_SOURCE, doc="upper-arm inertia I1 about the shoulder", bounds=_POSITIVE
    )
    forearm_inertia: float = param(
        0.045, unit="kg m^2", source=_SOURCE, doc="forearm inertia I2 about the elbow", bounds=_POSITIVE
    )
    gravity: bool = param(
        False,
        source="docs/model.md, the two-joint arm",
        doc="vertical plane with gravity along −y (default: horizontal)",
    )
    g: float = param(
        9.81, unit="m/s^2", source="standard gravity", doc="gravitational acceleration", bounds=Bounds(ge=0.0)
    )

    def _check(self):
        for seg in ("upper", "forearm"):
            length, com = getattr(self, f"{seg}_length"), getattr(self, f"{seg}_com")
            if com > length:
                raise ValidationError(
                    f"ArmSegments.{seg}_com", f"must be <= {seg}_length = {length:g} [m], got {com:g}"
                )
            mass, inertia = getattr(self, f"{seg}_mass"), getattr(self, f"{seg}_inertia")
            if inertia < mass * com**2:
                raise ValidationError(
                    f"ArmSegments.{seg}_inertia",
                    f"must be >= {seg}_mass * {seg}_com² = {mass * com**2:g} [kg m^2] (it is taken about the "
                    f"proximal joint), got {inertia:g}",
                )


@dataclass(frozen=True)
class ArmLimits(Validated):
    """The joints' working ranges and their hard stops (as :class:`LimitParams` does it for one joint).

    Default ranges: shoulder 0-140°, elbow 0-160°, the ranges of MotorNet's two-joint arm
    (Codol et al. 2024, eLife 12:RP88591). Past an end a unilateral spring-damper pushes
    the joint back, τ = max(0, k p + b dp/dt), p the penetration (MODEL.md 1).
    """

    shoulder_min: float = param(0.0, unit="rad", source="MotorNet", doc="shoulder lower stop", bounds=Bounds())
    shoulder_max: float = param(math.radians(140.0), unit="rad", source="MotorNet", doc="shoulder upper stop")
    elbow_min: float = param(0.0, unit="rad", source="MotorNet", doc="elbow lower stop", bounds=Bounds())
    elbow_max: float = param(math.radians(160.0), unit="rad", source="MotorNet", doc="elbow upper stop")
    stops: LimitParams = param(LimitParams(), doc="stiffness and damping of the stops (both joints), or none")

    def _check(self):
        for joint in ("shoulder", "elbow"):
            lo, hi = getattr(self, f"{joint}_min"), getattr(self, f"{joint}_max")
            if not lo < hi:
                raise ValidationError(f"ArmLimits.{joint}_max", f"must be > {joint}_min = {lo:g} [rad], got {hi:g}")


_ARM = Bounds(gt=-0.2, lt=0.2)


@dataclass(frozen=True)
class MomentArms(Validated):
    """The moment-arm matrix R(q) (2 x 6): R_ji(q_j) = R0_ji + R1_ji cos q_j [m].

    Row j is the joint (shoulder, elbow), column i the muscle (:data:`MUSCLE_NAMES`);
    positive entries flex the joint. R0 is Li & Todorov 2004's constant matrix; the cosine
    terms R1 (default 0: constant arms) are the option of angle-dependent arms. Each entry
    depends on its own joint's angle only, so the arms are the gradient of the muscle
    lengths (ΔL_i = L_off,i − Σ_j [R0_ji (q_j − q_ref,j) + R1_ji (sin q_j − sin q_ref,j)]) and
    the passive muscles are conservative. ``reference_posture`` is the posture where every
    muscle's length deviation equals its L_off.
    """

    shoulder: tuple[float, ...] = param(
        LI_TODOROV_MOMENT_ARMS[0], unit="m", source=_SOURCE, doc="R0 about the shoulder, per muscle", bounds=_ARM
    )
    elbow: tuple[float, ...] = param(
        LI_TODOROV_MOMENT_ARMS[1], unit="m", source=_SOURCE, doc="R0 about the elbow, per muscle", bounds=_ARM
    )
    shoulder_cos: tuple[float, ...] = param(
        (0.0,) * 6, unit="m", source="docs/model.md, the two-joint arm", doc="R1 about the shoulder", bounds=_ARM
    )
    elbow_cos: tuple[float, ...] = param(
        (0.0,) * 6, unit="m", source="docs/model.md, the two-joint arm", doc="R1 about the elbow", bounds=_ARM
    )
    reference_posture: tuple[float, ...] = param(
        (math.pi / 4, math.pi / 2),
        unit="rad",
        source="our choice: mid-workspace",
        doc="(shoulder, elbow) angles where ΔL_i = L_off,i",
        bounds=Bounds(),
    )

    def _check(self):
        for name in ("shoulder", "elbow", "shoulder_cos", "elbow_cos"):
            if len(getattr(self, name)) != len(MUSCLE_NAMES):
                raise ValidationError(f"MomentArms.{name}", f"must list 6 moment arms, got {len(getattr(self, name))}")
        if len(self.reference_posture) != 2:
            raise ValidationError("MomentArms.reference_posture", "must be (shoulder, elbow) [rad]")


def arm_muscle(f_max: float, **changes) -> MuscleParams:
    """One arm muscle: the maximal force ``f_max`` [N] of Li & Todorov, the rest our choices.

    Defaults (docs/model.md, "The two-joint arm"): w_L0 = 0.05 m (the active curve spans
    ±2.5 rad of a 2 cm moment arm); L_off = −0.025 m, half that width short of optimal at the
    reference posture, so that each muscle works on the ascending limb over the working
    range and its stiffness is positive, as the paper's flexor does (L_off/w_L0 = −0.58
    there, −0.5 here); K_p = 2 and p_L0 = 0.08 m (Table 2, M2); V_max = 1 m/s, about ten
    optimal fibre lengths per second for fibres of about 10 cm (Zajac 1989); N_n = 1.8 and
    K_v = 5 (Table 2).
    """
    values = {"l_off": -0.025, "w_l0": 0.05, "f_max": f_max, "k_p": 2.0, "p_l0": 0.08, "v_max": 1.0, "n_n": 1.8}
    values["k_v"] = 5.0
    values.update(changes)
    return MuscleParams(**values)


def _default_muscles() -> tuple[MuscleParams, ...]:
    return tuple(arm_muscle(f) for f in LI_TODOROV_F_MAX)


@dataclass(frozen=True)
class ArmParams(Validated):
    """The whole arm: segments, joint stops, moment arms and six muscles (:data:`MUSCLE_NAMES`).

    With ``activation_dynamics`` on, each muscle's activation a_i is a state that follows its
    excitation u_i by the one-joint model's law (:mod:`antagonist.model.activation_dynamics`,
    the same kernel and time constants for all six); the arm's state is then
    (q1, q2, q̇1, q̇2, a_1..a_6). With a compliant ``tendon`` each muscle is the one-joint
    model's fibre in series with that tendon (:mod:`antagonist.model.tendon`'s kernels, the
    same tendon for all six), and the six fibre length deviations ΔL_f,i are states too,
    after the activations.
    """

    segments: ArmSegments = param(ArmSegments(), doc="the two links and gravity")
    limits: ArmLimits = param(ArmLimits(), doc="working ranges and hard stops of both joints")
    moment_arms: MomentArms = param(MomentArms(), doc="the moment-arm matrix R(q)")
    muscles: tuple[MuscleParams, ...] = param(_default_muscles(), doc="the six muscles, in MUSCLE_NAMES order")
    curves: str = param(
        "paper",
        source="docs/model.md, curve families",
        doc="muscle curve family of all six muscles (as PlantParams.curves)",
        choices=tuple(FAMILIES),
    )
    activation_dynamics: ActivationDynamics = param(
        ActivationDynamics(),
        source="docs/model.md, the two-joint arm",
        doc="excitation -> activation of all six muscles, as PlantParams.activation_dynamics (off: a = u)",
    )
    tendon: Tendon = param(
        Tendon(),
        source="docs/model.md, the two-joint arm",
        doc="a compliant tendon in series with each of the six muscles, as PlantParams.tendon (off: rigid)",
    )

    def _check(self):
        if len(self.muscles) != len(MUSCLE_NAMES):
            raise ValidationError("ArmParams.muscles", f"must list 6 muscles ({', '.join(MUSCLE_NAMES)}), got "
                                  f"{len(self.muscles)}")  # fmt: skip

    def constants(self) -> ArmConstants:
        """The kernel record of this arm."""
        s, lim, r = self.segments, self.limits, self.moment_arms
        return ArmConstants(
            l1=s.upper_length,
            l2=s.forearm_length,
            m1=s.upper_mass,
            m2=s.forearm_mass,
            s1=s.upper_com,
            s2=s.forearm_com,
            i1=s.upper_inertia,
            i2=s.forearm_inertia,
            g=s.g if s.gravity else 0.0,
            q1_min=lim.shoulder_min,
            q1_max=lim.shoulder_max,
            q2_min=lim.elbow_min,
            q2_max=lim.elbow_max,
            limits_on=1.0 if lim.stops.enabled else 0.0,
            limit_stiffness=lim.stops.stiffness,
            limit_damping=lim.stops.damping,
            r0=tuple(r.shoulder) + tuple(r.elbow),
            r1=tuple(r.shoulder_cos) + tuple(r.elbow_cos),
            q1_ref=r.reference_posture[0],
            q2_ref=r.reference_posture[1],
            muscles=tuple(muscle_record(self.curves, m) for m in self.muscles),
        )


def li_todorov_arm(**changes) -> ArmParams:
    """The default arm (Li & Todorov 2004 segments, moment arms and maximal forces), with ``changes`` to its fields."""
    return ArmParams(**changes)
