"""The floor: a bare compiled kernel of Fig. 3c, the least a fixed-step RK4 run can cost.

Fig. 3c (the bundled ``fig3-high`` scenario: constant activations, tip force, 3 kg tip
mass, a 20 Nm pulse over [2, 2.02) s, 5 s) integrated with classical RK4 at 1 ms, written
the way nobody would ship it: every constant is a module global that numba bakes into the
machine code at compile time, the state is two local floats, the load is a step index
test, and there is no grid, no load table, no drive, no state-bound check and no contact
or event handling. The joint stops are left out: α stays inside the working range in
this run (:func:`check` verifies it), so they never push.

Two kernels:

``floor_kernel``
    No events at all: the RK4 steps run straight through the instants where ω changes
    sign, where F_V's slope jumps (a kink in the right-hand side).
``floor_kernel_reversals``
    The same plus what antagonist's fixed-step engine does at those kinks: a step over
    which the direction of motion changes (|ω| > 1e-9 rad/s up, down, or at rest) is
    redone, the switching instant located by 40 bisections and the step finished from
    there. With it the floor integrates the same numbers as the library.

The constants are read from the library's own prepared run of ``fig3-high`` when this
module is imported (so the two cannot drift apart), then frozen into the kernels.
:func:`check` runs both kernels against ``antagonist``'s fixed-step engine and prints
max |Δα|: the event-free kernel differs where the lever reverses (~1e-8 rad), the one
with reversals agrees to ~1e-12 rad or better, so it is the same model.

Run ``python benchmarks/floor.py`` to print the check and the cost per step.
"""

from __future__ import annotations

import math
import statistics
import time

import numba
import numpy as np

import antagonist as ag
from antagonist.engine.prepare import prepare
from antagonist.inputs.loads import external_torque_kernel

__all__ = ["N_STEPS", "check", "floor_kernel", "floor_kernel_reversals", "floor_step_cost"]

_PLAN = prepare(ag.load_scenario(ag.bundled_scenario("fig3-high")))
_PC = _PLAN.run.system.plant
_X0 = _PLAN.run.x0

_LOADS = _PLAN.run.loads

# --- the model's constants, as globals (numba freezes them at compile time) --------------
R = _PC.r  # moment arm [m]
INERTIA = _PC.inertia  # J + M_L l^2 [kg m^2]
GRAVITY_MOMENT = _PC.gravity_moment  # (m l/2 + M_L l) g [Nm]
E_OFF, E_W, E_FMAX, E_KP, E_PL0, E_VMAX, E_NN, E_KV = _PC.extensor  # M1: [m], [m], [N], [-], [m], [m/s], [-], [-]
F_OFF, F_W, F_FMAX, F_KP, F_PL0, F_VMAX, F_NN, F_KV = _PC.flexor  # M2, same units
LENGTHENING = 7.56  # eq. (5)'s constant
ALPHA0, OMEGA0 = float(_X0[0]), float(_X0[1])  # [rad], [rad/s]
H = 1e-3  # RK4 step [s]
N_STEPS = 5000  # 5 s
PULSE_ON, PULSE_OFF = 2000, 2020  # steps with the pulse: [2.0, 2.02) s
TAU_OFF = float(external_torque_kernel(1.0, 1.0, 0.0, 0.0, _LOADS, -1))  # F_L l [Nm]
TAU_ON = float(external_torque_kernel(2.01, 2.01, 0.0, 0.0, _LOADS, -1))  # F_L l + 20 Nm [Nm]
AT_REST = 1e-9  # |ω| below this is neither direction [rad/s] (as the engine)
LOCATE = 40  # bisection halvings


def _activations():
    """(a1, a2) of the scenario, as the library resolved them (eq. 11 for a2)."""
    sc = _PLAN.scenario.activation
    return float(sc.a1[0]), float(sc.a2[0])


A1, A2 = _activations()


@numba.njit(inline="always")
def _force(dl, v, a, off_w, kp, pl0, vmax, nn, kv, fmax):
    """Muscle force [N] at length deviation dl [m], shortening velocity v [m/s], activation a."""
    fla = 0.0
    if abs(dl) < off_w:
        x = dl / off_w
        fla = 1.0 - x * x
    if v > 0.0:
        fv = 0.0 if v >= vmax else (vmax - v) / (vmax + kv * v)
    else:
        fv = nn + (nn - 1.0) * (vmax + v) / (LENGTHENING * kv * v - vmax)
    flp = 0.0
    if dl >= 0.0:
        x = dl / pl0
        flp = kp * x * x
    return (fla * fv * a + flp) * fmax


@numba.njit(inline="always")
def _accel(alpha, omega, tau_load):
    """dω/dt [rad/s^2] of eq. (7), no stops."""
    f1 = _force(E_OFF + R * alpha, -R * omega, A1, E_W, E_KP, E_PL0, E_VMAX, E_NN, E_KV, E_FMAX)
    f2 = _force(F_OFF - R * alpha, R * omega, A2, F_W, F_KP, F_PL0, F_VMAX, F_NN, F_KV, F_FMAX)
    tau = R * (f2 - f1)
    return (tau - GRAVITY_MOMENT * math.cos(alpha) - tau_load) / INERTIA


@numba.njit(inline="always")
def _rk4(x, w, h, tau):
    """One classical RK4 step of (α, ω) over h with a constant load torque."""
    k1x, k1w = w, _accel(x, w, tau)
    x2, w2 = x + 0.5 * h * k1x, w + 0.5 * h * k1w
    k2x, k2w = w2, _accel(x2, w2, tau)
    x3, w3 = x + 0.5 * h * k2x, w + 0.5 * h * k2w
    k3x, k3w = w3, _accel(x3, w3, tau)
    x4, w4 = x + h * k3x, w + h * k3w
    k4x, k4w = w4, _accel(x4, w4, tau)
    x1 = x + h * (k1x / 6.0 + k2x / 3.0 + k3x / 3.0 + k4x / 6.0)
    w1 = w + h * (k1w / 6.0 + k2w / 3.0 + k3w / 3.0 + k4w / 6.0)
    return x1, w1


@numba.njit
def floor_kernel(out):
    """Fig. 3c, RK4 at 1 ms, no events: α after each step into out[1:], out[0] = α(0)."""
    x, w = ALPHA0, OMEGA0
    out[0] = x
    for k in range(N_STEPS):
        tau = TAU_ON if PULSE_ON <= k < PULSE_OFF else TAU_OFF
        x, w = _rk4(x, w, H, tau)
        out[k + 1] = x
    return w


@numba.njit(inline="always")
def _direction(w):
    if w > AT_REST:
        return 1
    if w < -AT_REST:
        return -1
    return 0


@numba.njit
def _through_reversal(x, w, h, tau, d):
    """The step over which the direction of motion changes: locate each change, step past it."""
    remaining = h
    for _ in range(8):
        x1, w1 = _rk4(x, w, remaining, tau)
        if _direction(w1) == d:
            return x1, w1
        lo, hi = 0.0, remaining
        for _ in range(LOCATE):
            mid = 0.5 * (lo + hi)
            _, wm = _rk4(x, w, mid, tau)
            if _direction(wm) == d:
                lo = mid
            else:
                hi = mid
        x, w = _rk4(x, w, hi, tau)
        d = _direction(w)
        remaining -= hi
        if remaining <= 0.0:
            return x, w
    return _rk4(x, w, remaining, tau)


@numba.njit
def floor_kernel_reversals(out):
    """As :func:`floor_kernel`, with the steps over a reversal of ω redone as the engine does."""
    x, w = ALPHA0, OMEGA0
    out[0] = x
    for k in range(N_STEPS):
        tau = TAU_ON if PULSE_ON <= k < PULSE_OFF else TAU_OFF
        d = _direction(w)
        x1, w1 = _rk4(x, w, H, tau)
        if _direction(w1) != d:
            x1, w1 = _through_reversal(x, w, H, tau, d)
        x, w = x1, w1
        out[k + 1] = x
    return w


def floor_step_cost(kernel=floor_kernel, repeats=200):
    """Median wall time of one call of ``kernel`` [s] (5000 steps), after a warm-up call."""
    out = np.empty(N_STEPS + 1)
    kernel(out)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        kernel(out)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def check(alpha_ours=None):
    """max |α_floor − α_ours| [rad] for both kernels, and ours' α range; ours from ``ag.simulate``."""
    if alpha_ours is None:
        alpha_ours = ag.simulate(_PLAN.scenario).alpha
    out = np.empty(N_STEPS + 1)
    floor_kernel(out)
    plain = float(np.abs(out - alpha_ours).max())
    floor_kernel_reversals(out)
    reversals = float(np.abs(out - alpha_ours).max())
    lo, hi = float(alpha_ours.min()), float(alpha_ours.max())
    inside = _PC.alpha_min < lo and hi < _PC.alpha_max
    return {"no_events": plain, "reversals": reversals, "alpha_range": (lo, hi), "inside_stops": inside}


def _main():
    result = check()
    lo, hi = result["alpha_range"]
    print(f"a1 = {A1:.17g}, a2 = {A2:.17g}, tau_L = {TAU_OFF:g} / {TAU_ON:g} Nm")
    print(f"ours: alpha in [{lo:.4f}, {hi:.4f}] rad, inside the stops: {result['inside_stops']}")
    for name, kernel in (("floor_kernel", floor_kernel), ("floor_kernel_reversals", floor_kernel_reversals)):
        err = result["no_events" if kernel is floor_kernel else "reversals"]
        wall = floor_step_cost(kernel)
        print(f"{name:24s} max |d alpha| vs ours {err:.2e} rad, {wall / N_STEPS * 1e6:.3f} us/step")


if __name__ == "__main__":
    _main()
