"""Hill-type muscle curves, eqs. (3)-(5), and their slopes.

Each curve is written once, as a compiled scalar kernel (``*_kernel``) that the joint
functions and the simulation engines call; the public function of the same name without
the suffix applies that kernel elementwise to scalars or broadcast arrays (parameters
too). This module is the only place these equations are written.

Units: lengths in m, velocities in m/s, outputs normalised (force / F_max).
Sign conventions (MODEL.md 1): ``delta_l`` is the effective length deviation from the
optimal length (positive = stretched); ``v`` is the *shortening* velocity (positive =
shortening).
"""

from __future__ import annotations

from antagonist._jit import elementwise, inline_kernel, kernel

__all__ = [
    "LENGTHENING_CURVE_FACTOR",
    "force_length_active",
    "force_length_active_kernel",
    "force_length_active_slope",
    "force_length_active_slope_kernel",
    "force_length_passive",
    "force_length_passive_integral_kernel",
    "force_length_passive_kernel",
    "force_length_passive_slope",
    "force_length_passive_slope_kernel",
    "force_velocity",
    "force_velocity_kernel",
    "force_velocity_slope",
    "force_velocity_slope_kernel",
]

#: The constant 7.56 of the lengthening branch of eq. (5), as printed.
LENGTHENING_CURVE_FACTOR = 7.56


@inline_kernel
def force_length_active_kernel(delta_l, w_l0):
    """Active force-length curve F_La, eq. (3).

    Parameters
    ----------
    delta_l : array_like
        Effective length deviation ΔL_eff [m].
    w_l0 : array_like
        Half width of the curve w·L0 [m] (Table 2).

    Returns
    -------
    ndarray
        ``1 - (ΔL/w_L0)²`` where ``|ΔL| < w_L0``, else 0 [-].

    Examples
    --------
    >>> float(force_length_active(0.04, 0.08))
    0.75
    """
    if abs(delta_l) < w_l0:
        x = delta_l / w_l0
        return 1.0 - x * x
    return 0.0


@kernel
def force_length_active_slope_kernel(delta_l, w_l0):
    """d F_La / d ΔL_eff [1/m]; zero outside the curve (one-sided at its ends)."""
    if abs(delta_l) < w_l0:
        return -2.0 * delta_l / (w_l0 * w_l0)
    return 0.0


@inline_kernel
def force_length_passive_kernel(delta_l, k_p, p_l0):
    """Passive force-length curve F_Lp, eq. (4): ``K_p (ΔL/p_L0)²`` for ΔL >= 0, else 0.

    Parameters
    ----------
    delta_l : array_like
        Effective length deviation ΔL_eff [m].
    k_p : array_like
        Passive curve constant K_p [-] (Table 2).
    p_l0 : array_like
        Length scaling factor p_L0 [m] (Table 2).
    """
    if delta_l >= 0.0:
        x = delta_l / p_l0
        return k_p * x * x
    return 0.0


@kernel
def force_length_passive_integral_kernel(delta_l, k_p, p_l0):
    """∫ F_Lp dΔL from 0 [m]: K_p ΔL³ / (3 p_L0²) for ΔL >= 0, else 0 (the passive elastic energy / F_max)."""
    if delta_l >= 0.0:
        return k_p * delta_l**3 / (3.0 * p_l0 * p_l0)
    return 0.0


@kernel
def force_length_passive_slope_kernel(delta_l, k_p, p_l0):
    """d F_Lp / d ΔL_eff [1/m]."""
    if delta_l >= 0.0:
        return 2.0 * k_p * delta_l / (p_l0 * p_l0)
    return 0.0


@inline_kernel
def force_velocity_kernel(v, v_max, n_n, k_v):
    """Force-velocity curve F_V, eq. (5), clamped at 0 beyond V_max.

    Parameters
    ----------
    v : array_like
        Shortening velocity V [m/s] (positive = shortening).
    v_max : array_like
        Maximal shortening velocity V_max [m/s].
    n_n : array_like
        Normalised force reached at V = -V_max, N_n [-].
    k_v : array_like
        Curvature constant K_v [-].

    Returns
    -------
    ndarray
        F_V [-]: 1 at V = 0 (continuous there, but its slope jumps), falling to 0 at
        V = V_max and clamped at 0 beyond (the printed formula would go negative: a muscle
        never pushes); rising towards about N_n when lengthening.
    """
    if v > 0.0:
        if v >= v_max:
            return 0.0
        return (v_max - v) / (v_max + k_v * v)
    return n_n + (n_n - 1.0) * (v_max + v) / (LENGTHENING_CURVE_FACTOR * k_v * v - v_max)


@kernel
def force_velocity_slope_kernel(v, v_max, n_n, k_v, side):
    """d F_V / d V [s/m].

    The slope jumps at V = 0; ``side`` picks the one-sided value there: ``side > 0`` the
    limit from the shortening side (V -> 0+), ``side <= 0`` from the lengthening side
    (V -> 0-). Away from 0, ``side`` is ignored. Zero beyond V_max (the clamp).
    """
    if (v > 0.0) | ((v == 0.0) & (side > 0.0)):
        if v >= v_max:
            return 0.0
        d = v_max + k_v * v
        return -v_max * (1.0 + k_v) / (d * d)
    c = LENGTHENING_CURVE_FACTOR * k_v
    d = c * v - v_max
    return -(n_n - 1.0) * v_max * (1.0 + c) / (d * d)


force_length_active = elementwise(force_length_active_kernel)
force_length_active_slope = elementwise(force_length_active_slope_kernel)
force_length_passive = elementwise(force_length_passive_kernel)
force_length_passive_slope = elementwise(force_length_passive_slope_kernel)
force_velocity = elementwise(force_velocity_kernel)
force_velocity_slope = elementwise(force_velocity_slope_kernel)
