"""The values of a sweep axis given as a ``range`` (evenly spaced) or as seeded ``random`` samples."""

from __future__ import annotations

import math

import numpy as np

from antagonist.errors import ValidationError
from antagonist.keypaths import brief

__all__ = ["generated"]


def _finite(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def generated(key, spec, kind, rng, room: int, too_many: str) -> np.ndarray:
    """An axis's values from its ``range`` or ``random`` table ``spec``; errors name ``key``."""
    if not isinstance(spec, dict):
        raise ValidationError(key, f"must be a table, got {brief(repr(spec))}")
    lo_key, hi_key, count = ("start", "stop", "num") if kind == "range" else ("low", "high", "n")
    known = {lo_key, hi_key, count, "scale"}
    for k in spec:
        if k not in known:
            raise ValidationError(f"{key}.{k}", f"unknown key; expected one of: {', '.join(sorted(known))}")
    for k in (lo_key, hi_key, count):
        if k not in spec:
            raise ValidationError(f"{key}.{k}", "is required")
    n = spec[count]
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValidationError(
            f"{key}.{count}", f"must be an integer >= 1 (the axis would be empty otherwise), got {brief(repr(n))}"
        )
    if n > room:
        raise ValidationError(f"{key}.{count}", f"is {n:,}: {too_many}")
    lo, hi = spec[lo_key], spec[hi_key]
    for k, v in ((lo_key, lo), (hi_key, hi)):
        if not _finite(v):
            raise ValidationError(f"{key}.{k}", f"must be a finite number, got {brief(repr(v))}")
    scale = spec.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ValidationError(f"{key}.scale", f"must be 'linear' or 'log', got {brief(repr(scale))}")
    if kind == "random" and not lo < hi:
        raise ValidationError(f"{key}.{lo_key}", f"must be below {hi_key}, got {lo_key} = {lo!r}, {hi_key} = {hi!r}")
    if scale == "log" and (lo <= 0 or hi <= 0):
        raise ValidationError(f"{key}.{lo_key}", "a log scale needs positive bounds")
    with np.errstate(all="ignore"):
        if kind == "range":
            values = np.geomspace(lo, hi, n) if scale == "log" else np.linspace(lo, hi, n)
        else:
            u = rng.random(n)
            values = np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))) if scale == "log" else lo + u * (hi - lo)
    if not np.all(np.isfinite(values)):  # e.g. linspace(-1e308, 1e308): the step overflows
        raise ValidationError(key, f"gives values that are not finite (from {lo!r} to {hi!r})")
    return values
