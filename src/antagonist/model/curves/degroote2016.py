"""De Groote, Kinney, Rao & Fregly (2016)'s muscle curves, in two variants.

De Groote et al. (2016), "Evaluation of direct collocation optimal control problem
formulations for solving the muscle redundancy problem", Ann Biomed Eng 44(10):2922-2936,
supplementary material. Normalised arguments: fibre length l̃ = length / L0, fibre
velocity ṽ = lengthening speed / V_max in [-1, 1], tendon length l̃_T = length / slack length.

* active force-length: Σ_{i=1..3} b1i exp(−½ (l̃ − b2i)² / (b3i + b4i l̃)²);
* passive force-length: (exp(kPE (l̃ − 1)/e0) − offset) / (exp(kPE) − offset);
* force-velocity: d1 ln(d2 ṽ + d3 + √((d2 ṽ + d3)² + 1)) + d4;
* tendon force-length: c1 exp(kT (l̃_T − c2)) − c3.

The two variants (:data:`PAPER` and :data:`OPENSIM`, both :class:`DeGrooteConstants`):

``PAPER``
    the constants as the 2016 paper prints them, as ``sympy.physics.biomechanics`` has
    them (``...DeGroote2016.with_defaults``): e0 = 0.6, offset 1 (the curve passes through
    (1, 0) and is negative below), c1, c2, c3 = 0.2, 0.995, 0.25, kT = 33.93669377311689.
    Active force at l̃ = 1 is 0.99414, F-V at ṽ = 0 is 1.0023.
``OPENSIM``
    OpenSim 4.6's ``DeGrooteFregly2016Muscle`` (``DeGrooteFregly2016Muscle.h``), which
    renormalised them: b11 = 0.815067... so that the active curve passes through (1, 1);
    d1, d4 so that F-V passes through (−1, 0) and (0, 1); the passive offset
    exp(kPE (0.2 − 1)/e0) so that it is 0 at l̃ = 0.2 (0.0356 at l̃ = 1.1 against 0.0177);
    c2 = 1, c3 = 0.2 so that the tendon force is 0 at l̃_T = 1; kT = ln((1 + c3)/c1)/(1 + 0.049 − c2)
    from the default tendon strain 0.049 at one normalised force. Default
    ``passive_fiber_strain_at_one_norm_force`` e0 = 0.6, ``active_force_width_scale`` 1.

``tests/test_curve_families.py`` checks every function against sympy (``PAPER``) and
OpenSim (``OPENSIM``), values and derivatives.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from antagonist._jit import kernel

__all__ = [
    "OPENSIM",
    "PAPER",
    "DeGrooteConstants",
    "active_force_length_kernel",
    "active_force_length_slope_kernel",
    "evaluate",
    "fiber_force_length_integral_kernel",
    "fiber_force_length_kernel",
    "fiber_force_length_slope_kernel",
    "force_velocity_kernel",
    "force_velocity_slope_kernel",
    "tendon_force_length_integral_kernel",
    "tendon_force_length_kernel",
    "tendon_force_length_slope_kernel",
]

#: The normalised fibre length where OpenSim's passive curve is 0, and the lower end of
#: the integrals below (OpenSim's ``getMinNormalizedFiberLength``).
MIN_FIBER_LENGTH = 0.2


class DeGrooteConstants(NamedTuple):
    """The constants of one variant (notation of the 2016 supplement)."""

    b11: float
    b21: float
    b31: float
    b41: float
    b12: float
    b22: float
    b32: float
    b42: float
    b13: float
    b23: float
    b33: float
    b43: float
    k_pe: float
    e0: float
    passive_offset: float
    d1: float
    d2: float
    d3: float
    d4: float
    c1: float
    c2: float
    c3: float
    k_t: float


_K_PE, _E0 = 4.0, 0.6

#: The 2016 paper's constants (as sympy.physics.biomechanics has them).
PAPER = DeGrooteConstants(
    0.814, 1.06, 0.162, 0.0633, 0.433, 0.717, -0.0299, 0.2, 0.1, 1.0, 0.354, 0.0,
    _K_PE, _E0, 1.0,
    -0.318, -8.149, -0.374, 0.886,
    0.2, 0.995, 0.25, 33.93669377311689,
)  # fmt: skip

#: OpenSim 4.6's renormalised constants (DeGrooteFregly2016Muscle.h).
OPENSIM = DeGrooteConstants(
    0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465,
    0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188,
    0.1, 1.0, 0.353553390593274, 0.0,
    _K_PE, _E0, math.exp(_K_PE * (MIN_FIBER_LENGTH - 1.0) / _E0),
    -0.3211346127989808, -8.149, -0.374, 0.8825327733249912,
    0.2, 1.0, 0.2, math.log((1.0 + 0.2) / 0.2) / (1.0 + 0.049 - 1.0),
)  # fmt: skip


@kernel
def _gaussian(x, b1, b2, b3, b4):
    s = b3 + b4 * x
    return b1 * math.exp(-0.5 * (x - b2) ** 2 / (s * s))


@kernel
def _gaussian_slope(x, b1, b2, b3, b4):
    s = b3 + b4 * x
    return b1 * math.exp(-((b2 - x) ** 2) / (2.0 * s * s)) * (b2 - x) * (b3 + b2 * b4) / (s * s * s)


@kernel
def active_force_length_kernel(l_norm, k):
    """Active force-length multiplier at l̃ [-] (``k``: a :class:`DeGrooteConstants`)."""
    return (
        _gaussian(l_norm, k.b11, k.b21, k.b31, k.b41)
        + _gaussian(l_norm, k.b12, k.b22, k.b32, k.b42)
        + _gaussian(l_norm, k.b13, k.b23, k.b33, k.b43)
    )


@kernel
def active_force_length_slope_kernel(l_norm, k):
    """d/dl̃ of :func:`active_force_length_kernel` [-]."""
    return (
        _gaussian_slope(l_norm, k.b11, k.b21, k.b31, k.b41)
        + _gaussian_slope(l_norm, k.b12, k.b22, k.b32, k.b42)
        + _gaussian_slope(l_norm, k.b13, k.b23, k.b33, k.b43)
    )


@kernel
def fiber_force_length_kernel(l_norm, k):
    """Passive fibre force-length multiplier at l̃ [-]."""
    return (math.exp(k.k_pe * (l_norm - 1.0) / k.e0) - k.passive_offset) / (math.exp(k.k_pe) - k.passive_offset)


@kernel
def fiber_force_length_slope_kernel(l_norm, k):
    """d/dl̃ of :func:`fiber_force_length_kernel` [-]."""
    return k.k_pe * math.exp(k.k_pe * (l_norm - 1.0) / k.e0) / (k.e0 * (math.exp(k.k_pe) - k.passive_offset))


@kernel
def fiber_force_length_integral_kernel(l_norm, k):
    """∫ of :func:`fiber_force_length_kernel` from l̃ = 0.2 to l̃ [-] (OpenSim's
    ``calcPassiveForceMultiplierIntegral`` for ``OPENSIM``)."""
    a = k.k_pe / k.e0
    primitive_hi = math.exp(a * (l_norm - 1.0)) / a - k.passive_offset * l_norm
    primitive_lo = math.exp(a * (MIN_FIBER_LENGTH - 1.0)) / a - k.passive_offset * MIN_FIBER_LENGTH
    return (primitive_hi - primitive_lo) / (math.exp(k.k_pe) - k.passive_offset)


@kernel
def force_velocity_kernel(v_norm, k):
    """Force-velocity multiplier at ṽ (positive lengthening) [-], domain [-1, 1]."""
    t = k.d2 * v_norm + k.d3
    return k.d1 * math.log(t + math.sqrt(t * t + 1.0)) + k.d4


@kernel
def force_velocity_slope_kernel(v_norm, k):
    """d/dṽ of :func:`force_velocity_kernel` [-]."""
    t = k.d2 * v_norm + k.d3
    return k.d1 * k.d2 / math.sqrt(t * t + 1.0)


@kernel
def tendon_force_length_kernel(l_norm, k):
    """Tendon force-length multiplier at l̃_T [-]: c1 exp(kT (l̃_T − c2)) − c3."""
    return k.c1 * math.exp(k.k_t * (l_norm - k.c2)) - k.c3


@kernel
def tendon_force_length_slope_kernel(l_norm, k):
    """d/dl̃_T of :func:`tendon_force_length_kernel` [-]."""
    return k.c1 * k.k_t * math.exp(k.k_t * (l_norm - k.c2))


@kernel
def tendon_force_length_integral_kernel(l_norm, k):
    """∫ of :func:`tendon_force_length_kernel` from where it is 0, l̃_T = c2 + ln(c3/c1)/kT, to
    l̃_T [-] (OpenSim's ``calcTendonForceMultiplierIntegral`` for ``OPENSIM``)."""
    slack = k.c2 + math.log(k.c3 / k.c1) / k.k_t
    return (k.c1 * math.exp(k.k_t * (l_norm - k.c2)) - k.c3) / k.k_t - k.c3 * (l_norm - slack)


_KERNELS = {
    "active_force_length": active_force_length_kernel,
    "active_force_length_slope": active_force_length_slope_kernel,
    "fiber_force_length": fiber_force_length_kernel,
    "fiber_force_length_slope": fiber_force_length_slope_kernel,
    "fiber_force_length_integral": fiber_force_length_integral_kernel,
    "force_velocity": force_velocity_kernel,
    "force_velocity_slope": force_velocity_slope_kernel,
    "tendon_force_length": tendon_force_length_kernel,
    "tendon_force_length_slope": tendon_force_length_slope_kernel,
    "tendon_force_length_integral": tendon_force_length_integral_kernel,
}


def evaluate(curve: str, x, constants: DeGrooteConstants = OPENSIM):
    """One of the curves above (its name without ``_kernel``) at the normalised argument(s) x.

    >>> tuple(round(evaluate("active_force_length", 1.0, c), 5) for c in (PAPER, OPENSIM))
    (0.99414, 1.0)
    """
    fn = _KERNELS[curve]
    out = np.vectorize(lambda v: fn(float(v), constants), otypes=[float])(np.asarray(x, dtype=float))
    return float(out) if out.ndim == 0 else out
