"""Open-loop activations: constant, or scheduled over time.

An :class:`ActivationSchedule` gives (a1, a2) at knot times; between knots the values are
held (``interpolation = "step"``, the knots are switch times) or interpolated linearly
(``"linear"``); before the first knot the first values hold, after the last knot the
last. The kernel :func:`activation_kernel` evaluates it for both engines.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from antagonist._jit import array_kernel
from antagonist.errors import ValidationError
from antagonist.inputs.drive import DriveSpec
from antagonist.validation import UNIT_INTERVAL, Bounds, Validated, param

__all__ = [
    "ActivationSchedule",
    "ScheduleDrive",
    "activation_kernel",
    "knot_index_kernel",
    "piece_value_kernel",
    "schedule_command",
    "schedule_piece_kernel",
    "schedule_sample",
]


@dataclass(frozen=True)
class ActivationSchedule(Validated, DriveSpec):
    """Activations of the extensor (a1) and flexor (a2) over time.

    Parameters
    ----------
    times : sequence of float
        Knot times [s], strictly increasing, the first >= 0.
    a1, a2 : sequence of float
        Activations in [0, 1] at each knot.
    interpolation : {"step", "linear"}
        Hold each value until the next knot, or interpolate linearly.

    Use :meth:`constant` for fixed activations.
    """

    times: tuple[float, ...] = param(unit="s", doc="knot times", bounds=Bounds(ge=0.0))
    a1: tuple[float, ...] = param(doc="extensor activation at each knot", bounds=UNIT_INTERVAL)
    a2: tuple[float, ...] = param(doc="flexor activation at each knot", bounds=UNIT_INTERVAL)
    interpolation: str = param("step", doc="between knots: hold ('step') or 'linear'", choices=("step", "linear"))

    @classmethod
    def constant(cls, a1: float, a2: float) -> ActivationSchedule:
        """Activations fixed for the whole run."""
        return cls(times=(0.0,), a1=(a1,), a2=(a2,))

    def _check(self):
        n = len(self.times)
        if n == 0:
            raise ValidationError("ActivationSchedule.times", "must list at least one time")
        for name in ("a1", "a2"):
            if len(getattr(self, name)) != n:
                raise ValidationError(
                    f"ActivationSchedule.{name}", f"must have one value per time ({n}), got {len(getattr(self, name))}"
                )
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValidationError("ActivationSchedule.times", f"must be strictly increasing, got {list(self.times)}")

    @property
    def is_constant(self) -> bool:
        return len(self.times) == 1

    def table(self) -> np.ndarray:
        """Kernel table, shape (n, 3): time, a1, a2."""
        return np.column_stack([self.times, self.a1, self.a2]).astype(float)

    def switch_times(self) -> list[float]:
        return list(self.times[1:]) if len(self.times) > 1 else []

    @property
    def linear(self) -> bool:
        return self.interpolation == "linear"

    def record(self) -> ScheduleDrive:
        """The schedule as the engines see it (see :mod:`antagonist.engine.drives`)."""
        return ScheduleDrive(self.table(), self.linear)


class ScheduleDrive(NamedTuple):
    """An :class:`ActivationSchedule` as a drive record: its table and interpolation."""

    table: np.ndarray
    linear: bool


@array_kernel
def knot_index_kernel(t, table):
    """The row of the last knot at or before t (0 before the first) of a table whose first
    column holds increasing times: by bisection, since a recorded excitation has thousands."""
    i, hi = 0, table.shape[0] - 1
    if table[hi, 0] <= t:
        return hi
    while hi - i > 1:
        mid = (i + hi) // 2
        if table[mid, 0] <= t:
            i = mid
        else:
            hi = mid
    return i


@array_kernel
def schedule_piece_kernel(t_window, table, linear):
    """The schedule over the interval containing ``t_window``, as an affine function of time.

    Returns (a1, d1, a2, d2, t0, span): a_i(t) = a_i + ((t − t0) / span) d_i, or the
    constants a_i where ``span`` is 0 (held values, before the first knot, after the last).
    """
    n = table.shape[0]
    i = knot_index_kernel(t_window, table)
    if (not linear) | (i + 1 >= n) | (t_window < table[0, 0]):
        return table[i, 1], 0.0, table[i, 2], 0.0, 0.0, 0.0
    t0, t1 = table[i, 0], table[i + 1, 0]
    return table[i, 1], table[i + 1, 1] - table[i, 1], table[i, 2], table[i + 1, 2] - table[i, 2], t0, t1 - t0


@array_kernel
def piece_value_kernel(t, piece):
    """(u1, u2) at time t of a piece from :func:`schedule_piece_kernel` (or a drive's interval command)."""
    if piece[5] == 0.0:
        return piece[0], piece[2]
    w = (t - piece[4]) / piece[5]
    return piece[0] + w * piece[1], piece[2] + w * piece[3]


@array_kernel
def activation_kernel(t, t_window, table, linear):
    """(a1, a2) of a schedule table at time ``t``; ``t_window`` picks the interval (see loads)."""
    return piece_value_kernel(t, schedule_piece_kernel(t_window, table, linear))


def schedule_command(drive, t_window, held):
    """The drive's command over the grid interval containing ``t_window`` (compiled into the engines)."""
    return schedule_piece_kernel(t_window, drive.table, drive.linear)


def schedule_sample(drive, t, x, tau_load, pc, memory, row, held):
    """A schedule's sample only records its value at t; it never fails."""
    held[0], held[1] = activation_kernel(t, t, drive.table, drive.linear)
    return 0
