"""Range checks shared by the parameter classes, the Python API and the command line.

The message format is fixed here once: ``must be <condition> [<unit>], got <value>``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import types
import typing

import numpy as np

from antagonist.errors import ValidationError

__all__ = ["Bounds", "Validated", "check_activation", "check_array", "check_number", "param"]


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


def param(
    default=dataclasses.MISSING,
    *,
    unit: str = "",
    source: str = "",
    doc: str = "",
    bounds: Bounds | None = None,
    choices: tuple[str, ...] | None = None,
):
    """A dataclass field carrying its unit, source, allowed range and description.

    :class:`Validated` reads the metadata to check the field at construction and
    to name the field, its unit and its allowed range in error messages.
    """
    meta = {"unit": unit, "source": source, "doc": doc, "bounds": bounds, "choices": choices}
    return dataclasses.field(default=default, metadata=meta)


@functools.cache
def _hints(cls) -> dict:
    return typing.get_type_hints(cls)


class Validated:
    """Mixin for frozen dataclasses: check and normalise every field after construction.

    By annotation: ``float`` fields must be finite real numbers within the field's
    ``bounds`` (ints become floats); ``float | None`` also accepts None; ``bool`` fields
    must be bools; ``str`` fields must be strings (one of ``choices`` if given);
    ``tuple[float, ...]`` fields take any sequence of such numbers; fields annotated with
    a class must hold an instance of it. Errors name ``ClassName.field``. Subclasses add
    cross-field checks in ``_check``.
    """

    def __post_init__(self):
        owner = type(self).__name__
        hints = _hints(type(self))
        for f in dataclasses.fields(self):
            value = _check_field(f"{owner}.{f.name}", getattr(self, f.name), hints[f.name], f.metadata)
            object.__setattr__(self, f.name, value)
        self._check()

    def _check(self):
        """Cross-field checks; overridden where needed."""


def _check_field(key: str, value, hint, meta):
    bounds, unit = meta.get("bounds"), meta.get("unit", "")
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType):
        if value is None and type(None) in args:
            return None
        members = [a for a in args if a is not type(None)]
        if len(members) > 1:  # a union of classes: any of them
            if not isinstance(value, tuple(members)):
                names = " or ".join(m.__name__ for m in members)
                raise ValidationError(key, f"must be a {names}, got {value!r}")
            return value
        (hint,) = members
    if hint is float:
        return check_number(key, value, bounds, unit)
    if hint is bool:
        if not isinstance(value, bool):
            raise ValidationError(key, f"must be true or false, got {value!r}")
        return value
    if hint is str:
        choices = meta.get("choices")
        if not isinstance(value, str) or (choices and value not in choices):
            allowed = f"one of {', '.join(repr(c) for c in choices)}" if choices else "a string"
            raise ValidationError(key, f"must be {allowed}, got {value!r}")
        return value
    if typing.get_origin(hint) is tuple:
        item = typing.get_args(hint)[0]
        what = "numbers" if item is float else f"{item.__name__} objects"
        if isinstance(value, str | bytes) or not isinstance(value, typing.Sequence | np.ndarray):
            raise ValidationError(key, f"must be a list of {what}, got {value!r}")
        return tuple(_check_field(f"{key}[{i}]", v, item, meta) for i, v in enumerate(value))
    if isinstance(hint, type) and not isinstance(value, hint):
        raise ValidationError(key, f"must be a {hint.__name__}, got {value!r}")
    return value
