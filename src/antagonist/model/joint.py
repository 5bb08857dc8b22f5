"""The antagonistic joint: muscle forces, net torque (8), stiffness (9), viscosity, dynamics (7).

Two layers, one set of equations:

* scalar kernels (``*_kernel``), compiled with numba, taking a
  :class:`~antagonist.model.constants.PlantConstants` record; the simulation engines call these;
* the public functions below them, which take a :class:`~antagonist.model.parameters.PlantParams`
  and numpy arrays (broadcast together), validate their inputs and run the same kernels
  in a compiled loop.

Conventions (MODEL.md 1): α [rad], positive = flexion; ω = dα/dt [rad/s]; M1 = extensor,
M2 = flexor; ΔL_1 = L_off,1 + r α, ΔL_2 = L_off,2 − r α (eq. 1); shortening velocities
V_1 = −r ω, V_2 = r ω (eq. 6); τ = r (F_2 − F_1) is positive in flexion (eq. 8); the
load torque τ_L is positive when it pushes the lever down (eq. 7).
"""

from __future__ import annotations

import math

import numpy as np

from antagonist._jit import inline_kernel, kernel, loop_kernel
from antagonist.model.curves.families import (
    active_force_length,
    active_force_length_slope,
    force_velocity,
    force_velocity_slope,
    passive_force_length,
    passive_force_length_integral,
    passive_force_length_slope,
)
from antagonist.model.parameters import PlantParams
from antagonist.model.states import StateDecl
from antagonist.validation import Bounds, check_activation, check_array, check_number

__all__ = [
    "angular_acceleration",
    "gravity_torque",
    "joint_states",
    "joint_stiffness",
    "joint_viscosity",
    "limit_torque",
    "muscle_forces",
    "net_torque",
    "plausible_angle_range",
    "potential_energy",
]


# ----------------------------------------------------------------------------- kernels


@inline_kernel
def muscle_force_kernel(delta_l, v, a, m):
    """Muscle force F [N], eq. (2), for one muscle ``m`` (its curve family's record, e.g. MuscleConstants)."""
    active = active_force_length(delta_l, m) * force_velocity(v, m)
    return (active * a + passive_force_length(delta_l, m)) * m.f_max


@inline_kernel
def muscle_slope_parts_kernel(delta_l, v, m):
    """The parts of dF/dΔL of one muscle that do not depend on its activation: (active, passive),
    with dF/dΔL = (active · a + passive) F_max (:func:`slope_from_parts_kernel`)."""
    return active_force_length_slope(delta_l, m) * force_velocity(v, m), passive_force_length_slope(delta_l, m)


@inline_kernel
def slope_from_parts_kernel(active, passive, a, m):
    """dF/dΔL [N/m] at activation ``a`` from :func:`muscle_slope_parts_kernel`'s parts."""
    return (active * a + passive) * m.f_max


@kernel
def muscle_force_length_slope_kernel(delta_l, v, a, m):
    """dF/dΔL [N/m] of one muscle at fixed velocity and activation."""
    active, passive = muscle_slope_parts_kernel(delta_l, v, m)
    return slope_from_parts_kernel(active, passive, a, m)


@kernel
def muscle_force_velocity_slope_kernel(delta_l, v, a, side, m):
    """dF/dV [N s/m] of one muscle; ``side`` picks the one-sided value at V = 0."""
    slope = force_velocity_slope(v, side, m)
    return active_force_length(delta_l, m) * slope * a * m.f_max


@inline_kernel
def net_torque_kernel(alpha, omega, a1, a2, pc):
    """Net muscle torque τ = r (F_2 − F_1) [Nm], eqs. (1), (2), (6), (8)."""
    r = pc.r
    f1 = muscle_force_kernel(pc.extensor.l_off + r * alpha, -r * omega, a1, pc.extensor)
    f2 = muscle_force_kernel(pc.flexor.l_off - r * alpha, r * omega, a2, pc.flexor)
    return r * (f2 - f1)


@kernel
def joint_stiffness_kernel(alpha, omega, a1, a2, pc):
    """Joint stiffness K = −∂τ/∂α [Nm/rad], eq. (9).

    With dΔL_1/dα = r and dΔL_2/dα = −r, K = r² (dF_1/dΔL_1 + dF_2/dΔL_2), which is the
    printed (9) term by term.
    """
    return stiffness_from_parts_kernel(joint_stiffness_parts_kernel(alpha, omega, pc), a1, a2, pc)


@inline_kernel
def joint_stiffness_parts_kernel(alpha, omega, pc):
    """The muscles' curves behind K (9) at (α, ω), for any activations: K is affine in each
    activation, so one evaluation serves every K at this state (the controller's loop solve
    needs four). Returns (active₁, passive₁, active₂, passive₂) of :func:`muscle_slope_parts_kernel`."""
    r = pc.r
    active1, passive1 = muscle_slope_parts_kernel(pc.extensor.l_off + r * alpha, -r * omega, pc.extensor)
    active2, passive2 = muscle_slope_parts_kernel(pc.flexor.l_off - r * alpha, r * omega, pc.flexor)
    return active1, passive1, active2, passive2


@inline_kernel
def stiffness_from_parts_kernel(parts, a1, a2, pc):
    """K (9) [Nm/rad] at activations (a1, a2) from :func:`joint_stiffness_parts_kernel`'s parts:
    the same operations as :func:`joint_stiffness_kernel`, so the same bits."""
    r = pc.r
    k1 = slope_from_parts_kernel(parts[0], parts[1], a1, pc.extensor)
    k2 = slope_from_parts_kernel(parts[2], parts[3], a2, pc.flexor)
    return r * r * (k1 + k2)


@kernel
def joint_viscosity_kernel(alpha, omega, a1, a2, side, pc):
    """Joint viscosity B = −∂τ/∂ω [Nms/rad] (Appendix B with its missing factor r restored).

    With dV_1/dω = −r and dV_2/dω = r, B = −r² (dF_1/dV_1 + dF_2/dV_2): it carries r² like K
    (MODEL.md 2). At ω = 0 the slope of F_V jumps; ``side > 0`` gives the limit ω → 0⁺
    (lever flexing: M1 lengthening, M2 shortening), ``side <= 0`` the limit ω → 0⁻.
    """
    r = pc.r
    s = side if omega == 0.0 else omega
    b1 = muscle_force_velocity_slope_kernel(pc.extensor.l_off + r * alpha, -r * omega, a1, -s, pc.extensor)
    b2 = muscle_force_velocity_slope_kernel(pc.flexor.l_off - r * alpha, r * omega, a2, s, pc.flexor)
    return -r * r * (b1 + b2)


@inline_kernel
def gravity_torque_kernel(alpha, pc):
    """τ_G = (m l/2 + M_L l) g cos α [Nm], eq. (7) with the tip load mass (MODEL.md 1)."""
    return pc.gravity_moment * math.cos(alpha)


@kernel
def potential_energy_kernel(alpha, pc):
    """Gravitational plus passive elastic energy [J], zero at α = 0 with slack muscles.

    −dU/dα equals the conservative torques of (7): the passive muscle torque minus τ_G.
    """
    r = pc.r
    m1, m2 = pc.extensor, pc.flexor
    elastic = m1.f_max * passive_force_length_integral(m1.l_off + r * alpha, m1)
    elastic += m2.f_max * passive_force_length_integral(m2.l_off - r * alpha, m2)
    return pc.gravity_moment * math.sin(alpha) + elastic


@inline_kernel
def limit_contact_kernel(alpha, omega, pc):
    """Which stop pushes at (α, ω): 1 the upper, 2 the lower, 0 none.

    A stop pushes while the lever is past it and its spring-damper force k p + b dp/dt is
    positive (it never pulls).
    """
    if pc.limits_on == 0.0:
        return 0
    if alpha > pc.alpha_max:
        if pc.limit_stiffness * (alpha - pc.alpha_max) + pc.limit_damping * omega > 0.0:
            return 1
    elif alpha < pc.alpha_min:
        if pc.limit_stiffness * (pc.alpha_min - alpha) - pc.limit_damping * omega > 0.0:
            return 2
    return 0


@inline_kernel
def limit_torque_in_contact_kernel(alpha, omega, pc, contact):
    """Stop torque [Nm] for a given contact (as :func:`limit_contact_kernel` numbers it).

    In contact the spring-damper law is continued smoothly (no clamp), so that an
    integrator holding the contact over a step sees a smooth right-hand side.
    """
    if contact == 1:
        return -(pc.limit_stiffness * (alpha - pc.alpha_max) + pc.limit_damping * omega)
    if contact == 2:
        return pc.limit_stiffness * (pc.alpha_min - alpha) - pc.limit_damping * omega
    return 0.0


@inline_kernel
def limit_torque_kernel(alpha, omega, pc):
    """Torque of the hard stops [Nm] (positive = flexion); 0 inside the working range."""
    return limit_torque_in_contact_kernel(alpha, omega, pc, limit_contact_kernel(alpha, omega, pc))


@inline_kernel
def angular_acceleration_kernel(alpha, omega, a1, a2, tau_load, pc, contacts):
    """dω/dt [rad/s²] of eq. (7): (τ + τ_stop − τ_G − τ_L) / (J + M_L l²).

    ``contacts < 0``: the stops' contact follows from the state; otherwise bits 0-1 of
    ``contacts`` hold it fixed (see :func:`antagonist.engine.system.contacts_kernel`).
    """
    if contacts < 0:
        stop = limit_torque_kernel(alpha, omega, pc)
    else:
        stop = limit_torque_in_contact_kernel(alpha, omega, pc, contacts & 3)
    tau = net_torque_kernel(alpha, omega, a1, a2, pc) + stop
    return (tau - gravity_torque_kernel(alpha, pc) - tau_load) / pc.inertia


#: With the joint stops switched off, how far past the working range α may go before a
#: run is stopped as implausible [rad]: a full turn (the lever then swings freely).
FREE_SWING = 2.0 * math.pi


def plausible_angle_range(joint, max_penetration: float) -> tuple[float, float]:
    """The angles [rad] a run may reach: the working range [alpha_min, alpha_max] of
    ``joint`` (a :class:`~antagonist.model.parameters.JointParams`) extended by
    ``max_penetration`` past each stop, or by :data:`FREE_SWING` when the stops are off."""
    reach = max_penetration if joint.limits.enabled else FREE_SWING
    return joint.alpha_min - reach, joint.alpha_max + reach


def joint_states(
    alpha: float, omega: float, angle_range: tuple[float, float] = (-math.inf, math.inf), max_speed: float = math.inf
) -> tuple[StateDecl, ...]:
    """The joint mechanics' states (eq. 7): angle α and angular velocity ω, with their values at t = 0.

    Their bounds are the plausible ones: α within ``angle_range``
    (:func:`plausible_angle_range`), |ω| at most ``max_speed`` [rad/s].
    """
    lo, hi = angle_range
    return (
        StateDecl("alpha", "rad", float(alpha), lo, hi, doc="joint angle, 0 = horizontal, positive = flexion"),
        StateDecl("omega", "rad/s", float(omega), -max_speed, max_speed, doc="angular velocity dα/dt"),
    )


# Quantities the vectorised evaluator knows; ``extra`` is the viscosity side or τ_L.
_TORQUE, _STIFFNESS, _VISCOSITY, _FORCE_1, _FORCE_2, _GRAVITY, _LIMIT, _ACCELERATION, _POTENTIAL = range(9)


@loop_kernel
def _evaluate(quantity, alpha, omega, a1, a2, extra, pc, out):
    r = pc.r
    for i in range(out.size):
        x, w = alpha[i], omega[i]
        if quantity == _TORQUE:
            out[i] = net_torque_kernel(x, w, a1[i], a2[i], pc)
        elif quantity == _STIFFNESS:
            out[i] = joint_stiffness_kernel(x, w, a1[i], a2[i], pc)
        elif quantity == _VISCOSITY:
            out[i] = joint_viscosity_kernel(x, w, a1[i], a2[i], extra[i], pc)
        elif quantity == _FORCE_1:
            out[i] = muscle_force_kernel(pc.extensor.l_off + r * x, -r * w, a1[i], pc.extensor)
        elif quantity == _FORCE_2:
            out[i] = muscle_force_kernel(pc.flexor.l_off - r * x, r * w, a2[i], pc.flexor)
        elif quantity == _GRAVITY:
            out[i] = gravity_torque_kernel(x, pc)
        elif quantity == _LIMIT:
            out[i] = limit_torque_kernel(x, w, pc)
        elif quantity == _POTENTIAL:
            out[i] = potential_energy_kernel(x, pc)
        else:
            out[i] = angular_acceleration_kernel(x, w, a1[i], a2[i], extra[i], pc, -1)


# ------------------------------------------------------------------------ public API

_ANY = Bounds()


def _vectorized(quantity, plant, alpha, omega=0.0, a1=0.0, a2=0.0, extra=0.0, load_mass=0.0):
    if not isinstance(plant, PlantParams):
        raise TypeError(f"plant must be a PlantParams (e.g. antagonist.preset('paper')), got {plant!r}")
    arrays = np.broadcast_arrays(
        check_array("alpha", alpha, _ANY, "rad"),
        check_array("omega", omega, _ANY, "rad/s"),
        check_activation("a1", a1),
        check_activation("a2", a2),
        np.asarray(extra, dtype=float),
    )
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a).reshape(-1) for a in arrays]
    out = np.empty(flat[0].size)
    _evaluate(quantity, *flat, plant.constants(load_mass), out)
    out = out.reshape(shape)
    return float(out) if out.ndim == 0 else out


def net_torque(plant, alpha, omega, a1, a2):
    """Net muscle torque τ = r (F_2 − F_1) [Nm], eq. (8).

    Parameters
    ----------
    plant : PlantParams
        Joint and muscles.
    alpha : array_like
        Joint angle α [rad] (0 = horizontal, positive = flexion).
    omega : array_like
        Angular velocity ω [rad/s].
    a1, a2 : array_like
        Activations of the extensor M1 and the flexor M2, each in [0, 1].

    Returns
    -------
    float or ndarray
        τ [Nm], positive in flexion, broadcast over the inputs.

    Examples
    --------
    >>> from antagonist import preset, net_torque
    >>> round(net_torque(preset("paper"), -0.4, 0.0, 1.0, 0.979), 2)
    6.61
    """
    return _vectorized(_TORQUE, plant, alpha, omega, a1, a2)


def muscle_forces(plant, alpha, omega, a1, a2):
    """Forces (F_1, F_2) [N] of the extensor and the flexor, eq. (2), same arguments as :func:`net_torque`."""
    return (_vectorized(_FORCE_1, plant, alpha, omega, a1, a2), _vectorized(_FORCE_2, plant, alpha, omega, a1, a2))


def joint_stiffness(plant, alpha, omega, a1, a2):
    """Joint stiffness K = −∂τ/∂α [Nm/rad], closed form (9).

    Same arguments as :func:`net_torque`. K jumps where a muscle leaves its active
    force-length curve (|ΔL| = w_L0; for M2 near α = 0.833 rad) and at passive onset.

    Examples
    --------
    >>> from antagonist import preset, joint_stiffness
    >>> round(joint_stiffness(preset("paper"), 0.785398, 0.0, 1.0, 1.0), 1)
    33.3
    """
    return _vectorized(_STIFFNESS, plant, alpha, omega, a1, a2)


def joint_viscosity(plant, alpha, omega, a1, a2, side=1.0):
    """Joint viscosity B = −∂τ/∂ω [Nms/rad] (Appendix B, corrected: MODEL.md 2).

    Parameters
    ----------
    plant, alpha, omega, a1, a2
        As in :func:`net_torque`.
    side : array_like, optional
        Only used where ω = 0, where B jumps: ``+1`` (default) gives the limit ω → 0⁺
        (flexing: the extensor lengthens), ``-1`` the limit ω → 0⁻ (extending).

    Returns
    -------
    float or ndarray
        B [Nms/rad].
    """
    return _vectorized(_VISCOSITY, plant, alpha, omega, a1, a2, extra=side)


def gravity_torque(plant, alpha, load_mass=0.0):
    """Gravity torque τ_G [Nm] about the joint (pushes the lever down), with a tip load mass [kg]."""
    return _vectorized(_GRAVITY, plant, alpha, load_mass=load_mass)


def limit_torque(plant, alpha, omega):
    """Torque [Nm] of the hard stops (:class:`~antagonist.model.parameters.LimitParams`), 0 inside the range."""
    return _vectorized(_LIMIT, plant, alpha, omega)


def angular_acceleration(plant, alpha, omega, a1, a2, load_torque=0.0, load_mass=0.0):
    """dω/dt [rad/s²] of the dynamics (7) with the hard stops.

    Parameters
    ----------
    plant, alpha, omega, a1, a2
        As in :func:`net_torque`.
    load_torque : array_like
        External load torque τ_L [Nm], positive pushing the lever down (a tip force F_L
        [N] gives τ_L = F_L l).
    load_mass : float
        Point mass M_L [kg] at the lever tip: adds M_L l² to the inertia and its weight to τ_G.
    """
    check_number("load_mass", load_mass, Bounds(ge=0.0), "kg")
    tau_l = check_array("load_torque", load_torque, _ANY, "Nm")
    return _vectorized(_ACCELERATION, plant, alpha, omega, a1, a2, extra=tau_l, load_mass=load_mass)


def potential_energy(plant, alpha, load_mass=0.0):
    """Potential energy [J]: gravitational ((m l/2 + M_L l) g sin α) plus passive elastic.

    The elastic part is Σ F_max,i ∫ F_Lp dΔL_i; with no activation, no viscosity and no
    stops, kinetic plus potential energy is conserved by (7).
    """
    return _vectorized(_POTENTIAL, plant, alpha, load_mass=load_mass)
