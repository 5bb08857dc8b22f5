"""The one entry point for running a scenario: :func:`simulate`.

Wiring (the only place plant, activations and loads meet):

1. the plant constants include the scenario's tip mass; the loads become a kernel table;
2. the run is split at every *switch time* (load windows, pulse edges, schedule knots),
   so no integrator steps across a discontinuity of the inputs;
3. an engine integrates each segment; samples are recorded at ``output.sample_rate``;
4. every recorded signal (forces, torques, K (9), B) is computed from the recorded
   states by the same kernels the engines integrate.

Engines: ``"reference"``, scipy's ``solve_ivp`` (DOP853 by default) with tight
tolerances, restarted at each switch time.
"""

from __future__ import annotations

import time as _time

import numpy as np
from scipy.integrate import solve_ivp

from ._jit import kernel
from .activation import activation_kernel
from .dynamics import open_loop_rhs_kernel
from .errors import SimulationError
from .joint import (
    gravity_torque_kernel,
    joint_stiffness_kernel,
    joint_viscosity_kernel,
    limit_torque_kernel,
    muscle_force_kernel,
    net_torque_kernel,
)
from .loads import load_table, load_torque_kernel
from .results import SIGNAL_UNITS, SimulationResult
from .scenario import Scenario

__all__ = ["simulate", "switch_times"]


def switch_times(scenario: Scenario) -> np.ndarray:
    """Sorted times in (0, duration) at which an input of the scenario jumps or kinks [s]."""
    times = [t for load in scenario.loads for t in load.switch_times()]
    times += scenario.activation.switch_times()
    return np.array(sorted({t for t in times if 0.0 < t < scenario.duration}), dtype=float)


def _sample_times(scenario: Scenario) -> np.ndarray:
    n = int(np.floor(scenario.duration * scenario.output.sample_rate + 1e-9))
    t = np.arange(n + 1) / scenario.output.sample_rate
    if t[-1] < scenario.duration - 1e-12:
        t = np.append(t, scenario.duration)
    return t


def simulate(scenario: Scenario) -> SimulationResult:
    """Run a scenario.

    Parameters
    ----------
    scenario : Scenario
        Plant, initial state, duration, activations, loads, output and solver options.

    Returns
    -------
    SimulationResult
        Samples at ``scenario.output.sample_rate`` (and at the final time) of the states
        and of every derived signal; see :data:`antagonist.results.SIGNAL_UNITS`.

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
    pc = scenario.plant.constants(scenario.load_mass)
    loads = load_table(scenario.loads, scenario.plant.joint.length)
    schedule = scenario.activation.table()
    linear = scenario.activation.linear
    samples = _sample_times(scenario)
    boundaries = np.concatenate([[0.0], switch_times(scenario), [scenario.duration]])
    states, info = _reference(scenario, pc, loads, schedule, linear, samples, boundaries)
    signals = _signals(samples, states, pc, loads, schedule, linear, scenario)
    info.update(
        engine=scenario.solver.engine, switch_times=boundaries[1:-1].tolist(), wall_time=_time.perf_counter() - started
    )
    return SimulationResult(time=samples, signals=signals, units=dict(SIGNAL_UNITS), scenario=scenario, info=info)


def _reference(scenario, pc, loads, schedule, linear, samples, boundaries):
    """solve_ivp on each segment between switch times; returns states at ``samples``."""
    opts = scenario.solver
    y = np.array([scenario.initial.alpha, scenario.initial.omega], dtype=float)
    out = np.empty((samples.size, 2))
    nfev = 0
    kwargs = {"method": opts.method, "rtol": opts.rtol, "atol": opts.atol}
    if opts.max_step is not None:
        kwargs["max_step"] = opts.max_step
    last = len(boundaries) - 2
    for k in range(last + 1):
        a, b = boundaries[k], boundaries[k + 1]
        t_window = 0.5 * (a + b)

        def rhs(t, x, t_window=t_window):
            return open_loop_rhs_kernel(t, t_window, x[0], x[1], pc, loads, schedule, linear)

        # Samples in [a, b), plus b itself to carry the state on; the last segment ends
        # with the final sample.
        inside = (samples >= a) & (samples < b) if k < last else (samples >= a)
        t_eval = samples[inside] if k == last else np.append(samples[inside], b)
        sol = solve_ivp(rhs, (a, b), y, t_eval=t_eval, **kwargs)
        nfev += sol.nfev
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            bad = sol.t[-1] if sol.t.size else a
            raise SimulationError(
                f"integration failed near t = {bad:.6g} s ({sol.message}); "
                f"state alpha = {sol.y[0, -1] if sol.y.size else y[0]:.6g} rad, "
                f"omega = {sol.y[1, -1] if sol.y.size else y[1]:.6g} rad/s"
            )
        n_in = int(inside.sum())
        out[inside] = sol.y[:, :n_in].T
        y = sol.y[:, -1].copy()
    return out, {"nfev": nfev, "method": opts.method, "rtol": opts.rtol, "atol": opts.atol}


@kernel
def _signals_kernel(t, alpha, omega, pc, loads, schedule, linear, row_owner, n_loads, out, per_load):
    r = pc.r
    for i in range(t.size):
        x, w, ti = alpha[i], omega[i], t[i]
        a1, a2 = activation_kernel(ti, ti, schedule, linear)
        out[i, 0] = a1
        out[i, 1] = a2
        out[i, 2] = muscle_force_kernel(pc.extensor.l_off + r * x, -r * w, a1, pc.extensor)
        out[i, 3] = muscle_force_kernel(pc.flexor.l_off - r * x, r * w, a2, pc.flexor)
        out[i, 4] = net_torque_kernel(x, w, a1, a2, pc)
        out[i, 5] = joint_stiffness_kernel(x, w, a1, a2, pc)
        out[i, 6] = joint_viscosity_kernel(x, w, a1, a2, 1.0, pc)
        out[i, 7] = gravity_torque_kernel(x, pc)
        out[i, 8] = limit_torque_kernel(x, w, pc)
        total = 0.0
        for j in range(n_loads):
            per_load[i, j] = 0.0
        for k in range(loads.shape[0]):
            tau = load_torque_kernel(loads[k], ti, ti, x, w)
            per_load[i, row_owner[k]] += tau
            total += tau
        out[i, 9] = total


_DERIVED = (
    "a1",
    "a2",
    "force_extensor",
    "force_flexor",
    "muscle_torque",
    "stiffness",
    "viscosity",
    "gravity_torque",
    "limit_torque",
    "load_torque",
)


def load_signal_names(loads) -> list[str]:
    """Names of the per-load torque signals: ``tau_<type>``, numbered when a type repeats."""
    kinds = [ld.type_name for ld in loads]
    return [f"tau_{k}" if kinds.count(k) == 1 else f"tau_{k}_{kinds[:i].count(k)}" for i, k in enumerate(kinds)]


def _signals(samples, states, pc, loads, schedule, linear, scenario):
    acting = [ld for ld in scenario.loads if ld.rows(pc.length)]  # a LoadMass acts through tau_G
    owner = np.array([i for i, ld in enumerate(acting) for _ in ld.rows(pc.length)], dtype=np.int64)
    n = samples.size
    out = np.empty((n, len(_DERIVED)))
    per_load = np.empty((n, len(acting)))
    alpha = np.ascontiguousarray(states[:, 0])
    omega = np.ascontiguousarray(states[:, 1])
    _signals_kernel(samples, alpha, omega, pc, loads, schedule, linear, owner, len(acting), out, per_load)
    signals = {"alpha": alpha, "omega": omega}
    signals.update({name: out[:, j].copy() for j, name in enumerate(_DERIVED)})
    for j, name in enumerate(load_signal_names(acting)):
        signals[name] = per_load[:, j].copy()
    return signals
