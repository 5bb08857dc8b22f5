"""One prepared run: everything the engines need, computed once per scenario.

:func:`prepare` turns a :class:`~antagonist.Scenario` into a :class:`RunPlan`: the
kernel record :class:`PreparedRun` (grid, switch times, samples, tables, constants, the
initial state vector; what the compiled engines receive, as one argument) and the
Python-side description of the same run (its state layout, drive kind, signal names).
Both engines, the batch runner and the recorded signals start from it.

Before anything is computed, :func:`prepare` refuses a run that would take more than
``solver.max_steps`` steps or record more than ``output.max_memory``
(:func:`~antagonist.engine.guards.check_run_size`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from antagonist.engine.drives import DriveKind, drive_kind
from antagonist.engine.fixed_step import STATE_OUT_OF_BOUNDS, step_grid
from antagonist.engine.guards import check_run_size, check_steps, check_tendon_step, out_of_bounds_message, state_bounds
from antagonist.engine.system import SystemConstants
from antagonist.inputs.loads import load_table, total_load_mass
from antagonist.model.activation_dynamics import activation_states
from antagonist.model.joint import joint_states, plausible_angle_range
from antagonist.model.states import StateLayout
from antagonist.model.tendon import tendon_states

__all__ = ["PreparedRun", "RunPlan", "prepare", "sample_times", "switch_times", "system_layout"]


class PreparedRun(NamedTuple):
    """A run as the compiled engines see it (one argument, numba-typed).

    ``lower`` and ``upper`` are the states' plausible bounds (their declared ones,
    :func:`~antagonist.engine.guards.state_bounds`), checked once per grid interval.
    """

    samples: np.ndarray
    grid: np.ndarray
    substeps: np.ndarray
    record: np.ndarray
    x0: np.ndarray
    system: SystemConstants
    drive: Any
    loads: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


@dataclass(frozen=True)
class RunPlan:
    """A prepared run and what it means.

    Attributes
    ----------
    run : PreparedRun
        What the engines integrate.
    scenario : Scenario
        What it was prepared from (with its activations resolved).
    layout : StateLayout
        The state vector's entries.
    kind : DriveKind
        The drive's kind (schedule, controller, ...).
    switches : ndarray
        Times in (0, duration) where an input jumps or kinks [s].
    """

    run: PreparedRun
    scenario: Any
    layout: StateLayout
    kind: DriveKind
    switches: np.ndarray

    @property
    def samples(self) -> np.ndarray:
        return self.run.samples

    @property
    def sample_rate(self) -> float:
        return self.kind.sample_rate(self.scenario.activation, self.scenario.output.sample_rate)

    @property
    def engine(self):
        """The compiled entry points for this run's drive (:func:`~antagonist.engine.uncached.engine_functions`)."""
        from antagonist.engine.uncached import engine_functions

        return engine_functions(self.kind.builtin)

    def new_memory(self) -> np.ndarray:
        """The drive's memory at t = 0 (zeros)."""
        return np.zeros(self.kind.memory_size(self.scenario.activation))

    def failure(self, code: int, fail: np.ndarray, control: np.ndarray) -> str:
        """The message for a nonzero code of an engine, ``fail`` = (t, x..., t_last, x_last...)
        (:func:`~antagonist.engine.fixed_step.fail_size`)."""
        m = self.run.x0.size
        t, x, t_last, x_last = fail[0], fail[1 : 1 + m], fail[1 + m], fail[2 + m : 2 + 2 * m]
        if code == STATE_OUT_OF_BOUNDS:
            step = None
            if self.scenario.solver.engine == "fixed":
                i = int(np.searchsorted(self.run.grid, t_last - 1e-12))
                i = min(max(i, 0), self.run.substeps.size - 1)
                step = (self.run.grid[i + 1] - self.run.grid[i]) / self.run.substeps[i]
            return out_of_bounds_message(self, t, x, t_last, x_last, step)
        if (code == 1 and not np.all(np.isfinite(x[:2]))) or self.kind.failure is None:
            what = "the state is not finite" if not np.all(np.isfinite(x)) else f"the drive stopped it (code {code})"
            return f"the run diverged at t = {t:.4f} s: {what}; state alpha = {x[0]:.6g} rad, omega = {x[1]:.6g} rad/s"
        row = control[int(np.searchsorted(self.run.samples, t - 1e-12))]
        return self.kind.failure(self.scenario.activation, code, t, x, row)


def system_layout(scenario) -> StateLayout:
    """The state vector of ``scenario``: each part's declared states, in order."""
    solver = scenario.solver
    angles = plausible_angle_range(scenario.plant.joint, solver.max_penetration)
    parts = [("joint", joint_states(scenario.initial.alpha, scenario.initial.omega, angles, solver.max_speed))]
    if scenario.plant.activation_dynamics.enabled:
        initial = scenario.initial
        parts.append(
            ("activation_dynamics", activation_states(getattr(initial, "a1", None), getattr(initial, "a2", None)))
        )
    if scenario.plant.tendon.enabled:
        parts.append(("tendon", tendon_states()))
    return StateLayout.of(parts)


def switch_times(scenario) -> np.ndarray:
    """Sorted times in (0, duration) at which an input of the scenario jumps or kinks [s]."""
    times = [t for load in scenario.loads for t in load.switch_times()]
    times += drive_kind(scenario.activation).switch_times(scenario.activation)
    return np.array(sorted({t for t in times if 0.0 < t < scenario.duration}), dtype=float)


def sample_times(rate: float, duration: float) -> np.ndarray:
    """0, 1/rate, 2/rate, ... up to ``duration``, and ``duration`` itself [s]."""
    n = int(np.floor(duration * rate + 1e-9))
    t = np.arange(n + 1) / rate
    if t[-1] < duration - 1e-12:
        t = np.append(t, duration)
    return t


def _make_grid(rate: float, duration: float, switches: tuple, dt: float):
    samples = sample_times(rate, duration)
    return (samples, *step_grid(samples, np.array(switches, dtype=float), dt))


#: Grids up to this many points are cached (larger ones would hold their memory after the run).
_CACHED_GRID_POINTS = 200_000
_cached_grid = functools.lru_cache(maxsize=64)(_make_grid)


def _grid(rate: float, duration: float, switches: tuple, dt: float, points: float):
    """Sample times and the aligned step grid; small ones cached, since batch variants usually share them."""
    if points <= _CACHED_GRID_POINTS:
        return _cached_grid(rate, duration, switches, dt)
    return _make_grid(rate, duration, switches, dt)


def prepare(scenario) -> RunPlan:
    """Prepare ``scenario`` for the engines (resolving its activations first if needed).

    Raises
    ------
    ValidationError
        If the run would take more than ``solver.max_steps`` steps or record more than
        ``output.max_memory`` (:func:`~antagonist.engine.guards.check_run_size`), or its
        activations cannot be resolved.
    """
    from antagonist.scenario.resolve import resolve_scenario

    size = check_run_size(scenario)  # before anything is computed
    scenario = resolve_scenario(scenario)
    kind = drive_kind(scenario.activation)
    layout = system_layout(scenario)
    plant = scenario.plant
    dynamics = plant.activation_dynamics
    system = SystemConstants(
        plant=plant.constants(total_load_mass(scenario.loads)),  # plus the plant's own tip mass
        activation=dynamics.constants(),
        activation_at=layout.slices["activation_dynamics"].start if dynamics.enabled else -1,
        tendon=plant.tendon.constants(),
        tendon_at=layout.slices["tendon"].start if plant.tendon.enabled else -1,
    )
    switches = switch_times(scenario)
    rate = kind.sample_rate(scenario.activation, scenario.output.sample_rate)
    samples, grid, substeps, record = _grid(
        rate, scenario.duration, tuple(switches), scenario.solver.dt, size.grid_points
    )
    if scenario.solver.engine == "fixed":
        check_steps(scenario, float(substeps.sum(dtype=float)), grid.size, exact=True)
        if plant.tendon.enabled:
            check_tendon_step(scenario, float(np.max(np.diff(grid) / substeps)) if substeps.size else 0.0)
    lower, upper = state_bounds(layout)
    # Every array is the run's own: arrays shared by the threads of a batch would have their
    # reference counts updated by all of them at once, which serialises the threads.
    run = PreparedRun(
        samples=samples.copy(),
        grid=grid.copy(),
        substeps=substeps.copy(),
        record=record.copy(),
        x0=np.array([s.initial for s in layout.states], dtype=float),
        system=system,
        drive=kind.record(scenario.activation),
        loads=load_table(scenario.loads, plant.joint.length),
        lower=lower,
        upper=upper,
    )
    return RunPlan(run=run, scenario=scenario, layout=layout, kind=kind, switches=switches)
