"""Many scenario variants in one call, spread over every core.

:func:`simulate_batch` prepares each scenario for the fixed-step engine, runs them with a
parallel compiled loop (numba ``prange``: one thread per core, each thread running
whole scenarios with the same kernel :func:`~antagonist.simulate` uses), and gathers the
requested signals into one :class:`BatchResult`, whose :meth:`~BatchResult.to_xarray`
gives a Dataset with dimensions ``variant`` and ``time``. A variant that fails (it
diverged) is recorded with its reason and NaN signals; the others are unaffected.
"""

from __future__ import annotations

import numbers
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import prange
from numba.typed import List

from antagonist._jit import parallel_kernel
from antagonist.control.controller import CONTROLLER_SIGNALS
from antagonist.engine.drives import drive_kind
from antagonist.engine.fixed_step import fail_size, run_fixed_step_kernel
from antagonist.engine.guards import MB, check_run_size
from antagonist.engine.lane_batch import lane_groups, record_type_key, run_lane_group
from antagonist.engine.prepare import RunPlan, prepare
from antagonist.engine.results import SIGNAL_LONG_NAMES, SIGNAL_UNITS, flat_fields
from antagonist.engine.signals import MUSCLE_OUTPUTS, load_signal_names, run_signals
from antagonist.errors import ValidationError
from antagonist.inputs.schedule import ScheduleDrive
from antagonist.scenario.core import Scenario, SolverOptions

__all__ = ["BATCH_SIGNALS", "BatchResult", "run_variants", "simulate_batch", "variant_signals", "varied_fields"]

_STATE_SIGNALS = ("alpha", "omega", "a1", "a2")
#: Signals a batch can record without a second pass: the states, the activations and (for
#: closed loops) the controller's signals. Any other signal of :class:`SimulationResult`
#: (``stiffness``, ``muscle_torque``, ...) is computed afterwards from these.
BATCH_SIGNALS = _STATE_SIGNALS + CONTROLLER_SIGNALS


@parallel_kernel
def _run_many(runs, memory_sizes, states, excitations, controls, fails, codes):
    for i in prange(len(runs)):
        v = np.int64(i)  # prange's index is unsigned; typed lists are indexed by int64
        run = runs[v]
        codes[v] = run_fixed_step_kernel(
            run, run.x0.copy(), np.zeros(memory_sizes[v]), states[v], excitations[v], controls[v], fails[v]
        )


@dataclass(frozen=True)
class BatchResult:
    """The signals of many runs on one time axis.

    Attributes
    ----------
    time : ndarray, shape (n_time,)
        Recorded times [s] (every ``every``-th sample of the runs).
    signals : dict of str to ndarray, shape (n_variants, n_time)
        The requested signals; NaN for failed variants.
    errors : list of str
        Per variant: "" if it ran, else why it stopped.
    scenarios : tuple of Scenario
    info : dict
        Wall time, steps, threads.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    errors: list[str]
    scenarios: tuple[Scenario, ...]
    info: dict = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        return np.array([not e for e in self.errors])

    def to_xarray(self, coords: dict[str, Sequence] | None = None):
        """An xarray Dataset (dims ``variant``, ``time``) with the varied parameters as coordinates.

        Parameters
        ----------
        coords : dict of str to sequence, optional
            Per-variant coordinates to add (one value per variant). Default: every field
            of the scenarios that differs between the variants (:func:`varied_fields`),
            named by its path (``loads[0].amplitude``, ``plant.extensor.f_max``); ``{}``
            adds none. ``variant`` (0 to n - 1) is always a coordinate.
        """
        import xarray as xr

        data = {
            name: (
                ("variant", "time"),
                values,
                {
                    "units": SIGNAL_UNITS.get(name, "Nm" if name.startswith("tau_") else ""),
                    "long_name": SIGNAL_LONG_NAMES.get(name, name),
                },
            )
            for name, values in self.signals.items()
        }
        data["error"] = (
            ("variant",),
            np.array(self.errors, dtype=str),
            {"long_name": "why a variant failed ('' if it ran)"},
        )
        ds = xr.Dataset(
            data, coords={"time": ("time", self.time, {"units": "s"}), "variant": np.arange(len(self.errors))}
        )
        for name, values in (varied_fields(self.scenarios) if coords is None else coords).items():
            ds = ds.assign_coords({name: ("variant", np.asarray(values))})
        return ds


def varied_fields(scenarios: Sequence[Scenario]) -> dict[str, np.ndarray]:
    """The scenario fields that differ between variants, by path, with one value per variant.

    Fields are compared by :func:`~antagonist.engine.results.flat_fields` (every leaf of
    the scenario dataclasses by its path, ``loads[0].amplitude``); a field missing from some
    variants (a different number of loads) or holding an array is left out. Numbers come
    back as floats (None as NaN), anything else as strings.
    """
    flat = [flat_fields(sc) for sc in scenarios]
    if len(flat) < 2:
        return {}
    out = {}
    for path in flat[0]:
        values = [f.get(path, _MISSING) for f in flat]
        if any(v is _MISSING or isinstance(v, list | dict) for v in values):
            continue
        if all(_same(v, values[0]) for v in values[1:]):
            continue
        out[path] = _coordinate(values)
    return out


_MISSING = object()


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:  # NaN == NaN here
        return True
    return type(a) is type(b) and a == b


def _coordinate(values: list) -> np.ndarray:
    numeric = all(v is None or (isinstance(v, numbers.Real) and not isinstance(v, bool)) for v in values)
    if numeric:
        return np.array([np.nan if v is None else float(v) for v in values])
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    return np.array([str(v) for v in values], dtype=str)


def simulate_batch(
    scenarios: Sequence[Scenario],
    *,
    signals: Sequence[str] = ("alpha",),
    every: int = 1,
    threads: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    chunk_size: int = 512,
) -> BatchResult:
    """Run many scenarios with the compiled fixed-step engine, in parallel.

    Parameters
    ----------
    scenarios : sequence of Scenario
        The variants. They must share their recorded time axis (duration and sample rate);
        their solver options are taken as they are, except that the engine is always the
        fixed-step one.
    signals : sequence of str
        Signals to keep: any of :data:`BATCH_SIGNALS` or any other signal of
        :class:`~antagonist.engine.results.SimulationResult` (computed afterwards, per variant).
    every : int
        Keep every ``every``-th sample.
    threads : int, optional
        Threads to use (default: numba's, one per core).
    progress : callable, optional
        Called as ``progress(done, total)`` after each chunk.
    chunk_size : int
        Variants per parallel call (bounds the memory of full-rate outputs).

    Returns
    -------
    BatchResult

    Raises
    ------
    ValidationError
        Before anything runs: for a bad argument, a variant that would exceed its own
        limits (``scenarios[i].solver.dt: ...``, see :func:`~antagonist.engine.guards.check_run_size`),
        or a batch whose arrays would exceed the largest ``output.max_memory`` of its
        variants (its step grids, ``chunk_size`` full-rate runs at a time, and the kept
        signals).
    """
    scenarios = tuple(
        sc if sc.solver.engine == "fixed" else sc.replace(solver=_as_fixed(sc.solver)) for sc in scenarios
    )
    if not scenarios:
        raise ValidationError("scenarios", "must hold at least one scenario")
    if isinstance(every, bool) or not isinstance(every, numbers.Integral) or every < 1:
        raise ValidationError("every", f"must be an integer >= 1, got {every!r}")
    _check_signal_names(scenarios, signals)
    _check_batch_size(scenarios, len(signals), int(every), chunk_size)
    started = _time.perf_counter()
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        runs = [prepare(sc) for sc in scenarios]
        samples = runs[0].samples
        for i, run in enumerate(runs):
            if run.samples.shape != samples.shape or not np.allclose(run.samples, samples, rtol=0, atol=1e-12):
                raise ValidationError(
                    f"scenarios[{i}]",
                    "records a different time axis than scenarios[0] (duration and sample rate must match in a batch)",
                )
        keep = slice(None, None, int(every))
        out = {name: np.full((len(runs), samples[keep].size), np.nan) for name in signals}
        errors = [""] * len(runs)
        steps = 0
        for start in range(0, len(runs), chunk_size):
            chunk = runs[start : start + chunk_size]
            states, excitations, controls, codes, fails = _run_chunk(chunk)
            for j, run in enumerate(chunk):
                v = start + j
                steps += int(run.run.substeps.sum())
                if codes[j]:
                    errors[v] = run.failure(int(codes[j]), fails[j], controls[j])
                    continue
                _store(out, v, run, states[j], excitations[j], controls[j], keep)
            if progress is not None:
                progress(min(start + chunk_size, len(runs)), len(runs))
        wall = _time.perf_counter() - started
        info = {"wall_time": wall, "steps": steps, "threads": numba.get_num_threads(), "variants": len(runs)}
    finally:
        numba.set_num_threads(previous)
    return BatchResult(time=samples[keep], signals=out, errors=errors, scenarios=scenarios, info=info)


def _check_signal_names(scenarios, names):
    """Reject an unknown signal before anything runs (not after the last variant)."""
    if isinstance(names, str) or not names:
        raise ValidationError("signals", f"must be a non-empty list of signal names, got {names!r}")
    common = set(BATCH_SIGNALS) | (set(SIGNAL_UNITS) - {"time"})
    for i, sc in enumerate(scenarios):
        known = common | set(load_signal_names([ld for ld in sc.loads if ld.rows(sc.plant.joint.length)]))
        known |= set(drive_kind(sc.activation).signals) if sc.resolved else set()
        for name in names:
            if name not in known:
                raise ValidationError(
                    "signals", f"unknown signal {name!r} for scenarios[{i}]; known: {', '.join(sorted(known))}"
                )


def _check_batch_size(scenarios, n_signals: int, every: int, chunk_size: int) -> None:
    """Refuse a variant beyond its own limits, or a batch beyond ``output.max_memory``, before anything runs."""
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) or chunk_size < 1:
        raise ValidationError("chunk_size", f"must be an integer >= 1, got {chunk_size!r}")
    sizes = []
    for i, sc in enumerate(scenarios):
        try:
            sizes.append(check_run_size(sc))
        except ValidationError as err:
            raise err.under(f"scenarios[{i}]") from None
    n = len(scenarios)
    at_once = min(n, chunk_size)
    kept = -(-sizes[0].drive_samples // every)
    total = sum(s.grid_bytes for s in sizes) + at_once * max(s.array_bytes for s in sizes) + 8.0 * n * n_signals * kept
    limit = max(sc.output.max_memory for sc in scenarios)
    if total > limit * MB:
        raise ValidationError(
            "scenarios",
            f"the batch would hold about {total / MB:.3g} MB ({n} variants' step grids, {at_once} full-rate "
            f"runs at a time (chunk_size), {n_signals} signals x {kept:.3g} samples per variant); limit "
            f"{limit:g} MB (output.max_memory): run fewer variants at once, keep fewer signals or a larger "
            "every, lower chunk_size, or raise output.max_memory",
        )


def _as_fixed(solver: SolverOptions) -> SolverOptions:
    import dataclasses

    return dataclasses.replace(solver, engine="fixed")


def _run_chunk(chunk: list[RunPlan]):
    """Run prepared variants in parallel; per variant (states, excitations, control, code, fail).

    Open-loop variants that share a step grid, a state layout and a drive kind run on the
    lane kernel (:mod:`antagonist.engine.lane_batch`: many variants per thread, SIMD across
    them); the others on ``_run_many``, one variant per thread. numba's typed lists hold
    one type, so those run in groups of one record type each. Closed loops stay off the
    lanes: the controller samples each lane on its own there, and 2,000 Fig. 7 variants
    took 2.1x the CPU time of ``_run_many`` (``benchmarks/batch_lanes.py --n 2000``).
    """
    n = len(chunk)
    states, excitations, controls, fails = [None] * n, [None] * n, [None] * n, [None] * n
    codes = np.zeros(n, dtype=np.int64)
    lane_sets, rest = lane_groups(chunk, drives=(ScheduleDrive,))
    for members in lane_sets:
        group = run_lane_group([chunk[j] for j in members])
        for k, j in enumerate(members):
            states[j], excitations[j], controls[j], codes[j], fails[j] = (part[k] for part in group)
    groups: dict = {}
    for j in rest:
        p = chunk[j]
        states[j] = np.empty((p.samples.size, p.run.x0.size))
        excitations[j] = np.empty((p.samples.size, 2))
        controls[j] = np.empty((p.samples.size, len(p.kind.signals)))
        fails[j] = np.zeros(fail_size(p.run.x0.size))
        groups.setdefault(record_type_key(p.run), []).append(j)
    for members in groups.values():
        group_codes = np.zeros(len(members), dtype=np.int64)
        chunk[members[0]].engine._run_many(
            List([chunk[j].run for j in members]),
            np.array([chunk[j].kind.memory_size(chunk[j].scenario.activation) for j in members], dtype=np.int64),
            List([states[j] for j in members]),
            List([excitations[j] for j in members]),
            List([controls[j] for j in members]),
            List([fails[j] for j in members]),
            group_codes,
        )
        codes[members] = group_codes
    return states, excitations, controls, codes, fails


def variant_signals(plan: RunPlan, states, excitations, control, names) -> dict[str, np.ndarray]:
    """The named signals of one finished variant, at its full recording rate."""
    out = {}
    derived = None
    for name in names:
        if name in plan.layout.names:
            out[name] = states[:, plan.layout.index(name)]
        elif name in plan.kind.signals:
            out[name] = control[:, plan.kind.signals.index(name)]
        elif name in CONTROLLER_SIGNALS:
            continue  # a controller's signal asked of an open-loop variant: left NaN
        else:
            if derived is None:
                muscles = any(n in MUSCLE_OUTPUTS for n in names)  # most of their cost: only if asked for
                derived = run_signals(plan, plan.samples, states, excitations, control, muscles)
            if name not in derived:
                raise ValidationError("signals", f"unknown signal {name!r}; known: {', '.join(derived)}")
            out[name] = derived[name]
    return out


def run_variants(scenarios: Sequence[Scenario], names: Sequence[str], threads: int | None = None):
    """Run scenarios (any time axes) and return, per scenario, ``(time, signals, error)``.

    ``signals`` holds the named full-rate signals (None if the variant failed, ``error``
    then says why: it diverged, or it was refused before running because it would exceed
    its limits, :func:`~antagonist.engine.guards.check_run_size`). Used by sweeps, which
    reduce each run to metrics at once. The variants run in groups whose engine arrays
    stay within ``output.max_memory``.
    """
    scenarios = [sc if sc.solver.engine == "fixed" else sc.replace(solver=_as_fixed(sc.solver)) for sc in scenarios]
    out: list = [None] * len(scenarios)
    groups, group, held = [], [], 0.0
    for v, sc in enumerate(scenarios):
        try:
            plan = prepare(sc)
            size = check_run_size(sc)
        except ValidationError as err:
            out[v] = (np.empty(0), None, str(err))
            continue
        if group and held + size.engine_bytes > sc.output.max_memory * MB:
            groups.append(group)
            group, held = [], 0.0
        group.append((v, plan))
        held += size.engine_bytes
    if group:
        groups.append(group)
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        for members in groups:
            plans = [plan for _, plan in members]
            states, excitations, controls, codes, fails = _run_chunk(plans)
            for j, (v, plan) in enumerate(members):
                if codes[j]:
                    out[v] = (plan.samples, None, plan.failure(int(codes[j]), fails[j], controls[j]))
                else:
                    out[v] = (plan.samples, variant_signals(plan, states[j], excitations[j], controls[j], names), "")
    finally:
        numba.set_num_threads(previous)
    return out


def _store(out, v, plan: RunPlan, states, excitations, control, keep):
    """Copy variant v's requested signals into the batch arrays."""
    for name, values in variant_signals(plan, states, excitations, control, list(out)).items():
        out[name][v] = values[keep]
