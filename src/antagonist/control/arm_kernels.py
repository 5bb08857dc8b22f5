"""The two-joint arm's controller: one sample, compiled, from the one-joint controller's blocks.

Each joint j (0 shoulder, 1 elbow) runs the paper's controller (docs/controller.md, "The
arm's controller") with its own gains ``ccs[j]`` (a :class:`ControllerConstants`), and
every equation is the one-joint kernel's: the adaptation (16)-(17)
(:func:`adaptation_kernel`), the compliant offset (12) (:func:`compliant_reference_kernel`),
the spindle (14), the Ia inhibition and the α-motor neurons (15), the stiffness PI (18)-(19)
with the algebraic loop solved (:func:`solve_affine_loop_kernel`) and its anti-windup
(:func:`windup_kernel`), the Renshaw saturation, the window of (17) (:func:`window_kernel`).
The joint's mono-articular pair is the one-joint model's pair (muscle 1, driven by a_α1,
is the extensor; muscle 2 the flexor); K_comp of joint j is the arm's K_q,jj
(:mod:`antagonist.model.arm.stiffness`) at the command, affine in the pair's two
activations with every other muscle held (the other joint's pair at its new command, the
biarticular pair at the previous sample's).

The biarticular pair (muscles 4, 5) follows the rule ``lc.biarticular``
(:data:`BIARTICULAR_RULES`): 0 ``"none"`` (held at 0), 1 ``"mean"`` (each gets the mean of
the two joints' commands to the muscles on its side: a_4 = (a_0 + a_2)/2, a_5 = (a_1 + a_3)/2),
2 ``"coactivation"`` (both get the mean co-activation sat((a_K,0 + a_K,1)/2)). With
``lc.matrix`` the PI is off: each muscle i gets sat(reciprocal drive + c_i(t)), c(t) the
co-activation schedule (from the wanted K_q, :mod:`antagonist.analysis.arm_control`); the
biarticular pair's reciprocal drive is the mean of the mono-articular ones on its side with
rule ``"mean"``, 0 otherwise.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from antagonist._jit import array_kernel, kernel, loop_kernel
from antagonist.control.kernels import (
    adaptation_kernel,
    alpha_motor_neurons_kernel,
    compliant_reference_kernel,
    divergence_kernel,
    reciprocal_inhibition_kernel,
    reference_kernel,
    renshaw_kernel,
    solve_affine_loop_kernel,
    spindle_kernel,
    window_kernel,
    windup_kernel,
)
from antagonist.inputs.schedule import knot_index_kernel
from antagonist.model.arm.stiffness import joint_stiffness_kernel

__all__ = [
    "ARM_STATE_SIZE",
    "BIARTICULAR_RULES",
    "ArmLoopConstants",
    "arm_controller_step_kernel",
    "arm_divergence_kernel",
    "sampled_kernel",
]

#: The rules that drive the biarticular pair, in the order of their codes.
BIARTICULAR_RULES = ("none", "mean", "coactivation")

# State: per joint (integral of e_K, window sum, ring position, sample count), then the six
# activations sent last.
_PER_JOINT = 4
_INTEGRAL, _WSUM, _RING_POS, _COUNT = range(_PER_JOINT)
_ACT = 2 * _PER_JOINT
ARM_STATE_SIZE = _ACT + 6


class ArmLoopConstants(NamedTuple):
    """What the arm's controller adds to the per-joint :class:`ControllerConstants`.

    ``biarticular``: index into :data:`BIARTICULAR_RULES`; ``matrix``: 1.0 for the
    stiffness-matrix mode; ``origin1``, ``origin2``: the angles [rad] where the feed-forward
    c_ff (α* + Δα − origin) of (15) vanishes; ``offset``: 1.0 if the compliant offset (12)
    acts, 0.0 if the measured load only gates the adaptation (17).
    """

    biarticular: float
    matrix: float
    origin1: float
    origin2: float
    offset: float


@array_kernel
def sampled_kernel(t, table, col):
    """Column ``col`` of a sampled table (first column time, increasing) at t: linear, held past the ends."""
    n = table.shape[0]
    if t <= table[0, 0]:
        return table[0, col]
    if t >= table[n - 1, 0]:
        return table[n - 1, col]
    lo = knot_index_kernel(t, table)
    hi = lo + 1
    s = (t - table[lo, 0]) / (table[hi, 0] - table[lo, 0])
    return table[lo, col] + s * (table[hi, col] - table[lo, col])


@kernel
def _k_diag(j, x, act, ac):
    """K_q,jj [Nm/rad] at the state x = (q1, q2, q̇1, q̇2) and activations ``act``."""
    k11, _, _, k22 = joint_stiffness_kernel(x[0], x[1], x[2], x[3], act, ac)
    return k11 if j == 0 else k22


@loop_kernel
def _pair_stiffness(j, x, act, ac):
    """(k00, k10, k01): K_q,jj with joint j's pair at (0, 0), (extensor 1, 0), (0, flexor 1), the rest as ``act``."""
    trial = act.copy()
    trial[2 * j] = 0.0
    trial[2 * j + 1] = 0.0
    k00 = _k_diag(j, x, trial, ac)
    trial[2 * j + 1] = 1.0
    k10 = _k_diag(j, x, trial, ac)
    trial[2 * j + 1] = 0.0
    trial[2 * j] = 1.0
    return k00, k10, _k_diag(j, x, trial, ac)


@loop_kernel
def _joint_pi(j, x, a_ext, a_flex, k_star, integral, cc, act, ac):
    """The solved PI (18)-(19) of joint j, as the one-joint ``_solved_pi``: (a_K, new integral)."""
    k00, k10, k01 = _pair_stiffness(j, x, act, ac)
    gain = cc.c_p_k + cc.c_i_k * cc.dt
    a_k = solve_affine_loop_kernel(a_ext, a_flex, k_star, gain, cc.c_i_k * integral, k00, k10, k01)
    a1, a2 = renshaw_kernel(a_ext, a_k), renshaw_kernel(a_flex, a_k)
    e_k = k_star - (k00 + (k10 - k00) * a1 + (k01 - k00) * a2)
    if (cc.anti_windup != 0.0) & windup_kernel(e_k, a_ext, a_flex, a_k):
        return solve_affine_loop_kernel(a_ext, a_flex, k_star, cc.c_p_k, cc.c_i_k * integral, k00, k10, k01), integral
    return a_k, integral + e_k * cc.dt


@loop_kernel
def arm_controller_step_kernel(t, x, tau_load, ac, ccs, lc, traj, kref1, kref2, coact, state, ring, act, out):
    """One sample of the arm's controller (module doc); writes the six activations into ``act``.

    ``x`` = (q1, q2, q̇1, q̇2) and ``tau_load`` (2,) [Nm] the measured external joint torques;
    ``traj`` (n, 5): t, q1*, q2*, q̇1*, q̇2*; ``kref1``, ``kref2``: the joints' K*_CNS
    (:class:`~antagonist.control.spec.Reference` tables); ``coact`` (m, 7): t, c_0..c_5
    (matrix mode); ``state`` (:data:`ARM_STATE_SIZE`) and ``ring`` (2, window) are updated in
    place; ``out`` (2, 10) receives each joint's CONTROLLER_SIGNALS.
    """
    drive = np.empty((2, 2))  # (extensor, flexor) α-MN drive per joint
    k_star = np.empty(2)
    errors = np.empty(2)
    for j in range(2):
        cc = ccs[j]
        b = _PER_JOINT * j
        alpha_star = sampled_kernel(t, traj, 1 + j)
        k_cns = reference_kernel(t, kref1) if j == 0 else reference_kernel(t, kref2)
        k_s = adaptation_kernel(state[b + _WSUM], tau_load[j], cc.c_s)
        k_star[j] = k_cns + k_s
        lo = ac.q1_min if j == 0 else ac.q2_min
        hi = ac.q1_max if j == 0 else ac.q2_max
        ref = compliant_reference_kernel(alpha_star, tau_load[j] * lc.offset, k_star[j], cc.offset_sign,
                                         cc.bound_reference, lo, hi)  # fmt: skip
        errors[j] = ref - x[j]
        a_ms = spindle_kernel(errors[j], sampled_kernel(t, traj, 3 + j) - x[2 + j], cc.c_p, cc.c_d)
        origin = lc.origin1 if j == 0 else lc.origin2
        inhibition = reciprocal_inhibition_kernel(errors[j])
        drive[j, 0], drive[j, 1] = alpha_motor_neurons_kernel(ref - origin, a_ms, inhibition, cc.c_ff_alpha,
                                                              cc.c_p_alpha)  # fmt: skip
        out[j, 0], out[j, 1], out[j, 2], out[j, 3], out[j, 4], out[j, 5] = (alpha_star, ref, errors[j], k_cns, k_s,
                                                                            k_star[j])  # fmt: skip
        out[j, 7], out[j, 8] = drive[j, 0], drive[j, 1]
    for i in range(6):
        act[i] = state[_ACT + i]
    a_k = np.zeros(2)
    for j in range(2):
        if lc.matrix != 0.0:
            act[2 * j] = renshaw_kernel(drive[j, 1], sampled_kernel(t, coact, 1 + 2 * j))
            act[2 * j + 1] = renshaw_kernel(drive[j, 0], sampled_kernel(t, coact, 2 + 2 * j))
            continue
        b = _PER_JOINT * j
        a_k[j], state[b + _INTEGRAL] = _joint_pi(j, x, drive[j, 0], drive[j, 1], k_star[j], state[b + _INTEGRAL],
                                                 ccs[j], act, ac)  # fmt: skip
        act[2 * j] = renshaw_kernel(drive[j, 1], a_k[j])
        act[2 * j + 1] = renshaw_kernel(drive[j, 0], a_k[j])
    rule = lc.biarticular
    if lc.matrix != 0.0:
        share = 0.5 if rule == 1.0 else 0.0
        act[4] = renshaw_kernel(share * (drive[0, 1] + drive[1, 1]), sampled_kernel(t, coact, 5))
        act[5] = renshaw_kernel(share * (drive[0, 0] + drive[1, 0]), sampled_kernel(t, coact, 6))
    elif rule == 1.0:
        act[4] = renshaw_kernel(0.5 * (act[0] + act[2]), 0.0)
        act[5] = renshaw_kernel(0.5 * (act[1] + act[3]), 0.0)
    elif rule == 2.0:
        act[4] = act[5] = renshaw_kernel(0.5 * (a_k[0] + a_k[1]), 0.0)
    else:
        act[4] = act[5] = 0.0
    for j in range(2):
        b = _PER_JOINT * j
        out[j, 6] = _k_diag(j, x, act, ac)
        out[j, 9] = a_k[j]
        state[b + _WSUM], pos = window_kernel(ring[j], int(state[b + _RING_POS]), state[b + _WSUM],
                                              abs(errors[j]) * ccs[j].dt)  # fmt: skip
        state[b + _RING_POS] = pos
        state[b + _COUNT] += 1.0
    for i in range(6):
        state[_ACT + i] = act[i]


@kernel
def arm_divergence_kernel(x, out, limit):
    """(code, joint): the one-joint :func:`divergence_kernel` on each joint's state and signals; code 0 if sane."""
    for j in range(2):
        code = divergence_kernel(x[j], x[2 + j], out[j], limit)
        if code != 0:
            return code, j
    return 0, 0
