"""The arm's physics as numpy functions: postures, velocities and activations as arrays.

Every function takes an :class:`~antagonist.model.arm.parameters.ArmParams` and arrays
whose last axis holds the components: ``q`` (..., 2) [rad] (shoulder, elbow), ``qdot``
(..., 2) [rad/s], ``activations`` (..., 6) in [0, 1] (:data:`MUSCLE_NAMES` order); the
leading axes broadcast together. They validate their inputs and run the compiled kernels
of :mod:`antagonist.model.arm.kernels` and :mod:`antagonist.model.arm.stiffness` in one
compiled loop, so 10,000 postures take milliseconds.
"""

from __future__ import annotations

import numpy as np

from antagonist._jit import loop_kernel
from antagonist.model.arm import kernels as k
from antagonist.model.arm import stiffness as s
from antagonist.model.arm.parameters import ArmParams
from antagonist.validation import Bounds, check_activation, check_array

__all__ = [
    "arm_acceleration",
    "arm_coriolis",
    "arm_endpoint_stiffness",
    "arm_endpoint_viscosity",
    "arm_energy",
    "arm_gravity",
    "arm_hand_position",
    "arm_inverse_kinematics",
    "arm_jacobian",
    "arm_joint_stiffness",
    "arm_joint_viscosity",
    "arm_mass_matrix",
    "arm_moment_arms",
    "arm_muscle_forces",
    "arm_muscle_lengths",
    "arm_muscle_torques",
    "arm_shortening_velocities",
]

(_FORCES, _LENGTHS, _VELOCITIES, _ARMS, _TORQUES, _MASS, _CORIOLIS, _GRAVITY, _ACCEL, _HAND, _JACOBIAN, _ENERGY,
 _K_JOINT, _B_JOINT, _K_HAND, _B_HAND) = range(16)  # fmt: skip


@loop_kernel
def _evaluate(quantity, q, w, act, extra, side, ac, out):
    for n in range(out.shape[0]):
        q1, q2, w1, w2 = q[n, 0], q[n, 1], w[n, 0], w[n, 1]
        a = act[n]
        o = out[n]
        if quantity == _FORCES:
            for i in range(k.N_MUSCLES):
                o[i] = k.arm_muscle_force_kernel(i, q1, q2, w1, w2, a[i], ac)
        elif quantity == _LENGTHS:
            for i in range(k.N_MUSCLES):
                o[i] = k.muscle_length_kernel(i, q1, q2, ac)
        elif quantity == _VELOCITIES:
            for i in range(k.N_MUSCLES):
                o[i] = k.shortening_velocity_kernel(i, q1, q2, w1, w2, ac)
        elif quantity == _ARMS:
            for i in range(k.N_MUSCLES):
                o[i] = k.moment_arm_kernel(0, i, q1, ac)
                o[k.N_MUSCLES + i] = k.moment_arm_kernel(1, i, q2, ac)
        elif quantity == _TORQUES:
            o[0], o[1] = k.muscle_torques_kernel(q1, q2, w1, w2, a, ac)
        elif quantity == _MASS:
            o[0], o[1], o[3] = k.mass_matrix_kernel(q2, ac)
            o[2] = o[1]
        elif quantity == _CORIOLIS:
            o[0], o[1] = k.coriolis_kernel(q2, w1, w2, ac)
        elif quantity == _GRAVITY:
            o[0], o[1] = k.gravity_kernel(q1, q2, ac)
        elif quantity == _ACCEL:
            o[0], o[1] = k.forward_dynamics_kernel(q1, q2, w1, w2, a, extra[n, 0], extra[n, 1], ac)
        elif quantity == _HAND:
            o[0], o[1] = k.hand_position_kernel(q1, q2, ac)
        elif quantity == _JACOBIAN:
            o[0], o[1], o[2], o[3] = k.jacobian_kernel(q1, q2, ac)
        elif quantity == _ENERGY:
            o[0] = k.kinetic_energy_kernel(q2, w1, w2, ac)
            o[1] = k.gravity_energy_kernel(q1, q2, ac)
            o[2] = k.passive_energy_kernel(q1, q2, ac)
        elif quantity == _K_JOINT:
            o[0], o[1], o[2], o[3] = s.joint_stiffness_kernel(q1, q2, w1, w2, a, ac)
        elif quantity == _B_JOINT:
            o[0], o[1], o[2], o[3] = s.joint_viscosity_kernel(q1, q2, w1, w2, a, side[n], ac)
        elif quantity == _K_HAND:
            o[0], o[1], o[2], o[3] = s.endpoint_stiffness_kernel(q1, q2, a, extra[n, 0], extra[n, 1], ac)
        else:
            o[0], o[1], o[2], o[3] = s.endpoint_viscosity_kernel(q1, q2, a, side[n], ac)


_WIDTH = {_FORCES: 6, _LENGTHS: 6, _VELOCITIES: 6, _ARMS: 12, _ENERGY: 3}
_MATRIX = {_ARMS: (2, 6), _MASS: (2, 2), _JACOBIAN: (2, 2), _K_JOINT: (2, 2), _B_JOINT: (2, 2), _K_HAND: (2, 2),
           _B_HAND: (2, 2)}  # fmt: skip
_ANY = Bounds()


def _components(key, value, n, unit, check=None):
    x = check(key, value) if check else check_array(key, value, _ANY, unit)
    if x.ndim == 0 or x.shape[-1] != n:
        raise ValueError(f"{key} must have {n} components on its last axis, got shape {x.shape}")
    return x


def _call(quantity, arm, q, qdot=0.0, act=0.0, extra=0.0, side=1.0):
    if not isinstance(arm, ArmParams):
        raise TypeError(
            f"arm must be an ArmParams (e.g. antagonist.model.arm.parameters.li_todorov_arm()), got {arm!r}"
        )
    q = _components("q", q, 2, "rad")
    w = _components("qdot", np.broadcast_to(np.asarray(qdot, dtype=float), q.shape) if np.ndim(qdot) == 0 else qdot,
                    2, "rad/s")  # fmt: skip
    a = check_activation("activations", act)
    a = np.broadcast_to(a, (*a.shape, k.N_MUSCLES)) if a.ndim == 0 else _components("activations", a, 6, "")
    e = np.asarray(extra, dtype=float)
    e = np.broadcast_to(e, (2,)) if e.ndim == 0 else _components("load", e, 2, "")
    side = np.asarray(side, dtype=float)
    shape = np.broadcast_shapes(q.shape[:-1], w.shape[:-1], a.shape[:-1], e.shape[:-1], side.shape)
    n = int(np.prod(shape))

    # Always fresh, writeable C arrays: a read-only view (np.broadcast_to's) is another type
    # to numba, and each type compiles the evaluator again.
    def flat(x, width):
        return np.array(np.broadcast_to(x, (*shape, width)).reshape(n, width), dtype=float, order="C")

    out = np.empty((n, _WIDTH.get(quantity, 4 if quantity in _MATRIX else 2)))
    sides = np.array(np.broadcast_to(side, shape).reshape(n), dtype=float, order="C")
    _evaluate(quantity, flat(q, 2), flat(w, 2), flat(a, 6), flat(e, 2), sides, arm.constants(), out)
    return out.reshape(*shape, *_MATRIX.get(quantity, (out.shape[1],)))


def arm_muscle_lengths(arm, q):
    """Muscle length deviations ΔL_i(q) [m], shape (..., 6); positive stretched."""
    return _call(_LENGTHS, arm, q)


def arm_shortening_velocities(arm, q, qdot):
    """Shortening velocities V_i = Σ_j R_ji q̇_j [m/s], shape (..., 6)."""
    return _call(_VELOCITIES, arm, q, qdot)


def arm_moment_arms(arm, q):
    """The moment-arm matrix R(q) [m], shape (..., 2, 6); positive entries flex the joint."""
    return _call(_ARMS, arm, q)


def arm_muscle_forces(arm, q, qdot, activations):
    """Muscle forces F_i [N], eq. (2), shape (..., 6)."""
    return _call(_FORCES, arm, q, qdot, activations)


def arm_muscle_torques(arm, q, qdot, activations):
    """Joint torques τ = R(q) F [Nm] (shoulder, elbow), positive in flexion, shape (..., 2)."""
    return _call(_TORQUES, arm, q, qdot, activations)


def arm_mass_matrix(arm, q):
    """M(q) [kg m²], shape (..., 2, 2)."""
    return _call(_MASS, arm, q)


def arm_coriolis(arm, q, qdot):
    """Coriolis and centrifugal torques c(q, q̇) [Nm], shape (..., 2): M q̈ = τ − c − g."""
    return _call(_CORIOLIS, arm, q, qdot)


def arm_gravity(arm, q):
    """Gravity torques g(q) [Nm], shape (..., 2); zero in the horizontal plane."""
    return _call(_GRAVITY, arm, q)


def arm_acceleration(arm, q, qdot, activations, load_torque=0.0):
    """q̈ [rad/s²] of M q̈ = R F + τ_stop + τ_load − c − g, shape (..., 2).

    ``load_torque`` (..., 2) [Nm] are external joint torques, positive in flexion (a hand
    force F gives Jᵀ F, :func:`arm_jacobian`).
    """
    check_array("load_torque", load_torque, _ANY, "Nm")
    return _call(_ACCEL, arm, q, qdot, activations, load_torque)


def arm_hand_position(arm, q):
    """Hand position (x, y) [m], shoulder at the origin, shape (..., 2)."""
    return _call(_HAND, arm, q)


def arm_jacobian(arm, q):
    """J = ∂x/∂q [m/rad], shape (..., 2, 2) (rows x, y; columns shoulder, elbow)."""
    return _call(_JACOBIAN, arm, q)


def arm_energy(arm, q, qdot):
    """(kinetic, gravitational, passive elastic) energy [J], shape (..., 3).

    Their sum is conserved by the unactivated arm without stops and without damping.
    """
    return _call(_ENERGY, arm, q, qdot)


def arm_joint_stiffness(arm, q, activations, qdot=0.0):
    """Joint stiffness K_q = −∂τ/∂q [Nm/rad], shape (..., 2, 2) (:mod:`~antagonist.model.arm.stiffness`).

    Examples
    --------
    >>> from antagonist.model.arm.parameters import li_todorov_arm
    >>> k = arm_joint_stiffness(li_todorov_arm(), [0.785398, 1.570796], [1.0] * 6)
    >>> [round(float(x), 2) for x in k.ravel()]
    [11.4, 2.86, 2.86, 11.35]
    """
    return _call(_K_JOINT, arm, q, qdot, activations)


def arm_joint_viscosity(arm, q, activations, qdot=0.0, side=1.0):
    """Joint viscosity B_q = −∂τ/∂q̇ [Nms/rad], shape (..., 2, 2).

    ``side`` is used for muscles whose shortening velocity is exactly 0, where the slope of
    F_V jumps: ``+1`` the shortening-side limit, ``-1`` the lengthening side.
    """
    return _call(_B_JOINT, arm, q, qdot, activations, side=side)


def arm_endpoint_stiffness(arm, q, activations, force=0.0):
    """Endpoint stiffness K_x [N/m] at rest, shape (..., 2, 2).

    ``force`` (..., 2) [N] is the external force on the hand (the load the posture holds);
    K_x = J⁻ᵀ (K_q − H(F)) J⁻¹ (:mod:`~antagonist.model.arm.stiffness`). Singular where the
    elbow is straight (q2 = 0 or π).
    """
    check_array("force", force, _ANY, "N")
    return _call(_K_HAND, arm, q, 0.0, activations, force)


def arm_endpoint_viscosity(arm, q, activations, side=1.0):
    """Endpoint viscosity B_x = J⁻ᵀ B_q J⁻¹ [Ns/m] at rest, shape (..., 2, 2).

    ``side`` as in :func:`arm_joint_viscosity`.
    """
    return _call(_B_HAND, arm, q, 0.0, activations, side=side)


def arm_inverse_kinematics(arm, x):
    """The posture q (..., 2) [rad] that puts the hand at ``x`` (..., 2) [m], elbow flexed (0 < q2 < π).

    Closed form: cos q2 = (|x|² − l1² − l2²) / (2 l1 l2), q1 = atan2(y, x) − atan2(l2 sin q2,
    l1 + l2 cos q2). Raises ValueError for a point out of reach (|x| outside [|l1 − l2|, l1 + l2]).
    """
    if not isinstance(arm, ArmParams):
        raise TypeError(f"arm must be an ArmParams, got {arm!r}")
    p = _components("x", x, 2, "m")
    l1, l2 = arm.segments.upper_length, arm.segments.forearm_length
    c2 = (np.sum(p * p, axis=-1) - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if np.any(np.abs(c2) > 1.0):
        raise ValueError(f"x: a point out of the arm's reach (|x| must lie in [{abs(l1 - l2):g}, {l1 + l2:g}] m)")
    q2 = np.arccos(c2)
    q1 = np.arctan2(p[..., 1], p[..., 0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return np.stack([q1, q2], axis=-1)
