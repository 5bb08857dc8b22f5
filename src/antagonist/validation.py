"""Range checks shared by the parameter classes, the Python API and the command line.

The message format is fixed here once: ``must be <condition> [<unit>], got <value>``.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import ValidationError

__all__ = ["Bounds", "check_activation", "check_array", "check_number"]


class Bounds:
    """An interval for a real number, open or closed at each end.

    Parameters
    ----------
    ge, gt, le, lt : float, optional
        Lower bound (inclusive ``ge`` or exclusive ``gt``) and upper bound (``le``/``lt``).
    """

    __slots__ = ("ge", "gt", "le", "lt")

    def __init__(self, *, ge=None, gt=None, le=None, lt=None):
        self.ge, self.gt, self.le, self.lt = ge, gt, le, lt

    def contains(self, x: float) -> bool:
        return not (
            (self.ge is not None and x < self.ge)
            or (self.gt is not None and x <= self.gt)
            or (self.le is not None and x > self.le)
            or (self.lt is not None and x >= self.lt)
        )

    def describe(self) -> str:
        """E.g. ``'in [0, 1]'``, ``'> 0'`` or ``'finite'``."""
        lo = ("[", self.ge) if self.ge is not None else ("(", self.gt) if self.gt is not None else None
        hi = ("]", self.le) if self.le is not None else (")", self.lt) if self.lt is not None else None
        if lo and hi:
            return f"in {lo[0]}{_fmt(lo[1])}, {_fmt(hi[1])}{hi[0]}"
        if lo:
            return f"{'>=' if lo[0] == '[' else '>'} {_fmt(lo[1])}"
        if hi:
            return f"{'<=' if hi[0] == ']' else '<'} {_fmt(hi[1])}"
        return "finite"


def _fmt(x) -> str:
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:g}" if isinstance(x, float) else str(x)


def _condition(bounds: Bounds | None, unit: str) -> str:
    text = (bounds or Bounds()).describe()
    return f"must be {text}" + (f" [{unit}]" if unit else "")


def check_number(key: str, value, bounds: Bounds | None = None, unit: str = "") -> float:
    """Return ``value`` as a float after checking it is a finite real number within ``bounds``.

    Raises
    ------
    ValidationError
        Naming ``key``, the allowed range with its unit, and the value given.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValidationError(key, f"{_condition(bounds, unit)}, got {value!r} (not a number)")
    x = float(value)
    if not math.isfinite(x) or (bounds is not None and not bounds.contains(x)):
        raise ValidationError(key, f"{_condition(bounds, unit)}, got {_fmt(x)}")
    return x


def check_array(key: str, value, bounds: Bounds | None = None, unit: str = "") -> np.ndarray:
    """Like :func:`check_number` for a scalar or an array; returns a float array."""
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValidationError(key, f"{_condition(bounds, unit)}, got {value!r} (not numeric)") from None
    bad = ~np.isfinite(x)
    if bounds is not None:
        ok = np.ones(x.shape, dtype=bool)
        if bounds.ge is not None:
            ok &= x >= bounds.ge
        if bounds.gt is not None:
            ok &= x > bounds.gt
        if bounds.le is not None:
            ok &= x <= bounds.le
        if bounds.lt is not None:
            ok &= x < bounds.lt
        bad |= ~ok
    if bad.any():
        where = "" if x.ndim == 0 else f" at index {tuple(int(i) for i in np.argwhere(bad)[0])}"
        raise ValidationError(key, f"{_condition(bounds, unit)}, got {_fmt(float(x[bad].flat[0]))}{where}")
    return x


UNIT_INTERVAL = Bounds(ge=0.0, le=1.0)


def check_activation(key: str, value) -> np.ndarray:
    """Check a muscle activation (scalar or array) lies in [0, 1]."""
    return check_array(key, value, UNIT_INTERVAL)
