"""The guards of a run: limits decided before it starts.

Before anything is allocated or integrated, :func:`check_run_size` estimates from the
scenario's fields alone how many steps the run takes and how much memory its recorded
arrays need, and refuses it (:class:`~antagonist.errors.ValidationError`, naming the field
to change) beyond ``solver.max_steps`` or ``output.max_memory``. ``solver.dt`` is bounded
below (1e-7 s) as well, so that a grid interval's step count always fits its integer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from antagonist.engine.drives import drive_kind
from antagonist.engine.system import OUTPUT_SIGNALS
from antagonist.errors import ValidationError
from antagonist.scenario.model import OutputOptions, SolverOptions

__all__ = ["RunSize", "check_run_size", "check_steps", "run_size"]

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
    """

    steps: float
    drive_samples: float
    output_samples: float
    grid_points: float
    engine_columns: int
    columns: int
    bytes: float

    @property
    def engine_bytes(self) -> float:
        """Memory of the engine's arrays while the run integrates: its samples and its step grid."""
        return self.array_bytes + self.grid_bytes

    @property
    def array_bytes(self) -> float:
        """Memory of the engine's recorded arrays (states, command, drive signals per sample)."""
        return 8.0 * self.drive_samples * self.engine_columns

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
    else:  # an equilibrium still to be solved becomes a constant schedule
        rate, drive_signals, switches = output_rate, 0, []
    switches += [t for load in scenario.loads for t in load.switch_times()]
    n_switches = sum(1 for t in switches if 0.0 < t < duration)
    drive_samples = _sample_count(rate, duration)
    output_samples = min(drive_samples, _sample_count(output_rate, duration))
    grid_points = drive_samples + n_switches
    dynamics = scenario.plant.activation_dynamics.enabled
    n_states = 2 + (2 if dynamics else 0)
    engine_columns = n_states + 2 + drive_signals
    acting = sum(1 for load in scenario.loads if load.rows(1.0))
    # time, alpha, omega, the outputs, u1 and u2 with activation dynamics, each load, the drive's
    columns = 3 + len(OUTPUT_SIGNALS) + (2 if dynamics else 0) + acting + drive_signals
    if solver.engine == "fixed":
        steps = max(grid_points - 1.0, duration / solver.dt)
    else:
        steps = duration / solver.max_step if solver.max_step is not None else 0.0
    size = RunSize(steps, drive_samples, output_samples, grid_points, engine_columns, columns, 0.0)
    total = size.engine_bytes + 8.0 * output_samples * columns * _RESULT_COPIES
    return RunSize(steps, drive_samples, output_samples, grid_points, engine_columns, columns, total)


def _rate_key(scenario) -> str:
    """The field that sets how many samples a run records, for messages."""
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
        raise ValidationError(
            _rate_key(scenario),
            f"the run would record about {size.bytes / MB:.3g} MB ({size.output_samples:.3g} samples of "
            f"{size.columns} signals, {size.drive_samples:.3g} engine samples of {size.engine_columns} values, "
            f"{size.grid_points:.3g} grid points, 8 bytes each, with working copies); limit "
            f"{scenario.output.max_memory:g} MB (output.max_memory): shorten the run, lower the sample rate "
            "or raise output.max_memory",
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
    return size
