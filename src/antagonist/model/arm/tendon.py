"""Compliant tendons in the arm: each muscle the one-joint model's fibre in series with a tendon.

With ``ArmParams.tendon`` on (:class:`~antagonist.model.tendon.Tendon`, the same for all six
muscles), muscle i's musculotendon length deviation is the rigid arm's ΔL_i(q)
(:func:`~antagonist.model.arm.kernels.muscle_length_kernel`), its fibre's deviation ΔL_f,i
is a state, the tendon carries F_T,i = F_max,i f_T(ΔL_i − ΔL_f,i) and the fibre shortens at
the V_f,i that carries it (:func:`~antagonist.model.tendon.tendon_unit_kernel`, the one-joint
kernels unchanged); the joints feel τ = R(q) F_T and dΔL_f,i/dt = −V_f,i. The fibres start
at rest in balance with their tendons (:func:`~antagonist.model.tendon.fibre_equilibrium_kernel`)
unless given. The fibre mode is stiff where a muscle is inactive (only the fibre damping
holds it): :func:`arm_fibre_mode_bound` gives RK4's worst case, as
:func:`~antagonist.model.tendon.fibre_mode_bound` does for one joint.
"""

from __future__ import annotations

import math

import numpy as np

from antagonist._jit import inline_kernel, kernel, loop_kernel
from antagonist.errors import ValidationError
from antagonist.model.activation_dynamics import activation_rate_kernel
from antagonist.model.arm.kernels import (
    N_MUSCLES,
    links_acceleration_kernel,
    moment_arm_kernel,
    moment_arm_slope_kernel,
    muscle_length_kernel,
)
from antagonist.model.arm.stiffness import to_endpoint_kernel
from antagonist.model.tendon import _unit_mode, fibre_equilibrium_kernel, series_stiffness_kernel, tendon_unit_kernel

__all__ = [
    "RK4_STABILITY",
    "arm_fibre_mode_bound",
    "arm_tendon_stiffness",
    "check_rk4_step",
    "fibre_start_kernel",
    "tendon_forward_dynamics_kernel",
    "tendon_joint_stiffness_kernel",
    "tendon_rates_kernel",
    "tendon_stiffness_rows_kernel",
]

#: Where classical RK4's stability region meets the negative real axis: h λ >= −2.7853.
RK4_STABILITY = 2.785293563405282


@inline_kernel
def tendon_forward_dynamics_kernel(q1, q2, w1, w2, act, fibres, tau1, tau2, ac, tc, vf):
    """q̈ [rad/s²] with compliant tendons; writes the fibres' shortening velocities V_f,i [m/s] into ``vf``."""
    t1 = 0.0
    t2 = 0.0
    for i in range(N_MUSCLES):
        f, vf[i] = tendon_unit_kernel(muscle_length_kernel(i, q1, q2, ac), fibres[i], act[i], ac.muscles[i], tc)
        t1 += moment_arm_kernel(0, i, q1, ac) * f
        t2 += moment_arm_kernel(1, i, q2, ac) * f
    return links_acceleration_kernel(q1, q2, w1, w2, t1, t2, tau1, tau2, ac)


@loop_kernel
def tendon_rates_kernel(x, u, tau1, tau2, ac, adc, tc, out):
    """Write dx/dt of x = (q1, q2, q̇1, q̇2, [a_1..a_6,] ΔL_f,1..ΔL_f,6) into ``out``.

    ``u``: the excitations with activation dynamics (``adc`` on: a_i are states), else the
    activations; (tau1, tau2) [Nm] the external joint torques.
    """
    out[0] = x[2]
    out[1] = x[3]
    at = 4
    if adc.model != 0.0:
        at = 10
        for i in range(N_MUSCLES):
            out[4 + i] = activation_rate_kernel(u[i], x[4 + i], adc)
    act = x[4:10] if adc.model != 0.0 else u
    vf = out[at:]
    out[2], out[3] = tendon_forward_dynamics_kernel(x[0], x[1], x[2], x[3], act, x[at:], tau1, tau2, ac, tc, vf)
    for i in range(N_MUSCLES):
        out[at + i] = -vf[i]


@loop_kernel
def fibre_start_kernel(x, act, at, ac, tc):
    """Set each fibre state x[at + i] that is NaN to its rest length in balance with the tendon at ``act``."""
    for i in range(N_MUSCLES):
        if math.isnan(x[at + i]):
            x[at + i] = fibre_equilibrium_kernel(muscle_length_kernel(i, x[0], x[1], ac), act[i], ac.muscles[i], tc)


def arm_fibre_mode_bound(arm) -> tuple[float, float]:
    """(k [N/m], c [N s/m]) of the stiffest fibre mode c dΔL_f/dt = −k ΔL_f of the six muscles.

    Each muscle's worst case is the one-joint bound's (inactive, only the damping holding the
    fibre) at its largest musculotendon deviation over the joints' ranges (a 41 x 41 grid of
    postures, corners included).
    """
    from antagonist.model.arm.api import arm_muscle_lengths

    lim = arm.limits
    grid = np.stack(np.meshgrid(np.linspace(lim.shoulder_min, lim.shoulder_max, 41),
                                np.linspace(lim.elbow_min, lim.elbow_max, 41)), axis=-1)  # fmt: skip
    longest = arm_muscle_lengths(arm, grid).reshape(-1, N_MUSCLES).max(axis=0)
    modes = [_unit_mode(m, arm.tendon, float(d)) for m, d in zip(arm.muscles, longest, strict=True)]
    return max(modes, key=lambda kc: kc[0] / kc[1])


def _floor2(x: float) -> float:
    """x rounded down to two significant digits."""
    digits = 10.0 ** (math.floor(math.log10(x)) - 1)
    hint = math.floor(x / digits) * digits
    while hint > x:  # the product's rounding
        hint -= digits
    return hint


def check_rk4_step(arm, dt: float, key: str) -> None:
    """Refuse an RK4 step ``dt`` [s] that is unstable for the arm's fast modes; ``key`` names the step.

    The tendons' fibre mode: dt <= 2.785 c/k (:func:`arm_fibre_mode_bound`). The activation
    dynamics: their rate −∂ȧ/∂a is at most 1/min(τ_a, τ_d) (``"first_order"``: u/τ_a +
    (1 − u)/τ_d, everywhere) or 2/min(τ_a, τ_d) (``"degroote2016"`` at a steady state:
    1/(τ_a (0.5 + 1.5a)) at a = 0, (0.5 + 1.5a)/τ_d at a = 1), so dt <= 2.785 min(τ_a, τ_d)
    / (1 or 2). Rigid tendons and no
    activation dynamics: nothing to check.
    """
    if arm.tendon.enabled:
        k, c = arm_fibre_mode_bound(arm)
        stable = RK4_STABILITY * c / k
        if dt > stable:
            raise ValidationError(key, f"RK4 steps of {dt:.3g} s are unstable for the compliant tendons' fibre mode "
                                  f"(rate up to {k / c:.3g} 1/s where only the fibre damping holds it): choose {key} "
                                  f"<= {_floor2(stable):.2g} s, or (open loop, in Python) a stiff method such as "
                                  f"'Radau'")  # fmt: skip
    law = arm.activation_dynamics
    if law.enabled:
        rate = (2.0 if law.model == "degroote2016" else 1.0) / min(law.tau_act, law.tau_deact)
        stable = RK4_STABILITY / rate
        if dt > stable:
            raise ValidationError(key, f"RK4 steps of {dt:.3g} s are unstable for the activation dynamics (rate up to "
                                  f"{rate:.3g} 1/s with tau_act = {law.tau_act:g} s, tau_deact = {law.tau_deact:g} s): "
                                  f"choose {key} <= {_floor2(stable):.2g} s or longer time constants")  # fmt: skip


@kernel
def tendon_joint_stiffness_kernel(q1, q2, act, fibres, ac, tc):
    """K_q [Nm/rad] with compliant tendons at rest, as (K11, K12, K21, K22).

    As the rigid arm's K_q (:mod:`~antagonist.model.arm.stiffness`) with each muscle's own
    stiffness replaced by its unit's series stiffness k_m k_t / (k_m + k_t)
    (:func:`~antagonist.model.tendon.series_stiffness_kernel`, the one-joint model's, at the
    fibre state and its velocity) and its force by the tendon's: Σ_i R_ji k_s,i R_ki −
    δ_jk Σ_i R'_ji F_T,i. At the fibres' equilibrium it is −dτ/dq with the fibres kept in
    balance with their tendons.
    """
    k11 = k12 = k22 = 0.0
    for i in range(N_MUSCLES):
        m = ac.muscles[i]
        mt = muscle_length_kernel(i, q1, q2, ac)
        f_t, v = tendon_unit_kernel(mt, fibres[i], act[i], m, tc)
        ks = series_stiffness_kernel(fibres[i], mt - fibres[i], v, act[i], m, tc)
        r1, r2 = moment_arm_kernel(0, i, q1, ac), moment_arm_kernel(1, i, q2, ac)
        cross = r1 * ks * r2
        k11 += r1 * ks * r1 - moment_arm_slope_kernel(0, i, q1, ac) * f_t
        k12 += cross
        k22 += r2 * ks * r2 - moment_arm_slope_kernel(1, i, q2, ac) * f_t
    return k11, k12, k12, k22


@loop_kernel
def tendon_stiffness_rows_kernel(q, act, fibres, ac, tc, joint, hand):
    """Per row n: K_q (:func:`tendon_joint_stiffness_kernel`) into ``joint[n]`` (4,) and the endpoint
    K_x = J⁻ᵀ K_q J⁻¹ (at rest, no hand force) into ``hand[n]`` (4,)."""
    for n in range(q.shape[0]):
        k11, k12, k21, k22 = tendon_joint_stiffness_kernel(q[n, 0], q[n, 1], act[n], fibres[n], ac, tc)
        joint[n, 0], joint[n, 1], joint[n, 2], joint[n, 3] = k11, k12, k21, k22
        hand[n, 0], hand[n, 1], hand[n, 2], hand[n, 3] = to_endpoint_kernel(q[n, 0], q[n, 1], k11, k12, k21, k22, ac)


def arm_tendon_stiffness(arm, q, activations, fibres) -> tuple[np.ndarray, np.ndarray]:
    """(K_q [Nm/rad], K_x [N/m]), each (n, 2, 2), of the arm with compliant tendons at the rows of
    ``q`` (n, 2) [rad], ``activations`` (n, 6) and ``fibres`` (n, 6) [m] (:func:`tendon_joint_stiffness_kernel`)."""
    q, act, fib = (np.ascontiguousarray(x, dtype=float) for x in (q, activations, fibres))
    joint, hand = np.empty((len(q), 4)), np.empty((len(q), 4))
    tendon_stiffness_rows_kernel(q, act, fib, arm.constants(), arm.tendon.constants(), joint, hand)
    return joint.reshape(-1, 2, 2), hand.reshape(-1, 2, 2)
