"""The bio-inspired position/stiffness controller of section 5 (Figs. 4-6, Table 4): its kernels.

Each block is a compiled kernel of its own, testable alone, and
:func:`controller_step_kernel` wires them in the order below at every controller sample
(MODEL.md 4 and 5.5 for the choices the paper leaves open):

1. references α*(t) and K*_CNS(t) (:class:`Reference`);
2. adaptation (16)-(17): K*_S = c_S · ∫_{t−T}^{t} |e| dt while τ_L ≠ 0, else 0, with the
   window integral as of the previous sample (this breaks the loop e -> K* -> Δα -> e);
   K* = K*_CNS + K*_S;
3. compliant offset (12): Δα = s · τ_L / K*, s = −1 by default (the joint yields in the
   load's direction; s = +1 is the printed sign), the compliant reference α* + Δα bounded
   to the working range; error (13) e = α* + Δα − α;
4. muscle spindle (14): a_ms = c_p e + c_d de/dt with de/dt = dα*/dt − ω: the spindle
   senses the muscle's velocity and the reference's rate comes with the reference, while
   the compliant offset Δα enters without its rate (option ``derivative = "backward"``
   differentiates the whole e over one sample; docs/controller.md shows why that is not
   the default);
5. reciprocal inhibition and α-motor neurons (15, as read in MODEL.md 4):
   I = 1 if e < 0 else 0, a_α1 = |c_ff (α* + Δα) + c_pα a_ms| I, a_α2 = |...| (1 − I);
6.-7. stiffness computation (9) and PI (18)-(19): e_K = K* − K_comp,
   a_K = c_pK e_K + c_iK ∫ e_K dt. K_comp depends on the activations a_K produces (an
   algebraic loop); by default it is solved exactly at each sample (K is affine in each
   activation, so the loop equation is piecewise linear in a_K). Option
   ``algebraic_loop = "delay"`` uses the previous sample's activations instead; with
   Table 4's c_pK the one-sample loop gain c_pK dK/da exceeds 1 above α ≈ 0 rad and a_K
   chatters at half the sampling rate. The integral is frozen while both muscles are saturated in
   the direction it would push (conditional-integration anti-windup, ``anti_windup``);
8. Renshaw cell: a_i = sat(a_αi + a_K) into [0, 1].

Between samples the activations are held (zero-order hold) while the plant is integrated:
the closed loop is a sampled-data system, 1 kHz by default. At t = 0 every controller
state is zero: the integrators (unless ``integral_start = "steady"``), the window (which
then fills from empty), and the previous activations. :func:`controller_update_kernel`
takes each input as measured, so that the reflex-loop delays of
:mod:`antagonist.control.delays` can feed it delayed ones.
"""

from __future__ import annotations

import math

from antagonist._jit import array_kernel, inline_kernel, larger, leaf_kernel, loop_kernel, smaller
from antagonist.control.references import reference_kernel, reference_rate_kernel
from antagonist.model.joint import joint_stiffness_kernel, joint_stiffness_parts_kernel, stiffness_from_parts_kernel

__all__ = [
    "CONTROLLER_SIGNALS",
    "MAX_SPEED",
    "STATE_COUNT",
    "STATE_SIZE",
    "adaptation_kernel",
    "alpha_motor_neurons_kernel",
    "compliant_reference_kernel",
    "controller_step_kernel",
    "controller_update_kernel",
    "divergence_kernel",
    "divergence_message",
    "reciprocal_inhibition_kernel",
    "reference_kernel",
    "reference_rate_kernel",
    "renshaw_kernel",
    "solve_affine_loop_kernel",
    "solve_stiffness_loop_kernel",
    "spindle_kernel",
    "steady_integral_kernel",
    "stiffness_pi_kernel",
    "window_kernel",
    "windup_kernel",
]


@leaf_kernel
def compliant_reference_kernel(alpha_star, tau_load, k_star, sign, bound, alpha_min, alpha_max):
    """α* + Δα with Δα = sign · τ_L / K* (12), bounded to [alpha_min, alpha_max] if ``bound``."""
    ref = alpha_star + sign * tau_load / k_star if k_star > 0.0 else alpha_star
    if bound != 0.0:
        ref = smaller(larger(ref, alpha_min), alpha_max)
    return ref


@leaf_kernel
def spindle_kernel(error, error_rate, c_p, c_d):
    """Muscle spindle PD (14): a_ms = c_p e + c_d de/dt."""
    return c_p * error + c_d * error_rate


@leaf_kernel
def reciprocal_inhibition_kernel(error):
    """Ia inhibition: 1 if e < 0 (lever above the reference: the extensor works), else 0."""
    return 1.0 if error < 0.0 else 0.0


@leaf_kernel
def alpha_motor_neurons_kernel(reference, a_ms, inhibition, c_ff_alpha, c_p_alpha):
    """α-MN firing (15, MODEL.md 4): (a_α1, a_α2) = |c_ff (α* + Δα) + c_pα a_ms| · (I, 1 − I)."""
    drive = abs(c_ff_alpha * reference + c_p_alpha * a_ms)
    return drive * inhibition, drive * (1.0 - inhibition)


@leaf_kernel
def renshaw_kernel(a_alpha, a_k):
    """Renshaw cell: the activation sent to a muscle, sat(a_α + a_K) into [0, 1]."""
    return smaller(larger(a_alpha + a_k, 0.0), 1.0)


@leaf_kernel
def stiffness_pi_kernel(error_k, integral, dt, c_p_k, c_i_k, a_alpha1, a_alpha2, anti_windup):
    """PI stiffness controller (18)-(19) with conditional-integration anti-windup.

    Returns (a_K, new integral). The integral of e_K advances by e_K dt unless, with
    ``anti_windup``, both muscles would be saturated in the direction the integral pushes.
    """
    new = integral + error_k * dt
    a_k = c_p_k * error_k + c_i_k * new
    if anti_windup != 0.0:
        up = (error_k > 0.0) & (a_alpha1 + a_k >= 1.0) & (a_alpha2 + a_k >= 1.0)
        down = (error_k < 0.0) & (a_alpha1 + a_k <= 0.0) & (a_alpha2 + a_k <= 0.0)
        if up | down:
            new = integral
            a_k = c_p_k * error_k + c_i_k * new
    return a_k, new


@leaf_kernel
def _loop_residual(a_k, a_alpha1, a_alpha2, k_star, gain, offset, k00, k10, k01):
    """a_K − gain (K* − K(a1, a2)) − offset, with a_i = sat(a_αi + a_K) and K affine in (a1, a2)."""
    a1, a2 = renshaw_kernel(a_alpha1, a_k), renshaw_kernel(a_alpha2, a_k)
    k = k00 + (k10 - k00) * a1 + (k01 - k00) * a2
    return a_k - gain * (k_star - k) - offset


@loop_kernel
def solve_stiffness_loop_kernel(alpha, omega, a_alpha1, a_alpha2, k_star, gain, offset, pc):
    """The co-activation a_K with a_K = gain · (K* − K_comp(a1, a2)) + offset, solved exactly.

    K (9) is affine in each activation at fixed (α, ω), and a_i = sat(a_αi + a_K) is
    piecewise linear in a_K, so the residual is piecewise linear with breakpoints where a
    muscle saturates: evaluate it there and interpolate on the segment where it changes
    sign (slope 1 beyond the outermost breakpoints, where both muscles are saturated).
    """
    parts = joint_stiffness_parts_kernel(alpha, omega, pc)
    return _solve_parts_loop(parts, a_alpha1, a_alpha2, k_star, gain, offset, pc)


@inline_kernel
def _solve_parts_loop(parts, a_alpha1, a_alpha2, k_star, gain, offset, pc):
    """:func:`solve_stiffness_loop_kernel` from the curves' parts at (α, ω) (:func:`joint_stiffness_parts_kernel`)."""
    k00 = stiffness_from_parts_kernel(parts, 0.0, 0.0, pc)
    k10 = stiffness_from_parts_kernel(parts, 1.0, 0.0, pc)
    k01 = stiffness_from_parts_kernel(parts, 0.0, 1.0, pc)
    return solve_affine_loop_kernel(a_alpha1, a_alpha2, k_star, gain, offset, k00, k10, k01)


@leaf_kernel
def solve_affine_loop_kernel(a_alpha1, a_alpha2, k_star, gain, offset, k00, k10, k01):
    """a_K = gain · (K* − K) + offset, a_i = sat(a_αi + a_K), K = k00 + (k10 − k00) a1 + (k01 − k00) a2.

    The solve of :func:`solve_stiffness_loop_kernel` for any K affine in the two activations
    (k10: muscle 1 alone at full activation, k01: muscle 2 alone); the arm's controller too.
    """
    lo, hi = smaller(-a_alpha1, -a_alpha2), larger(-a_alpha1, -a_alpha2)
    pts = (lo, smaller(hi, lo + 1.0), larger(hi, lo + 1.0), hi + 1.0)
    g_prev = _loop_residual(pts[0], a_alpha1, a_alpha2, k_star, gain, offset, k00, k10, k01)
    if g_prev >= 0.0:
        return pts[0] - g_prev
    for j in range(1, 4):
        g = _loop_residual(pts[j], a_alpha1, a_alpha2, k_star, gain, offset, k00, k10, k01)
        if g >= 0.0:
            return pts[j - 1] + (pts[j] - pts[j - 1]) * (-g_prev) / (g - g_prev)
        g_prev = g
    return pts[3] - g_prev


@leaf_kernel
def windup_kernel(e_k, a_alpha1, a_alpha2, a_k):
    """True where both muscles saturate in the direction e_K pushes (the integral is then frozen)."""
    up = (e_k > 0.0) & (a_alpha1 + a_k >= 1.0) & (a_alpha2 + a_k >= 1.0)
    down = (e_k < 0.0) & (a_alpha1 + a_k <= 0.0) & (a_alpha2 + a_k <= 0.0)
    return up | down


@array_kernel
def window_kernel(ring, pos, total, new):
    """The window of |e| dt of (17) advanced by one sample ``new``: returns (its sum, the next position).

    A ring of the last n samples (rectangle rule; it starts zeroed, so the window fills from
    empty). The running sum is recomputed exactly once per lap of the ring, so that rounding
    cannot accumulate over long runs.
    """
    n = ring.shape[0]
    total += new - ring[pos]
    ring[pos] = new
    pos = (pos + 1) % n
    if pos == 0:
        total = 0.0
        for j in range(n):
            total += ring[j]
    return total, pos


@leaf_kernel
def adaptation_kernel(window_sum, tau_load, c_s):
    """Adaptive stiffness (17): K*_S = c_S · ∫_{t−T}^{t} |e| dt while τ_L ≠ 0, else 0."""
    return c_s * window_sum if tau_load != 0.0 else 0.0


@loop_kernel
def _solved_pi(alpha, omega, a_alpha1, a_alpha2, k_star, integral, cc, pc):
    """PI (18)-(19) with K_comp evaluated at the activations it produces (backward-Euler integral).

    a_K = c_pK e_K + c_iK (I + e_K dt) with e_K = K* − K_comp(sat(a_α + a_K)); with anti-windup
    the integral is frozen (a_K = c_pK e_K + c_iK I) when both muscles saturate in the direction
    e_K pushes. Returns (a_K, new integral, K_comp).
    """
    parts = joint_stiffness_parts_kernel(alpha, omega, pc)  # every K below is at this (α, ω)
    gain = cc.c_p_k + cc.c_i_k * cc.dt
    a_k = _solve_parts_loop(parts, a_alpha1, a_alpha2, k_star, gain, cc.c_i_k * integral, pc)
    k_comp = stiffness_from_parts_kernel(parts, renshaw_kernel(a_alpha1, a_k), renshaw_kernel(a_alpha2, a_k), pc)
    e_k = k_star - k_comp
    if (cc.anti_windup != 0.0) & windup_kernel(e_k, a_alpha1, a_alpha2, a_k):
        a_k = _solve_parts_loop(parts, a_alpha1, a_alpha2, k_star, cc.c_p_k, cc.c_i_k * integral, pc)
        a1, a2 = renshaw_kernel(a_alpha1, a_k), renshaw_kernel(a_alpha2, a_k)
        return a_k, integral, stiffness_from_parts_kernel(parts, a1, a2, pc)
    return a_k, integral + e_k * cc.dt, k_comp


@loop_kernel
def steady_integral_kernel(alpha, omega, a_alpha1, a_alpha2, k_star, cc, pc):
    """The PI integral at which K_comp = K* with the command it produces (e_K = 0): a_K = c_iK I.

    K_comp = K* is solved as a_K = g (K* − K_comp) with a gain g so large that K_comp
    matches K* to about 1e-12 of its scale (K* out of reach: the nearest end).
    """
    a_k = solve_stiffness_loop_kernel(alpha, omega, a_alpha1, a_alpha2, k_star, _STEADY_GAIN, 0.0, pc)
    return a_k / cc.c_i_k


_STEADY_GAIN = 1e12  # [1/(Nm/rad)]


# Controller state vector: integral of e_K, previous e, window sum, ring position, the
# activations sent last, and the number of samples taken.
_INTEGRAL, _E_PREV, _WSUM, _RING_POS, _A1, _A2, _COUNT, _TAU_F = range(8)
STATE_SIZE = 8
#: Index of the sample counter in the controller state.
STATE_COUNT = _COUNT

#: Signals the controller records at each sample, in this order.
CONTROLLER_SIGNALS = (
    "reference",
    "compliant_reference",
    "error",
    "k_star_cns",
    "k_star_s",
    "k_star",
    "k_comp",
    "a_alpha1",
    "a_alpha2",
    "a_k",
)


@array_kernel
def controller_step_kernel(t, alpha, omega, tau_load, pc, cc, position, stiffness, state, ring, out):
    """One controller sample without delays: updates ``state`` and ``ring`` in place, fills ``out``.

    ``out`` receives the :data:`CONTROLLER_SIGNALS`; returns the activations (a1, a2) to
    hold until the next sample. :func:`controller_update_kernel` with every input measured now.
    """
    return controller_update_kernel(
        t, alpha, omega, tau_load, alpha, omega, 0.0, 0.0, False, pc, cc, position, stiffness, state, ring, out
    )


@array_kernel
def controller_update_kernel(
    t, alpha, omega, tau_load, alpha_k, omega_k, m1, m2, measured, pc, cc, position, stiffness, state, ring, out
):
    """One controller sample from its inputs as measured (each possibly delayed).

    ``alpha``, ``omega``: what the spindle sees; ``tau_load``: the load torque (12), (17) see;
    ``alpha_k``, ``omega_k``: the stiffness estimate's joint state; with ``measured``, K_comp
    (9) is evaluated at the measured activations (m1, m2) and the PI is explicit; otherwise at
    the command itself (the loop solved, or the previous command with ``algebraic_loop =
    "delay"``). Updates ``state`` and ``ring``, fills ``out``; returns the command (a1, a2).
    """
    dt = cc.dt
    alpha_star = reference_kernel(t, position)
    k_cns = reference_kernel(t, stiffness)
    k_s = adaptation_kernel(state[_WSUM], tau_load, cc.c_s)
    k_star = k_cns + k_s
    count = state[_COUNT]
    tau_f = tau_load if count == 0.0 else state[_TAU_F] + cc.load_filter * (tau_load - state[_TAU_F])
    state[_TAU_F] = tau_f
    ref = compliant_reference_kernel(
        alpha_star, tau_f, k_star, cc.offset_sign, cc.bound_reference, pc.alpha_min, pc.alpha_max
    )
    error = ref - alpha
    if cc.velocity_derivative != 0.0:
        rate = reference_rate_kernel(t, position) - omega
    elif count == 0.0:
        rate = 0.0
    else:
        rate = (error - state[_E_PREV]) / dt
    a_ms = spindle_kernel(error, rate, cc.c_p, cc.c_d)
    inhibition = reciprocal_inhibition_kernel(error)
    a_alpha1, a_alpha2 = alpha_motor_neurons_kernel(ref, a_ms, inhibition, cc.c_ff_alpha, cc.c_p_alpha)
    if (count == 0.0) & (cc.steady_start != 0.0) & (cc.c_i_k > 0.0):  # as if at rest before t = 0
        state[_INTEGRAL] = steady_integral_kernel(alpha_k, omega_k, a_alpha1, a_alpha2, k_star, cc, pc)
    if measured:
        k_comp = joint_stiffness_kernel(alpha_k, omega_k, m1, m2, pc)
        a_k, integral = stiffness_pi_kernel(
            k_star - k_comp, state[_INTEGRAL], dt, cc.c_p_k, cc.c_i_k, a_alpha1, a_alpha2, cc.anti_windup
        )
    elif cc.solve_loop != 0.0:
        a_k, integral, k_comp = _solved_pi(alpha_k, omega_k, a_alpha1, a_alpha2, k_star, state[_INTEGRAL], cc, pc)
    else:
        k_comp = joint_stiffness_kernel(alpha_k, omega_k, state[_A1], state[_A2], pc)
        a_k, integral = stiffness_pi_kernel(
            k_star - k_comp, state[_INTEGRAL], dt, cc.c_p_k, cc.c_i_k, a_alpha1, a_alpha2, cc.anti_windup
        )
    a1 = renshaw_kernel(a_alpha1, a_k)
    a2 = renshaw_kernel(a_alpha2, a_k)

    state[_WSUM], pos = window_kernel(ring, int(state[_RING_POS]), state[_WSUM], abs(error) * dt)
    state[_RING_POS] = pos
    state[_INTEGRAL] = integral
    state[_E_PREV] = error
    state[_A1] = a1
    state[_A2] = a2
    state[_COUNT] = count + 1.0

    out[0] = alpha_star
    out[1] = ref
    out[2] = error
    out[3] = k_cns
    out[4] = k_s
    out[5] = k_star
    out[6] = k_comp
    out[7] = a_alpha1
    out[8] = a_alpha2
    out[9] = a_k
    return a1, a2


#: |ω| beyond this [rad/s] stops a closed-loop run as diverged.
MAX_SPEED = 1e4

_I_A_ALPHA1, _I_A_ALPHA2, _I_A_K = (CONTROLLER_SIGNALS.index(n) for n in ("a_alpha1", "a_alpha2", "a_k"))


@array_kernel
def divergence_kernel(alpha, omega, row, limit):
    """0 if a closed-loop sample looks sane, else a code: 1 not finite, 2 |ω| > MAX_SPEED,
    3/4/5 |a_α1| / |a_α2| / |a_K| above ``limit`` (activations live in [0, 1])."""
    if not (math.isfinite(alpha) & math.isfinite(omega)):
        return 1
    for j in range(row.shape[0]):
        if not math.isfinite(row[j]):
            return 1
    if abs(omega) > MAX_SPEED:
        return 2
    if abs(row[_I_A_ALPHA1]) > limit:
        return 3
    if abs(row[_I_A_ALPHA2]) > limit:
        return 4
    if abs(row[_I_A_K]) > limit:
        return 5
    return 0


def divergence_message(code: int, t: float, alpha: float, omega: float, row, limit: float) -> str:
    """The error message for a :func:`divergence_kernel` code."""
    what = {
        1: "a state or controller signal is not finite",
        2: f"|omega| exceeds {MAX_SPEED:g} rad/s",
        3: f"a_alpha1 = {row[_I_A_ALPHA1]:.4g} exceeds {limit:g} in magnitude",
        4: f"a_alpha2 = {row[_I_A_ALPHA2]:.4g} exceeds {limit:g} in magnitude",
        5: f"a_K = {row[_I_A_K]:.4g} exceeds {limit:g} in magnitude",
    }[code]
    if code >= 3:
        what += " (activations live in [0, 1]): the loop is unstable"
    return f"the run diverged at t = {t:.4f} s: {what}; state alpha = {alpha:.6g} rad, omega = {omega:.6g} rad/s"
