"""External loads on the lever, as composable pieces.

Each load is a frozen, validated dataclass. Sign convention (eq. 7): a load torque τ_L is
positive when it pushes the lever down (towards extension); a tip force F_L [N] gives
τ_L = F_L l. Every load is active on a time window ``start <= t < stop`` (``stop = None``
means until the end), and its window edges are *switch times* the integrators stop at,
so a short pulse is never stepped over.

For the compiled engines the loads are encoded once into a table of rows
(:func:`load_table`); :func:`load_torque_kernel` evaluates a row and
:func:`external_torque_kernel` sums the table. Both engines call these kernels.

Every row is evaluated at every step, active or not, so the cost of a step grows with the
number of rows (one per pulse of a :class:`TorquePulses`, one per other load): a scenario
may have at most :data:`MAX_LOAD_ROWS` of them (1000 rows make a Fig. 8 run about 20
times slower). A window (``stop - start``, a pulse's ``duration``) must be at least
:data:`MIN_WINDOW` long: the engines merge times closer than 1e-12 s.

=================  ==========================================================
TOML ``type``      load
=================  ==========================================================
``tip_force``      :class:`TipForce`: constant force F_L at the tip [N]
``torque_step``    :class:`TorqueStep`: constant torque from ``start`` [Nm]
``sine_torque``    :class:`SineTorque`: A sin(w (t − start) + phase) [Nm]
``torque_pulses``  :class:`TorquePulses`: rectangular pulses [Nm]
``obstacle``       :class:`Obstacle`: a stiff one-sided spring at the tip
``load_mass``      :class:`LoadMass`: a point mass at the tip [kg]
=================  ==========================================================
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from antagonist._jit import array_kernel
from antagonist.errors import ValidationError
from antagonist.validation import Bounds, Validated, param

__all__ = [
    "LOAD_TYPES",
    "Load",
    "LoadMass",
    "Obstacle",
    "SineTorque",
    "TipForce",
    "TorquePulses",
    "TorqueStep",
    "constant_tip_force",
    "external_torque_kernel",
    "load_onsets",
    "load_row_count",
    "load_table",
    "load_torque_kernel",
    "total_load_mass",
]

# Row layout of the load table: kind, start, stop, then up to four parameters.
ROW_WIDTH = 7
CONSTANT, SINE, OBSTACLE = 0.0, 1.0, 2.0

_TIME = Bounds(ge=0.0)
_ANY = Bounds()

#: Most rows the load table of a scenario may have (each pulse is one row).
MAX_LOAD_ROWS = 1000
#: Shortest window a load may act on (stop - start, a pulse's duration) [s].
MIN_WINDOW = 1e-9


def _window_check(load):
    if load.stop is not None and load.stop <= load.start:
        raise ValidationError(f"{type(load).__name__}.stop", f"must be > start = {load.start:g} [s], got {load.stop:g}")
    if load.stop is not None and load.stop - load.start < MIN_WINDOW:
        raise ValidationError(
            f"{type(load).__name__}.stop",
            f"must be >= start + {MIN_WINDOW:g} [s] (the engines tell times apart to 1e-12 s), got {load.stop:.17g}",
        )


class Load(Validated):
    """Base of the load pieces: a TOML ``type`` name, kernel rows and switch times."""

    type_name: ClassVar[str] = ""

    def rows(self, length: float) -> list[list[float]]:
        """Rows of the kernel table; ``length`` is the lever length l [m]."""
        return []

    def switch_times(self) -> list[float]:
        """Times [s] at which this load switches on, off or jumps."""
        return []

    def _window(self) -> tuple[float, float]:
        return self.start, (math.inf if self.stop is None else self.stop)

    def _window_times(self) -> list[float]:
        return [self.start] + ([] if self.stop is None else [self.stop])


@dataclass(frozen=True)
class TipForce(Load):
    """A constant force F_L at the lever tip (Table 3), τ_L = F_L l; positive pushes down."""

    type_name: ClassVar[str] = "tip_force"
    force: float = param(unit="N", doc="tip force F_L, positive pushes the lever down", bounds=_ANY)
    start: float = param(0.0, unit="s", doc="switch-on time", bounds=_TIME)
    stop: float | None = param(None, unit="s", doc="switch-off time (none: never)", bounds=_TIME)

    def _check(self):
        _window_check(self)

    def rows(self, length):
        return [[CONSTANT, *self._window(), self.force * length, 0.0, 0.0, 0.0]]

    def switch_times(self):
        return self._window_times()


@dataclass(frozen=True)
class TorqueStep(Load):
    """A constant load torque from ``start`` (to ``stop``): a step."""

    type_name: ClassVar[str] = "torque_step"
    amplitude: float = param(unit="Nm", doc="torque τ_L, positive pushes the lever down", bounds=_ANY)
    start: float = param(0.0, unit="s", doc="step time", bounds=_TIME)
    stop: float | None = param(None, unit="s", doc="switch-off time (none: never)", bounds=_TIME)

    def _check(self):
        _window_check(self)

    def rows(self, length):
        return [[CONSTANT, *self._window(), self.amplitude, 0.0, 0.0, 0.0]]

    def switch_times(self):
        return self._window_times()


@dataclass(frozen=True)
class SineTorque(Load):
    """τ_L = amplitude · sin(frequency · (t − start) + phase) on [start, stop) (Figs. 7, 8)."""

    type_name: ClassVar[str] = "sine_torque"
    amplitude: float = param(unit="Nm", doc="amplitude", bounds=_ANY)
    frequency: float = param(unit="rad/s", doc="angular frequency", bounds=Bounds(gt=0.0))
    start: float = param(0.0, unit="s", doc="switch-on time; the phase counts from here", bounds=_TIME)
    stop: float | None = param(None, unit="s", doc="switch-off time (none: never)", bounds=_TIME)
    phase: float = param(0.0, unit="rad", doc="phase at start", bounds=_ANY)

    def _check(self):
        _window_check(self)

    def rows(self, length):
        return [[SINE, *self._window(), self.amplitude, self.frequency, self.phase, 0.0]]

    def switch_times(self):
        return self._window_times()


@dataclass(frozen=True)
class TorquePulses(Load):
    """Rectangular torque pulses of one amplitude and duration (Fig. 3 impulse, Fig. 8 pulses)."""

    type_name: ClassVar[str] = "torque_pulses"
    amplitude: float = param(unit="Nm", doc="torque during each pulse, positive pushes down", bounds=_ANY)
    duration: float = param(unit="s", doc="length of each pulse", bounds=Bounds(gt=0.0))
    starts: tuple[float, ...] = param(unit="s", doc="start time of each pulse", bounds=_TIME)

    def _check(self):
        if not self.starts:
            raise ValidationError("TorquePulses.starts", "must list at least one start time")
        if len(self.starts) > MAX_LOAD_ROWS:
            raise ValidationError(
                "TorquePulses.starts",
                f"must list at most {MAX_LOAD_ROWS} start times (each pulse is a row of the load table, "
                f"evaluated at every step), got {len(self.starts)}",
            )
        if self.duration < MIN_WINDOW:
            raise ValidationError(
                "TorquePulses.duration",
                f"must be >= {MIN_WINDOW:g} [s] (the engines tell times apart to 1e-12 s), got {self.duration:g}",
            )
        s = sorted(self.starts)
        for a, b in itertools.pairwise(s):
            if b < a + self.duration:
                raise ValidationError(
                    "TorquePulses.starts", f"pulses at {a:g} s and {b:g} s overlap (duration {self.duration:g} s)"
                )

    def rows(self, length):
        return [[CONSTANT, t, t + self.duration, self.amplitude, 0.0, 0.0, 0.0] for t in self.starts]

    def switch_times(self):
        return [x for t in self.starts for x in (t, t + self.duration)]


@dataclass(frozen=True)
class Obstacle(Load):
    """A stiff one-sided spring at the lever tip (Fig. 8's "collision").

    While active and while the lever is past ``angle`` on the obstacle's ``side``, it
    pushes back with the force K_x p_tip + c dp_tip/dt (never pulling), where p_tip =
    l · (penetration angle) is the tip's penetration along its arc. At the joint this is a
    torsional spring K_x l² [Nm/rad] with damper c l².
    """

    type_name: ClassVar[str] = "obstacle"
    angle: float = param(unit="rad", doc="lever angle where the tip touches the obstacle", bounds=_ANY)
    stiffness: float = param(unit="N/m", doc="spring constant K_x at the tip", bounds=Bounds(gt=0.0))
    side: str = param(
        "above", doc="'above': blocks flexion past angle; 'below': blocks extension", choices=("above", "below")
    )
    damping: float = param(0.0, unit="N s/m", doc="damping at the tip", bounds=Bounds(ge=0.0))
    start: float = param(0.0, unit="s", doc="time the obstacle appears", bounds=_TIME)
    stop: float | None = param(None, unit="s", doc="time it is removed (none: never)", bounds=_TIME)

    def _check(self):
        _window_check(self)

    def rows(self, length):
        sign = 1.0 if self.side == "above" else -1.0
        return [[OBSTACLE, *self._window(), self.angle, self.stiffness * length**2, self.damping * length**2, sign]]

    def switch_times(self):
        return self._window_times()


@dataclass(frozen=True)
class LoadMass(Load):
    """A point mass at the lever tip (Table 3): adds M_L l² to the inertia, its weight to τ_G."""

    type_name: ClassVar[str] = "load_mass"
    mass: float = param(unit="kg", doc="tip mass M_L", bounds=Bounds(ge=0.0))


#: TOML ``type`` name -> load class.
LOAD_TYPES: dict[str, type[Load]] = {
    cls.type_name: cls for cls in (TipForce, TorqueStep, SineTorque, TorquePulses, Obstacle, LoadMass)
}


def load_table(loads, length: float) -> np.ndarray:
    """The kernel table of ``loads`` (shape (n, ROW_WIDTH)); ``length`` is l [m]."""
    rows = [row for load in loads for row in load.rows(length)]
    return np.array(rows, dtype=float).reshape(len(rows), ROW_WIDTH)


def load_row_count(loads) -> int:
    """How many rows ``loads`` make in the load table (one per pulse, one per other load but a mass)."""
    return sum(len(load.rows(1.0)) for load in loads)


def constant_tip_force(loads, length: float) -> float:
    """The tip force [N] equivalent to the loads acting unchanged for the whole run.

    Tip forces and torque steps that start at 0 and never stop (a torque step τ counts as
    τ / l); these, with the tip mass, are the load an equilibrium (11) balances.
    """
    force = 0.0
    for ld in loads:
        if isinstance(ld, TipForce | TorqueStep) and ld.start == 0 and ld.stop is None:
            force += ld.force if isinstance(ld, TipForce) else ld.amplitude / length
    return force


def load_onsets(loads) -> list[float]:
    """Times [s] after 0 at which a load starts acting (each pulse counts), sorted."""
    times = {t for ld in loads for t in getattr(ld, "starts", (getattr(ld, "start", 0.0),))}
    return sorted(t for t in times if t > 0)


def total_load_mass(loads) -> float:
    """Sum of the :class:`LoadMass` pieces [kg]."""
    return float(sum(load.mass for load in loads if isinstance(load, LoadMass)))


@array_kernel
def obstacle_contact_kernel(table, k, t_window, alpha, omega):
    """Whether obstacle row k pushes at (α, ω): active, lever past it, force K p + c dp/dt > 0.

    Rows are addressed by index rather than passed as slices: a slice is an array object
    whose reference counting would cost more than the physics here.
    """
    # Nested ifs, not `and`/`or`: numba compiles short-circuit logic on floats ~10x slower.
    if table[k, 0] != OBSTACLE:
        return False
    if not (table[k, 1] <= t_window < table[k, 2]):
        return False
    side = table[k, 6]
    penetration = side * (alpha - table[k, 3])
    if penetration <= 0.0:
        return False
    return table[k, 4] * penetration + table[k, 5] * side * omega > 0.0


@array_kernel
def load_torque_in_contact_kernel(table, k, t, t_window, alpha, omega, contact):
    """τ_L [Nm] of row k of the load table at time ``t`` and state (α, ω), an obstacle's contact given.

    ``t_window`` decides whether the row is active (``start <= t_window < stop``). The
    integrators pass a time strictly inside the current segment between switch times,
    so a load that switches at a segment's end is seen consistently over the segment.
    In contact an obstacle's spring-damper law is continued smoothly (no clamp).
    """
    if not (table[k, 1] <= t_window < table[k, 2]):
        return 0.0
    kind = table[k, 0]
    if kind == CONSTANT:
        return table[k, 3]
    if kind == SINE:
        return table[k, 3] * math.sin(table[k, 4] * (t - table[k, 1]) + table[k, 5])
    if not contact:
        return 0.0
    side = table[k, 6]
    return side * (table[k, 4] * side * (alpha - table[k, 3]) + table[k, 5] * side * omega)


@array_kernel
def load_torque_kernel(table, k, t, t_window, alpha, omega):
    """τ_L [Nm] of row k of the load table at time ``t`` and state (α, ω) (see the in-contact form)."""
    contact = obstacle_contact_kernel(table, k, t_window, alpha, omega)
    return load_torque_in_contact_kernel(table, k, t, t_window, alpha, omega, contact)


#: Bit of the contact word used by row k of the load table (bits 0-1 are the joint stops).
CONTACT_BIT_OFFSET = 2
MAX_CONTACT_ROWS = 59  # bits 2..60; bits 61 and 62 are the fixed-step engine's motion bits


@array_kernel
def external_torque_kernel(t, t_window, alpha, omega, table, contacts):
    """Total external load torque τ_L [Nm]: the sum of the rows' torques.

    ``contacts < 0``: obstacle contacts follow from the state; otherwise bit 2 + k of
    ``contacts`` holds row k's contact fixed (rows past :data:`MAX_CONTACT_ROWS` always
    follow the state).
    """
    total = 0.0
    for k in range(table.shape[0]):
        if (contacts < 0) | (k >= MAX_CONTACT_ROWS):
            total += load_torque_kernel(table, k, t, t_window, alpha, omega)
        else:
            contact = (contacts >> (k + CONTACT_BIT_OFFSET)) & 1 == 1
            total += load_torque_in_contact_kernel(table, k, t, t_window, alpha, omega, contact)
    return total
