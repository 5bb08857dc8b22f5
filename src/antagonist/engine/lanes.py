"""The lane kernel's vector passes: one loop over the lanes of a block per stage of a step.

The fixed-step engine (:mod:`antagonist.engine.fixed_step`) integrates one variant at a
time. The lane kernel integrates a block of :data:`~antagonist.engine.lane_views.LANES`
variants ("lanes") that share their step grid and state layout together: each
per-variant number (plant constants, load table, command, states, the RK4 stages) is a
row of the block's workspace (:func:`workspace_layout`) with one column per lane, and
each pass here is one loop over the lanes of those rows calling the system's own
kernels (:func:`~antagonist.engine.system.system_rhs_kernel`, :func:`~antagonist.engine.system.events_kernel`),
inlined with everything they call (:func:`~antagonist.engine.lane_views.inlined`).
Those loops have no calls but the math library's and no branches LLVM cannot turn into
selects, so they compile to SIMD instructions across lanes (AVX2: four lanes per
instruction).

A step of the fixed-step engine's :func:`~antagonist.engine.fixed_step.hybrid_step_kernel`
is here :func:`start_step`, four :func:`stage_pass` and :func:`end_pass`: the classical
RK4 step with the contacts held, its stages accumulated in the scalar engine's order,
so that every lane's numbers equal the scalar engine's bit for bit; lanes whose event
word changed over the step are marked and stepped again by the scalar engine's
:func:`~antagonist.engine.fixed_step.step_through_events_kernel` (:mod:`antagonist.engine.lane_block`,
which also runs the per-lane parts: the drive's samples and commands, the failures).
"""

from __future__ import annotations

import numpy as np

from antagonist._jit import array_kernel, loop_kernel
from antagonist.engine.lane_views import LANES, inlined, lane_record, lane_view, leaf_count
from antagonist.engine.system import MOTION, SystemConstants, events_kernel, system_rhs_kernel
from antagonist.inputs.loads import ROW_WIDTH
from antagonist.model.activation_dynamics import ActivationConstants
from antagonist.model.constants import PlantConstants

__all__ = [
    "bounds_pass",
    "copy_rows",
    "end_pass",
    "events_pass",
    "lane_column",
    "lane_command",
    "lane_loads",
    "lane_system",
    "stage_pass",
    "start_step",
    "workspace_layout",
]

_N_PLANT = leaf_count(PlantConstants)
_N_SYSTEM = _N_PLANT + leaf_count(ActivationConstants)
_rhs = inlined(system_rhs_kernel)
_events = inlined(events_kernel)


@array_kernel
def workspace_layout(ns, nr):
    """First rows of a block's workspace for ``ns`` states and ``nr`` load-table rows.

    Rows: the system constants (plant then activation, :func:`lane_record` order), the
    states' lower and upper bounds, the load table (row by row), the command (six
    numbers), then the state, its value at the interval's start, the RK4 stage
    derivative, weighted sum, stage state and trial state. Returns (low, up, loads,
    command, x, x_last, k, acc, stage, trial, rows).
    """
    low = _N_SYSTEM
    up = low + ns
    loads = up + ns
    command = loads + ROW_WIDTH * nr
    x = command + 6
    x_last = x + ns
    k = x_last + ns
    acc = k + ns
    stage = acc + ns
    trial = stage + ns
    return low, up, loads, command, x, x_last, k, acc, stage, trial, trial + ns


@array_kernel
def lane_system(ws, lane, at_token, like):
    """A lane's SystemConstants; the activations' index is the group's, known at compile time.

    Lane groups have rigid tendons (:func:`~antagonist.engine.lane_batch.lane_groups`)."""
    plant = lane_record(ws, lane, LANES, like.plant)
    activation = lane_record(ws, _N_PLANT * LANES + lane, LANES, like.activation)
    return SystemConstants(plant, activation, len(at_token) - 1, like.tendon, -1)  # rigid tendons only


@array_kernel
def lane_loads(ws, lane, first, nr_token):
    return lane_view(ws, first * LANES + lane, (len(nr_token), ROW_WIDTH), (ROW_WIDTH * LANES, LANES))


@array_kernel
def lane_column(ws, lane, first, n):
    """Rows first .. first + n - 1 of the lane, as a 1-D array."""
    return lane_view(ws, first * LANES + lane, (n,), (LANES,))


@array_kernel
def lane_command(ws, lane, first):
    """The lane's command (six numbers from row ``first``), read with the workspace's constant strides."""
    c = lane_view(ws, first * LANES + lane, (6,), (LANES,))
    return (c[0], c[1], c[2], c[3], c[4], c[5])


# ---------------------------------------------------------------------------- vector passes


@loop_kernel
def events_pass(t_window, ws, words, tokens, like):
    """The event word of every lane at its state (an interval's start)."""
    ns_token, nr_token, at_token = tokens
    lay = workspace_layout(len(ns_token), len(nr_token))
    for lane in range(LANES):
        sc = lane_system(ws, lane, at_token, like)
        words[lane] = _events(
            t_window, ws[lay[4], lane], ws[lay[4] + 1, lane], sc, lane_loads(ws, lane, lay[2], nr_token)
        )


@loop_kernel
def start_step(ws, tokens):
    """Stage state = state and weighted sum = 0 for every lane, as the RK4 step starts."""
    ns = len(tokens[0])
    lay = workspace_layout(ns, len(tokens[1]))
    for j in range(ns):
        for lane in range(LANES):
            ws[lay[8] + j, lane] = ws[lay[4] + j, lane]
            ws[lay[7] + j, lane] = 0.0


@loop_kernel
def stage_pass(t, weight, node_h, t_window, ws, words, tokens, like):
    """One RK4 stage for every lane, contacts held: k = f(t, stage), sum += weight k, stage = x + node_h k."""
    ns_token, nr_token, at_token = tokens
    ns = len(ns_token)
    lay = workspace_layout(ns, len(nr_token))
    for lane in range(LANES):
        sc = lane_system(ws, lane, at_token, like)
        x = lane_column(ws, lane, lay[4], ns)
        k = lane_column(ws, lane, lay[6], ns)
        acc = lane_column(ws, lane, lay[7], ns)
        stage = lane_column(ws, lane, lay[8], ns)
        loads = lane_loads(ws, lane, lay[2], nr_token)
        _rhs(t, t_window, stage, lane_command(ws, lane, lay[3]), sc, loads, words[lane] & ~MOTION, k)
        for j in range(ns):
            acc[j] += weight * k[j]
            stage[j] = x[j] + node_h * k[j]


@loop_kernel
def end_pass(h, t_window, ws, words, redo, tokens, like):
    """Trial = x + h sum; where the event word stays, the lane takes it; else it is marked for a redo.

    Returns how many lanes are marked.
    """
    ns_token, nr_token, at_token = tokens
    ns = len(ns_token)
    lay = workspace_layout(ns, len(nr_token))
    # Three loops rather than one: each vectorises alone, LLVM does not split the one.
    for j in range(ns):
        for lane in range(LANES):
            ws[lay[9] + j, lane] = ws[lay[4] + j, lane] + h * ws[lay[7] + j, lane]
    marked = 0
    for lane in range(LANES):
        sc = lane_system(ws, lane, at_token, like)
        end = _events(t_window, ws[lay[9], lane], ws[lay[9] + 1, lane], sc, lane_loads(ws, lane, lay[2], nr_token))
        mark = 0 if end == words[lane] else 1
        redo[lane] = mark
        marked += mark
    for j in range(ns):
        for lane in range(LANES):
            if redo[lane] == 0:
                ws[lay[4] + j, lane] = ws[lay[9] + j, lane]
    return marked


@loop_kernel
def bounds_pass(ws, outside, tokens):
    """outside[lane] = 1 where the lane's state left its bounds or is not finite; returns how many."""
    ns = len(tokens[0])
    lay = workspace_layout(ns, len(tokens[1]))
    count = 0
    for lane in range(LANES):
        inside = True
        for j in range(ns):
            v = ws[lay[4] + j, lane]
            inside &= (ws[lay[0] + j, lane] <= v) & (v <= ws[lay[1] + j, lane]) & np.isfinite(v)
        outside[lane] = 0 if inside else 1
        count += outside[lane]
    return count


@loop_kernel
def copy_rows(ws, to, frm, n):
    for j in range(n):
        for lane in range(LANES):
            ws[to + j, lane] = ws[frm + j, lane]
