"""A drive of your own: a PD position controller with constant co-activation.

This module lives outside the package and plugs into every engine of antagonist (the
fixed-step engine, the reference engine, batches and sweeps) through
:func:`antagonist.engine.drives.register_drive`. It is the example of
``docs/extending.md`` and is run by ``tests/test_extending.py``.

The law, sampled at ``sample_rate`` and held in between (a sampled-data controller):

    v  = k_p (α* − α) − k_d ω
    u1 = sat(c − v),  u2 = sat(c + v)     (sat: clip to [0, 1])

so both muscles get the co-activation c and the position command moves activation from
the extensor M1 to the flexor M2 (or back). It is deliberately simpler than the paper's
controller: no spindle model, no reciprocal inhibition, no stiffness loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from antagonist.engine.drives import DriveKind, register_drive
from antagonist.inputs.drive import DriveSpec
from antagonist.validation import Bounds, Validated, param


@dataclass(frozen=True)
class PDCoactivation(Validated, DriveSpec):
    """The spec a Scenario's ``activation`` holds (validated like every other record)."""

    alpha_star: float = param(unit="rad", doc="angle to hold", bounds=Bounds())
    k_p: float = param(2.0, unit="1/rad", doc="proportional gain", bounds=Bounds(ge=0.0))
    k_d: float = param(0.1, unit="s/rad", doc="derivative gain", bounds=Bounds(ge=0.0))
    coactivation: float = param(0.3, doc="activation both muscles get", bounds=Bounds(ge=0.0, le=1.0))
    sample_rate: float = param(1000.0, unit="Hz", doc="controller sampling rate", bounds=Bounds(gt=0.0, le=1e5))


class PDRecord(NamedTuple):
    """What the compiled engines receive: numbers (and arrays, if a drive needs tables)."""

    alpha_star: float
    k_p: float
    k_d: float
    coactivation: float


def pd_command(drive, t_window, held):
    """Between samples the command is held: constants (u1, 0, u2, 0) over the interval, span 0."""
    return held[0], 0.0, held[1], 0.0, 0.0, 0.0


def pd_sample(drive, t, x, tau_load, pc, memory, row, held):
    """At each sample: measure α = x[0], ω = x[1], set the held excitations, record v."""
    v = drive.k_p * (drive.alpha_star - x[0]) - drive.k_d * x[1]
    held[0] = min(max(drive.coactivation - v, 0.0), 1.0)
    held[1] = min(max(drive.coactivation + v, 0.0), 1.0)
    row[0] = v
    return 0  # 0: carry on; any other code stops the run with DriveKind.failure's message


register_drive(
    DriveKind(
        name="pd",
        spec_type=PDCoactivation,
        record_type=PDRecord,
        record=lambda spec: PDRecord(spec.alpha_star, spec.k_p, spec.k_d, spec.coactivation),
        sample_rate=lambda spec, output_rate: spec.sample_rate,
        holds=True,
        signals=("pd_command",),
        units=("",),
    ),
    pd_command,
    pd_sample,
)
