"""The reference engine: scipy's ``solve_ivp`` (DOP853 by default) with tight tolerances.

The same prepared run and the same kernels as the fixed-step engine
(:mod:`antagonist.engine.fixed_step`): the system's right-hand side, the drive's samples.
The integrator restarts at every switch time of the inputs and, for a drive that holds
its command between samples (a sampled-data controller), at every sample; a schedule's
samples are only recorded (``t_eval``).

Every recorded sample and every segment's end is checked against the states' plausible
bounds (:mod:`antagonist.engine.guards`); a state outside them stops the run with the
last plausible state. With an explicit method (DOP853, RK45) a run whose stiffest contact
or fastest sine load would force too many steps is refused before it starts
(:func:`check_explicit_steps`, an estimate), and every run stops after
``solver.max_evaluations`` right-hand-side evaluations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from antagonist.engine.guards import _round_down, out_of_bounds_message, rk4_stable_step
from antagonist.engine.prepare import RunPlan
from antagonist.errors import SimulationError, ValidationError
from antagonist.inputs.loads import Obstacle, SineTorque, total_load_mass
from antagonist.scenario.model import MIN_DT

__all__ = ["check_explicit_steps", "evaluation_budget_message", "explicit_step_estimate", "run_reference"]

#: Estimates of the largest stable step h = c / omega of solve_ivp's explicit methods on an
#: undamped oscillation of angular frequency omega (their stability regions along the
#: imaginary axis), and the right-hand-side evaluations each step takes.
EXPLICIT_METHODS = {"DOP853": (3.3, 12), "RK45": (2.8, 6)}


@dataclass(frozen=True)
class StepEstimate:
    """The fastest mode of a run for an explicit method: what it is and the steps it forces.

    ``step`` is the estimated largest stable step [s], ``steps`` how many such steps its
    active time takes, ``evaluations`` the right-hand-side evaluations of those steps,
    ``dt`` the fixed engine's stable RK4 step for it (None for a load, which no step
    makes unstable), ``key`` the field to change.
    """

    what: str
    key: str
    omega: float
    step: float
    steps: float
    evaluations: float
    dt: float | None


def _window_length(load, duration: float) -> float:
    stop = duration if load.stop is None else min(load.stop, duration)
    return max(0.0, stop - load.start)


def explicit_step_estimate(scenario) -> StepEstimate | None:
    """The mode that forces the most steps of the reference engine's explicit method, if any.

    From the scenario's fields only: each contact that can push (the joint stops, each
    obstacle: J θ'' + c θ' + k θ = 0 with ω the largest |root|) and each sine load (ω its
    frequency), over the time it is active. The step bound c/ω (c ≈ 3.3 for DOP853, 2.8
    for RK45) is an estimate of the method's stability limit; the tolerances usually make
    the steps smaller still. None for the fixed engine and the implicit methods.
    """
    solver = scenario.solver
    if solver.engine != "reference" or solver.method not in EXPLICIT_METHODS:
        return None
    c_method, per_step = EXPLICIT_METHODS[solver.method]
    plant = scenario.plant
    inertia = plant.joint.inertia + (plant.tip_mass + total_load_mass(scenario.loads)) * plant.joint.length**2
    length = plant.joint.length
    modes = []  # (what, key, omega, active time, k, c)
    limits = plant.joint.limits
    if limits.enabled:
        what = f"the joint stops' stiffness of {limits.stiffness:g} Nm/rad"
        modes.append((what, "params.overrides.joint.limits.stiffness", limits.stiffness, limits.damping, None))
    for i, load in enumerate(scenario.loads):
        if isinstance(load, Obstacle):
            k = load.stiffness * length**2
            what = f"the obstacle loads[{i}] of {load.stiffness:g} N/m ({k:.3g} Nm/rad at the joint)"
            modes.append((what, f"loads[{i}].stiffness", k, load.damping * length**2, load))
        elif isinstance(load, SineTorque):
            what = f"the sine load loads[{i}] at {load.frequency:g} rad/s"
            modes.append((what, f"loads[{i}].frequency", None, load.frequency, load))
    best = None
    for what, key, k, c, load in modes:
        active = scenario.duration if load is None else _window_length(load, scenario.duration)
        if k is None:  # a sine load: c is its frequency
            omega, dt = c, None
        else:
            omega = float(max(abs(np.roots([inertia, c, k]))))
            dt = rk4_stable_step(k, c, inertia)
        if not omega > 0 or active <= 0:
            continue
        step = c_method / omega
        steps = active / step
        if best is None or steps > best.steps:
            best = StepEstimate(what, key, omega, step, steps, steps * per_step, dt)
    return best


def _stiff_advice(scenario, estimate: StepEstimate | None) -> str:
    """What to do about a run too stiff for the reference engine's explicit method."""
    solver = scenario.solver
    if solver.method not in EXPLICIT_METHODS:
        return "loosen solver.rtol / solver.atol, or use the fixed engine (solver.engine = 'fixed')"
    fixed = ""
    if estimate is not None and estimate.dt is not None:
        suggest = _round_down(estimate.dt)
        if suggest >= MIN_DT and scenario.duration / suggest <= solver.max_steps:
            fixed = f", or the fixed engine (solver.engine = 'fixed') with solver.dt <= {suggest:.2g}"
    elif estimate is not None:
        fixed = f", or lower {estimate.key}"
    return f"set solver.method = 'Radau' (implicit, for stiff contacts){fixed}"


def check_explicit_steps(scenario) -> None:
    """Refuse a reference run whose explicit method's stability-limited steps are beyond its limits."""
    estimate = explicit_step_estimate(scenario)
    if estimate is None:
        return
    solver = scenario.solver
    if estimate.steps > solver.max_steps:
        over = f"limit {solver.max_steps:.3g} steps (solver.max_steps)"
    elif estimate.evaluations > solver.max_evaluations:
        over = (
            f"about {estimate.evaluations:.3g} right-hand-side evaluations; limit {solver.max_evaluations:.3g} "
            "(solver.max_evaluations)"
        )
    else:
        return
    raise ValidationError(
        "solver.method",
        f"solver.engine = 'reference' with solver.method = '{solver.method}' would take at least about "
        f"{estimate.steps:.3g} steps: {estimate.what} limits its steps to about {estimate.step:.2g} s "
        f"(an estimate of the method's stability limit, h = {EXPLICIT_METHODS[solver.method][0]:g}/omega with "
        f"omega = {estimate.omega:.3g} rad/s); {over}: {_stiff_advice(scenario, estimate)}",
    )


def evaluation_budget_message(plan, count: int, t: float, x) -> str:
    """The message for a reference run stopped after ``count`` right-hand-side evaluations at ``t``, state ``x``."""
    scenario = plan.scenario
    solver = scenario.solver
    state = ", ".join(
        f"{s.name} = {v:.6g}" + (f" {s.unit}" if s.unit else "") for s, v in zip(plan.layout.states, x, strict=True)
    )
    estimate = explicit_step_estimate(scenario)
    why = (
        f"{estimate.what} limits solver.method = '{solver.method}' to steps of about {estimate.step:.2g} s"
        if estimate is not None and estimate.evaluations * 100 > solver.max_evaluations
        else f"solver.method = '{solver.method}' needs very small steps here (a stiff contact or a fast load)"
    )
    return (
        f"the reference engine (solver.engine = 'reference') stopped after {count:.6g} right-hand-side "
        f"evaluations (solver.max_evaluations = {solver.max_evaluations:.3g}) at t = {t:.6g} s of "
        f"{scenario.duration:g} s; last state {state}. Likely cause: {why}: {_stiff_advice(scenario, estimate)}, "
        "or raise solver.max_evaluations"
    )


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


def _compiled_entry(dispatcher, *args):
    """The machine code ``dispatcher`` runs for arguments of the types of ``args``, as a callable.

    For a function called from Python many times with arguments of the same types (a
    right-hand side handed to ``scipy.integrate.solve_ivp``): numba's dispatcher works
    out the argument types at every call, which for the kernels' records (NamedTuples of
    numbers and arrays) took 7 µs per call against 0.9 µs for the call itself. It is
    called once here with ``args`` (compiling or loading the code), so it must be
    harmless to run. The callable converts each argument to the compiled type without
    checking it: pass the types given here (arrays C-contiguous float64 where they were).
    Falls back to the dispatcher where numba files the code under other types.
    """
    dispatcher(*args)
    compiled = dispatcher.overloads.get(tuple(numba.typeof(a) for a in args))
    return dispatcher if compiled is None else compiled.entry_point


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
    # Called at every evaluation: without numba's per-call type checks of the records.
    rates = _compiled_entry(system_rhs, 0.0, 0.0, y.copy(), held, sc, drive, loads, np.empty(y.size))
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
            rates(float(t), t_window, np.ascontiguousarray(x, dtype=np.float64), held, sc, drive, loads, dx)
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
