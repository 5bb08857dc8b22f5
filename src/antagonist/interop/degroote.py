"""The curves of OpenSim's ``DeGrooteFregly2016Muscle``, in numpy, to map ours onto them.

Constants as in OpenSim 4.6 (``OpenSim/Actuators/DeGrooteFregly2016Muscle.h``), which
adjusted those of De Groote et al. (2016) so that the active curve passes through (1, 1)
and the force-velocity curve through (−1, 0) and (0, 1). ``tests/test_interop_opensim.py``
checks each function against OpenSim's own. Normalised fibre length l̃ = fibre length / L0;
normalised fibre velocity ṽ = lengthening speed / (max_contraction_velocity · L0).
"""

from __future__ import annotations

import math

import numpy as np

from antagonist.model.muscle import force_length_active as _ours

__all__ = [
    "ACTIVE_CURVATURE",
    "FV_SLOPE_AT_REST",
    "active_force_length",
    "force_velocity",
    "optimal_fiber_length",
    "passive_force_length",
]

#: The active curve's three Gaussians b1 exp(−½ ((l̃ − b2) / (b3 + b4 l̃))²): (b1, b2, b3, b4).
GAUSSIANS = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0),
)
#: The passive curve's exponent kPE and the normalised length where it is 0.
PASSIVE_EXPONENT, MIN_FIBER_LENGTH = 4.0, 0.2
#: The force-velocity curve d1 ln(d2 ṽ + d3 + √((d2 ṽ + d3)² + 1)) + d4: (d1, d2, d3, d4).
FV = (-0.3211346127989808, -8.149, -0.374, 0.8825327733249912)


def active_force_length(l_norm):
    """The active force-length multiplier at l̃ (``active_force_width_scale`` 1).

    >>> round(float(active_force_length(1.0)), 12)
    1.0
    """
    x = np.asarray(l_norm, dtype=float)
    return sum(b1 * np.exp(-0.5 * ((x - b2) / (b3 + b4 * x)) ** 2) for b1, b2, b3, b4 in GAUSSIANS)


def _curvature_at_one() -> float:
    total = 0.0
    for b1, b2, b3, b4 in GAUSSIANS:
        s = b3 + b4
        u, du, d2u = (1 - b2) / s, (b3 + b4 * b2) / s**2, -2 * b4 * (b3 + b4 * b2) / s**3
        total += b1 * math.exp(-0.5 * u * u) * (u * u * du * du - du * du - u * d2u)
    return total


#: d²f/dl̃² of the active curve at l̃ = 1 (≈ −11.749), in closed form.
ACTIVE_CURVATURE = _curvature_at_one()


def passive_force_length(l_norm, strain):
    """The passive force-length multiplier; ``strain``: passive_fiber_strain_at_one_norm_force.

    It is 1 at l̃ = 1 + strain, and 1/(e⁴ − ...) ≈ 0.0183 at l̃ = 1 whatever the strain.
    """
    offset = math.exp(PASSIVE_EXPONENT * (MIN_FIBER_LENGTH - 1.0) / strain)
    x = np.asarray(l_norm, dtype=float)
    return (np.exp(PASSIVE_EXPONENT * (x - 1.0) / strain) - offset) / (math.exp(PASSIVE_EXPONENT) - offset)


def force_velocity(v_norm):
    """The force-velocity multiplier at ṽ in [−1, 1] (positive = lengthening)."""
    d1, d2, d3, d4 = FV
    t = d2 * np.asarray(v_norm, dtype=float) + d3
    return d1 * np.log(t + np.sqrt(t * t + 1.0)) + d4


#: dF_V/dṽ at ṽ = 0 (≈ 2.45): the force-velocity slope at rest, per max_contraction_velocity.
FV_SLOPE_AT_REST = FV[0] * FV[1] / math.hypot(FV[2], 1.0)


def optimal_fiber_length(w_l0: float, delta_l, fit: str = "range") -> float:
    """The L0 [m] that maps our active curve 1 − (ΔL/w_L0)² onto DeGroote's, with l̃ = 1 + ΔL/L0.

    ``fit="range"``: the least RMS difference of the two over the length deviations
    ``delta_l`` [m] (those a muscle goes through); ``"curvature"``: the same curvature at
    ΔL = 0, L0 = w_L0 √(−f''(1)/2) (``delta_l`` unused).
    """
    if fit == "curvature":
        return w_l0 * math.sqrt(-ACTIVE_CURVATURE / 2.0)
    from scipy.optimize import minimize_scalar

    dl = np.asarray(delta_l, dtype=float)
    ours = _ours(dl, w_l0)

    def rms(ratio):  # of L0 / w_L0
        return float(np.sqrt(np.mean((active_force_length(1.0 + dl / (ratio * w_l0)) - ours) ** 2)))

    grid = np.linspace(0.5, 5.0, 91)
    best = int(np.argmin([rms(x) for x in grid]))
    bounds = (grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)])
    return float(minimize_scalar(rms, bounds=bounds, method="bounded", options={"xatol": 1e-9}).x) * w_l0
