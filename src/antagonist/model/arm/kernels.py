"""The arm's physics as compiled scalar kernels over an :class:`ArmConstants` record.

Muscles (docs/model.md, "The two-joint arm"): muscle i's length deviation, shortening
velocity and force

    ΔL_i = L_off,i − Σ_j [R0_ji (q_j − q_ref,j) + R1_ji (sin q_j − sin q_ref,j)],
    V_i = Σ_j R_ji(q_j) q̇_j,   R_ji(q_j) = R0_ji + R1_ji cos q_j,
    F_i = (F_La(ΔL_i) F_V(V_i) a_i + F_Lp(ΔL_i)) F_max,i        (eq. 2, any curve family)

and the joint torques τ = R(q) F (positive in flexion). Links (Li & Todorov 2004, I_i
about the proximal joint): with a1 = I1 + I2 + m2 l1², a2 = m2 l1 s2, a3 = I2,

    M(q) = [[a1 + 2 a2 cos q2, a3 + a2 cos q2], [a3 + a2 cos q2, a3]],
    c(q, q̇) = a2 sin q2 (−q̇2 (2 q̇1 + q̇2), q̇1²),
    g(q) = g ((m1 s1 + m2 l1) cos q1 + m2 s2 cos(q1 + q2), m2 s2 cos(q1 + q2))  (vertical plane),
    M q̈ = τ + τ_stop + τ_ext − c − g.

Hand position x = (l1 cos q1 + l2 cos(q1 + q2), l1 sin q1 + l2 sin(q1 + q2)).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from antagonist._jit import inline_kernel, kernel
from antagonist.model.curves.families import passive_force_length_integral
from antagonist.model.joint import (
    muscle_force_kernel,
    muscle_force_length_slope_kernel,
    muscle_force_velocity_slope_kernel,
)

__all__ = ["N_MUSCLES", "ArmConstants"]

N_MUSCLES = 6


class ArmConstants(NamedTuple):
    """The arm as the kernels see it (:meth:`~antagonist.model.arm.parameters.ArmParams.constants`).

    ``r0``, ``r1``: the moment-arm matrix's constant and cosine parts, row-major (the
    shoulder's six entries, then the elbow's) [m]; ``g`` is 0 in the horizontal plane;
    ``muscles`` holds six records of one curve family.
    """

    l1: float
    l2: float
    m1: float
    m2: float
    s1: float
    s2: float
    i1: float
    i2: float
    g: float
    q1_min: float
    q1_max: float
    q2_min: float
    q2_max: float
    limits_on: float
    limit_stiffness: float
    limit_damping: float
    r0: tuple
    r1: tuple
    q1_ref: float
    q2_ref: float
    muscles: tuple


# ----------------------------------------------------------------------------- muscles


@inline_kernel
def moment_arm_kernel(j, i, qj, ac):
    """R_ji(q_j) [m]: moment arm of muscle i about joint j (0 shoulder, 1 elbow)."""
    k = N_MUSCLES * j + i
    return ac.r0[k] + ac.r1[k] * math.cos(qj)


@inline_kernel
def moment_arm_slope_kernel(j, i, qj, ac):
    """dR_ji/dq_j [m/rad]."""
    return -ac.r1[N_MUSCLES * j + i] * math.sin(qj)


@inline_kernel
def muscle_length_kernel(i, q1, q2, ac):
    """ΔL_i(q) [m], positive stretched (module doc)."""
    d = ac.r0[i] * (q1 - ac.q1_ref) + ac.r1[i] * (math.sin(q1) - math.sin(ac.q1_ref))
    k = N_MUSCLES + i
    d += ac.r0[k] * (q2 - ac.q2_ref) + ac.r1[k] * (math.sin(q2) - math.sin(ac.q2_ref))
    return ac.muscles[i].l_off - d


@inline_kernel
def shortening_velocity_kernel(i, q1, q2, w1, w2, ac):
    """V_i = Σ_j R_ji q̇_j [m/s], positive shortening."""
    return moment_arm_kernel(0, i, q1, ac) * w1 + moment_arm_kernel(1, i, q2, ac) * w2


@inline_kernel
def arm_muscle_force_kernel(i, q1, q2, w1, w2, a, ac):
    """F_i [N], eq. (2) with the muscle's curve family."""
    m = ac.muscles[i]
    return muscle_force_kernel(muscle_length_kernel(i, q1, q2, ac), shortening_velocity_kernel(i, q1, q2, w1, w2, ac),
                               a, m)  # fmt: skip


@inline_kernel
def muscle_torques_kernel(q1, q2, w1, w2, act, ac):
    """τ = R(q) F [Nm] (shoulder, elbow), positive in flexion; ``act`` the six activations."""
    t1 = 0.0
    t2 = 0.0
    for i in range(N_MUSCLES):
        f = arm_muscle_force_kernel(i, q1, q2, w1, w2, act[i], ac)
        t1 += moment_arm_kernel(0, i, q1, ac) * f
        t2 += moment_arm_kernel(1, i, q2, ac) * f
    return t1, t2


@kernel
def muscle_slopes_kernel(i, q1, q2, w1, w2, a, side, ac):
    """(F, dF/dΔL at fixed V, dF/dV at fixed ΔL) of muscle i.

    Where V_i = 0 the F-V slope jumps; ``side > 0`` takes the shortening-side limit, else
    the lengthening side.
    """
    m = ac.muscles[i]
    dl = muscle_length_kernel(i, q1, q2, ac)
    v = shortening_velocity_kernel(i, q1, q2, w1, w2, ac)
    s = side if v == 0.0 else v
    f = muscle_force_kernel(dl, v, a, m)
    return f, muscle_force_length_slope_kernel(dl, v, a, m), muscle_force_velocity_slope_kernel(dl, v, a, s, m)


@kernel
def passive_energy_kernel(q1, q2, ac):
    """Σ_i F_max,i ∫ F_Lp dΔL_i [J]: the passive muscles' elastic energy (zero where all are slack)."""
    e = 0.0
    for i in range(N_MUSCLES):
        m = ac.muscles[i]
        e += m.f_max * passive_force_length_integral(muscle_length_kernel(i, q1, q2, ac), m)
    return e


# ----------------------------------------------------------------------------- links


@inline_kernel
def mass_matrix_kernel(q2, ac):
    """(M11, M12, M22) [kg m²] of the two links (module doc)."""
    a2c = ac.m2 * ac.l1 * ac.s2 * math.cos(q2)
    return ac.i1 + ac.i2 + ac.m2 * ac.l1 * ac.l1 + 2.0 * a2c, ac.i2 + a2c, ac.i2


@inline_kernel
def coriolis_kernel(q2, w1, w2, ac):
    """Coriolis and centrifugal torques c(q, q̇) [Nm] (on the right-hand side as −c)."""
    a2s = ac.m2 * ac.l1 * ac.s2 * math.sin(q2)
    return -a2s * w2 * (2.0 * w1 + w2), a2s * w1 * w1


@inline_kernel
def gravity_kernel(q1, q2, ac):
    """Gravity torques g(q) [Nm] (on the right-hand side as −g); 0 in the horizontal plane."""
    c12 = math.cos(q1 + q2)
    g2 = ac.g * ac.m2 * ac.s2 * c12
    return ac.g * (ac.m1 * ac.s1 + ac.m2 * ac.l1) * math.cos(q1) + g2, g2


@kernel
def gravity_energy_kernel(q1, q2, ac):
    """Gravitational potential energy [J], zero with both links along the x axis."""
    return ac.g * ((ac.m1 * ac.s1 + ac.m2 * ac.l1) * math.sin(q1) + ac.m2 * ac.s2 * math.sin(q1 + q2))


@kernel
def kinetic_energy_kernel(q2, w1, w2, ac):
    """½ q̇ᵀ M q̇ [J]."""
    m11, m12, m22 = mass_matrix_kernel(q2, ac)
    return 0.5 * (m11 * w1 * w1 + 2.0 * m12 * w1 * w2 + m22 * w2 * w2)


@inline_kernel
def hand_position_kernel(q1, q2, ac):
    """Hand position (x, y) [m], shoulder at the origin."""
    return ac.l1 * math.cos(q1) + ac.l2 * math.cos(q1 + q2), ac.l1 * math.sin(q1) + ac.l2 * math.sin(q1 + q2)


@inline_kernel
def jacobian_kernel(q1, q2, ac):
    """J = ∂x/∂q as (J11, J12, J21, J22) [m/rad] (rows x, y; columns shoulder, elbow)."""
    s1, c1 = ac.l1 * math.sin(q1), ac.l1 * math.cos(q1)
    s12, c12 = ac.l2 * math.sin(q1 + q2), ac.l2 * math.cos(q1 + q2)
    return -s1 - s12, -s12, c1 + c12, c12


@inline_kernel
def stop_torque_kernel(q, w, lo, hi, ac):
    """Torque [Nm] of one joint's hard stops, positive in flexion; 0 inside [lo, hi] (MODEL.md 1)."""
    if ac.limits_on == 0.0:
        return 0.0
    if q > hi:
        push = ac.limit_stiffness * (q - hi) + ac.limit_damping * w
        return -push if push > 0.0 else 0.0
    if q < lo:
        push = ac.limit_stiffness * (lo - q) - ac.limit_damping * w
        return push if push > 0.0 else 0.0
    return 0.0


@inline_kernel
def forward_dynamics_kernel(q1, q2, w1, w2, act, tau1, tau2, ac):
    """q̈ = M⁻¹ (R F + τ_stop + τ_ext − c − g) [rad/s²]; (tau1, tau2) the external joint torques [Nm]."""
    t1, t2 = muscle_torques_kernel(q1, q2, w1, w2, act, ac)
    return links_acceleration_kernel(q1, q2, w1, w2, t1, t2, tau1, tau2, ac)


@inline_kernel
def links_acceleration_kernel(q1, q2, w1, w2, t1, t2, tau1, tau2, ac):
    """q̈ = M⁻¹ (τ_m + τ_stop + τ_ext − c − g) [rad/s²] for the muscle torques (t1, t2) [Nm]."""
    c1, c2 = coriolis_kernel(q2, w1, w2, ac)
    g1, g2 = gravity_kernel(q1, q2, ac)
    b1 = t1 + stop_torque_kernel(q1, w1, ac.q1_min, ac.q1_max, ac) + tau1 - c1 - g1
    b2 = t2 + stop_torque_kernel(q2, w2, ac.q2_min, ac.q2_max, ac) + tau2 - c2 - g2
    m11, m12, m22 = mass_matrix_kernel(q2, ac)
    det = m11 * m22 - m12 * m12
    return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det
