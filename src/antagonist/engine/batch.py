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
from antagonist.control.controller import CONTROLLER_SIGNALS, STATE_SIZE
from antagonist.engine.fixed_step import run_fixed_step_kernel
from antagonist.engine.results import SIGNAL_UNITS
from antagonist.engine.simulate import FixedRun, _signals, fixed_failure, load_signal_names, prepare_fixed_run
from antagonist.errors import ValidationError
from antagonist.scenario.core import Scenario, SolverOptions

__all__ = ["BATCH_SIGNALS", "BatchResult", "run_variants", "simulate_batch", "variant_signals"]

_STATE_SIGNALS = ("alpha", "omega", "a1", "a2")
#: Signals a batch can record without a second pass: the states, the activations and (for
#: closed loops) the controller's signals. Any other signal of :class:`SimulationResult`
#: (``stiffness``, ``muscle_torque``, ...) is computed afterwards from these.
BATCH_SIGNALS = _STATE_SIGNALS + CONTROLLER_SIGNALS


@parallel_kernel
def _run_many(
    n,
    grids,
    substeps,
    records,
    alpha0,
    omega0,
    pcs,
    loads,
    schedules,
    linears,
    closed,
    ccs,
    positions,
    stiffnesses,
    windows,
    limits,
    outs,
    controls,
    fails,
    codes,
):
    for i in prange(n):
        v = np.int64(i)  # prange's index is unsigned; typed lists are indexed by int64
        state = np.zeros(STATE_SIZE)
        ring = np.zeros(windows[v])
        codes[v] = run_fixed_step_kernel(
            grids[v],
            substeps[v],
            records[v],
            alpha0[v],
            omega0[v],
            pcs[v],
            loads[v],
            schedules[v],
            linears[v],
            closed[v],
            ccs[v],
            positions[v],
            stiffnesses[v],
            state,
            ring,
            limits[v],
            outs[v],
            controls[v],
            fails[v],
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
        """An xarray Dataset (dims ``variant``, ``time``); ``coords`` adds per-variant coordinates."""
        import xarray as xr

        data = {
            name: (("variant", "time"), values, {"units": SIGNAL_UNITS.get(name, "")})
            for name, values in self.signals.items()
        }
        data["error"] = (("variant",), np.array(self.errors, dtype=object))
        ds = xr.Dataset(
            data, coords={"time": ("time", self.time, {"units": "s"}), "variant": np.arange(len(self.errors))}
        )
        for name, values in (coords or {}).items():
            ds = ds.assign_coords({name: ("variant", np.asarray(values))})
        return ds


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
    """
    scenarios = tuple(
        sc if sc.solver.engine == "fixed" else sc.replace(solver=_as_fixed(sc.solver)) for sc in scenarios
    )
    if not scenarios:
        raise ValidationError("scenarios", "must hold at least one scenario")
    if isinstance(every, bool) or not isinstance(every, numbers.Integral) or every < 1:
        raise ValidationError("every", f"must be an integer >= 1, got {every!r}")
    _check_signal_names(scenarios, signals)
    started = _time.perf_counter()
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        runs = [prepare_fixed_run(sc) for sc in scenarios]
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
            states, controls, codes, fails = _run_chunk(chunk)
            for j, run in enumerate(chunk):
                v = start + j
                steps += int(run.substeps.sum())
                if codes[j]:
                    errors[v] = fixed_failure(run, int(codes[j]), fails[j], controls[j])
                    continue
                _store(out, v, scenarios[v], run, states[j], controls[j], keep)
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
        for name in names:
            if name not in known:
                raise ValidationError(
                    "signals", f"unknown signal {name!r} for scenarios[{i}]; known: {', '.join(sorted(known))}"
                )


def _as_fixed(solver: SolverOptions) -> SolverOptions:
    import dataclasses

    return dataclasses.replace(solver, engine="fixed")


def _run_chunk(chunk: list[FixedRun]):
    n = len(chunk)
    outs = List([np.empty((r.samples.size, 4)) for r in chunk])
    controls = List([np.empty((r.samples.size if r.closed else 1, len(CONTROLLER_SIGNALS))) for r in chunk])
    fails = List([np.zeros(3) for _ in chunk])
    codes = np.zeros(n, dtype=np.int64)
    _run_many(
        n,
        List([r.grid for r in chunk]),
        List([r.substeps for r in chunk]),
        List([r.record for r in chunk]),
        np.array([r.alpha0 for r in chunk]),
        np.array([r.omega0 for r in chunk]),
        List([r.pc for r in chunk]),
        List([r.loads for r in chunk]),
        List([r.schedule for r in chunk]),
        np.array([r.linear for r in chunk]),
        np.array([r.closed for r in chunk]),
        List([r.cc for r in chunk]),
        List([r.position for r in chunk]),
        List([r.stiffness for r in chunk]),
        np.array([r.window for r in chunk], dtype=np.int64),
        np.array([r.limit for r in chunk]),
        outs,
        controls,
        fails,
        codes,
    )
    return outs, controls, codes, fails


def variant_signals(scenario, run: FixedRun, states, control, names) -> dict[str, np.ndarray]:
    """The named signals of one finished variant, at its full recording rate."""
    out = {}
    derived = None
    for name in names:
        if name in ("alpha", "omega"):
            out[name] = states[:, _STATE_SIGNALS.index(name)]
        elif name in CONTROLLER_SIGNALS:
            if run.closed:
                out[name] = control[:, CONTROLLER_SIGNALS.index(name)]
        else:
            if derived is None:
                from antagonist.engine.simulate import _schedule_activations

                acts = states[:, 2:4] if run.closed else _schedule_activations(run.samples, scenario.activation)
                derived = _signals(run.samples, states[:, :2], acts, run.pc, run.loads, scenario)
            if name not in derived:
                raise ValidationError("signals", f"unknown signal {name!r}; known: {', '.join(derived)}")
            out[name] = derived[name]
    return out


def run_variants(scenarios: Sequence[Scenario], names: Sequence[str], threads: int | None = None):
    """Run scenarios (any time axes) and return, per scenario, ``(time, signals, error)``.

    ``signals`` holds the named full-rate signals (None if the variant failed, ``error``
    then says why). Used by sweeps, which reduce each run to metrics at once.
    """
    scenarios = [sc if sc.solver.engine == "fixed" else sc.replace(solver=_as_fixed(sc.solver)) for sc in scenarios]
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        runs = [prepare_fixed_run(sc) for sc in scenarios]
        states, controls, codes, fails = _run_chunk(runs)
    finally:
        numba.set_num_threads(previous)
    out = []
    for j, (sc, run) in enumerate(zip(scenarios, runs, strict=True)):
        if codes[j]:
            out.append((run.samples, None, fixed_failure(run, int(codes[j]), fails[j], controls[j])))
        else:
            out.append((run.samples, variant_signals(sc, run, states[j], controls[j], names), ""))
    return out


def _store(out, v, scenario, run: FixedRun, states, control, keep):
    """Copy variant v's requested signals into the batch arrays."""
    for name, values in variant_signals(scenario, run, states, control, list(out)).items():
        out[name][v] = values[keep]
