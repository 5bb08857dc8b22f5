"""What drives the muscles: an open-loop schedule and a controller are two kinds of one thing.

A *drive* gives the muscles their excitations (u1, u2). It has a kernel record (a
NamedTuple of numbers and arrays) and two functions that numba compiles into the engines:

``command(drive, t_window, held) -> (u1, d1, u2, d2, t0, span)``
    the excitations over the grid interval containing ``t_window`` (``held``: what the
    last sample set), as an affine function of time: u_i(t) = u_i + ((t − t0) / span) d_i,
    or the constants u_i where ``span`` is 0. The engines evaluate it once per interval
    and the RK4 stages see only these six numbers; a drive whose command bends between
    samples must list the bends as switch times, so that they become grid points;
``sample(drive, t, x, tau_load, pc, memory, row, held) -> code``
    what happens at each of the drive's samples: a schedule only records its value; a
    controller measures the state x and the load torque, updates its ``memory`` in place,
    writes its signals into ``row`` and the excitations to hold into ``held``. A non-zero
    code stops the run (see :meth:`DriveKind.failure`).

The engines call :func:`drive_command` and :func:`drive_sample`, which numba resolves at
compile time from the record's type: each kind gets its own specialised machine code,
with no flags and no placeholder arguments, and the compiled engines stay cacheable
because nothing is generated or passed as a function at run time.

Adding a drive (a new controller) outside the package: define a NamedTuple record and
its two functions in your own module, then :func:`register_drive` them with a
:class:`DriveKind` that says how to build the record from your spec object; see
``docs/extending.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba.extending import overload

__all__ = [
    "DRIVE_KINDS",
    "DriveKind",
    "drive_command",
    "drive_kind",
    "drive_measures_load",
    "drive_sample",
    "register_drive",
]


@dataclass(frozen=True)
class DriveKind:
    """The Python side of a drive kind.

    Attributes
    ----------
    name : str
        For messages ("schedule", "controller").
    spec_type : type
        The validated spec a :class:`~antagonist.Scenario`'s ``activation`` holds.
    record_type : type
        The NamedTuple the kernels receive.
    record : callable
        ``record(spec) -> record_type instance``.
    sample_rate : callable
        ``sample_rate(spec, output_rate) -> Hz``: how often ``sample`` runs. A drive that
        acts only at its samples (``holds = True``) runs its own rate; a schedule samples
        at the output rate, only to record.
    holds : bool
        True if the excitations are held between samples (a sampled-data controller), so
        that an adaptive integrator must restart at every sample.
    signals : tuple of str
        Names of what ``sample`` writes into its row, in order, with ``units``.
    memory_size : callable
        ``memory_size(spec) -> int``: floats of memory the drive keeps during a run (zeroed at t = 0).
    failure : callable
        ``failure(spec, code, t, x, row) -> str``: the message for a non-zero code of ``sample``.
    switch_times : callable
        ``switch_times(spec) -> list`` of times where ``command`` jumps or kinks.
    builtin : bool
        True for the package's own kinds, whose compiled engines are cached on disk; the
        engines for other kinds are compiled in memory (:mod:`antagonist.engine.uncached`).
    measures_load : bool
        False if ``sample`` never reads ``tau_load``: the engines then pass 0 instead of
        summing the load torque (12) at every sample (a schedule's samples only record).
    """

    name: str
    spec_type: type
    record_type: type
    record: Callable[[Any], Any]
    sample_rate: Callable[[Any, float], float]
    holds: bool
    signals: tuple[str, ...] = ()
    units: tuple[str, ...] = ()
    memory_size: Callable[[Any], int] = lambda spec: 0
    failure: Callable[[Any, int, float, np.ndarray, np.ndarray], str] | None = None
    switch_times: Callable[[Any], list] = lambda spec: []
    builtin: bool = False
    measures_load: bool = True


#: Registered kinds, by spec type.
DRIVE_KINDS: dict[type, DriveKind] = {}
_COMMANDS: dict[type, Callable] = {}
_SAMPLES: dict[type, Callable] = {}
_MEASURES: dict[type, bool] = {}


def drive_command(drive, t_window, held):  # pragma: no cover - replaced by the overload in compiled code
    raise NotImplementedError("drive_command runs in compiled code only")


def drive_sample(drive, t, x, tau_load, pc, memory, row, held):  # pragma: no cover - as drive_command
    raise NotImplementedError("drive_sample runs in compiled code only")


def _kind_of(record_type_numba, table):
    return table.get(getattr(record_type_numba, "instance_class", None))


@overload(drive_command)
def _drive_command(drive, t_window, held):
    return _kind_of(drive, _COMMANDS)


def drive_measures_load(drive):  # pragma: no cover - as drive_command
    raise NotImplementedError("drive_measures_load runs in compiled code only")


@overload(drive_measures_load, inline="always")
def _drive_measures_load(drive):
    if _kind_of(drive, _MEASURES) is False:
        return lambda drive: False
    return lambda drive: True


@overload(drive_sample, inline="always")
def _drive_sample(drive, t, x, tau_load, pc, memory, row, held):
    return _kind_of(drive, _SAMPLES)


def register_drive(kind: DriveKind, command: Callable, sample: Callable) -> None:
    """Make a drive kind known to every engine.

    ``command`` and ``sample`` are plain Python functions with the signatures of the
    module docstring, written in the subset of Python that numba compiles; they are
    compiled into the engines for records of ``kind.record_type``.
    """
    DRIVE_KINDS[kind.spec_type] = kind
    _COMMANDS[kind.record_type] = command
    _SAMPLES[kind.record_type] = sample
    _MEASURES[kind.record_type] = kind.measures_load


def drive_kind(spec) -> DriveKind:
    """The registered kind of a drive spec (an ActivationSchedule, a ControllerSpec, ...)."""
    for spec_type, kind in DRIVE_KINDS.items():
        if isinstance(spec, spec_type):
            return kind
    known = ", ".join(k.__name__ for k in DRIVE_KINDS)
    raise TypeError(f"no drive kind is registered for {type(spec).__name__}; known: {known}")


def _register_builtins() -> None:
    from antagonist.control.controller import (
        CONTROLLER_SIGNALS,
        ControllerDrive,
        ControllerSpec,
        controller_command,
        controller_sample,
        divergence_message,
    )
    from antagonist.engine.results import SIGNAL_UNITS
    from antagonist.inputs.schedule import ActivationSchedule, ScheduleDrive, schedule_command, schedule_sample

    schedule = DriveKind(
        name="schedule",
        spec_type=ActivationSchedule,
        record_type=ScheduleDrive,
        record=lambda spec: spec.record(),
        sample_rate=lambda spec, output_rate: output_rate,
        holds=False,
        switch_times=lambda spec: spec.switch_times(),
        builtin=True,
        measures_load=False,
    )
    controller = DriveKind(
        name="controller",
        spec_type=ControllerSpec,
        record_type=ControllerDrive,
        record=lambda spec: spec.record(),
        sample_rate=lambda spec, output_rate: spec.options.sample_rate,
        holds=True,
        signals=CONTROLLER_SIGNALS,
        units=tuple(SIGNAL_UNITS[name] for name in CONTROLLER_SIGNALS),
        memory_size=lambda spec: spec.memory_size,
        failure=lambda spec, code, t, x, row: divergence_message(
            code, t, x[0], x[1], row, spec.options.activation_limit
        ),
        switch_times=lambda spec: spec.switch_times(),
        builtin=True,
    )
    register_drive(schedule, schedule_command, schedule_sample)
    register_drive(controller, controller_command, controller_sample)


_register_builtins()
