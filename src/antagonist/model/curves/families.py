"""Curve families: which curves a muscle uses, mapped onto the paper's variables.

A family is chosen by name (``PlantParams.curves``). Each has its own kernel record, a
NamedTuple type, that takes the place of :class:`~antagonist.model.constants.MuscleConstants`
in :class:`~antagonist.model.constants.PlantConstants`; the paper's family keeps
``MuscleConstants`` itself. The muscle kernels of :mod:`antagonist.model.joint` call the
functions below (:func:`active_force_length`, ...), which numba resolves at compile time
from the record's type, as :mod:`antagonist.engine.drives` does for drive kinds: each
family gets machine code of its own, with no branch on the family at run time, and the
paper's family computes what it always did, bit for bit.

The mapping (docs/model.md, "Curve families"): with L0 the optimal fibre length and V_max
the maximal shortening velocity of the muscle [m/s],

* normalised fibre length l̃ = 1 + ΔL/L0 (ΔL = 0 at the optimum, eq. 1), so that
  dF/dΔL = f'(l̃)/L0;
* normalised fibre velocity ṽ = −V/V_max (V is the shortening velocity, eq. 6; ṽ is
  positive lengthening, in [-1, 1] up to V_max), so that dF/dV = −f'(ṽ)/V_max;
* F = (f_a(l̃) f_v(ṽ) a + f_p(l̃)) F_max, eq. (2), with a rigid tendon.

L0 is ``MuscleParams.optimal_fiber_length``; left unset it is derived from the paper's
half width w_L0 so that the family's active curve is at least 0.5 over a range of ΔL as
wide as the paper's parabola's, √2 w_L0: L0 = √2 w_L0 / (l̃_hi − l̃_lo), where l̃_lo and
l̃_hi are the family's :attr:`CurveFamily.half_force_lengths`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from numba.extending import overload

from antagonist.model.constants import MuscleConstants
from antagonist.model.curves import degroote2016 as dg
from antagonist.model.curves import gaussian, paper
from antagonist.model.curves import millard2012 as millard

__all__ = [
    "FAMILIES",
    "CurveFamily",
    "DeGroote2016Muscle",
    "GaussianMuscle",
    "Millard2012Muscle",
    "active_force_length",
    "active_force_length_slope",
    "force_velocity",
    "force_velocity_slope",
    "muscle_record",
    "optimal_fiber_length",
    "passive_force_length",
    "passive_force_length_integral",
    "passive_force_length_slope",
]


class GaussianMuscle(NamedTuple):
    """One muscle with the Gaussian active curve; the paper's passive and F-V curves."""

    l_off: float
    f_max: float
    l0: float
    k_p: float
    p_l0: float
    v_max: float
    n_n: float
    k_v: float


class Millard2012Muscle(NamedTuple):
    """One muscle with Millard 2012's curves (OpenSim's defaults)."""

    l_off: float
    f_max: float
    l0: float
    v_max: float


class DeGroote2016Muscle(NamedTuple):
    """One muscle with De Groote 2016's curves; ``curves`` picks the variant."""

    l_off: float
    f_max: float
    l0: float
    v_max: float
    curves: dg.DeGrooteConstants


@dataclass(frozen=True)
class CurveFamily:
    """A family as users choose it."""

    name: str
    record_type: type
    #: l̃ where the active curve is 0.5 (None: the paper's curves, which need no L0).
    half_force_lengths: tuple[float, float] | None
    #: Whether it defines a tendon force-length curve (the paper's and the Gaussian family do not).
    tendon: bool
    source: str


FAMILIES = {
    f.name: f
    for f in (
        CurveFamily("paper", MuscleConstants, None, False, "the paper, eqs. (3)-(5)"),
        CurveFamily("gaussian", GaussianMuscle, gaussian.HALF_FORCE_LENGTHS, False,
                    "Thelen 2003 Gaussian active curve; the paper's passive (4) and F-V (5)"),
        CurveFamily("millard2012", Millard2012Muscle, (0.613824025564359, 1.4311500000000006), True,
                    "Millard et al. 2013, OpenSim 4.6 default curves"),
        CurveFamily("degroote2016", DeGroote2016Muscle, (0.6466146648566301, 1.3423744761066716), True,
                    "De Groote et al. 2016, the paper's constants (as sympy.physics.biomechanics)"),
        CurveFamily("degroote2016_opensim", DeGroote2016Muscle, (0.6449319990455861, 1.3383805527292476), True,
                    "De Groote et al. 2016 as renormalised in OpenSim 4.6 (DeGrooteFregly2016Muscle)"),
    )
}  # fmt: skip


def optimal_fiber_length(family: str, muscle) -> float | None:
    """L0 [m] of ``muscle`` (a MuscleParams) in ``family``: its own, or derived from w_L0 (module doc)."""
    lo_hi = FAMILIES[family].half_force_lengths
    if lo_hi is None:
        return None
    if muscle.optimal_fiber_length is not None:
        return muscle.optimal_fiber_length
    return math.sqrt(2.0) * muscle.w_l0 / (lo_hi[1] - lo_hi[0])


def muscle_record(family: str, muscle):
    """The kernel record of ``muscle`` (a MuscleParams) for the curve family ``family``."""
    if family == "paper":
        return muscle.constants()
    m, l0 = muscle, optimal_fiber_length(family, muscle)
    if family == "gaussian":
        return GaussianMuscle(m.l_off, m.f_max, l0, m.k_p, m.p_l0, m.v_max, m.n_n, m.k_v)
    if family == "millard2012":
        return Millard2012Muscle(m.l_off, m.f_max, l0, m.v_max)
    return DeGroote2016Muscle(m.l_off, m.f_max, l0, m.v_max, dg.PAPER if family == "degroote2016" else dg.OPENSIM)


# ------------------------------------------------------------------ compiled dispatch
# Each function takes the paper's variables and a muscle record ``m``; in Python they
# only raise, in compiled code the overloads below replace them.


def active_force_length(delta_l, m):  # pragma: no cover - compiled code only
    """F_La(ΔL) [-] of the record's family."""
    raise NotImplementedError("curve functions run in compiled code only")


def active_force_length_slope(delta_l, m):  # pragma: no cover
    """dF_La/dΔL [1/m]."""
    raise NotImplementedError("curve functions run in compiled code only")


def passive_force_length(delta_l, m):  # pragma: no cover
    """F_Lp(ΔL) [-]."""
    raise NotImplementedError("curve functions run in compiled code only")


def passive_force_length_slope(delta_l, m):  # pragma: no cover
    """dF_Lp/dΔL [1/m]."""
    raise NotImplementedError("curve functions run in compiled code only")


def passive_force_length_integral(delta_l, m):  # pragma: no cover
    """∫₀^ΔL F_Lp dΔL [m] (the passive elastic energy / F_max)."""
    raise NotImplementedError("curve functions run in compiled code only")


def force_velocity(v, m):  # pragma: no cover
    """F_V(V) [-]."""
    raise NotImplementedError("curve functions run in compiled code only")


def force_velocity_slope(v, side, m):  # pragma: no cover
    """dF_V/dV [s/m]; ``side`` picks the one-sided value where the slope jumps (paper's F_V at V = 0)."""
    raise NotImplementedError("curve functions run in compiled code only")


def _paper_active(delta_l, m):
    return paper.force_length_active_kernel(delta_l, m.w_l0)


def _paper_active_slope(delta_l, m):
    return paper.force_length_active_slope_kernel(delta_l, m.w_l0)


def _paper_passive(delta_l, m):
    return paper.force_length_passive_kernel(delta_l, m.k_p, m.p_l0)


def _paper_passive_slope(delta_l, m):
    return paper.force_length_passive_slope_kernel(delta_l, m.k_p, m.p_l0)


def _paper_passive_integral(delta_l, m):
    return paper.force_length_passive_integral_kernel(delta_l, m.k_p, m.p_l0)


def _paper_velocity(v, m):
    return paper.force_velocity_kernel(v, m.v_max, m.n_n, m.k_v)


def _paper_velocity_slope(v, side, m):
    return paper.force_velocity_slope_kernel(v, m.v_max, m.n_n, m.k_v, side)


def _gaussian_active(delta_l, m):
    return gaussian.active_force_length_kernel(1.0 + delta_l / m.l0, gaussian.GAMMA)


def _gaussian_active_slope(delta_l, m):
    return gaussian.active_force_length_slope_kernel(1.0 + delta_l / m.l0, gaussian.GAMMA) / m.l0


def _millard_active(delta_l, m):
    return millard.active_force_length_kernel(1.0 + delta_l / m.l0)


def _millard_active_slope(delta_l, m):
    return millard.active_force_length_slope_kernel(1.0 + delta_l / m.l0) / m.l0


def _millard_passive(delta_l, m):
    return millard.fiber_force_length_kernel(1.0 + delta_l / m.l0)


def _millard_passive_slope(delta_l, m):
    return millard.fiber_force_length_slope_kernel(1.0 + delta_l / m.l0) / m.l0


def _millard_passive_integral(delta_l, m):
    # The fibre curve is 0 up to l̃ = 1, where its integral starts: no offset to subtract.
    return millard.fiber_force_length_integral_kernel(1.0 + delta_l / m.l0) * m.l0


def _millard_velocity(v, m):
    return millard.force_velocity_kernel(-v / m.v_max)


def _millard_velocity_slope(v, side, m):
    return -millard.force_velocity_slope_kernel(-v / m.v_max) / m.v_max


def _degroote_active(delta_l, m):
    return dg.active_force_length_kernel(1.0 + delta_l / m.l0, m.curves)


def _degroote_active_slope(delta_l, m):
    return dg.active_force_length_slope_kernel(1.0 + delta_l / m.l0, m.curves) / m.l0


def _degroote_passive(delta_l, m):
    return dg.fiber_force_length_kernel(1.0 + delta_l / m.l0, m.curves)


def _degroote_passive_slope(delta_l, m):
    return dg.fiber_force_length_slope_kernel(1.0 + delta_l / m.l0, m.curves) / m.l0


def _degroote_passive_integral(delta_l, m):
    at = dg.fiber_force_length_integral_kernel(1.0 + delta_l / m.l0, m.curves)
    return (at - dg.fiber_force_length_integral_kernel(1.0, m.curves)) * m.l0


def _degroote_velocity(v, m):
    # Clamped at 0 where the curve would go negative (shortening faster than V_max), as eq. (5) is.
    return max(dg.force_velocity_kernel(-v / m.v_max, m.curves), 0.0)


def _degroote_velocity_slope(v, side, m):
    if dg.force_velocity_kernel(-v / m.v_max, m.curves) <= 0.0:
        return 0.0
    return -dg.force_velocity_slope_kernel(-v / m.v_max, m.curves) / m.v_max


_IMPLEMENTATIONS = {
    MuscleConstants: (_paper_active, _paper_active_slope, _paper_passive, _paper_passive_slope,
                      _paper_passive_integral, _paper_velocity, _paper_velocity_slope),
    GaussianMuscle: (_gaussian_active, _gaussian_active_slope, _paper_passive, _paper_passive_slope,
                     _paper_passive_integral, _paper_velocity, _paper_velocity_slope),
    Millard2012Muscle: (_millard_active, _millard_active_slope, _millard_passive, _millard_passive_slope,
                        _millard_passive_integral, _millard_velocity, _millard_velocity_slope),
    DeGroote2016Muscle: (_degroote_active, _degroote_active_slope, _degroote_passive, _degroote_passive_slope,
                         _degroote_passive_integral, _degroote_velocity, _degroote_velocity_slope),
}  # fmt: skip


# The overloads are compiled as calls, not inlined (inline="always"): the joint's muscle
# kernels are themselves inlined into the right-hand side, and an inlined overload inside
# them trips numba's SSA check (NumbaIRAssumptionWarning, an error under the tests'
# filterwarnings). Each call's callee inlines the family's curve kernels; Fig. 8 runs as
# fast as with the curves called directly (43-47 ms against 44-47 ms, within the noise).


#: The curve functions are compiled into each caller by LLVM (numba's ``forceinline``): as calls
#: they were ~20 % of Fig. 3c's run time (six calls per RK4 stage; ``perf record``).
_INLINED = {"forceinline": True}


def _implementation(m, index):
    table = _IMPLEMENTATIONS.get(getattr(m, "instance_class", None))
    return None if table is None else table[index]


@overload(active_force_length, jit_options=_INLINED)
def _ov_active(delta_l, m):
    return _implementation(m, 0)


@overload(active_force_length_slope, jit_options=_INLINED)
def _ov_active_slope(delta_l, m):
    return _implementation(m, 1)


@overload(passive_force_length, jit_options=_INLINED)
def _ov_passive(delta_l, m):
    return _implementation(m, 2)


@overload(passive_force_length_slope, jit_options=_INLINED)
def _ov_passive_slope(delta_l, m):
    return _implementation(m, 3)


@overload(passive_force_length_integral, jit_options=_INLINED)
def _ov_passive_integral(delta_l, m):
    return _implementation(m, 4)


@overload(force_velocity, jit_options=_INLINED)
def _ov_velocity(v, m):
    return _implementation(m, 5)


@overload(force_velocity_slope, jit_options=_INLINED)
def _ov_velocity_slope(v, side, m):
    return _implementation(m, 6)
