"""The controller's parameters and references (Table 4; MODEL.md 4, 5.3-5.5): validated records.

:class:`ControllerSpec` is what a closed-loop :class:`~antagonist.Scenario` holds; its
:meth:`~ControllerSpec.record` is what the engines receive (:class:`ControllerDrive`).
The kernels that run it are in :mod:`antagonist.control.kernels`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from antagonist.control.delays import DELAY_OPTIONS, HISTORY_ROW, K_COMP_ACTIVATIONS, MAX_DELAY, check_whole_samples
from antagonist.control.kernels import STATE_SIZE, reference_kernel
from antagonist.errors import ValidationError
from antagonist.inputs.drive import DriveSpec
from antagonist.model.paper import TABLE_4
from antagonist.validation import Bounds, Validated, param

__all__ = [
    "GAIN_PRESETS",
    "ControllerConstants",
    "ControllerDrive",
    "ControllerGains",
    "ControllerOptions",
    "ControllerSpec",
    "Reference",
    "ReferencePiece",
    "gain_preset",
]

#: The longest adaptation window [s]: its ring buffer holds window x sample_rate values.
MAX_WINDOW = 1000.0
_NON_NEGATIVE = Bounds(ge=0.0)
_ANY = Bounds()
_DELAY = Bounds(ge=0.0, le=MAX_DELAY)


@dataclass(frozen=True)
class ControllerGains(Validated):
    """Controller gains, Table 4 (:data:`GAIN_PRESETS` holds the named sets)."""

    c_p: float = param(
        TABLE_4["c_p"],
        doc="spindle proportional gain c_p (both muscles)",
        source="Table 4",
        bounds=_NON_NEGATIVE,
        unit="1/rad",
    )
    c_d: float = param(
        TABLE_4["c_d"],
        doc="spindle derivative gain c_d (both muscles)",
        source="Table 4",
        bounds=_NON_NEGATIVE,
        unit="s/rad",
    )
    c_p_alpha: float = param(
        TABLE_4["c_p_alpha"], doc="alpha-MN amplification c_p,alpha", source="Table 4", bounds=_NON_NEGATIVE
    )
    c_ff_alpha: float = param(
        TABLE_4["c_ff_alpha"],
        doc="feed-forward scaling c_ff,alpha",
        source="Table 4",
        bounds=_NON_NEGATIVE,
        unit="1/rad",
    )
    c_p_k: float = param(
        TABLE_4["c_p_K"],
        doc="stiffness PI proportional gain c_p,K",
        source="Table 4",
        bounds=_NON_NEGATIVE,
        unit="rad/Nm",
    )
    c_i_k: float = param(
        TABLE_4["c_i_K"],
        doc="stiffness PI integral gain c_i,K",
        source="Table 4",
        bounds=_NON_NEGATIVE,
        unit="rad/(Nm s)",
    )
    c_s: float = param(
        TABLE_4["c_S"],
        doc="adaptation gain c_S of (17)",
        source="Table 4 (MODEL.md 5.3)",
        bounds=_NON_NEGATIVE,
        unit="Nm/rad^2/s",
    )
    window: float = param(
        TABLE_4["T"],
        doc="adaptation window T of (17) (at most 1000 s: its ring buffer holds T x sample_rate values)",
        source="Table 4",
        bounds=Bounds(gt=0.0, le=MAX_WINDOW),
        unit="s",
    )


#: Named gain sets. ``paper``: Table 4 as printed. ``sample-sum``: Table 4 with c_S
#: multiplied by 1000, i.e. (17)'s integral read as a plain sum of 1 ms samples
#: (MODEL.md 5.3); with the literal c_S the adaptation is too small to see.
GAIN_PRESETS = {"paper": ControllerGains(), "sample-sum": ControllerGains(c_s=TABLE_4["c_S"] / 1e-3)}


def gain_preset(name: str) -> ControllerGains:
    """The named :class:`ControllerGains` (``paper`` or ``sample-sum``)."""
    try:
        return GAIN_PRESETS[name]
    except (KeyError, TypeError):
        raise ValidationError(
            "gains", f"unknown gain preset {name!r}; choose one of: {', '.join(GAIN_PRESETS)}"
        ) from None


@dataclass(frozen=True)
class ControllerOptions(Validated):
    """The controller's details the paper leaves open (MODEL.md 5.4, 5.5); defaults are ours."""

    sample_rate: float = param(1000.0, unit="Hz", doc="controller sampling rate", bounds=Bounds(gt=0.0, le=1e5))
    offset_sign: str = param(
        "compliant",
        doc="sign of (12): 'compliant' (Δα = −τ_L/K*, yield to the load) or 'printed' (Δα = +τ_L/K*)",
        choices=("compliant", "printed"),
    )
    bound_reference: bool = param(True, doc="clamp α* + Δα to the working range")
    derivative: str = param(
        "velocity",
        doc="de/dt of the spindle (14): 'velocity' = dα*/dt − ω (the spindle senses the muscle's velocity; "
        "the offset Δα enters without its rate), or 'backward' = (e_k − e_(k−1)) / dt",
        choices=("velocity", "backward"),
    )
    anti_windup: bool = param(True, doc="freeze the stiffness integrator while both muscles saturate")
    load_filter: float = param(
        0.0,
        unit="s",
        doc="time constant of a first-order low-pass on the measured τ_L used by the compliant offset (12); 0: none",
        bounds=Bounds(ge=0.0),
    )
    algebraic_loop: str = param(
        "solve",
        doc="K_comp <- a_K <- e_K: 'solve' it exactly at each sample, or 'delay' (K_comp from the previous "
        "sample's activations)",
        choices=("solve", "delay"),
    )
    activation_limit: float = param(
        1e3, doc="|a_alpha| or |a_K| beyond this stops the run as diverged", bounds=Bounds(gt=1.0)
    )
    delay_spindle: float = param(
        0.0,
        unit="s",
        doc="afferent delay of the spindle's measured α and ω: the error (13), its rate (14) and the "
        "inhibition (15) see them this late; a whole number of controller samples",
        source="beyond the paper (docs/controller.md)",
        bounds=_DELAY,
    )
    delay_load: float = param(
        0.0,
        unit="s",
        doc="afferent delay of the measured load torque τ_L: the offset (12) and the gate of (17) see it "
        "this late; a whole number of controller samples",
        source="beyond the paper (docs/controller.md)",
        bounds=_DELAY,
    )
    delay_stiffness: float = param(
        0.0,
        unit="s",
        doc="afferent delay of the stiffness estimate's inputs: the α and ω of K_comp (9) and, with "
        "k_comp_activations = 'delayed', the muscles' activations; a whole number of controller samples",
        source="beyond the paper (docs/controller.md)",
        bounds=_DELAY,
    )
    delay_efferent: float = param(
        0.0,
        unit="s",
        doc="efferent delay of the motor command: the muscles receive each sample's (a1, a2) this late; "
        "a whole number of controller samples",
        source="beyond the paper (docs/controller.md)",
        bounds=_DELAY,
    )
    integral_start: str = param(
        "zero",
        doc="the stiffness PI's integral at t = 0: 'zero' (as in the paper) or 'steady' (set at the first "
        "sample so that K_comp = K*: the loop as if it had rested in its first state before t = 0)",
        choices=("zero", "steady"),
    )
    k_comp_activations: str = param(
        "command",
        doc="the activations the stiffness estimate K_comp (9) uses: 'command' (those the controller sends "
        "now, as in the paper; the efferent delay stays outside the stiffness loop), 'muscles' (those the "
        "muscles have now: the command delay_efferent ago, or the activation states) or 'delayed' (those "
        "of 'muscles' delay_stiffness ago)",
        choices=K_COMP_ACTIVATIONS,
    )

    def _check(self):
        for name in DELAY_OPTIONS:
            check_whole_samples(f"ControllerOptions.{name}", getattr(self, name), self.sample_rate)

    def delay_samples(self, name: str) -> int:
        """A delay option (``delay_spindle``, ...) in controller samples."""
        return round(getattr(self, name) * self.sample_rate)

    @property
    def max_delay_samples(self) -> int:
        """The longest of the four delays, in controller samples."""
        return max(self.delay_samples(name) for name in DELAY_OPTIONS)


@dataclass(frozen=True)
class ReferencePiece(Validated):
    """One piece of a reference signal, from ``start`` until the next piece starts:

    r(t) = value + slope (t − start) + amplitude sin(frequency (t − start) + phase).
    """

    start: float = param(0.0, unit="s", doc="time the piece starts", bounds=Bounds(ge=0.0))
    value: float = param(0.0, doc="constant part", bounds=_ANY)
    slope: float = param(0.0, doc="rate of the ramp part [unit/s]", bounds=_ANY)
    amplitude: float = param(0.0, doc="amplitude of the sine part", bounds=_ANY)
    frequency: float = param(0.0, unit="rad/s", doc="angular frequency of the sine part", bounds=_NON_NEGATIVE)
    phase: float = param(0.0, unit="rad", doc="phase of the sine part at start", bounds=_ANY)


@dataclass(frozen=True)
class Reference(Validated):
    """A piecewise reference signal: constants, steps, ramps and sinusoids."""

    pieces: tuple[ReferencePiece, ...] = param(doc="pieces, by increasing start; the first starts at 0")

    @classmethod
    def constant(cls, value: float) -> Reference:
        return cls((ReferencePiece(value=value),))

    @classmethod
    def steps(cls, times, values) -> Reference:
        return cls(tuple(ReferencePiece(start=t, value=v) for t, v in zip(times, values, strict=True)))

    def _check(self):
        if not self.pieces:
            raise ValidationError("Reference.pieces", "must hold at least one piece")
        if self.pieces[0].start != 0.0:
            raise ValidationError("Reference.pieces[0].start", f"must be 0 [s], got {self.pieces[0].start:g}")
        starts = [p.start for p in self.pieces]
        if any(b <= a for a, b in itertools.pairwise(starts)):
            raise ValidationError("Reference.pieces", f"starts must increase strictly, got {starts}")

    def table(self) -> np.ndarray:
        """Kernel table, shape (n, 6): start, value, slope, amplitude, frequency, phase."""
        return np.array(
            [[p.start, p.value, p.slope, p.amplitude, p.frequency, p.phase] for p in self.pieces], dtype=float
        )

    def __call__(self, t):
        """The reference at times ``t`` (scalar or array)."""
        table = self.table()
        return np.vectorize(lambda x: reference_kernel(float(x), table), otypes=[float])(t)


@dataclass(frozen=True)
class ControllerSpec(Validated, DriveSpec):
    """Everything the closed loop needs besides the plant: gains, options, references."""

    position: Reference = param(doc="position reference α*(t) [rad]")
    stiffness: Reference = param(doc="stiffness reference K*_CNS(t) [Nm/rad]")
    gains: ControllerGains = param(GAIN_PRESETS["paper"], doc="Table 4 gains")
    options: ControllerOptions = param(ControllerOptions(), doc="unstated details")
    gains_label: str = param("paper", doc="name of the gain set, for captions")

    def _check(self):
        if self.gains.window * self.options.sample_rate < 1.0:
            raise ValidationError(
                "ControllerSpec.gains", f"adaptation window T = {self.gains.window:g} s is shorter than one sample"
            )

    def constants(self) -> ControllerConstants:
        g, o = self.gains, self.options
        return ControllerConstants(
            c_p=g.c_p,
            c_d=g.c_d,
            c_p_alpha=g.c_p_alpha,
            c_ff_alpha=g.c_ff_alpha,
            c_p_k=g.c_p_k,
            c_i_k=g.c_i_k,
            c_s=g.c_s,
            dt=1.0 / o.sample_rate,
            offset_sign=-1.0 if o.offset_sign == "compliant" else 1.0,
            bound_reference=1.0 if o.bound_reference else 0.0,
            velocity_derivative=1.0 if o.derivative == "velocity" else 0.0,
            anti_windup=1.0 if o.anti_windup else 0.0,
            solve_loop=1.0 if o.algebraic_loop == "solve" else 0.0,
            load_filter=1.0 if o.load_filter == 0.0 else 1.0 - math.exp(-1.0 / (o.sample_rate * o.load_filter)),
            delay_spindle=float(o.delay_samples("delay_spindle")),
            delay_load=float(o.delay_samples("delay_load")),
            delay_stiffness=float(o.delay_samples("delay_stiffness")),
            delay_efferent=float(o.delay_samples("delay_efferent")),
            k_comp_source=float(K_COMP_ACTIVATIONS.index(o.k_comp_activations)),
            steady_start=1.0 if o.integral_start == "steady" else 0.0,
        )

    @property
    def window_samples(self) -> int:
        """Samples in the adaptation window T."""
        return max(1, round(self.gains.window * self.options.sample_rate))

    def switch_times(self) -> list[float]:
        return []

    def record(self) -> ControllerDrive:
        """The controller as the engines see it (see :mod:`antagonist.engine.drives`)."""
        return ControllerDrive(
            self.constants(),
            self.position.table(),
            self.stiffness.table(),
            self.window_samples,
            self.options.activation_limit,
            self.history_samples,
        )

    @property
    def history_samples(self) -> int:
        """Rows of the delay lines' ring: the longest delay in samples, plus the current sample."""
        return 1 + self.options.max_delay_samples

    @property
    def memory_size(self) -> int:
        """Floats of controller memory: the state vector, the adaptation window's ring and the delay lines' ring."""
        return STATE_SIZE + self.window_samples + self.history_samples * HISTORY_ROW


class ControllerConstants(NamedTuple):
    """The controller's gains and options as the kernels see them (flags as 0.0/1.0)."""

    c_p: float
    c_d: float
    c_p_alpha: float
    c_ff_alpha: float
    c_p_k: float
    c_i_k: float
    c_s: float
    dt: float
    offset_sign: float
    bound_reference: float
    velocity_derivative: float
    anti_windup: float
    solve_loop: float
    load_filter: float
    delay_spindle: float  # the delays in controller samples
    delay_load: float
    delay_stiffness: float
    delay_efferent: float
    k_comp_source: float  # index into K_COMP_ACTIVATIONS
    steady_start: float


class ControllerDrive(NamedTuple):
    """A :class:`ControllerSpec` as a drive record (see :mod:`antagonist.engine.drives`)."""

    cc: ControllerConstants
    position: np.ndarray
    stiffness: np.ndarray
    window: int
    limit: float
    history: int  # rows of the delay lines' ring (HISTORY_ROW floats each)
