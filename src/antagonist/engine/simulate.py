"""The one entry point for running a scenario: :func:`simulate`.

1. :func:`~antagonist.engine.prepare.prepare` resolves the scenario's activations and
   turns it into one prepared run: the system's state layout and constants, the drive's
   record, the load table, and a grid split at every *switch time* (load windows, pulse
   edges, schedule knots), so no integrator steps across a discontinuity of the inputs;
2. an engine integrates it and records, at each of the drive's samples, the state vector,
   the held command and the drive's signals;
3. the recorded signals (forces, torques, K (9), B, loads) are computed from those by the
   system's own kernels (:mod:`antagonist.engine.signals`).

Engines: ``"fixed"`` (the default), the compiled RK4 loop of :mod:`antagonist.engine.fixed_step`
(steps of at most ``solver.dt`` aligned to every switch time and sample, contact switches
located); ``"reference"``, scipy's ``solve_ivp`` (DOP853 by default) with tight tolerances
(:mod:`antagonist.engine.reference`).
"""

from __future__ import annotations

import time as _time

import numpy as np

from antagonist.engine.fixed_step import fail_size
from antagonist.engine.prepare import RunPlan, prepare
from antagonist.engine.reference import run_reference
from antagonist.engine.results import SIGNAL_UNITS, SimulationResult
from antagonist.engine.signals import run_signals
from antagonist.errors import SimulationError

__all__ = ["run_fixed", "simulate"]


def run_fixed(plan: RunPlan, states=None, excitations=None, control=None):
    """Run the fixed-step kernel on a prepared run; returns (states, excitations, control, code, fail).

    One row per drive sample; ``code`` is 0 or the kernel's failure code, ``fail`` the
    (t, x..., t_last, x_last...) where it stopped (:func:`~antagonist.engine.fixed_step.fail_size`).
    Output arrays may be passed in to be reused.
    """
    run = plan.run
    n, m = run.samples.size, run.x0.size
    states = np.empty((n, m)) if states is None else states
    excitations = np.empty((n, 2)) if excitations is None else excitations
    control = np.empty((n, len(plan.kind.signals))) if control is None else control
    fail = np.zeros(fail_size(m))
    code = plan.engine.run_fixed_step_kernel(run, run.x0.copy(), plan.new_memory(), states, excitations, control, fail)
    return states, excitations, control, code, fail


def simulate(scenario) -> SimulationResult:
    """Run a scenario.

    Parameters
    ----------
    scenario : Scenario
        Plant, initial state, duration, activations or controller, loads, output and
        solver options. Activations given as ``"equilibrium"`` are solved first.

    Returns
    -------
    SimulationResult
        Samples at ``scenario.output.sample_rate`` (and at the final time) of the states
        and of every derived signal; see :data:`antagonist.engine.results.SIGNAL_UNITS`.

    Raises
    ------
    SimulationError
        If the integration fails or the state stops being finite.

    Examples
    --------
    >>> import antagonist as ag
    >>> sc = ag.Scenario(plant=ag.preset("calibrated"), duration=1.0,
    ...                  activation=ag.ActivationSchedule.constant(0.5, 0.5))
    >>> res = ag.simulate(sc)
    >>> float(res.time[-1]), res.alpha.shape
    (1.0, (1001,))
    """
    started = _time.perf_counter()
    plan = prepare(scenario)
    scenario = plan.scenario
    samples = plan.samples
    if scenario.solver.engine == "fixed":
        states, excitations, control, code, fail = run_fixed(plan)
        if code:
            raise SimulationError(plan.failure(int(code), fail, control))
        info = {"dt": scenario.solver.dt, "steps": int(plan.run.substeps.sum()), "grid_points": plan.run.grid.size}
        if plan.kind.holds:
            info["controller_rate"] = plan.sample_rate
    else:
        states, excitations, control, info = run_reference(plan)
    # One row per drive sample, thinned to the output rate if that is lower.
    every = max(1, min(samples.size, round(plan.sample_rate / scenario.output.sample_rate)))
    keep = np.arange(0, samples.size, every)
    if keep[-1] != samples.size - 1:
        keep = np.append(keep, samples.size - 1)  # always record the final state
    samples, states, excitations, control = samples[keep], states[keep], excitations[keep], control[keep]
    signals = run_signals(plan, samples, states, excitations, control)
    info.update(
        engine=scenario.solver.engine,
        switch_times=plan.switches.tolist(),
        states=list(plan.layout.names),
        wall_time=_time.perf_counter() - started,
    )
    units = dict(SIGNAL_UNITS)
    units.update(plan.layout.units)
    return SimulationResult(time=samples, signals=signals, units=units, scenario=scenario, info=info)
