"""The reference engine: scipy's ``solve_ivp`` (DOP853 by default) with tight tolerances.

The same prepared run and the same kernels as the fixed-step engine
(:mod:`antagonist.engine.fixed_step`): the system's right-hand side, the drive's samples.
The integrator restarts at every switch time of the inputs and, for a drive that holds
its command between samples (a sampled-data controller), at every sample; a schedule's
samples are only recorded (``t_eval``).

Every recorded sample and every segment's end is checked against the states' plausible
bounds (:mod:`antagonist.engine.guards`); a state outside them stops the run with the
last plausible state.
"""

from __future__ import annotations

import numpy as np

from antagonist.engine.guards import evaluation_budget_message, out_of_bounds_message
from antagonist.engine.prepare import RunPlan
from antagonist.errors import SimulationError

__all__ = ["run_reference"]


def _failure(t_reached, y, message) -> SimulationError:
    return SimulationError(
        f"the reference engine's integration failed at t = {t_reached:.6g} s ({message}); last state "
        f"alpha = {y[0]:.6g} rad, omega = {y[1]:.6g} rad/s: loosen solver.rtol / solver.atol or use "
        "solver.method = 'Radau'"
    )


class _Budget:
    """Counts the right-hand-side evaluations of a run and stops it beyond ``solver.max_evaluations``.

    The exception raised from inside the right-hand side ends ``solve_ivp`` at once.
    """

    __slots__ = ("count", "limit", "plan", "t", "x")

    def __init__(self, plan):
        self.plan, self.limit, self.count = plan, plan.scenario.solver.max_evaluations, 0
        self.t, self.x = 0.0, plan.run.x0

    def spend(self, t, x):
        self.count += 1
        if self.count > self.limit:
            raise SimulationError(evaluation_budget_message(self.plan, self.count - 1, self.t, self.x))
        self.t, self.x = t, x


def _first_implausible(values, lower, upper) -> int:
    """Index of the first column of ``values`` (states x times) with a state out of bounds, or -1."""
    ok = np.isfinite(values) & (values >= lower[:, None]) & (values <= upper[:, None])
    bad = np.flatnonzero(~ok.all(axis=0))
    return int(bad[0]) if bad.size else -1


def run_reference(plan: RunPlan):
    """Integrate ``plan``; returns (states, excitations, control, info) per drive sample."""
    from scipy.integrate import solve_ivp  # imported here: it takes 0.3 s, and only this engine needs it

    run, opts = plan.run, plan.scenario.solver
    samples = run.samples
    n = samples.size
    holds = plan.kind.holds
    sc, drive, loads = run.system, run.drive, run.loads
    sample_drive_kernel, system_rhs = plan.engine.sample_drive_kernel, plan.engine.system_rhs
    kwargs = {"method": opts.method, "rtol": opts.rtol, "atol": opts.atol}
    if opts.max_step is not None:
        kwargs["max_step"] = opts.max_step

    y = run.x0.copy()
    states = np.empty((n, y.size))
    excitations = np.empty((n, 2))
    control = np.empty((n, len(plan.kind.signals)))
    memory = plan.new_memory()
    held = np.zeros(2)
    boundaries = np.union1d(plan.switches, samples if holds else [])
    boundaries = np.union1d(boundaries, [0.0, plan.scenario.duration])
    boundaries = boundaries[np.concatenate([[True], np.diff(boundaries) > 1e-12])]
    is_sample = np.zeros(boundaries.size, dtype=bool)
    is_sample[np.searchsorted(boundaries, samples - 1e-12).clip(0, boundaries.size - 1)] = True
    if not holds:  # the states that start from the first command are set from the schedule at t = 0
        sample_drive_kernel(0.0, True, y, held, sc, drive, loads, memory, control[0])
    budget = _Budget(plan)
    k = 0  # next sample to record
    for i in range(boundaries.size):
        a = boundaries[i]
        if holds and is_sample[i]:
            code = sample_drive_kernel(a, k == 0, y, held, sc, drive, loads, memory, control[k])
            if code:
                fail = np.concatenate([[a], y, [a], y])
                raise SimulationError(plan.failure(int(code), fail, control))
            states[k], excitations[k] = y, held
            k += 1
        if i == boundaries.size - 1:
            break
        b = boundaries[i + 1]
        t_window = 0.5 * (a + b)

        def rhs(t, x, t_window=t_window):
            budget.spend(t, x)
            dx = np.empty(x.size)
            system_rhs(t, t_window, x, held, sc, drive, loads, dx)
            return dx

        if holds:
            t_eval = [b]
        else:
            # Samples in [a, b), plus b itself to carry the state on; the last segment ends
            # with the final sample.
            last = i == boundaries.size - 2
            inside = (samples >= a) & (samples < b) if not last else (samples >= a)
            t_eval = samples[inside] if last else np.append(samples[inside], b)
        sol = solve_ivp(rhs, (a, b), y, t_eval=t_eval, **kwargs)
        # A failed integration that reached none of t_eval leaves sol.t and sol.y as empty lists.
        ts = np.asarray(sol.t, dtype=float)
        ys = np.asarray(sol.y, dtype=float).reshape(y.size, ts.size)
        j = _first_implausible(ys, run.lower, run.upper) if ts.size else -1
        if j >= 0:
            t_last, x_last = (ts[j - 1], ys[:, j - 1]) if j > 0 else (a, y)
            raise SimulationError(out_of_bounds_message(plan, ts[j], ys[:, j], t_last, x_last))
        if sol.status != 0:
            t_reached, y_reached = (ts[-1], ys[:, -1]) if ts.size else (a, y)
            raise _failure(t_reached, y_reached, sol.message)
        if not holds:
            m = int(inside.sum())
            states[k : k + m] = ys[:, :m].T
            k += m
        y = ys[:, -1].copy()
    if not holds:  # a schedule's samples record its value at each time
        for j in range(n):
            sample_drive_kernel(samples[j], False, states[j], excitations[j], sc, drive, loads, memory, control[j])
    info = {"nfev": budget.count, "method": opts.method, "rtol": opts.rtol, "atol": opts.atol}
    if holds:
        info["controller_rate"] = plan.sample_rate
    return states, excitations, control, info
