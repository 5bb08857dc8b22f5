"""A scenario: everything one simulation needs, as one validated, frozen object.

A :class:`Scenario` holds the plant, the initial state, the duration, the activation
source, the loads, and output and solver options. It is built in Python or read from a
TOML file (:mod:`antagonist.scenario.toml`, format in ``docs/scenarios.md``); either way the
same validation applies, and errors from a file name the key path that is wrong::

    loads[1].duration: must be > 0 [s], got -0.02

Building a scenario checks values only; it computes nothing. An activation that still has
to be solved for (:class:`EquilibriumActivation`) is replaced by concrete activations in a
separate step, :func:`antagonist.scenario.resolve.resolve_scenario`, which the engine runs
before simulating.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.inputs.drive import DriveSpec
from antagonist.inputs.loads import MAX_LOAD_ROWS, Load, load_row_count, total_load_mass
from antagonist.model.joint import plausible_angle_range
from antagonist.model.parameters import PlantParams
from antagonist.validation import UNIT_INTERVAL, Bounds, Validated, param

__all__ = ["EquilibriumActivation", "InitialState", "OutputOptions", "Scenario", "SolverOptions"]

_ANY = Bounds()
#: The smallest RK4 step [s]: below it a grid interval's steps could not be told apart
#: from the rounding of its times, and no run would stay within ``max_steps``.
MIN_DT = 1e-7
#: The tightest tolerances of the reference engine: scipy raises a smaller rtol to
#: 100 x machine epsilon (about 2.2e-14) with a warning; an atol below 1e-20 is far below
#: the rounding of any state and makes the step-size control overflow.
MIN_RTOL = 1e-13
MIN_ATOL = 1e-20
#: The shortest run [s]: the engines tell times apart to 1e-12 s.
MIN_DURATION = 1e-6
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


def check_stiffness_stays_positive(reference, duration: float, key: str) -> None:
    """K*_CNS divides the offset (12): it must stay positive over the run. A piece's lowest
    value is at least value − |amplitude| + min(0, slope · its length)."""
    pieces = reference.pieces
    for i, p in enumerate(pieces):
        end = pieces[i + 1].start if i + 1 < len(pieces) else duration
        low = p.value - abs(p.amplitude) + min(0.0, p.slope * max(0.0, end - p.start))
        if low <= 0:
            raise ValidationError(
                key, f"must stay > 0 [Nm/rad] over the run; piece {i} (from t = {p.start:g} s) can reach {low:g}"
            )


@dataclass(frozen=True)
class InitialState(Validated):
    """State at t = 0.

    A :class:`Scenario` checks ``alpha`` against the plausible range of its plant (the
    working range extended by ``solver.max_penetration``) and ``omega`` against
    ``solver.max_speed``: the engines would stop a run started outside them at once.
    """

    alpha: float = param(0.0, unit="rad", doc="joint angle", bounds=_ANY)
    omega: float = param(0.0, unit="rad/s", doc="angular velocity", bounds=_ANY)
    a1: float | None = param(
        None,
        doc="initial activation of the extensor when activation dynamics are on; None: the first excitation u(0)",
        bounds=UNIT_INTERVAL,
    )
    a2: float | None = param(
        None,
        doc="initial activation of the flexor when activation dynamics are on; None: the first excitation u(0)",
        bounds=UNIT_INTERVAL,
    )


@dataclass(frozen=True)
class OutputOptions(Validated):
    """What a run records."""

    sample_rate: float = param(1000.0, unit="Hz", doc="rate of the recorded samples", bounds=Bounds(gt=0.0, le=1e6))
    max_memory: float = param(
        4000.0,
        unit="MB",
        doc="largest estimated memory of the arrays a run (or a batch) records, in megabytes (1e6 bytes); "
        "a run estimated above it is refused before it starts",
        bounds=Bounds(gt=0.0),
    )


@dataclass(frozen=True)
class SolverOptions(Validated):
    """How the plant is integrated.

    ``engine = "fixed"`` (the default) is the compiled RK4 engine (:mod:`antagonist.engine.fixed_step`)
    with steps of at most ``dt``, aligned to every switch time and sample, contacts located;
    ``engine = "reference"`` uses scipy's ``solve_ivp`` (``method``, tight ``rtol`` and
    ``atol``), restarted at every switch time (and at every controller sample). The two
    agree to better than 2e-5 rad on the shipped scenarios (tests/test_fixed_step.py).

    Guards: a run is refused before it starts if it would take more than ``max_steps``
    steps; it is stopped (a :class:`~antagonist.errors.SimulationError` naming the time,
    the last plausible state and the likely cause) when α leaves the working range by more
    than ``max_penetration`` or |ω| exceeds ``max_speed`` (:mod:`antagonist.engine.guards`).
    The reference engine with an explicit method (DOP853, RK45) is also refused when its
    estimated stability-limited steps exceed ``max_steps``, and stopped after
    ``max_evaluations`` right-hand-side evaluations.
    """

    engine: str = param(
        "fixed", doc="'fixed' (compiled RK4, the default) or 'reference' (solve_ivp)", choices=("fixed", "reference")
    )
    method: str = param(
        "DOP853", doc="solve_ivp method of the reference engine", choices=("DOP853", "RK45", "Radau", "LSODA", "BDF")
    )
    rtol: float = param(
        1e-10,
        doc="relative tolerance of the reference engine (scipy's floor is 100 x machine epsilon, about 2.2e-14)",
        bounds=Bounds(ge=MIN_RTOL, lt=1.0),
    )
    atol: float = param(
        1e-10,
        doc="absolute tolerance of the reference engine (below 1e-20 it is far below the rounding of any state)",
        bounds=Bounds(ge=MIN_ATOL),
    )
    max_step: float | None = param(
        None, unit="s", doc="largest step of the reference engine (none: no limit)", bounds=Bounds(ge=MIN_DT)
    )
    dt: float = param(1e-3, unit="s", doc="largest RK4 step of the fixed engine", bounds=Bounds(ge=MIN_DT, le=1.0))
    max_steps: float = param(
        1e8,
        doc="most steps a run may take, checked before it starts: RK4 steps of the fixed engine, "
        "duration / max_step for the reference engine (1e8 RK4 steps take about a minute)",
        bounds=Bounds(ge=1.0, le=1e12),
    )
    max_evaluations: float = param(
        5e6,
        doc="most right-hand-side evaluations the reference engine may spend on a run before it is stopped, "
        "and the most its up-front estimate for DOP853/RK45 may reach (the bundled scenarios take at most "
        "about 7.3e5; the reference engine manages some 2e4 to 3e4 per second)",
        bounds=Bounds(ge=1e3, le=1e12),
    )
    max_penetration: float = param(
        0.5,
        unit="rad",
        doc="how far past a joint stop the lever may go before the run is stopped as implausible "
        "(with the stops off: a full turn past the working range)",
        bounds=Bounds(gt=0.0, le=3.14159),
    )
    max_speed: float = param(
        1000.0, unit="rad/s", doc="largest |omega| before the run is stopped as implausible", bounds=Bounds(gt=0.0)
    )


@dataclass(frozen=True)
class EquilibriumActivation(Validated):
    """Constant activations, one given, the other solved from eq. (11) at ``alpha_star``.

    Only a description: nothing is solved when it is built. The static balance is solved
    under the scenario's constant tip force and tip mass by
    :func:`~antagonist.scenario.resolve.resolve_scenario`, which replaces it by
    ``ActivationSchedule.constant(a1, a2)`` (or refuses an infeasible one).

    >>> act = EquilibriumActivation(given="a1", value=1.0, alpha_star=-0.4)
    >>> act.solve
    'a2'
    """

    given: str = param(doc="the activation given: 'a1' (extensor) or 'a2' (flexor)", choices=("a1", "a2"))
    value: float = param(doc="the given activation", bounds=UNIT_INTERVAL)
    alpha_star: float = param(unit="rad", doc="the angle the equilibrium holds", bounds=_ANY)

    @property
    def solve(self) -> str:
        """The activation solved for: the one not given."""
        return "a2" if self.given == "a1" else "a1"


@dataclass(frozen=True)
class Scenario(Validated):
    """One simulation run, fully specified.

    Attributes
    ----------
    plant : PlantParams
        Joint and muscles.
    duration : float
        Length of the run [s].
    activation : ActivationSchedule, ControllerSpec or EquilibriumActivation
        Where the activations come from. An :class:`EquilibriumActivation` is still to be
        solved (:func:`~antagonist.scenario.resolve.resolve_scenario`).
    initial : InitialState
        State at t = 0.
    loads : tuple of Load
        External loads (:mod:`antagonist.inputs.loads`), including any tip mass.
    alpha_star : float or None
        The angle the run should hold [rad], used by summaries (settling); None: none.
        With an :class:`EquilibriumActivation` it defaults to, and must equal, its ``alpha_star``.
    name, description : str
        For file names, captions and summaries.
    params_label : str
        Which parameter set the plant is (a preset name, plus "+ overrides").
    output, solver : OutputOptions, SolverOptions
    """

    plant: PlantParams = param(doc="joint and muscles")
    duration: float = param(unit="s", doc="length of the run", bounds=Bounds(gt=0.0, le=1e5))
    activation: DriveSpec | EquilibriumActivation = param(
        doc="what drives the muscles: an open-loop schedule, a controller (or a registered drive of your own), "
        "or an equilibrium still to be solved"
    )
    initial: InitialState = param(InitialState(), doc="state at t = 0")
    loads: tuple[Load, ...] = param((), doc="external loads")
    alpha_star: float | None = param(None, unit="rad", doc="angle the run should hold", bounds=_ANY)
    name: str = param("scenario", doc="short name, used for output files")
    description: str = param("", doc="one line shown in summaries and captions")
    params_label: str = param("custom", doc="parameter set, for captions")
    output: OutputOptions = param(OutputOptions(), doc="what the run records")
    solver: SolverOptions = param(SolverOptions(), doc="how the plant is integrated")

    def _check(self):
        if not _NAME.fullmatch(self.name):
            raise ValidationError(
                "Scenario.name",
                f"must be a file-name-like word (letters, digits, '.', '_', '-'; no path), got {self.name!r}",
            )
        if self.duration < MIN_DURATION:
            raise ValidationError(
                "Scenario.duration",
                f"must be >= {MIN_DURATION:g} [s] (the engines tell times apart to 1e-12 s), got {self.duration:g}",
            )
        if self.output.sample_rate * self.duration < 1.0:
            raise ValidationError(
                "Scenario.output.sample_rate",
                f"must be >= 1/duration = {1.0 / self.duration:.6g} [Hz] (at least one sample interval in the "
                f"run), got {self.output.sample_rate:g}",
            )
        self._check_initial_state()
        self._check_initial_activations()
        rows = load_row_count(self.loads)
        if rows > MAX_LOAD_ROWS:
            raise ValidationError(
                "Scenario.loads",
                f"make {rows} rows of the load table (one per pulse, one per other load); at most "
                f"{MAX_LOAD_ROWS}: the engines evaluate every row at every step",
            )
        if isinstance(self.activation, EquilibriumActivation):
            target = self.activation.alpha_star
            if self.alpha_star is None:
                object.__setattr__(self, "alpha_star", target)
            elif self.alpha_star != target:
                raise ValidationError(
                    "Scenario.alpha_star",
                    f"must equal the equilibrium's alpha_star = {target:g} [rad], got {self.alpha_star:g}",
                )
        if isinstance(self.activation, ControllerSpec):
            self._check_controller()

    def _check_initial_state(self):
        joint, solver = self.plant.joint, self.solver
        lo, hi = plausible_angle_range(joint, solver.max_penetration)
        if not lo <= self.initial.alpha <= hi:
            why = f"the working range [{joint.alpha_min:g}, {joint.alpha_max:g}] extended by " + (
                f"solver.max_penetration = {solver.max_penetration:g} rad" if joint.limits.enabled else "a turn"
            )
            raise ValidationError(
                "Scenario.initial.alpha", f"must be in [{lo:.6g}, {hi:.6g}] [rad] ({why}), got {self.initial.alpha:g}"
            )
        speed = solver.max_speed
        if abs(self.initial.omega) > speed:
            raise ValidationError(
                "Scenario.initial.omega",
                f"must be in [{-speed:g}, {speed:g}] [rad/s] (solver.max_speed), got {self.initial.omega:g}",
            )

    def _check_initial_activations(self):
        if self.plant.activation_dynamics.enabled:
            return
        for key in ("a1", "a2"):
            if getattr(self.initial, key) is not None:
                raise ValidationError(
                    f"Scenario.initial.{key}",
                    "applies only with activation dynamics (params.activation_dynamics.model = "
                    "'first_order' or 'degroote2016'); this plant has none (a = u), so leave it out",
                )

    def _check_controller(self):
        spec = self.activation
        rate = spec.options.sample_rate
        samples = self.duration * rate
        if abs(samples - round(samples)) > 1e-6:
            raise ValidationError(
                "Scenario.duration",
                f"must be a whole number of controller samples (1/{rate:g} s), got {self.duration:g} s",
            )
        ratio = rate / self.output.sample_rate
        if ratio > 1 and abs(ratio - round(ratio)) > 1e-9:
            raise ValidationError(
                "Scenario.output.sample_rate",
                f"must divide the controller's rate {rate:g} Hz "
                f"(closed-loop runs record every n-th sample), got {self.output.sample_rate:g}",
            )
        check_stiffness_stays_positive(spec.stiffness, self.duration, "controller.stiffness")

    @property
    def resolved(self) -> bool:
        """Whether the activations are concrete (nothing left for ``resolve_scenario`` to solve)."""
        return not isinstance(self.activation, EquilibriumActivation)

    @property
    def load_mass(self) -> float:
        """Total tip mass [kg]: the plant's ``tip_mass`` plus any :class:`~antagonist.inputs.loads.LoadMass` loads."""
        return self.plant.tip_mass + total_load_mass(self.loads)

    def replace(self, **changes) -> Scenario:
        return dataclasses.replace(self, **changes)
