"""The lane kernel's driver: one block of lanes over the whole grid, and the parts run per lane.

:func:`run_lanes_kernel` integrates one block of lanes as
:func:`~antagonist.engine.fixed_step.run_fixed_step_kernel` integrates one variant, in
the same order: at a grid point with a sample, the drive's sample per lane
(:func:`~antagonist.engine.fixed_step.sample_drive_kernel`) and the recording; per grid
interval the command per lane and the event words; per RK4 step the vector passes of
:mod:`antagonist.engine.lanes`, then :func:`~antagonist.engine.fixed_step.step_through_events_kernel`
for each lane whose event word changed; after the interval the bounds check. A lane that
fails (a drive code, a state out of bounds) stops with the scalar engine's code and
``fail`` contents; the others go on.

The per-lane calls get the scalar engine's argument types (C-contiguous arrays: the
lane's state copied into a scratch array, its load table and drive tables from
lane-major copies), so they run the scalar engine's own compiled functions. Threads run
blocks side by side (:func:`~antagonist.engine.lane_batch.run_lane_group`); the kernel
holds the GIL for none of it.
"""

from __future__ import annotations

import numpy as np
from numba.extending import overload

from antagonist._borrow import alive as keep_alive
from antagonist._borrow import borrowed
from antagonist._jit import array_kernel, loop_kernel
from antagonist.control.spec import ControllerDrive
from antagonist.engine.drives import drive_command
from antagonist.engine.fixed_step import STATE_OUT_OF_BOUNDS, sample_drive_kernel, step_through_events_kernel
from antagonist.engine.lane_views import LANES, block_view, lane_record
from antagonist.engine.lanes import (
    bounds_pass,
    copy_rows,
    end_pass,
    events_pass,
    lane_command,
    lane_system,
    stage_pass,
    start_step,
    workspace_layout,
)
from antagonist.inputs.loads import ROW_WIDTH
from antagonist.inputs.schedule import ScheduleDrive

__all__ = ["DRIVE_RECORDS", "drive_numbers", "lane_drive", "run_lanes_kernel"]

#: The drive records the lane kernel rebuilds per lane (:func:`lane_drive`).
DRIVE_RECORDS = (ScheduleDrive, ControllerDrive)
# The stages of the fixed-step engine's classical RK4 step, as fixed_step.rk4_step_kernel
# takes them: stage times t + node h, weighted sum from 0, stage states x + (node h) k.
_NODES = (0.0, 0.5, 0.5, 1.0)
_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


def drive_numbers(drive) -> list[float]:
    """A drive record's numbers in the order :func:`lane_drive` reads them."""
    if isinstance(drive, ScheduleDrive):
        return [float(drive.linear), *drive.table.ravel()]
    scalars = (float(drive.window), float(drive.limit), float(drive.history))
    return [*drive.cc, *scalars, *drive.position.ravel(), *drive.stiffness.ravel()]


def lane_drive(like, numbers):  # pragma: no cover - replaced by the overload in compiled code
    """The drive record of ``like``'s type (and table shapes) from a lane's :func:`drive_numbers`."""
    raise NotImplementedError("lane_drive runs in compiled code only")


# Not inline="always": inlined at numba's IR level into _sample_lanes, the overload made
# the compiled sample drop system_start_kernel's second activation (a2 stayed NaN). LLVM's
# inlining (forceinline) instead: where the record goes unused (a controller's command is
# the held value), its rebuilding disappears (it was 10 % of a closed-loop lane step).
@overload(lane_drive, jit_options={"forceinline": True})
def _lane_drive(like, numbers):
    kind = getattr(like, "instance_class", None)
    if kind is ScheduleDrive:

        def schedule(like, numbers):
            return ScheduleDrive(block_view(numbers, 1, like.table.shape), numbers[0] != 0.0)

        return schedule
    if kind is ControllerDrive:

        def controller(like, numbers):
            n = len(like.cc)
            at = n + 3 + like.position.size
            position = block_view(numbers, n + 3, like.position.shape)
            stiffness = block_view(numbers, at, like.stiffness.shape)
            return ControllerDrive(
                lane_record(numbers, 0, 1, like.cc),
                position,
                stiffness,
                int(numbers[n]),
                numbers[n + 1],
                int(numbers[n + 2]),
            )

        return controller
    return None


@array_kernel
def _lane(block, lane):
    """A lane's C-contiguous row of a lane-major block array (LANES, ...)."""
    size = block.size // LANES
    return block_view(block, lane * size, block.shape[1:])


@array_kernel
def _state_in(ws, lane, first, x):
    for j in range(x.shape[0]):
        x[j] = ws[first + j, lane]


@array_kernel
def _state_out(ws, lane, first, x):
    for j in range(x.shape[0]):
        ws[first + j, lane] = x[j]


@loop_kernel
def _sample_lanes(t, first, r, ws, lanes, x, memory, out, tokens, likes):
    """The drive's sample of every running lane at grid time t, its recording, and its code."""
    loads, drives, held, alive, index = lanes
    states, excitations, control, fail, codes = out
    ns = len(tokens[0])
    lay = workspace_layout(ns, len(tokens[1]))
    n_samples, n_signals = control.shape[1], control.shape[2]
    for lane in range(LANES):
        if alive[lane] == 0:
            continue
        v = index[lane]
        _state_in(ws, lane, lay[4], x)
        u = _lane(held, lane)
        sc = lane_system(ws, lane, tokens[2], likes[0])
        drive = lane_drive(likes[1], _lane(drives, lane))
        row = block_view(control, (v * n_samples + r) * n_signals, (n_signals,))
        mem = block_view(memory, v * memory.shape[1], (memory.shape[1],))
        code = sample_drive_kernel(t, first, x, u, sc, drive, _lane(loads, lane), mem, row)
        _state_out(ws, lane, lay[4], x)  # the first sample may set the activations' start
        if code != 0:
            fail[v, 0] = t
            fail[v, 1 + ns] = t
            for j in range(ns):
                fail[v, 1 + j] = x[j]
                fail[v, 2 + ns + j] = x[j]
            codes[v] = code
            alive[lane] = 0
            continue
        for j in range(ns):
            states[v, r, j] = x[j]
        excitations[v, r, 0] = u[0]
        excitations[v, r, 1] = u[1]


@loop_kernel
def _command_lanes(t_window, ws, lanes, tokens, likes):
    """Every running lane's command over the interval containing t_window, into its rows."""
    _, drives, held, alive, _ = lanes
    first = workspace_layout(len(tokens[0]), len(tokens[1]))[3]
    for lane in range(LANES):
        if alive[lane] != 0:
            command = drive_command(lane_drive(likes[1], _lane(drives, lane)), t_window, _lane(held, lane))
            for j in range(6):
                ws[first + j, lane] = command[j]


@loop_kernel
def _redo_lanes(t, h, t_window, ws, words, redo, lanes, x, work, trial, tokens, like):
    """The step again, event by event, for the running lanes whose event word changed over it."""
    loads, alive = lanes[0], lanes[3]
    lay = workspace_layout(len(tokens[0]), len(tokens[1]))
    for lane in range(LANES):
        if (redo[lane] != 0) & (alive[lane] != 0):
            _state_in(ws, lane, lay[4], x)
            command = lane_command(ws, lane, lay[3])
            sc = lane_system(ws, lane, tokens[2], like)
            words[lane] = step_through_events_kernel(t, h, t_window, x, command, sc, _lane(loads, lane), words[lane])
            _state_out(ws, lane, lay[4], x)


@loop_kernel
def _stop_outside(t_next, t, ws, outside, lanes, fail, codes, tokens):
    """Lanes whose state left its bounds over [t, t_next] stop (fixed_step's STATE_OUT_OF_BOUNDS)."""
    alive, index = lanes[3], lanes[4]
    ns = len(tokens[0])
    lay = workspace_layout(ns, len(tokens[1]))
    for lane in range(LANES):
        if (outside[lane] != 0) & (alive[lane] != 0):
            v = index[lane]
            fail[v, 0] = t_next
            fail[v, 1 + ns] = t
            for j in range(ns):
                fail[v, 1 + j] = ws[lay[4] + j, lane]
                fail[v, 2 + ns + j] = ws[lay[5] + j, lane]
            codes[v] = STATE_OUT_OF_BOUNDS
            alive[lane] = 0


@loop_kernel
def _run_block(ws, lanes, scratch, grid, substeps, record, memory, out, tokens, likes):
    """Integrate one block of lanes over the whole grid (fixed_step.run_fixed_step_kernel per lane)."""
    words, flags, x, work, trial = scratch
    alive = lanes[3]
    ns = len(tokens[0])
    lay = workspace_layout(ns, len(tokens[1]))
    n = grid.size
    for i in range(n):
        running = 0
        for lane in range(LANES):
            running += alive[lane]
        if running == 0:
            return
        t = grid[i]
        r = record[i]
        if r >= 0:
            _sample_lanes(t, i == 0, r, ws, lanes, x, memory, out, tokens, likes)
        if i == n - 1:
            break
        span = grid[i + 1] - t
        m = substeps[i]
        h = span / m
        t_window = t + 0.5 * span
        copy_rows(ws, lay[5], lay[4], ns)  # the last state known to be in bounds, for the message
        _command_lanes(t_window, ws, lanes, tokens, likes)
        events_pass(t_window, ws, words, tokens, likes[0])
        for s in range(m):
            ts = t + s * h
            start_step(ws, tokens)
            for stage in range(4):
                node_h = _NODES[stage + 1] * h if stage < 3 else 0.0
                stage_pass(ts + _NODES[stage] * h, _WEIGHTS[stage], node_h, t_window, ws, words, tokens, likes[0])
            if end_pass(h, t_window, ws, words, flags, tokens, likes[0]) > 0:
                _redo_lanes(ts, h, t_window, ws, words, flags, lanes, x, work, trial, tokens, likes[0])
        if bounds_pass(ws, flags, tokens) > 0:
            _stop_outside(grid[i + 1], t, ws, flags, lanes, out[3], out[4], tokens)


@loop_kernel
def run_lanes_kernel(block, blocks, grid, substeps, record, memory, out, tokens, likes):
    """Integrate block ``block`` of lanes; threads may run other blocks of the same arrays meanwhile.

    ``blocks`` = (workspaces, loads, drives, alive, index) with a leading block axis:
    workspaces (n_blocks, rows, LANES) laid out by :func:`~antagonist.engine.lanes.workspace_layout`,
    then lane-major per lane its load table (rows, ROW_WIDTH), its :func:`drive_numbers`,
    1 if it runs and its variant (its row of the outputs). ``memory`` (variants, drive
    memory); ``out`` = (states, excitations, control, fail, codes), per variant the scalar
    engine's arrays stacked. ``tokens`` = tuples whose lengths are the states, the load-table
    rows and the activations' index + 1 (known at compile time); ``likes`` = one lane's
    SystemConstants and drive record (the group's types and table shapes).
    """
    # Every array is borrowed (no reference counts: antagonist._borrow), so that no counter
    # is shared with the threads running other blocks, and none is updated at each call:
    # ``likes`` holds the group's drive record, whose tables every lane's shapes are read
    # from. ``keep_alive`` below keeps this call's own allocations until the end.
    blocks, grid, substeps, record = borrowed(blocks), borrowed(grid), borrowed(substeps), borrowed(record)
    memory, out, likes = borrowed(memory), borrowed(out), borrowed(likes)
    workspaces, loads, drives, running, index = blocks
    rows, nr, nd = workspaces.shape[1], loads.shape[2], drives.shape[2]
    ns = len(tokens[0])
    held, words, flags = np.zeros((LANES, 2)), np.zeros(LANES, dtype=np.int64), np.zeros(LANES, dtype=np.int64)
    x, work, trial = np.zeros(ns), np.zeros((3, ns)), np.zeros(ns)  # work, trial: scratch kept for the block layout
    lanes = (
        block_view(loads, block * LANES * nr * ROW_WIDTH, (LANES, nr, ROW_WIDTH)),
        block_view(drives, block * LANES * nd, (LANES, nd)),
        borrowed(held),
        block_view(running, block * LANES, (LANES,)),
        block_view(index, block * LANES, (LANES,)),
    )
    scratch = borrowed((words, flags, x, work, trial))
    block_ws = block_view(workspaces, block * rows * LANES, (rows, LANES))
    _run_block(block_ws, lanes, scratch, grid, substeps, record, memory, out, tokens, likes)
    keep_alive((held, words, flags, x, work, trial))
