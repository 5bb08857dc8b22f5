"""The controller's references α*(t) and K*_CNS(t) (:class:`~antagonist.control.spec.Reference`) at a sample.

A reference is piecewise: per piece (a row of its table: start, value, slope, amplitude,
frequency, phase) r(t) = value + slope s + amplitude sin(frequency s + phase), s = t − start.
Most pieces are constant or ramps (amplitude 0); their sine term is ±0, which leaves the
sum as it is unless the sum is −0, so it is skipped there without changing a bit (the
math library's sin and cos were 26 % of a closed-loop step in Fig. 8, and a sample needs
three of them).
"""

from __future__ import annotations

import math

from antagonist._jit import array_kernel
from antagonist.inputs.schedule import knot_index_kernel

__all__ = ["reference_kernel", "reference_rate_kernel"]


@array_kernel
def _unchanged_by_zero(x):
    """True where x + (±0) is x for either zero: x is not −0 (−0 + +0 is +0)."""
    return (x != 0.0) | (math.copysign(1.0, x) > 0.0)


@array_kernel
def reference_kernel(t, table):
    """A piecewise reference at time t."""
    i = knot_index_kernel(t, table)
    s = t - table[i, 0]
    base = table[i, 1] + table[i, 2] * s
    if (table[i, 3] == 0.0) & _unchanged_by_zero(base):
        return base
    return base + table[i, 3] * math.sin(table[i, 4] * s + table[i, 5])


@array_kernel
def reference_rate_kernel(t, table):
    """dr/dt of a piecewise reference at time t."""
    i = knot_index_kernel(t, table)
    gain = table[i, 3] * table[i, 4]
    if (gain == 0.0) & _unchanged_by_zero(table[i, 2]):
        return table[i, 2]
    return table[i, 2] + gain * math.cos(table[i, 4] * (t - table[i, 0]) + table[i, 5])
