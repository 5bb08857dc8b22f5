"""A compliant tendon in series with each muscle's contractile element.

The paper's muscles are rigid-tendon: the length deviation ΔL of eq. (1) is the fibre's
(``model = "rigid"``, the default, so every result of the paper is unchanged). With
``model = "degroote2016"`` each muscle is a contractile element (the fibre, eqs. 2-5) in
series with an elastic tendon, and the fibre's length deviation ΔL_f becomes a state:

* the musculotendon deviation is eq. (1)'s, ΔL_mt,1 = L_off,1 + r α, ΔL_mt,2 = L_off,2 − r α;
* the tendon's stretch is e = ΔL_mt − ΔL_f, its normalised length l̃_T = 1 + e / L_TS
  (L_TS the tendon slack length: ΔL_f = ΔL_mt leaves the tendon at slack);
* the tendon force is F_T = F_max f_T(l̃_T), with De Groote et al. (2016)'s curve in the
  form OpenSim 4.6's ``DeGrooteFregly2016Muscle`` evaluates it (zero at slack):
  f_T(l̃) = c1 (exp(k_T (l̃ − 1)) − 1), c1 = 0.2, k_T = ln((1 + c1)/c1) / ε0, so that
  f_T(1 + ε0) = 1 (ε0, ``strain_at_one_norm_force``: 0.049 in OpenSim and De Groote 2016);
* the fibre carries the same force: F_T = F_max (a F_La(ΔL_f) F_V(V_f) + F_Lp(ΔL_f) − β V_f / V_max),
  with De Groote's fibre damping β (V_f the fibre's shortening velocity).

The last line is an implicit equation for V_f. Solved explicitly (V_f = F_V⁻¹(...)) it is
undefined where a F_La = 0 (a1 = 0 in Fig. 3 low, zero activations from inhibition or
clipping, F_La = 0 outside |ΔL_f| < w_L0); with the damping β > 0 its right-hand side is
strictly decreasing in V_f (F_V decreases, the damping term too), so it has exactly one
root for every state, activation and tendon force, which :func:`fibre_velocity_kernel`
finds by a safeguarded Newton iteration (bisection where Newton would leave the bracket).
The fibre state's rate is dΔL_f/dt = −V_f.

The fibre mode is stiff: its rate is −(k_m + k_t) / (F_max (a F_La |F_V'| + β / V_max))
(k_m, k_t the fibre's and tendon's stiffness), hundreds to thousands per second with a > 0
and far more where only the damping holds the fibre (a F_La = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from antagonist._jit import kernel
from antagonist.model.curves.families import (
    active_force_length,
    active_force_length_slope,
    force_velocity,
    force_velocity_slope,
    passive_force_length,
    passive_force_length_slope,
)
from antagonist.model.muscle import force_length_passive_kernel, force_length_passive_slope_kernel
from antagonist.model.states import StateDecl
from antagonist.validation import Bounds, Validated, param

__all__ = [
    "TENDON_C1",
    "TENDON_MODELS",
    "Tendon",
    "TendonConstants",
    "fibre_equilibrium_kernel",
    "fibre_mode_bound",
    "fibre_velocity_kernel",
    "series_stiffness_kernel",
    "tendon_force_kernel",
    "tendon_force_multiplier_kernel",
    "tendon_force_multiplier_slope_kernel",
    "tendon_states",
    "tendon_stiffness_kernel",
    "tendon_unit_kernel",
]

#: Model names and the code the kernels see.
TENDON_MODELS = {"rigid": 0.0, "degroote2016": 1.0}

#: c1 of De Groote et al. (2016)'s tendon curve (OpenSim DeGrooteFregly2016Muscle).
TENDON_C1 = 0.2

#: Bounds of a fibre length deviation state [m]: a metre either way is far past any
#: muscle of the plant (MuscleParams.l_off is within (-1, 1) m).
FIBRE_RANGE = 1.0

_ITERATIONS = 100


@dataclass(frozen=True)
class Tendon(Validated):
    """The tendons of both muscles (off by default: rigid, as in the paper)."""

    model: str = param(
        "rigid",
        doc="'rigid' (ΔL is the fibre's, the paper) or 'degroote2016' (an elastic tendon in series)",
        choices=tuple(TENDON_MODELS),
    )
    slack_length: float = param(
        0.1,
        unit="m",
        source="our choice (docs/model.md, compliant tendon)",
        doc="tendon slack length L_TS",
        bounds=Bounds(gt=0.0, le=10.0),
    )
    strain_at_one_norm_force: float = param(
        0.049,
        unit="",
        source="De Groote et al. 2016; OpenSim DeGrooteFregly2016Muscle",
        doc="tendon strain ε0 at the maximal isometric force (smaller: stiffer)",
        bounds=Bounds(ge=1e-6, le=1.0),
    )
    fibre_damping: float = param(
        0.01,
        unit="",
        source="De Groote et al. 2016",
        doc="fibre damping β, in F_max per V_max of fibre velocity",
        bounds=Bounds(ge=1e-9, le=10.0),
    )

    @property
    def enabled(self) -> bool:
        return self.model != "rigid"

    @property
    def shape(self) -> float:
        """k_T = ln((1 + c1)/c1) / ε0 (OpenSim's ``m_kT``)."""
        return math.log((1.0 + TENDON_C1) / TENDON_C1) / self.strain_at_one_norm_force

    def constants(self) -> TendonConstants:
        return TendonConstants(TENDON_MODELS[self.model], self.slack_length, self.shape, self.fibre_damping)


class TendonConstants(NamedTuple):
    """:class:`Tendon` as the kernels see it (``model`` as its code, ``k_t`` the curve's shape k_T)."""

    model: float
    slack_length: float
    k_t: float
    damping: float


@kernel
def tendon_force_multiplier_kernel(l_norm, k_t):
    """f_T(l̃_T) = c1 (exp(k_T (l̃_T − 1)) − 1) [-]: 0 at slack, 1 at l̃_T = 1 + ε0."""
    return TENDON_C1 * (math.exp(k_t * (l_norm - 1.0)) - 1.0)


@kernel
def tendon_force_multiplier_slope_kernel(l_norm, k_t):
    """df_T/dl̃_T [-]."""
    return TENDON_C1 * k_t * math.exp(k_t * (l_norm - 1.0))


@kernel
def tendon_force_kernel(stretch, tc):
    """f_T [-] (tendon force / F_max) at a stretch e = ΔL_mt − ΔL_f [m] past slack."""
    return tendon_force_multiplier_kernel(1.0 + stretch / tc.slack_length, tc.k_t)


@kernel
def tendon_stiffness_kernel(stretch, tc):
    """dF_T/de / F_max [1/m]: OpenSim's ``calcTendonStiffness`` divided by F_max."""
    return tendon_force_multiplier_slope_kernel(1.0 + stretch / tc.slack_length, tc.k_t) / tc.slack_length


@kernel
def _stretch_at_force(f, tc):
    """The stretch e [m] at which the tendon carries f_T = f (f > −c1)."""
    return tc.slack_length * math.log1p(f / TENDON_C1) / tc.k_t


@kernel
def fibre_velocity_kernel(delta_f, f_t, a, m, tc):
    """The fibre's shortening velocity V_f [m/s] at which it carries the tendon force f_T (/F_max).

    Solves a F_La(ΔL_f) F_V(V) + F_Lp(ΔL_f) − β V / V_max = f_T for V: its left side is
    strictly decreasing in V, so the root is unique; it lies in [0, V_max g0/β] when
    g0 (the left side minus f_T at V = 0) is positive, in [V_max g0/β, 0] otherwise.
    Newton's iteration from the root of the tangent at V = 0, kept inside the bracket
    by bisection, stops when a step changes V by less than 1e-13 of it.
    """
    act = a * active_force_length(delta_f, m)
    g0 = act + passive_force_length(delta_f, m) - f_t
    if g0 == 0.0:
        return 0.0
    beta = tc.damping / m.v_max
    side = 1.0 if g0 > 0.0 else -1.0
    if g0 > 0.0:
        lo, hi = 0.0, g0 / beta
    else:
        lo, hi = g0 / beta, 0.0
    v = g0 / (beta - act * force_velocity_slope(0.0, side, m))
    for _ in range(_ITERATIONS):
        g = act * force_velocity(v, m) - beta * v + g0 - act
        if g == 0.0:
            return v
        if g > 0.0:
            lo = v
        else:
            hi = v
        dg = act * force_velocity_slope(v, side, m) - beta
        step = g / dg
        new = v - step
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - v) <= 1e-13 * abs(new) or new == v:
            return new
        v = new
    return v


@kernel
def fibre_equilibrium_kernel(delta_mt, a, m, tc):
    """The fibre length deviation ΔL_f [m] at rest (V_f = 0) in balance with the tendon.

    Solves a F_La(ΔL_f) + F_Lp(ΔL_f) = f_T(ΔL_mt − ΔL_f): the residual is ≥ 0 at
    ΔL_f = ΔL_mt (tendon slack) and ≤ 0 where the tendon carries a + F_Lp(ΔL_mt), so a
    root lies between; safeguarded Newton as in :func:`fibre_velocity_kernel`. The root is
    unique where k_m + k_t > 0 (the tendon stiffer than the fibre's descending limb).
    """
    hi = delta_mt
    lo = delta_mt - _stretch_at_force(a + passive_force_length(delta_mt, m), tc)
    x = hi
    for _ in range(_ITERATIONS):
        fibre = a * active_force_length(x, m) + passive_force_length(x, m)
        h = fibre - tendon_force_kernel(delta_mt - x, tc)
        if h == 0.0:
            return x
        if h > 0.0:
            hi = x
        else:
            lo = x
        dh = a * active_force_length_slope(x, m) + passive_force_length_slope(x, m)
        dh += tendon_stiffness_kernel(delta_mt - x, tc)
        new = x - h / dh if dh > 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - x) <= 1e-15 * (abs(new) + tc.slack_length) or new == x:
            return new
        x = new
    return x


@kernel
def series_stiffness_kernel(delta_f, stretch, v, a, m, tc):
    """dF_T/dΔL_mt [N/m] of one muscle-tendon unit with its fibre at rest: k_m k_t / (k_m + k_t).

    k_m = F_max (a F_La'(ΔL_f) F_V(V_f) + F_Lp'(ΔL_f)) is the fibre's stiffness at its
    velocity V_f, k_t = F_max f_T'(l̃_T) / L_TS the tendon's; at the fibre's equilibrium
    (V_f = 0, F_V = 1) this is the derivative of the unit's equilibrium force.
    """
    k_m = a * active_force_length_slope(delta_f, m) * force_velocity(v, m)
    k_m += passive_force_length_slope(delta_f, m)
    k_t = tendon_stiffness_kernel(stretch, tc)
    return m.f_max * k_m * k_t / (k_m + k_t)


def tendon_states() -> tuple[StateDecl, ...]:
    """The part's states: each fibre's length deviation, starting at rest with its tendon (NaN)."""
    nan = float("nan")
    return (
        StateDecl("fibre1", "m", nan, -FIBRE_RANGE, FIBRE_RANGE, "fibre length deviation ΔL_f of the extensor M1"),
        StateDecl("fibre2", "m", nan, -FIBRE_RANGE, FIBRE_RANGE, "fibre length deviation ΔL_f of the flexor M2"),
    )


@kernel
def tendon_unit_kernel(delta_mt, delta_f, a, m, tc):
    """(F_T [N], V_f [m/s]) of one muscle-tendon unit at ΔL_mt, its fibre state ΔL_f and activation a."""
    f_t = tendon_force_kernel(delta_mt - delta_f, tc)
    return m.f_max * f_t, fibre_velocity_kernel(delta_f, f_t, a, m, tc)


def _unit_mode(m, tendon: Tendon, delta_max: float) -> tuple[float, float]:
    passive = force_length_passive_kernel(delta_max, m.k_p, m.p_l0)
    k_m = 2.0 / m.w_l0 + force_length_passive_slope_kernel(delta_max, m.k_p, m.p_l0)
    f_ref = m.n_n + (m.n_n - 1.0) / (7.56 * m.k_v) + passive
    k_t = tendon.shape * (f_ref + TENDON_C1) / tendon.slack_length
    return m.f_max * (k_m + k_t), m.f_max * tendon.fibre_damping / m.v_max


def fibre_mode_bound(plant, angle_range: tuple[float, float]) -> tuple[float, float]:
    """(k, c) of the fibre mode c dΔL_f/dt = −k ΔL_f at its stiffest, for an up-front step check.

    The mode's rate is (k_m + k_t) / (F_max (a F_La |F_V'| + β/V_max)); its worst case is
    a F_La = 0 (only the damping c = F_max β / V_max holds the fibre) with the stiffest
    fibre and tendon a unit can reach over ``angle_range`` [rad] of ``plant`` (a
    PlantParams), at its largest musculotendon deviation Δ: k_m ≤ F_max (2/w_L0 + F_Lp'(Δ)),
    and k_t at the force of a fully active lengthening fibre, F_max (N_n + (N_n − 1)/(7.56 K_v)
    + F_Lp(Δ)). Of the two muscles, the faster mode. [N/m, N s/m]
    """
    r, (lo, hi) = plant.joint.radius, angle_range
    modes = [
        _unit_mode(plant.extensor, plant.tendon, plant.extensor.l_off + r * hi),
        _unit_mode(plant.flexor, plant.tendon, plant.flexor.l_off - r * lo),
    ]
    return max(modes, key=lambda kc: kc[0] / kc[1])
