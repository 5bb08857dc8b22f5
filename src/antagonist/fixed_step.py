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

from ._jit import kernel
from .controller import controller_step_kernel, divergence_kernel
from .dynamics import contacts_kernel, open_loop_rhs_kernel, plant_rhs_kernel
from .loads import OBSTACLE, external_torque_kernel

__all__ = [
    "hybrid_step_kernel",
    "rk4_step_kernel",
    "run_fixed_step_kernel",
    "step_grid",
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


@kernel
def _derivatives(t, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, contacts):
    if closed:
        return plant_rhs_kernel(t, t_window, x, w, a1, a2, pc, loads, contacts)
    return open_loop_rhs_kernel(t, t_window, x, w, pc, loads, schedule, linear, contacts)


@kernel
def rk4_step_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, contacts):
    """One classical Runge-Kutta step of (7) from (x, w) = (α, ω) at t over h, the contacts held."""
    args = (a1, a2, pc, loads, schedule, linear, closed, contacts)
    k1x, k1w = _derivatives(t, t_window, x, w, *args)
    k2x, k2w = _derivatives(t + 0.5 * h, t_window, x + 0.5 * h * k1x, w + 0.5 * h * k1w, *args)
    k3x, k3w = _derivatives(t + 0.5 * h, t_window, x + 0.5 * h * k2x, w + 0.5 * h * k2w, *args)
    k4x, k4w = _derivatives(t + h, t_window, x + h * k3x, w + h * k3w, *args)
    return (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w))


_LOCATE_ITERATIONS = 40  # bisection halvings: a 1 ms step is resolved to ~1e-15 s
_MAX_EVENTS_PER_STEP = 8
_MOVING_UP = 1 << 62  # event bit: ω > 0. F_V's slope jumps at ω = 0 (a kink in the right-hand side)


@kernel
def _events(t_window, x, w, pc, loads):
    """The contact word plus the sign of ω: where it changes, the right-hand side is not smooth."""
    word = contacts_kernel(t_window, x, w, pc, loads)
    return word | _MOVING_UP if w > 0.0 else word


@kernel
def hybrid_step_kernel(t, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, has_contacts):
    """An RK4 step of size h that stops wherever the right-hand side is not smooth.

    Those instants are where a contact (joint stop, obstacle) switches on or off, a jump
    with a damped contact, and where ω changes sign (F_V's slope jumps: a kink). The step
    is taken with the contacts of its start held fixed. If the event word at its end
    differs, the switching instant is found by bisection on the same trajectory, the
    state is advanced to it, and the rest of the step is taken from there.
    """
    remaining = h
    for _ in range(_MAX_EVENTS_PER_STEP):
        state = _events(t_window, x, w, pc, loads)
        held = state & ~_MOVING_UP if has_contacts else -1
        x1, w1 = rk4_step_kernel(t, remaining, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, held)
        if _events(t_window, x1, w1, pc, loads) == state:
            return x1, w1
        lo, hi = 0.0, remaining
        for _ in range(_LOCATE_ITERATIONS):
            mid = 0.5 * (lo + hi)
            xm, wm = rk4_step_kernel(t, mid, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, held)
            if _events(t_window, xm, wm, pc, loads) == state:
                lo = mid
            else:
                hi = mid
        x, w = rk4_step_kernel(t, hi, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, held)
        t += hi
        remaining -= hi
        if remaining <= 0.0:
            return x, w
    return rk4_step_kernel(t, remaining, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, -1)


@kernel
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
    a :func:`~antagonist.controller.divergence_kernel` code, or 1 if the state stopped
    being finite. For a closed loop the activations held after each sample are written to
    ``states[:, 2:4]``.
    """
    a1 = 0.0
    a2 = 0.0
    n = grid.size
    has_contacts = pc.limits_on != 0.0
    for k in range(loads.shape[0]):
        if loads[k, 0] == OBSTACLE:
            has_contacts = True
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
        for s in range(m):
            x, w = hybrid_step_kernel(
                t + s * h, h, t_window, x, w, a1, a2, pc, loads, schedule, linear, closed, has_contacts
            )
        if not (np.isfinite(x) and np.isfinite(w)):
            fail[0], fail[1], fail[2] = grid[i + 1], x, w
            return 1
    return 0
