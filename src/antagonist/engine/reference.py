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

from antagonist.engine.guards import out_of_bounds_message
from antagonist.engine.prepare import RunPlan
from antagonist.errors import SimulationError

__all__ = ["run_reference"]


def _failure(sol, a, y) -> SimulationError:
    t = sol.t[-1] if sol.t.size else a
    state = sol.y[:, -1] if sol.y.size else y
    return SimulationError(
        f"integration failed after t = {t:.6g} s ({sol.message}); last state alpha = {state[0]:.6g} rad, "
        f"omega = {state[1]:.6g} rad/s"
    )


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
    nfev = 0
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
        nfev += sol.nfev
        j = _first_implausible(sol.y, run.lower, run.upper) if sol.y.size else -1
        if j >= 0:
            t_last, x_last = (sol.t[j - 1], sol.y[:, j - 1]) if j > 0 else (a, y)
            raise SimulationError(out_of_bounds_message(plan, sol.t[j], sol.y[:, j], t_last, x_last))
        if sol.status != 0:
            raise _failure(sol, a, y)
        if not holds:
            m = int(inside.sum())
            states[k : k + m] = sol.y[:, :m].T
            k += m
        y = sol.y[:, -1].copy()
    if not holds:  # a schedule's samples record its value at each time
        for j in range(n):
            sample_drive_kernel(samples[j], False, states[j], excitations[j], sc, drive, loads, memory, control[j])
    info = {"nfev": nfev, "method": opts.method, "rtol": opts.rtol, "atol": opts.atol}
    if holds:
        info["controller_rate"] = plan.sample_rate
    return states, excitations, control, info
