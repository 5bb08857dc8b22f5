"""The compiled fixed-step engine: classical RK4 on a grid aligned to every event.

The grid is the union of the recorded samples (for a closed loop: the controller
samples) and the inputs' switch times; each grid interval is cut into equal RK4 steps no
longer than ``dt``. A pulse edge or a controller sample therefore never falls inside a
step, which is where most fixed-step error would come from. The loads are seen with the
interval's midpoint as their window time (as in the reference engine), the controller
runs at its samples with the same kernel, and the plant's right-hand side is the same
kernel the reference engine integrates: one set of equations, two integrators.
"""

from __future__ import annotations

import numpy as np

from antagonist._jit import array_kernel, loop_kernel
from antagonist.control.controller import controller_step_kernel, divergence_kernel
from antagonist.engine.system import contacts_kernel, rhs_kernel
from antagonist.inputs.loads import CONTACT_BIT_OFFSET, MAX_CONTACT_ROWS, external_torque_kernel

__all__ = [
    "events_kernel",
    "hybrid_step_kernel",
    "rk4_step_kernel",
    "run_fixed_step_kernel",
    "step_grid",
    "step_through_events_kernel",
]


def step_grid(samples: np.ndarray, switches: np.ndarray, dt: float):
    """Grid times, RK4 steps per interval, and each grid point's sample index (or -1).

    Times closer than 1e-12 s are merged.
    """
    times = np.union1d(samples, switches)
    keep = np.concatenate([[True], np.diff(times) > 1e-12])
    grid = times[keep]
    substeps = np.maximum(1, np.ceil(np.diff(grid) / dt - 1e-9)).astype(np.int64)
    record = np.full(grid.size, -1, dtype=np.int64)
    record[np.searchsorted(grid, samples - 1e-12)] = np.arange(samples.size)
    return grid, substeps, record


# Classical RK4 as a loop over its stages, so that the right-hand side is compiled (inlined)
# once per step function rather than four times.
_NODES = (0.0, 0.5, 0.5, 1.0)
_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


@array_kernel
def rk4_step_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, contacts):
    """One classical Runge-Kutta step of (7) from (x, w) = (α, ω) at t over h, the contacts held."""
    sx, sw = x, w
    acc_x, acc_w = 0.0, 0.0
    for stage in range(4):
        dx, dw = rhs_kernel(
            t + _NODES[stage] * h, t_window, sx, sw, a1, a2, pc, loads, schedule, linear, use_schedule, contacts
        )
        acc_x += _WEIGHTS[stage] * dx
        acc_w += _WEIGHTS[stage] * dw
        if stage < 3:
            sx = x + _NODES[stage + 1] * h * dx
            sw = w + _NODES[stage + 1] * h * dw
    return x + h * acc_x, w + h * acc_w


_LOCATE_ITERATIONS = 40  # bisection halvings: a 1 ms step is resolved to ~1e-15 s
_MAX_EVENTS_PER_STEP = 8
# Event bits for the direction of motion: F_V's slope jumps at ω = 0, a kink in the
# right-hand side. |ω| below _AT_REST counts as neither, so that a lever at rest, whose ω
# jitters around 0 by rounding, does not trigger an event every step.
_MOVING_UP = 1 << 62
_MOVING_DOWN = 1 << 61
_MOTION = _MOVING_UP | _MOVING_DOWN
assert CONTACT_BIT_OFFSET + MAX_CONTACT_ROWS <= 61, "contact bits would collide with the motion bits"
_AT_REST = 1e-9  # rad/s


@array_kernel
def events_kernel(t_window, x, w, pc, loads):
    """The contact word plus the direction of motion: where it changes, the right-hand side is not smooth."""
    word = contacts_kernel(t_window, x, w, pc, loads)
    if w > _AT_REST:
        return word | _MOVING_UP
    if w < -_AT_REST:
        return word | _MOVING_DOWN
    return word


@array_kernel
def hybrid_step_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, word):
    """An RK4 step of size h that stops wherever the right-hand side is not smooth.

    Those instants are where a contact (joint stop, obstacle) switches on or off, a jump
    with a damped contact, and where the lever reverses (F_V's slope jumps at ω = 0: a
    kink). ``word`` is :func:`events_kernel` at the start; the step is taken with the
    contacts it holds, which keeps the right-hand side smooth over the step. If the word at
    the end differs, :func:`step_through_events_kernel` redoes the step event by event.
    Returns the new state and its event word.
    """
    x1, w1 = rk4_step_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, word & ~_MOTION)
    end = events_kernel(t_window, x1, w1, pc, loads)
    if end == word:
        return x1, w1, end
    return step_through_events_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, word)


@loop_kernel
def step_through_events_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, word):
    """The rare path of :func:`hybrid_step_kernel`: a step over which the event word changes.

    The switching instant is found by bisection on the held-contact trajectory (each trial
    one RK4 step from the start, on the smooth side of the switch), the state is advanced
    to just past it, and the rest of the step is taken from there, up to
    _MAX_EVENTS_PER_STEP times.
    """
    remaining = h
    for _ in range(_MAX_EVENTS_PER_STEP):
        held = word & ~_MOTION
        x1, w1 = rk4_step_kernel(t, remaining, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, held)
        if events_kernel(t_window, x1, w1, pc, loads) == word:
            return x1, w1, word
        lo, hi = 0.0, remaining
        for _ in range(_LOCATE_ITERATIONS):
            mid = 0.5 * (lo + hi)
            xm, wm = rk4_step_kernel(t, mid, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, held)
            if events_kernel(t_window, xm, wm, pc, loads) == word:
                lo = mid
            else:
                hi = mid
        x, w = rk4_step_kernel(t, hi, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, held)
        word = events_kernel(t_window, x, w, pc, loads)
        t += hi
        remaining -= hi
        if remaining <= 0.0:
            return x, w, word
    x, w = rk4_step_kernel(t, remaining, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, -1)
    return x, w, events_kernel(t_window, x, w, pc, loads)


@loop_kernel
def run_fixed_step_kernel(
    grid,
    substeps,
    record,
    x,
    w,
    pc,
    loads,
    schedule,
    linear,
    closed,
    cc,
    position,
    stiffness,
    state,
    ring,
    limit,
    states,
    control,
    fail,
):
    """Integrate over ``grid``; fills ``states`` (and ``control`` for a closed loop) per sample.

    Returns 0, or a nonzero code with ``fail`` = (t, α, ω) where the run stopped:
    a :func:`~antagonist.control.controller.divergence_kernel` code, or 1 if the state stopped
    being finite. For a closed loop the activations held after each sample are written to
    ``states[:, 2:4]``.
    """
    a1 = 0.0
    a2 = 0.0
    n = grid.size
    use_schedule = not closed
    for i in range(n):
        t = grid[i]
        r = record[i]
        if r >= 0:
            if closed:
                tau = external_torque_kernel(t, t, x, w, loads, -1)
                a1, a2 = controller_step_kernel(t, x, w, tau, pc, cc, position, stiffness, state, ring, control[r])
                code = divergence_kernel(x, w, control[r], limit)
                if code != 0:
                    fail[0], fail[1], fail[2] = t, x, w
                    return code
            states[r, 0] = x
            states[r, 1] = w
            states[r, 2] = a1
            states[r, 3] = a2
        if i == n - 1:
            break
        span = grid[i + 1] - t
        m = substeps[i]
        h = span / m
        t_window = t + 0.5 * span
        word = events_kernel(t_window, x, w, pc, loads)
        for s in range(m):
            x, w, word = hybrid_step_kernel(
                t + s * h, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, use_schedule, word
            )
        if not (np.isfinite(x) & np.isfinite(w)):
            fail[0], fail[1], fail[2] = grid[i + 1], x, w
            return 1
    return 0
