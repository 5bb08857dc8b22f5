"""A Gaussian active force-length curve (Thelen 2003), the paper's other curves unchanged.

F_La = exp(−(l̃ − 1)² / γ), l̃ = 1 + ΔL/L0, with γ = 0.45: Thelen (2003), "Adjustment of
muscle mechanics model parameters to simulate dynamic contractions in older adults",
J Biomech Eng 125(1):70-77, eq. (2); OpenSim 4.6's ``Thelen2003Muscle`` (``calcfal``,
property ``KshapeActive`` = 0.45). Unlike the paper's parabola (3) it never reaches 0,
and its slope is smooth everywhere. The passive curve and the force-velocity curve of
this family are the paper's, eqs. (4) and (5), so that only the shape of the active curve
differs from the default family.

``tests/test_curve_families.py`` checks it against OpenSim's ``Thelen2003Muscle`` and
against sympy's derivative of the same expression.
"""

from __future__ import annotations

import math

from antagonist._jit import elementwise, kernel

__all__ = ["GAMMA", "HALF_FORCE_LENGTHS", "active_force_length", "active_force_length_kernel",
           "active_force_length_slope", "active_force_length_slope_kernel"]  # fmt: skip

#: Thelen 2003's shape factor γ (OpenSim's ``KshapeActive``) [-].
GAMMA = 0.45
#: Where the curve is 0.5: l̃ = 1 ± √(γ ln 2).
HALF_FORCE_LENGTHS = (1.0 - math.sqrt(GAMMA * math.log(2.0)), 1.0 + math.sqrt(GAMMA * math.log(2.0)))


@kernel
def active_force_length_kernel(l_norm, gamma):
    """exp(−(l̃ − 1)²/γ) at normalised fibre length l̃ [-], γ the shape factor [-].

    >>> active_force_length(1.0, GAMMA)
    1.0
    """
    x = (l_norm - 1.0) * (l_norm - 1.0)
    return math.exp(-x / gamma)


@kernel
def active_force_length_slope_kernel(l_norm, gamma):
    """d/dl̃ of :func:`active_force_length_kernel` [-]."""
    x = l_norm - 1.0
    return -2.0 * x / gamma * math.exp(-x * x / gamma)


active_force_length = elementwise(active_force_length_kernel)
active_force_length_slope = elementwise(active_force_length_slope_kernel)
