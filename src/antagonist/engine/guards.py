"""The guards of a run: limits decided before it starts, plausibility checked while it runs.

Before anything is allocated or integrated, :func:`check_run_size` estimates from the
scenario's fields alone how many steps the run takes and how much memory its recorded
arrays need, and refuses it (:class:`~antagonist.errors.ValidationError`, naming the field
to change) beyond ``solver.max_steps`` or ``output.max_memory``. ``solver.dt`` is bounded
below (1e-7 s) as well, so that a grid interval's step count always fits its integer.

While it runs, every engine checks each state against the bounds its part declares
(:class:`~antagonist.model.states.StateDecl`): the joint's α within the working range
extended by ``solver.max_penetration`` (:func:`~antagonist.model.joint.plausible_angle_range`),
|ω| at most ``solver.max_speed``, activations in [0, 1]. The fixed-step engine checks once
per grid interval, the reference engine at every recorded sample and segment end. A state
outside (or not finite) stops the run with :func:`out_of_bounds_message`: the time, which
state left which range, the last state that was still plausible, and the likely cause
(a contact too stiff for the RK4 step, a load the stops cannot hold, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from antagonist.engine.drives import drive_kind
from antagonist.engine.system import OUTPUT_SIGNALS
from antagonist.errors import ValidationError
from antagonist.inputs.loads import Obstacle
from antagonist.scenario.model import MIN_DT, OutputOptions, SolverOptions

__all__ = [
    "RunSize",
    "check_run_size",
    "check_steps",
    "check_tendon_step",
    "out_of_bounds",
    "out_of_bounds_message",
    "rk4_stable_step",
    "run_size",
    "state_bounds",
]

MB = 1e6
#: 8-byte words per grid point a prepared run holds: samples, grid, substeps, record.
_GRID_WORDS = 4
#: Copies of the recorded signals held at once: the kernels' outputs, the signals, the CSV table.
_RESULT_COPIES = 3
_DEFAULT_DT = SolverOptions().dt
_DEFAULT_RATE = OutputOptions().sample_rate


@dataclass(frozen=True)
class RunSize:
    """What a run will cost, estimated from its scenario before anything is allocated.

    Attributes
    ----------
    steps : float
        Fixed engine: a lower bound of the RK4 steps, max(grid intervals, duration / dt);
        reference engine: duration / max_step (0 without a max_step).
    drive_samples, output_samples, grid_points : float
        Samples the engine records (at the drive's rate), samples of the result (at the
        output rate), points of the step grid.
    engine_columns, columns : int
        Values per engine sample (states, command, drive signals) and per result sample.
    bytes : float
        Memory of those arrays [bytes].
    memory_words : float
        Floats of memory the drive keeps while it runs (a controller's adaptation window).
    """

    steps: float
    drive_samples: float
    output_samples: float
    grid_points: float
    engine_columns: int
    columns: int
    bytes: float
    memory_words: float = 0.0

    @property
    def engine_bytes(self) -> float:
        """Memory of the engine's arrays while the run integrates: its samples and its step grid."""
        return self.array_bytes + self.grid_bytes

    @property
    def array_bytes(self) -> float:
        """Memory of the engine's recorded arrays (states, command, drive signals per sample) and the drive's own."""
        return 8.0 * (self.drive_samples * self.engine_columns + self.memory_words)

    @property
    def grid_bytes(self) -> float:
        """Memory of the step grid (kept by a prepared run until it is dropped)."""
        return 8.0 * self.grid_points * _GRID_WORDS


def _sample_count(rate: float, duration: float) -> float:
    """How many times :func:`~antagonist.engine.prepare.sample_times` gives, without making them."""
    n = math.floor(duration * rate + 1e-9)
    return n + 1.0 + (1.0 if n / rate < duration - 1e-12 else 0.0)


def run_size(scenario) -> RunSize:
    """The estimated size of a run of ``scenario`` (resolved or not), from its fields only."""
    duration, solver = scenario.duration, scenario.solver
    output_rate = scenario.output.sample_rate
    if scenario.resolved:
        kind = drive_kind(scenario.activation)
        rate = kind.sample_rate(scenario.activation, output_rate)
        drive_signals = len(kind.signals)
        switches = list(kind.switch_times(scenario.activation))
        memory_words = float(kind.memory_size(scenario.activation))
    else:  # an equilibrium still to be solved becomes a constant schedule
        rate, drive_signals, switches, memory_words = output_rate, 0, [], 0.0
    switches += [t for load in scenario.loads for t in load.switch_times()]
    n_switches = sum(1 for t in switches if 0.0 < t < duration)
    drive_samples = _sample_count(rate, duration)
    output_samples = min(drive_samples, _sample_count(output_rate, duration))
    grid_points = drive_samples + n_switches
    dynamics = scenario.plant.activation_dynamics.enabled
    n_states = 2 + (2 if dynamics else 0) + (2 if scenario.plant.tendon.enabled else 0)
    engine_columns = n_states + 2 + drive_signals
    acting = sum(1 for load in scenario.loads if load.rows(1.0))
    # time, alpha, omega, the outputs, u1 and u2 (activation dynamics), the fibres (tendons), each load, the drive's
    columns = 3 + len(OUTPUT_SIGNALS) + n_states - 2 + acting + drive_signals
    if solver.engine == "fixed":
        steps = max(grid_points - 1.0, duration / solver.dt)
    else:
        steps = duration / solver.max_step if solver.max_step is not None else 0.0
    size = RunSize(steps, drive_samples, output_samples, grid_points, engine_columns, columns, 0.0, memory_words)
    total = size.engine_bytes + 8.0 * output_samples * columns * _RESULT_COPIES
    return RunSize(steps, drive_samples, output_samples, grid_points, engine_columns, columns, total, memory_words)


def _rate_key(scenario, size: RunSize | None = None) -> str:
    """The field that sets how many samples a run records (or the drive's memory, if that dominates), for messages."""
    if size is not None and 8.0 * size.memory_words > 0.5 * size.bytes:
        window = getattr(getattr(scenario.activation, "gains", None), "window", None)
        return "controller.gains.window" if window is not None else "activation"
    if scenario.output.sample_rate > _DEFAULT_RATE:
        return "output.sample_rate"
    if scenario.resolved:
        kind = drive_kind(scenario.activation)
        if kind.holds and kind.sample_rate(scenario.activation, scenario.output.sample_rate) > _DEFAULT_RATE:
            return f"{kind.name}.sample_rate"
    return "duration"


def check_steps(scenario, steps: float, grid_points: float, exact: bool) -> None:
    """Refuse ``steps`` RK4 steps above ``solver.max_steps``, naming the field to change."""
    solver = scenario.solver
    if steps <= solver.max_steps:
        return
    if grid_points - 1.0 >= scenario.duration / solver.dt:
        key, why = _rate_key(scenario), f"at least one per grid interval: {grid_points:.6g} grid points"
        advice = "lower the sample rate or shorten the run"
    else:
        key = "solver.dt" if solver.dt < _DEFAULT_DT else "duration"
        why = f"duration {scenario.duration:g} s in steps of at most {solver.dt:g} s"
        advice = "choose a larger solver.dt or a shorter duration"
    raise ValidationError(
        key,
        f"the run would take {'' if exact else 'at least '}{steps:.6g} RK4 steps ({why}); limit "
        f"{solver.max_steps:.6g} (solver.max_steps, about a minute per 1e8 steps): {advice}, or raise "
        "solver.max_steps",
    )


def check_run_size(scenario) -> RunSize:
    """Refuse a run that would take too many steps or too much memory; returns its :class:`RunSize`.

    Called by :func:`~antagonist.engine.prepare.prepare` before anything is computed.

    Raises
    ------
    ValidationError
        Naming the field (``solver.dt``, ``duration``, ``output.sample_rate``, ...), the
        estimate and the limit.
    """
    size = run_size(scenario)
    solver = scenario.solver
    limit = scenario.output.max_memory * MB
    if size.bytes > limit:
        key = _rate_key(scenario, size)
        memory = f", {size.memory_words:.3g} values of the drive's memory" if size.memory_words else ""
        advice = (
            "shorten the adaptation window"
            if key == "controller.gains.window"
            else "shorten the run, lower the sample rate"
        )
        raise ValidationError(
            key,
            f"the run would record about {size.bytes / MB:.3g} MB ({size.output_samples:.3g} samples of "
            f"{size.columns} signals, {size.drive_samples:.3g} engine samples of {size.engine_columns} values, "
            f"{size.grid_points:.3g} grid points{memory}, 8 bytes each, with working copies); limit "
            f"{scenario.output.max_memory:g} MB (output.max_memory): {advice} or raise output.max_memory",
        )
    if solver.engine == "fixed":
        check_steps(scenario, size.steps, size.grid_points, exact=False)
    elif size.steps > solver.max_steps:
        raise ValidationError(
            "solver.max_step",
            f"the run would take at least {size.steps:.3g} steps (duration {scenario.duration:g} s / "
            f"max_step {solver.max_step:g} s); limit {solver.max_steps:.3g} (solver.max_steps): choose a "
            "larger solver.max_step or raise solver.max_steps",
        )
    else:
        from antagonist.engine.reference import check_explicit_steps  # the reference engine's own estimate

        check_explicit_steps(scenario)
    return size


# ------------------------------------------------------------------ plausibility while running


def state_bounds(layout) -> tuple[np.ndarray, np.ndarray]:
    """The engines' bounds of each state: the declared ones, widened by rounding (1e-9 relative)."""
    lower = np.array(layout.lower, dtype=float)
    upper = np.array(layout.upper, dtype=float)
    with np.errstate(invalid="ignore"):
        lower = lower - 1e-9 * np.maximum(1.0, np.abs(lower))
        upper = upper + 1e-9 * np.maximum(1.0, np.abs(upper))
    return lower, upper


def out_of_bounds(layout, x) -> int:
    """Index of the first state of ``x`` outside its declared bounds (or not finite), -1 if none."""
    lower, upper = state_bounds(layout)
    for j, v in enumerate(x):
        if not (math.isfinite(v) and lower[j] <= v <= upper[j]):
            return j
    return -1


def _rk4_gain(z: complex) -> float:
    return abs(1 + z + z * z / 2 + z**3 / 6 + z**4 / 24)


def rk4_stable_step(stiffness: float, damping: float, inertia: float) -> float:
    """The largest step [s] for which classical RK4 is stable on J θ'' + c θ' + k θ = 0.

    For an undamped contact that is 2√2/ω_n ≈ 2.8/ω_n with ω_n = sqrt(k/J); damping
    moves it a little. Found by bisection on the RK4 amplification of both eigenvalues.
    With J = 0 it is the first-order mode c θ' + k θ = 0 (rate k/c): 2.785 c/k.
    """
    roots = np.roots([inertia, damping, stiffness])
    scale = max(abs(roots))
    if not scale > 0:
        return math.inf

    def stable(h):
        return all(_rk4_gain(h * r) <= 1.0 + 1e-12 for r in roots)

    lo, hi = 0.0, 2.0 / scale
    while stable(hi):
        lo, hi = hi, hi * 1.25
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def check_tendon_step(scenario, step: float) -> None:
    """Refuse a fixed-engine step [s] above RK4's stable step for the compliant tendons' fibre mode."""
    from antagonist.model.joint import plausible_angle_range
    from antagonist.model.tendon import fibre_mode_bound

    k, c = fibre_mode_bound(
        scenario.plant, plausible_angle_range(scenario.plant.joint, scenario.solver.max_penetration)
    )
    stable = rk4_stable_step(k, c, 0.0)
    if step > stable:
        raise ValidationError(
            "solver.dt",
            f"RK4 steps of {step:.3g} s are unstable for the compliant tendons' fibre mode (rate up to {k / c:.3g} "
            f"1/s where only the fibre damping holds it): choose solver.dt <= {_round_down(stable):.3g} s, or the "
            "reference engine with a stiff method (solver.engine = 'reference', solver.method = 'Radau' or 'BDF')",
        )


def _round_down(x: float) -> float:
    """x rounded down to two significant digits."""
    e = math.floor(math.log10(x)) - 1
    digits = math.floor(x / 10.0**e)
    while digits * 10.0**e > x:  # the product's rounding
        digits -= 1
    return digits * 10.0**e


def _contacts(plan, t_window):
    """The contacts that can push at ``t_window``: (what, k [Nm/rad], c [Nms/rad])."""
    pc = plan.run.system.plant
    out = []
    if pc.limits_on:
        out.append(
            (f"the joint stops' stiffness of {pc.limit_stiffness:g} Nm/rad", pc.limit_stiffness, pc.limit_damping)
        )
    length = plan.scenario.plant.joint.length
    for i, load in enumerate(plan.scenario.loads):
        if not isinstance(load, Obstacle):
            continue
        if load.start <= t_window < (math.inf if load.stop is None else load.stop):
            k = load.stiffness * length**2
            what = f"the obstacle loads[{i}] of {load.stiffness:g} N/m ({k:.3g} Nm/rad at the joint)"
            out.append((what, k, load.damping * length**2))
    return out


def _peak_load(plan, t_window) -> float:
    """The largest load torque [Nm] the table's constant and sine rows can give at ``t_window``."""
    from antagonist.inputs.loads import OBSTACLE

    total = 0.0
    for row in plan.run.loads:
        if row[0] != OBSTACLE and row[1] <= t_window < row[2]:
            total += abs(row[3])
    return total


def _likely_cause(plan, t, t_last, name, finite, step) -> str:
    scenario = plan.scenario
    solver, pc = scenario.solver, plan.run.system.plant
    t_window = 0.5 * (t + t_last)
    if step is not None:
        limits = [(rk4_stable_step(k, c, pc.inertia), what, k) for what, k, c in _contacts(plan, t_window)]
        if limits:
            h_max, what, k = min(limits)
            if step > h_max:
                w_n = math.sqrt(k / pc.inertia)
                text = (
                    f"{what} needs RK4 steps below {h_max:.2g} s for this inertia J = {pc.inertia:.3g} kg m^2 "
                    f"(RK4 is stable up to h = 2.8/omega_n with omega_n = sqrt(k/J) = {w_n:.3g} rad/s); the run's "
                    f"steps are {step:.3g} s"
                )
                suggest = _round_down(h_max)
                if suggest < MIN_DT:
                    return text + f": lower the stiffness (solver.dt cannot go below {MIN_DT:g} s)"
                return text + f": set solver.dt <= {suggest:.2g}"
    if name in ("alpha", "omega") and pc.limits_on:
        hold = pc.limit_stiffness * solver.max_penetration
        load = _peak_load(plan, t_window)
        if load > hold:
            return (
                f"the load torque (up to {load:.3g} Nm) exceeds what the joint stops hold within "
                f"solver.max_penetration: {pc.limit_stiffness:g} Nm/rad x {solver.max_penetration:g} rad = "
                f"{hold:.3g} Nm, so the lever is pushed through the stop: lower the load, stiffen "
                "params.overrides.joint.limits.stiffness or raise solver.max_penetration"
            )
    if not finite:
        return "the integration blew up: try a smaller solver.dt or solver.engine = 'reference'"
    if name == "alpha":
        if not pc.limits_on:
            return "the joint stops are off and the lever swings freely; switch them on (params.joint.limits)"
        return "if so deep a penetration is intended, raise solver.max_penetration; otherwise try a smaller solver.dt"
    if name == "omega":
        return "if so fast a motion is intended, raise solver.max_speed; otherwise try a smaller solver.dt"
    return "try a smaller solver.dt or solver.engine = 'reference'"


def _range_note(plan, name) -> str:
    solver = plan.scenario.solver
    if name == "alpha":
        if plan.run.system.plant.limits_on:
            return f"the working range extended by solver.max_penetration = {solver.max_penetration:g} rad"
        return "the working range extended by a turn, the stops being off"
    if name == "omega":
        return f"solver.max_speed = {solver.max_speed:g} rad/s"
    return ""


def out_of_bounds_message(plan, t: float, x, t_last: float, x_last, step: float | None = None) -> str:
    """The message for a run stopped at t with state ``x`` outside its bounds.

    ``x_last`` is the last state, at ``t_last``, that was still in bounds; ``step`` the
    fixed engine's RK4 step over the failing interval (None for the reference engine).
    """
    layout = plan.layout
    j = out_of_bounds(layout, x)
    j = 0 if j < 0 else j
    decl = layout.states[j]
    unit = f" {decl.unit}" if decl.unit else ""
    finite = bool(np.isfinite(x[j]))
    if finite:
        note = _range_note(plan, decl.name)
        what = f"{decl.name} = {x[j]:.4g}{unit} left its plausible range [{decl.lower:.4g}, {decl.upper:.4g}]{unit}" + (
            f" ({note})" if note else ""
        )
    else:
        what = f"{decl.name} = {x[j]} is not finite"
    last = ", ".join(
        f"{s.name} = {v:.6g}" + (f" {s.unit}" if s.unit else "") for s, v in zip(layout.states, x_last, strict=True)
    )
    cause = _likely_cause(plan, t, t_last, decl.name, finite, step)
    return (
        f"the run diverged at t = {t:.4f} s: {what}; last plausible state at t = {t_last:.4f} s: {last}. "
        f"Likely cause: {cause}"
    )
