"""The one entry point for running a scenario: :func:`simulate`.

Wiring (the only place plant, activations and loads meet):

1. the plant constants include the scenario's tip mass; the loads become a kernel table;
2. the run is split at every *switch time* (load windows, pulse edges, schedule knots),
   so no integrator steps across a discontinuity of the inputs;
3. an engine integrates each segment; samples are recorded at ``output.sample_rate``;
4. every recorded signal (forces, torques, K (9), B) is computed from the recorded
   states by the same kernels the engines integrate.

Engines: ``"fixed"`` (the default), the compiled RK4 loop of :mod:`antagonist.engine.fixed_step`
(steps of at most ``solver.dt`` aligned to every switch time and sample, contact switches
located; closed-loop runs step the controller inside the same loop); ``"reference"``,
scipy's ``solve_ivp`` (DOP853 by default) with tight tolerances, restarted at each switch
time and controller sample.
"""

from __future__ import annotations

import functools
import time as _time
from typing import NamedTuple

import numpy as np

from antagonist._jit import loop_kernel
from antagonist.control.controller import (
    CONTROLLER_SIGNALS,
    STATE_SIZE,
    ControllerConstants,
    ControllerGains,
    ControllerOptions,
    ControllerSpec,
    Reference,
    controller_step_kernel,
    divergence_kernel,
    divergence_message,
)
from antagonist.engine.fixed_step import run_fixed_step_kernel, step_grid
from antagonist.engine.results import SIGNAL_UNITS, SimulationResult
from antagonist.engine.system import rhs_kernel
from antagonist.errors import SimulationError
from antagonist.inputs.loads import external_torque_kernel, load_table, load_torque_kernel
from antagonist.inputs.schedule import ActivationSchedule, activation_kernel
from antagonist.model.constants import PlantConstants
from antagonist.model.joint import (
    gravity_torque_kernel,
    joint_stiffness_kernel,
    joint_viscosity_kernel,
    limit_torque_kernel,
    muscle_force_kernel,
    net_torque_kernel,
)
from antagonist.scenario.core import Scenario

__all__ = ["simulate", "switch_times"]

_NO_SCHEDULE = np.zeros((1, 3))

# Placeholders of the right types for the controller arguments of an open-loop fixed-step run.
_OPEN_LOOP_CONTROLLER = (
    ControllerSpec(
        position=Reference.constant(0.0),
        stiffness=Reference.constant(0.0),
        gains=ControllerGains(),
        options=ControllerOptions(),
    ).constants(),
    np.zeros((1, 6)),
    np.zeros((1, 6)),
    1,
    1e3,
)


def switch_times(scenario: Scenario) -> np.ndarray:
    """Sorted times in (0, duration) at which an input of the scenario jumps or kinks [s]."""
    times = [t for load in scenario.loads for t in load.switch_times()]
    times += scenario.activation.switch_times()
    return np.array(sorted({t for t in times if 0.0 < t < scenario.duration}), dtype=float)


def _sample_times(rate: float, duration: float) -> np.ndarray:
    n = int(np.floor(duration * rate + 1e-9))
    t = np.arange(n + 1) / rate
    if t[-1] < duration - 1e-12:
        t = np.append(t, duration)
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
    pc = scenario.plant.constants(scenario.load_mass)
    loads = load_table(scenario.loads, scenario.plant.joint.length)
    switches = switch_times(scenario)
    closed = isinstance(scenario.activation, ControllerSpec)
    rate = scenario.activation.options.sample_rate if closed else scenario.output.sample_rate
    samples = _sample_times(rate, scenario.duration)
    if scenario.solver.engine == "fixed":
        states, acts, control, info = _fixed(scenario, prepare_fixed_run(scenario))
    elif closed:
        states, acts, control, info = _reference_closed_loop(scenario, pc, loads, samples, switches)
    else:
        boundaries = np.concatenate([[0.0], switches, [scenario.duration]])
        states, info = _reference(scenario, pc, loads, samples, boundaries)
        acts, control = None, None
    if closed:
        # One row per controller sample, thinned to the output rate if that is lower.
        keep = np.arange(0, samples.size, max(1, round(rate / scenario.output.sample_rate)))
        if keep[-1] != samples.size - 1:
            keep = np.append(keep, samples.size - 1)  # always record the final state
        samples, states, acts, control = samples[keep], states[keep], acts[keep], control[keep]
    if acts is None:
        acts = _schedule_activations(samples, scenario.activation)
    signals = _signals(samples, states, acts, pc, loads, scenario)
    if control is not None:
        signals.update({name: control[:, j].copy() for j, name in enumerate(CONTROLLER_SIGNALS)})
    info.update(engine=scenario.solver.engine, switch_times=switches.tolist(), wall_time=_time.perf_counter() - started)
    return SimulationResult(time=samples, signals=signals, units=dict(SIGNAL_UNITS), scenario=scenario, info=info)


def _solve_options(opts):
    kwargs = {"method": opts.method, "rtol": opts.rtol, "atol": opts.atol}
    if opts.max_step is not None:
        kwargs["max_step"] = opts.max_step
    return kwargs


def _failure(sol, a, y) -> SimulationError:
    t = sol.t[-1] if sol.t.size else a
    alpha, omega = (sol.y[0, -1], sol.y[1, -1]) if sol.y.size else (y[0], y[1])
    return SimulationError(
        f"integration failed near t = {t:.6g} s ({sol.message}); state alpha = {alpha:.6g} rad, "
        f"omega = {omega:.6g} rad/s"
    )


def _reference(scenario, pc, loads, samples, boundaries):
    """Open loop: solve_ivp on each segment between switch times; states at ``samples``."""
    from scipy.integrate import solve_ivp  # imported here: it takes 0.3 s, and only this engine needs it

    act = scenario.activation
    schedule, linear = act.table(), act.linear
    y = np.array([scenario.initial.alpha, scenario.initial.omega], dtype=float)
    out = np.empty((samples.size, 2))
    nfev = 0
    kwargs = _solve_options(scenario.solver)
    last = len(boundaries) - 2
    for k in range(last + 1):
        a, b = boundaries[k], boundaries[k + 1]
        t_window = 0.5 * (a + b)

        def rhs(t, x, t_window=t_window):
            return rhs_kernel(t, t_window, x[0], x[1], 0.0, 0.0, pc, loads, schedule, linear, True, -1)

        # Samples in [a, b), plus b itself to carry the state on; the last segment ends
        # with the final sample.
        inside = (samples >= a) & (samples < b) if k < last else (samples >= a)
        t_eval = samples[inside] if k == last else np.append(samples[inside], b)
        sol = solve_ivp(rhs, (a, b), y, t_eval=t_eval, **kwargs)
        nfev += sol.nfev
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            raise _failure(sol, a, y)
        out[inside] = sol.y[:, : int(inside.sum())].T
        y = sol.y[:, -1].copy()
    return out, {
        "nfev": nfev,
        "method": scenario.solver.method,
        "rtol": scenario.solver.rtol,
        "atol": scenario.solver.atol,
    }


def _reference_closed_loop(scenario, pc, loads, samples, switches):
    """Sampled-data loop: the controller at each sample, solve_ivp on the plant in between.

    The activations are held between samples; each interval is split further at the
    loads' switch times. Returns states, activations and controller signals per sample.
    """
    from scipy.integrate import solve_ivp

    spec = scenario.activation
    cc = spec.constants()
    position, stiffness = spec.position.table(), spec.stiffness.table()
    limit = spec.options.activation_limit
    state = np.zeros(STATE_SIZE)
    ring = np.zeros(spec.window_samples)
    n = samples.size
    control = np.empty((n, len(CONTROLLER_SIGNALS)))
    acts = np.empty((n, 2))
    states = np.empty((n, 2))
    y = np.array([scenario.initial.alpha, scenario.initial.omega], dtype=float)
    kwargs = _solve_options(scenario.solver)
    nfev = 0
    for k in range(n):
        t = samples[k]
        tau = external_torque_kernel(t, t, y[0], y[1], loads, -1)
        a1, a2 = controller_step_kernel(t, y[0], y[1], tau, pc, cc, position, stiffness, state, ring, control[k])
        code = divergence_kernel(y[0], y[1], control[k], limit)
        if code:
            raise SimulationError(divergence_message(code, t, y[0], y[1], control[k], limit))
        states[k] = y
        acts[k] = a1, a2
        if k == n - 1:
            break
        b_end = samples[k + 1]
        inner = switches[(switches > t) & (switches < b_end)]
        for a, b in zip(np.concatenate([[t], inner]), np.concatenate([inner, [b_end]]), strict=True):
            t_window = 0.5 * (a + b)

            def rhs(tt, x, t_window=t_window, a1=a1, a2=a2):
                return rhs_kernel(tt, t_window, x[0], x[1], a1, a2, pc, loads, _NO_SCHEDULE, False, False, -1)

            sol = solve_ivp(rhs, (a, b), y, t_eval=[b], **kwargs)
            nfev += sol.nfev
            if sol.status != 0 or not np.all(np.isfinite(sol.y)):
                raise _failure(sol, a, y)
            y = sol.y[:, -1].copy()
    info = {
        "nfev": nfev,
        "method": scenario.solver.method,
        "rtol": scenario.solver.rtol,
        "atol": scenario.solver.atol,
        "controller_rate": spec.options.sample_rate,
    }
    return states, acts, control, info


class FixedRun(NamedTuple):
    """Everything :func:`~antagonist.engine.fixed_step.run_fixed_step_kernel` needs for one scenario."""

    samples: np.ndarray
    grid: np.ndarray
    substeps: np.ndarray
    record: np.ndarray
    alpha0: float
    omega0: float
    pc: PlantConstants
    loads: np.ndarray
    schedule: np.ndarray
    linear: bool
    closed: bool
    cc: ControllerConstants
    position: np.ndarray
    stiffness: np.ndarray
    window: int
    limit: float


def prepare_fixed_run(scenario: Scenario) -> FixedRun:
    """The fixed-step engine's inputs for ``scenario`` (used by :func:`simulate` and the batch runner)."""
    pc = scenario.plant.constants(scenario.load_mass)
    loads = load_table(scenario.loads, scenario.plant.joint.length)
    closed = isinstance(scenario.activation, ControllerSpec)
    rate = scenario.activation.options.sample_rate if closed else scenario.output.sample_rate
    samples, grid, substeps, record = _grid(rate, scenario.duration, tuple(switch_times(scenario)), scenario.solver.dt)
    if closed:
        spec = scenario.activation
        cc, position, stiffness = spec.constants(), spec.position.table(), spec.stiffness.table()
        window, limit, schedule, linear = spec.window_samples, spec.options.activation_limit, np.zeros((1, 3)), False
    else:
        cc, position, stiffness, window, limit = _OPEN_LOOP_CONTROLLER
        position, stiffness = position.copy(), stiffness.copy()
        schedule, linear = scenario.activation.table(), scenario.activation.linear
    # Every array is the run's own: arrays shared by the threads of a batch would have their
    # reference counts updated by all of them at once, which serialises the threads.
    arrays = (samples.copy(), grid.copy(), substeps.copy(), record.copy())
    return FixedRun(
        *arrays,
        scenario.initial.alpha,
        scenario.initial.omega,
        pc,
        loads,
        schedule,
        linear,
        closed,
        cc,
        position,
        stiffness,
        window,
        limit,
    )


@functools.lru_cache(maxsize=64)
def _grid(rate: float, duration: float, switches: tuple, dt: float):
    """Sample times and the aligned step grid; cached, since batch variants usually share them."""
    samples = _sample_times(rate, duration)
    return (samples, *step_grid(samples, np.array(switches, dtype=float), dt))


def fixed_failure(run: FixedRun, code: int, fail: np.ndarray, control: np.ndarray) -> str:
    """The message for a nonzero code of the fixed-step kernel."""
    t, x, w = fail
    if not run.closed or (code == 1 and not np.all(np.isfinite([x, w]))):
        return (
            f"the run diverged at t = {t:.4f} s: the state is not finite; state alpha = {x:.6g} rad, "
            f"omega = {w:.6g} rad/s"
        )
    row = control[int(np.searchsorted(run.samples, t - 1e-12))]
    return divergence_message(code, t, x, w, row, run.limit)


def run_prepared(run: FixedRun, out: np.ndarray | None = None, control: np.ndarray | None = None):
    """Run the fixed-step kernel on prepared inputs; returns (states, control, code, fail).

    ``states`` has columns α, ω and (closed loop) the held a1, a2, one row per sample;
    ``code`` is 0 or the kernel's failure code, ``fail`` the (t, α, ω) where it stopped.
    Output arrays may be passed in to be reused.
    """
    n = run.samples.size
    out = np.empty((n, 4)) if out is None else out
    control = np.empty((n if run.closed else 1, len(CONTROLLER_SIGNALS))) if control is None else control
    fail = np.zeros(3)
    code = run_fixed_step_kernel(
        run.grid,
        run.substeps,
        run.record,
        run.alpha0,
        run.omega0,
        run.pc,
        run.loads,
        run.schedule,
        run.linear,
        run.closed,
        run.cc,
        run.position,
        run.stiffness,
        np.zeros(STATE_SIZE),
        np.zeros(run.window),
        run.limit,
        out,
        control,
        fail,
    )
    return out, control, code, fail


def _fixed(scenario, run: FixedRun):
    """The compiled fixed-step engine (:mod:`antagonist.engine.fixed_step`)."""
    out, control, code, fail = run_prepared(run)
    if code:
        raise SimulationError(fixed_failure(run, code, fail, control))
    info = {"dt": scenario.solver.dt, "steps": int(run.substeps.sum()), "grid_points": int(run.grid.size)}
    if run.closed:
        info["controller_rate"] = scenario.activation.options.sample_rate
        return out[:, :2], out[:, 2:4], control, info
    return out[:, :2], None, None, info


@loop_kernel
def _schedule_kernel(t, schedule, linear, out):
    for i in range(t.size):
        out[i, 0], out[i, 1] = activation_kernel(t[i], t[i], schedule, linear)


def _schedule_activations(samples, schedule: ActivationSchedule) -> np.ndarray:
    out = np.empty((samples.size, 2))
    _schedule_kernel(samples, schedule.table(), schedule.linear, out)
    return out


@loop_kernel
def _signals_kernel(t, alpha, omega, acts, pc, loads, row_owner, n_loads, out, per_load):
    r = pc.r
    for i in range(t.size):
        x, w, ti = alpha[i], omega[i], t[i]
        a1, a2 = acts[i, 0], acts[i, 1]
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
            tau = load_torque_kernel(loads, k, ti, ti, x, w)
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


def _signals(samples, states, acts, pc, loads, scenario):
    acting = [ld for ld in scenario.loads if ld.rows(pc.length)]  # a LoadMass acts through tau_G
    owner = np.array([i for i, ld in enumerate(acting) for _ in ld.rows(pc.length)], dtype=np.int64)
    n = samples.size
    out = np.empty((n, len(_DERIVED)))
    per_load = np.empty((n, len(acting)))
    alpha = np.ascontiguousarray(states[:, 0])
    omega = np.ascontiguousarray(states[:, 1])
    _signals_kernel(samples, alpha, omega, np.ascontiguousarray(acts), pc, loads, owner, len(acting), out, per_load)
    signals = {"alpha": alpha, "omega": omega}
    signals.update({name: out[:, j].copy() for j, name in enumerate(_DERIVED)})
    for j, name in enumerate(load_signal_names(acting)):
        signals[name] = per_load[:, j].copy()
    return signals
