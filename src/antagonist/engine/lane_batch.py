"""Batches on the lane kernel (:mod:`antagonist.engine.lanes`): which variants share it, and how.

:func:`lane_groups` sorts prepared variants into groups the lane kernel can run together
and the rest; :func:`run_lane_group` packs a group into struct-of-arrays workspaces (one
row per number, one column per lane, :func:`~antagonist.engine.lanes.workspace_layout`),
runs it and returns the scalar engine's outputs per variant (views of stacked arrays).

Variants share a group when they have

* the same step grid (grid times, RK4 steps per interval, recorded samples);
* the same state layout (states, the activations' index);
* the same drive record type, one of :data:`~antagonist.engine.lane_block.DRIVE_RECORDS`
  (the package's schedule and controller), with tables of the same shapes and the same
  drive memory size;
* the same number of load-table rows, at most :data:`MAX_LANE_LOAD_ROWS`.

Every other variant, and every group of fewer than :data:`MIN_LANE_GROUP` variants, runs
on the prange kernel (one variant per thread, :func:`~antagonist.engine.batch.simulate_batch`'s
``_run_many``): drives registered from outside the package (the lane kernel is compiled
and cached for the package's own records), load tables of many rows (each row count is
a compilation of its own, its loop unrolled into every stage), and small groups (not
worth a compilation of their own the first time). The lane kernel is compiled once per
(states, activations' index, load rows, drive record) combination and cached on disk.
"""

from __future__ import annotations

import concurrent.futures
import itertools
import threading

import numba
import numpy as np

from antagonist.engine.fixed_step import fail_size
from antagonist.engine.lane_block import DRIVE_RECORDS, drive_numbers, run_lanes_kernel
from antagonist.engine.lane_views import LANES, flat_record
from antagonist.engine.lanes import workspace_layout

__all__ = ["MAX_LANE_LOAD_ROWS", "MIN_LANE_GROUP", "lane_groups", "record_type_key", "run_lane_group"]

#: Most load-table rows a variant may have to run on the lane kernel.
MAX_LANE_LOAD_ROWS = 8
#: Fewest variants of a group run on the lane kernel: one block.
MIN_LANE_GROUP = LANES


def _key(plan, drives=DRIVE_RECORDS):
    """What variants of one lane group share, or None if the variant cannot run on lanes.

    The lanes are rebuilt from packed numbers (:mod:`antagonist.engine.lane_block`), so a
    group needs one drive record class with tables of one shape, one state layout and one
    load-table size, and rigid tendons; every other number may differ.
    """
    run = plan.run
    if not plan.kind.builtin or not isinstance(run.drive, drives) or run.loads.shape[0] > MAX_LANE_LOAD_ROWS:
        return None
    if run.system.tendon_at >= 0:  # compliant tendons: their fibre states are not packed into lanes
        return None
    tables = tuple(a.shape for a in run.drive if isinstance(a, np.ndarray))
    memory = plan.kind.memory_size(plan.scenario.activation)
    grid = (run.grid.size, float(run.grid[0]), float(run.grid[-1]), int(run.substeps.sum()), run.samples.size)
    return (type(run.drive), tables, run.x0.size, run.system.activation_at, run.loads.shape, memory, grid)


def _same_grid(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in ((a.grid, b.grid), (a.substeps, b.substeps), (a.record, b.record)))


def lane_groups(plans, drives=DRIVE_RECORDS) -> tuple[list[list[int]], list[int]]:
    """Indices of ``plans`` in lane groups, and the indices left for the prange kernel.

    ``drives``: the drive record types that may run on lanes (default: every type the lane
    kernel holds).
    """
    groups: dict = {}
    rest = []
    for j, plan in enumerate(plans):
        key = _key(plan, drives)
        if key is None:
            rest.append(j)
            continue
        members = groups.setdefault(key, [])
        if members and not _same_grid(plans[members[0]].run, plan.run):
            rest.append(j)
            continue
        members.append(j)
    lanes = [members for members in groups.values() if len(members) >= MIN_LANE_GROUP]
    rest += [j for members in groups.values() if len(members) < MIN_LANE_GROUP for j in members]
    return lanes, sorted(rest)


def record_type_key(value):
    """What decides numba's type of a run record, for grouping a batch's variants by
    compiled kernel without numba (``numba.typeof`` took about 1 ms per variant). Records
    that numba types alike may get two keys (a Python and a numpy float), never the reverse."""
    if isinstance(value, np.ndarray):
        flags = value.flags
        return (value.dtype.str, value.ndim, flags.c_contiguous, flags.f_contiguous, flags.writeable, flags.aligned)
    if isinstance(value, tuple):
        return (type(value), tuple(record_type_key(v) for v in value))
    return type(value)


def _blocks(plans, ns, nr):
    """The arrays :func:`~antagonist.engine.lane_block.run_lanes_kernel` takes as ``blocks``."""
    lay = workspace_layout.py_func(ns, nr)
    low, up, loads, x, rows = lay[0], lay[1], lay[2], lay[4], lay[10]
    n = len(plans)
    n_blocks = -(-n // LANES)
    lanes = np.zeros((n_blocks * LANES, rows))
    tables = np.zeros((n_blocks * LANES, nr, plans[0].run.loads.shape[1]))
    drives = np.zeros((n_blocks * LANES, len(drive_numbers(plans[0].run.drive))))
    for j, plan in enumerate(plans):
        run = plan.run
        row = lanes[j]
        row[:low] = flat_record(run.system.plant) + flat_record(run.system.activation)
        row[low:up] = run.lower
        row[up:loads] = run.upper
        row[loads : loads + run.loads.size] = run.loads.ravel()
        row[x : x + ns] = run.x0
        tables[j] = run.loads
        drives[j] = drive_numbers(run.drive)
    for a in (lanes, tables, drives):  # padding lanes compute a copy of the last variant; they never run
        a[n:] = a[n - 1]
    workspaces = np.ascontiguousarray(lanes.reshape(n_blocks, LANES, rows).transpose(0, 2, 1))
    index = np.full(n_blocks * LANES, -1, dtype=np.int64)
    index[:n] = np.arange(n)
    alive = (index >= 0).astype(np.int64)
    shape = (n_blocks, LANES)
    return (
        workspaces,
        tables.reshape(*shape, *tables.shape[1:]),
        drives.reshape(*shape, -1),
        alive.reshape(shape),
        index.reshape(shape),
    )


def run_lane_group(plans):
    """Run one lane group; per variant (states, excitations, control, code, fail) as the scalar engine gives them."""
    first = plans[0]
    run = first.run
    ns, nr = run.x0.size, run.loads.shape[0]
    n, n_samples = len(plans), run.samples.size
    blocks = _blocks(plans, ns, nr)
    memory = np.zeros((n, first.kind.memory_size(first.scenario.activation)))
    states = np.empty((n, n_samples, ns))
    excitations = np.empty((n, n_samples, 2))
    control = np.empty((n, n_samples, len(first.kind.signals)))
    fail = np.zeros((n, fail_size(ns)))
    codes = np.zeros(n, dtype=np.int64)
    tokens = ((0,) * ns, (0,) * nr, (0,) * (run.system.activation_at + 1))
    args = (blocks, run.grid, run.substeps, run.record, memory, (states, excitations, control, fail, codes))
    args += (tokens, (run.system, run.drive))
    n_blocks = blocks[0].shape[0]
    order = itertools.count()  # next() on a count is atomic under the GIL: each block runs once
    stop = threading.Event()

    def worker():
        for block in order:
            if block >= n_blocks or stop.is_set():
                return
            run_lanes_kernel(block, *args)  # releases the GIL while it runs

    threads = max(1, min(numba.get_num_threads(), n_blocks))
    if threads == 1:
        worker()
    else:
        # numba compiles (or loads) the kernel once under its compiler lock, whichever thread asks first.
        with concurrent.futures.ThreadPoolExecutor(threads) as pool:
            running = [pool.submit(worker) for _ in range(threads)]
            try:
                for done in running:
                    done.result()
            except BaseException:  # Ctrl-C or a failure: the other threads finish their block and stop
                stop.set()
                raise
    return list(states), list(excitations), list(control), codes, list(fail)
