"""The compiled fixed-step engine: classical RK4 on a grid aligned to every event.

The grid is the union of the drive's samples (the recorded samples of a schedule, the
samples of a controller) and the inputs' switch times; each grid interval is cut into
equal RK4 steps no longer than ``dt``. A pulse edge or a controller sample therefore
never falls inside a step, which is where most fixed-step error would come from. The
loads are seen with the interval's midpoint as their window time (as in the reference
engine), the drive samples with the same kernel as in the reference engine, and the
right-hand side is the system's (:mod:`antagonist.engine.system`): one set of equations,
two integrators.

After every grid interval the state is checked against its declared bounds
(:class:`~antagonist.model.states.StateDecl`; NaN fails too): one comparison per state
and interval, none inside the RK4 steps. A state outside stops the run with
:data:`STATE_OUT_OF_BOUNDS`, the offending state and the last state that was still in
bounds (the previous grid point's), laid out as :func:`fail_size` says;
:mod:`antagonist.engine.guards` turns that into the message.
"""

from __future__ import annotations

import numpy as np

from antagonist._borrow import alive, borrowed
from antagonist._jit import array_kernel, loop_kernel
from antagonist.engine.drives import drive_command, drive_measures_load, drive_sample
from antagonist.engine.system import (
    AT_REST,
    MOTION,
    MOVING_DOWN,
    MOVING_UP,
    activation_states_kernel,
    events_kernel,
    fibre_states_kernel,
    store_states_kernel,
    system_rates_kernel,
    system_start_kernel,
)
from antagonist.inputs.loads import external_torque_kernel

__all__ = [
    "STATE_OUT_OF_BOUNDS",
    "active_loads_kernel",
    "fail_size",
    "interval_steps_kernel",
    "rk4_kernel",
    "rk4_step_kernel",
    "run_fixed_step_kernel",
    "sample_drive_kernel",
    "step_grid",
    "step_through_events_kernel",
]


#: The code :func:`run_fixed_step_kernel` returns when a state left its bounds or stopped
#: being finite (a drive's own codes are positive).
STATE_OUT_OF_BOUNDS = -1


def fail_size(n_states: int) -> int:
    """Length of the ``fail`` array of :func:`run_fixed_step_kernel` for ``n_states`` states:
    (t, x..., t_last, x_last...), where the run stopped and the last grid point before it."""
    return 2 + 2 * n_states


def step_grid(samples: np.ndarray, switches: np.ndarray, dt: float):
    """Grid times, RK4 steps per interval, and each grid point's sample index (or -1).

    Times closer than 1e-12 s are merged. The steps are counted in floating point first:
    a count beyond what an int64 holds (a dt absurdly small for the grid) raises
    ``OverflowError`` instead of wrapping around.
    """
    times = np.union1d(samples, switches)
    keep = np.concatenate([[True], np.diff(times) > 1e-12])
    grid = times[keep]
    steps = np.maximum(1.0, np.ceil(np.diff(grid) / dt - 1e-9))
    if steps.size and not steps.max() < 2.0**62:
        raise OverflowError(f"a grid interval would need {steps.max():.3g} RK4 steps of {dt:g} s")
    substeps = steps.astype(np.int64)
    record = np.full(grid.size, -1, dtype=np.int64)
    record[np.searchsorted(grid, samples - 1e-12)] = np.arange(samples.size)
    return grid, substeps, record


# Classical RK4 on scalars: (α, ω), the activation states (s1, s2: unused, rate 0,
# without activation dynamics) and the fibre states (f1, f2: unused, rate 0, with rigid
# tendons) stay in registers, and the right-hand side
# (system_rates_kernel) is compiled into the step once, inside the loop over stages (not
# once per stage: that would multiply the compiled code by four). The operations and their
# order are those of the textbook loop (acc = 0 + k1/6 + k2/3 + k3/3 + k4/6; stage states
# x + (c h) k), so results do not depend on how the step is written.
_NODES = (0.0, 0.5, 0.5, 1.0)
_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


@array_kernel
def rk4_kernel(t, h, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, contacts):
    """One classical Runge-Kutta step of the system's rates from (α, ω, s1, s2, f1, f2) at t over h.

    The contacts are held as ``contacts`` says (-1: they follow the state). Returns the
    six new values.
    """
    z0, z1, z2, z3, z4, z5 = y0, y1, y2, y3, y4, y5
    a0, a1, a2, a3, a4, a5 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for stage in range(4):
        k0, k1, k2, k3, k4, k5 = system_rates_kernel(
            t + _NODES[stage] * h, t_window, z0, z1, z2, z3, z4, z5, command, sc, loads, contacts
        )
        w = _WEIGHTS[stage]
        a0, a1, a2, a3 = a0 + w * k0, a1 + w * k1, a2 + w * k2, a3 + w * k3
        a4, a5 = a4 + w * k4, a5 + w * k5
        if stage < 3:
            c = _NODES[stage + 1] * h
            z0, z1, z2, z3 = y0 + c * k0, y1 + c * k1, y2 + c * k2, y3 + c * k3
            z4, z5 = y4 + c * k4, y5 + c * k5
    return y0 + h * a0, y1 + h * a1, y2 + h * a2, y3 + h * a3, y4 + h * a4, y5 + h * a5


@loop_kernel
def rk4_called_kernel(t, h, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, contacts):
    """:func:`rk4_kernel` as a called function, for the rare path (one compiled copy for its call sites)."""
    return rk4_kernel(t, h, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, contacts)


@array_kernel
def rk4_step_kernel(t, h, t_window, x, out, command, sc, loads, contacts):
    """:func:`rk4_kernel` on a state vector: the step from x into ``out`` (which may be ``x``)."""
    s1, s2 = activation_states_kernel(x, sc)
    f1, f2 = fibre_states_kernel(x, sc)
    y0, y1, y2, y3, y4, y5 = rk4_kernel(t, h, t_window, x[0], x[1], s1, s2, f1, f2, command, sc, loads, contacts)
    store_states_kernel(out, y0, y1, y2, y3, y4, y5, sc)


_LOCATE_ITERATIONS = 40  # bisection halvings: a 1 ms step is resolved to ~1e-15 s
_MAX_EVENTS_PER_STEP = 8
_GUIDE_ITERATIONS = 12  # regula falsi trials before the bisection (motion events only)
_GUIDE_WIDTH = 2.0**-34  # ... until the bracket is this fraction of the step or less


@array_kernel
def motion_margin_kernel(word, omega):
    """How far ω is inside the direction of motion ``word`` holds (> 0 inside, <= 0 left it:
    MOVING_UP needs ω > AT_REST, MOVING_DOWN ω < −AT_REST, at rest |ω| <= AT_REST)."""
    if word & MOVING_UP:
        return omega - AT_REST
    if word & MOVING_DOWN:
        return -omega - AT_REST
    return AT_REST - abs(omega)


@array_kernel
def guide_bracket_kernel(t, h, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, word, held_word, g_end):
    """A bracket [a, b] of the instant within a step of size h where the direction of motion
    leaves ``word``: the step over a keeps ``word``, the step over b does not (b = h: the
    whole step does not; ``g_end`` the end's :func:`motion_margin_kernel`).

    Regula falsi (Illinois) on the margin of the held-contact RK4 step's ω, until the
    bracket is ``_GUIDE_WIDTH`` of the step or after ``_GUIDE_ITERATIONS`` trials. Only the
    event word decides which side a trial lands on; the margin only picks the next trial
    (the midpoint where the two disagree).
    """
    a, b = 0.0, h
    ga, gb = motion_margin_kernel(word, y1), g_end
    side = 0
    for _ in range(_GUIDE_ITERATIONS):
        if b - a <= _GUIDE_WIDTH * h:
            break
        c = a + (b - a) * ga / (ga - gb) if ga > 0.0 >= gb else 0.5 * (a + b)
        c = min(max(c, a + 1e-6 * (b - a)), b - 1e-6 * (b - a))
        z0, z1, _, _, _, _ = rk4_called_kernel(t, c, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, held_word)
        gc = motion_margin_kernel(word, z1)
        if events_kernel(t_window, z0, z1, sc, loads) == word:
            a, ga = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
        else:
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
    return a, b


@loop_kernel
def step_through_events_kernel(t, h, t_window, x, command, sc, loads, word):
    """The rare path of a step: one over which the event word changes (x updated in place).

    Those instants are where a contact (joint stop, obstacle) switches on or off, a jump
    with a damped contact, and where the lever reverses (F_V's slope jumps at ω = 0: a
    kink). ``word`` is :func:`~antagonist.engine.system.events_kernel` at the start. The
    switching instant is found by bisection on the held-contact trajectory (each trial one
    RK4 step from the start, on the smooth side of the switch), the state is advanced to
    just past it, and the rest of the step is taken from there, up to
    _MAX_EVENTS_PER_STEP times. Returns the new event word.

    Where only the direction of motion changes (most events), :func:`guide_bracket_kernel`
    first brackets the instant with a few trials, and the bisection takes a trial only at
    midpoints inside that bracket: a midpoint before it keeps the word and one after it
    does not, so the bisection takes the same halvings, and ends at the same instant, as
    with a trial at every midpoint (as long as the word changes once within the step),
    with about 12 trials instead of 40.
    """
    remaining = h
    y0, y1 = x[0], x[1]
    y2, y3 = activation_states_kernel(x, sc)
    y4, y5 = fibre_states_kernel(x, sc)
    for _ in range(_MAX_EVENTS_PER_STEP):
        held_word = word & ~MOTION
        z0, z1, z2, z3, z4, z5 = rk4_called_kernel(
            t, remaining, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, held_word
        )
        end = events_kernel(t_window, z0, z1, sc, loads)
        if end == word:
            store_states_kernel(x, z0, z1, z2, z3, z4, z5, sc)
            return word
        a, b = 0.0, remaining
        if (end & ~MOTION) == held_word:  # only the direction of motion changes
            a, b = guide_bracket_kernel(t, remaining, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads,
                                        word, held_word, motion_margin_kernel(word, z1))  # fmt: skip
        lo, hi = 0.0, remaining
        for _ in range(_LOCATE_ITERATIONS):
            mid = 0.5 * (lo + hi)
            if mid <= a:
                lo = mid
                continue
            if mid >= b:
                hi = mid
                continue
            z0, z1, z2, z3, z4, z5 = rk4_called_kernel(
                t, mid, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, held_word
            )
            if events_kernel(t_window, z0, z1, sc, loads) == word:
                lo = a = mid
            else:
                hi = b = mid
        y0, y1, y2, y3, y4, y5 = rk4_called_kernel(
            t, hi, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, held_word
        )
        word = events_kernel(t_window, y0, y1, sc, loads)
        t += hi
        remaining -= hi
        if remaining <= 0.0:
            store_states_kernel(x, y0, y1, y2, y3, y4, y5, sc)
            return word
    y0, y1, y2, y3, y4, y5 = rk4_called_kernel(t, remaining, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, -1)
    store_states_kernel(x, y0, y1, y2, y3, y4, y5, sc)
    return events_kernel(t_window, y0, y1, sc, loads)


@array_kernel
def interval_steps_kernel(t, h, m, t_window, x, command, sc, loads, word):
    """m RK4 steps of size h from t (x updated in place), each stopping wherever the
    right-hand side is not smooth (:func:`step_through_events_kernel`).

    ``word`` is :func:`~antagonist.engine.system.events_kernel` at the start. Each step is
    taken with the contacts the event word holds at its start, which keeps the right-hand
    side smooth over the step; if the word at the step's end differs, the step is redone
    event by event. Returns the event word at the end (the next interval's start word
    while the same load rows are active).
    """
    y0, y1 = x[0], x[1]
    y2, y3 = activation_states_kernel(x, sc)
    y4, y5 = fibre_states_kernel(x, sc)
    for s in range(m):
        z0, z1, z2, z3, z4, z5 = rk4_kernel(
            t + s * h, h, t_window, y0, y1, y2, y3, y4, y5, command, sc, loads, word & ~MOTION
        )
        end = events_kernel(t_window, z0, z1, sc, loads)
        if end == word:
            y0, y1, y2, y3, y4, y5 = z0, z1, z2, z3, z4, z5
            continue
        store_states_kernel(x, y0, y1, y2, y3, y4, y5, sc)
        word = step_through_events_kernel(t + s * h, h, t_window, x, command, sc, loads, word)
        y0, y1 = x[0], x[1]
        y2, y3 = activation_states_kernel(x, sc)
        y4, y5 = fibre_states_kernel(x, sc)
    store_states_kernel(x, y0, y1, y2, y3, y4, y5, sc)
    return word


@array_kernel
def active_loads_kernel(t_window, loads, active):
    """The rows of the load table active at ``t_window``, in order, copied into ``active``:
    the table a grid interval sees (returned as a view of ``active``), and the first time
    after ``t_window`` at which a row starts or ends (inf if none): until then the same
    rows are active, so the engine copies them again only there."""
    n = 0
    change = np.inf
    for k in range(loads.shape[0]):
        start, end = loads[k, 1], loads[k, 2]
        if start <= t_window < end:
            for c in range(loads.shape[1]):
                active[n, c] = loads[k, c]
            n += 1
        if t_window < start < change:
            change = start
        elif t_window < end < change:
            change = end
    return active[:n], change


@array_kernel
def sample_drive_kernel(t, first, x, held, sc, drive, loads, memory, row):
    """The drive's sample at t: it measures the state and the load torque (12) and sets ``held``.

    At the first sample, the states that start from the first command are set. Returns
    the drive's code (0: carry on).
    """
    tau = external_torque_kernel(t, t, x[0], x[1], loads, -1) if drive_measures_load(drive) else 0.0
    code = drive_sample(drive, t, x, tau, sc.plant, memory, row, held)
    if first:
        system_start_kernel(x, held, sc)
    return code


@loop_kernel
def run_fixed_step_kernel(run, x, memory, states, excitations, control, fail):
    """Integrate the prepared run (:class:`~antagonist.engine.prepare.PreparedRun`) from state x.

    Fills, per drive sample, ``states`` (the state vector), ``excitations`` (the held
    command u1, u2) and ``control`` (the drive's signals). Returns 0, or a nonzero code
    with ``fail`` = (t, x..., t_last, x_last...) (:func:`fail_size`): the drive's code with
    the state at its sample, or :data:`STATE_OUT_OF_BOUNDS` with the first state outside
    ``run.lower``/``run.upper`` (or not finite) and the last grid point's state.
    """
    # Every array the loop touches is borrowed (no reference counting: antagonist._borrow);
    # the run record and the arguments keep theirs alive, and ``alive(owner)`` at the end the
    # allocation behind held and active (numba frees a local after its last use).
    run, x, memory, fail = borrowed(run), borrowed(x), borrowed(memory), borrowed(fail)
    grid, substeps, record = run.grid, run.substeps, run.record
    sc, drive, loads = run.system, run.drive, run.loads
    lower, upper = run.lower, run.upper
    states, excitations, control = borrowed(states), borrowed(excitations), borrowed(control)
    n_states = x.shape[0]
    owner = np.zeros(2 + loads.size)  # held (2) and the active load rows, in one allocation
    held = borrowed(owner[:2])
    active = borrowed(owner[2:].reshape(loads.shape))
    table, change = active[:0], -np.inf  # the active rows, valid until t_window reaches change
    word, fresh = 0, True  # the event word at x, and whether it must be computed (new rows)
    n = grid.size
    for i in range(n):
        t = grid[i]
        r = record[i]
        if r >= 0:
            code = sample_drive_kernel(t, i == 0, x, held, sc, drive, loads, memory, control[r])
            if code != 0:
                fail[0] = t
                fail[1 + n_states] = t
                for j in range(n_states):
                    fail[1 + j] = x[j]
                    fail[2 + n_states + j] = x[j]
                return code
            for j in range(n_states):
                states[r, j] = x[j]
            excitations[r, 0] = held[0]
            excitations[r, 1] = held[1]
        if i == n - 1:
            break
        span = grid[i + 1] - t
        m = substeps[i]
        h = span / m
        t_window = t + 0.5 * span
        for j in range(n_states):  # the last state known to be in bounds, for the message
            fail[2 + n_states + j] = x[j]
        command = drive_command(drive, t_window, held)  # the drive's command over this interval
        if t_window >= change:
            table, change = active_loads_kernel(t_window, loads, active)
            fresh = True
        if fresh:  # otherwise the last interval's end word: the same rows, the same (α, ω)
            word = events_kernel(t_window, x[0], x[1], sc, table)
            fresh = False
        word = interval_steps_kernel(t, h, m, t_window, x, command, sc, table, word)
        inside = True
        for j in range(n_states):  # NaN compares false: it fails too
            inside &= (lower[j] <= x[j]) & (x[j] <= upper[j]) & np.isfinite(x[j])
        if not inside:
            fail[0] = grid[i + 1]
            fail[1 + n_states] = t
            for j in range(n_states):
                fail[1 + j] = x[j]
            return STATE_OUT_OF_BOUNDS
    alive(owner)
    return 0
