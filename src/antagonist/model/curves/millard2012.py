"""Millard et al. (2013)'s muscle curves with OpenSim 4.6's default parameters.

The curves of OpenSim's ``Millard2012EquilibriumMuscle`` as its default-constructed
``ActiveForceLengthCurve``, ``ForceVelocityCurve``, ``FiberForceLengthCurve`` and
``TendonForceLengthCurve`` build them (``SmoothSegmentedFunctionFactory``: the
constructions below follow its ``createFiber...``/``createTendon...`` functions step by
step), evaluated as :mod:`antagonist.model.curves.bezier` describes. Source: Millard,
Uchida, Seth & Delp (2013), "Flexing computational muscle: modeling and simulation of
musculotendon dynamics", J Biomech Eng 135(2):021005; OpenSim 4.6,
``OpenSim/Actuators/*Curve.cpp`` and ``OpenSim/Common/SmoothSegmentedFunctionFactory.cpp``.

Arguments are normalised: fibre length l̃ = length / L0 (optimal fibre length), fibre
velocity ṽ = lengthening speed / V_max in [-1, 1] (OpenSim's ``max_contraction_velocity``
times L0 is V_max), tendon length l̃_T = length / tendon slack length. Values are
normalised forces (force / F_max). ``tests/test_curve_families.py`` checks every value,
slope and integral against OpenSim's ``calcValue``/``calcDerivative``/``calcIntegral``.
"""

from __future__ import annotations

from antagonist._jit import elementwise, kernel
from antagonist.model.curves.bezier import corner_control_points, scale_curviness, segmented_curve, segmented_kernel

__all__ = [
    "ACTIVE",
    "FIBER",
    "TENDON",
    "VELOCITY",
    "active_force_length",
    "active_force_length_kernel",
    "active_force_length_slope",
    "active_force_length_slope_kernel",
    "fiber_force_length",
    "fiber_force_length_integral",
    "fiber_force_length_integral_kernel",
    "fiber_force_length_kernel",
    "fiber_force_length_slope",
    "fiber_force_length_slope_kernel",
    "force_velocity",
    "force_velocity_kernel",
    "force_velocity_slope",
    "force_velocity_slope_kernel",
    "tendon_force_length",
    "tendon_force_length_integral",
    "tendon_force_length_integral_kernel",
    "tendon_force_length_kernel",
    "tendon_force_length_slope",
    "tendon_force_length_slope_kernel",
]


def _active_curve(x0=0.47 - 0.0259, x1=0.73, x2=1.0, x3=1.8123, ylow=0.1, dydx=0.8616, curviness=1.0):
    """``createFiberActiveForceLengthCurve`` with ``ActiveForceLengthCurve``'s defaults
    (min/transition/max active lengths 0.4441, 0.73, 1.8123; minimum value 0.1; shallow
    ascending slope 0.8616; curviness 1)."""
    c = scale_curviness(curviness)
    x_delta = 0.05 * x2
    xs = x2 - x_delta
    y0, dydx0 = 0.0, 0.0
    y1 = 1 - dydx * (xs - x1)
    dydx01 = 1.25 * (y1 - y0) / (x1 - x0)
    x01, y01 = x0 + 0.5 * (x1 - x0), y0 + 0.5 * (y1 - y0)
    x1s, y1s, dydx1s = x1 + 0.5 * (xs - x1), y1 + 0.5 * (1 - y1), dydx
    y2, dydx2, y3, dydx3 = 1.0, 0.0, 0.0, 0.0
    x23 = (x2 + x_delta) + 0.5 * (x3 - (x2 + x_delta))
    y23 = y2 + 0.5 * (y3 - y2)
    dydx23 = (y3 - y2) / ((x3 - x_delta) - (x2 + x_delta))
    corners = [
        corner_control_points(x0, ylow, dydx0, x01, y01, dydx01, c),
        corner_control_points(x01, y01, dydx01, x1s, y1s, dydx1s, c),
        corner_control_points(x1s, y1s, dydx1s, x2, y2, dydx2, c),
        corner_control_points(x2, y2, dydx2, x23, y23, dydx23, c),
        corner_control_points(x23, y23, dydx23, x3, ylow, dydx3, c),
    ]
    return segmented_curve(corners, (x0, x3, ylow, ylow, 0.0, 0.0))


def _velocity_curve(fmax_e=1.4, dydx_c=0.0, dydx_near_c=0.25, dydx_iso=5.0, dydx_e=0.0, dydx_near_e=0.15,
                    conc_curviness=0.6, ecc_curviness=0.9):  # fmt: skip
    """``createFiberForceVelocityCurve`` with ``ForceVelocityCurve``'s defaults."""
    c_c, c_e = scale_curviness(conc_curviness), scale_curviness(ecc_curviness)
    x_c, y_c = -1.0, 0.0
    x_near_c = -0.9
    y_near_c = y_c + 0.5 * dydx_near_c * (x_near_c - x_c) + 0.5 * dydx_c * (x_near_c - x_c)
    x_iso, y_iso = 0.0, 1.0
    x_e, y_e = 1.0, fmax_e
    x_near_e = 0.9
    y_near_e = y_e + 0.5 * dydx_near_e * (x_near_e - x_e) + 0.5 * dydx_e * (x_near_e - x_e)
    corners = [
        corner_control_points(x_c, y_c, dydx_c, x_near_c, y_near_c, dydx_near_c, c_c),
        corner_control_points(x_near_c, y_near_c, dydx_near_c, x_iso, y_iso, dydx_iso, c_c),
        corner_control_points(x_iso, y_iso, dydx_iso, x_near_e, y_near_e, dydx_near_e, c_e),
        corner_control_points(x_near_e, y_near_e, dydx_near_e, x_e, y_e, dydx_e, c_e),
    ]
    return segmented_curve(corners, (x_c, x_e, y_c, y_e, dydx_c, dydx_e))


def _fiber_curve(e_zero=0.0, e_iso=0.7, k_low=0.2, k_iso=2.0 / 0.7, curviness=0.75):
    """``createFiberForceLengthCurve`` with ``FiberForceLengthCurve``'s defaults (strain
    0 at zero force and 0.7 at one; the "fitted" stiffnesses 0.2 and 2/0.7; curviness 0.75)."""
    c = scale_curviness(curviness)
    x_zero, y_zero = 1 + e_zero, 0.0
    x_iso, y_iso = 1 + e_iso, 1.0
    delta_x = min(0.1 * (1.0 / k_iso), 0.1 * (x_iso - x_zero))
    x_low = x_zero + delta_x
    x_foot = x_zero + 0.5 * (x_low - x_zero)
    y_low = 0.0 + k_low * (x_low - x_foot)
    corners = [
        corner_control_points(x_zero, y_zero, 0, x_low, y_low, k_low, c),
        corner_control_points(x_low, y_low, k_low, x_iso, y_iso, k_iso, c),
    ]
    return segmented_curve(corners, (x_zero, x_iso, y_zero, y_iso, 0.0, k_iso))


def _tendon_curve(e_iso=0.049, k_iso=1.375 / 0.049, f_toe=2.0 / 3.0, curviness=0.5):
    """``createTendonForceLengthCurve`` with ``TendonForceLengthCurve``'s defaults (strain
    0.049 at one normalised force; the "fitted" stiffness 1.375/0.049, toe force 2/3, curviness 0.5)."""
    c = scale_curviness(curviness)
    x0, y0, dydx0 = 1.0, 0.0, 0.0
    x_iso, y_iso, dydx_iso = 1.0 + e_iso, 1.0, k_iso
    y_toe = f_toe
    x_toe = (y_toe - 1) / k_iso + x_iso
    x_foot, y_foot = 1.0 + (x_toe - 1.0) / 10.0, 0.0
    y_toe_mid = y_toe * 0.5
    x_toe_mid = (y_toe_mid - y_iso) / k_iso + x_iso
    dydx_toe_mid = (y_toe_mid - y_foot) / (x_toe_mid - x_foot)
    x_toe_ctrl = x_foot + 0.5 * (x_toe_mid - x_foot)
    y_toe_ctrl = y_foot + dydx_toe_mid * (x_toe_ctrl - x_foot)
    corners = [
        corner_control_points(x0, y0, dydx0, x_toe_ctrl, y_toe_ctrl, dydx_toe_mid, c),
        corner_control_points(x_toe_ctrl, y_toe_ctrl, dydx_toe_mid, x_toe, y_toe, dydx_iso, c),
    ]
    return segmented_curve(corners, (x0, x_toe, y0, y_toe, dydx0, dydx_iso))


#: The four curves (:class:`~antagonist.model.curves.bezier.SegmentedCurve`).
ACTIVE, VELOCITY, FIBER, TENDON = _active_curve(), _velocity_curve(), _fiber_curve(), _tendon_curve()
# numba freezes module-level arrays and tuples into the compiled code as constants.
_AX, _AY, _AE, _AA = ACTIVE
_VX, _VY, _VE, _VA = VELOCITY
_FX, _FY, _FE, _FA = FIBER
_TX, _TY, _TE, _TA = TENDON


@kernel
def active_force_length_kernel(l_norm):
    """Active force-length multiplier at normalised fibre length l̃ [-]; 0.1 outside [0.4441, 1.8123]."""
    return segmented_kernel(l_norm, _AX, _AY, _AE, _AA, 0)


@kernel
def active_force_length_slope_kernel(l_norm):
    """d/dl̃ of :func:`active_force_length_kernel` [-]."""
    return segmented_kernel(l_norm, _AX, _AY, _AE, _AA, 1)


@kernel
def force_velocity_kernel(v_norm):
    """Force-velocity multiplier at ṽ (positive lengthening) [-]: 0 at ṽ <= -1, 1 at 0, 1.4 at ṽ >= 1."""
    return segmented_kernel(v_norm, _VX, _VY, _VE, _VA, 0)


@kernel
def force_velocity_slope_kernel(v_norm):
    """d/dṽ of :func:`force_velocity_kernel` [-] (5 at ṽ = 0)."""
    return segmented_kernel(v_norm, _VX, _VY, _VE, _VA, 1)


@kernel
def fiber_force_length_kernel(l_norm):
    """Passive fibre force-length multiplier at l̃ [-]: 0 up to l̃ = 1, 1 at l̃ = 1.7, linear beyond."""
    return segmented_kernel(l_norm, _FX, _FY, _FE, _FA, 0)


@kernel
def fiber_force_length_slope_kernel(l_norm):
    """d/dl̃ of :func:`fiber_force_length_kernel` [-]."""
    return segmented_kernel(l_norm, _FX, _FY, _FE, _FA, 1)


@kernel
def fiber_force_length_integral_kernel(l_norm):
    """∫ of :func:`fiber_force_length_kernel` from l̃ = 1 (where it leaves 0) to l̃ [-]."""
    return segmented_kernel(l_norm, _FX, _FY, _FE, _FA, -1)


@kernel
def tendon_force_length_kernel(l_norm):
    """Tendon force-length multiplier at l̃_T = length / slack length [-]: 0 up to 1, 1 at 1.049."""
    return segmented_kernel(l_norm, _TX, _TY, _TE, _TA, 0)


@kernel
def tendon_force_length_slope_kernel(l_norm):
    """d/dl̃_T of :func:`tendon_force_length_kernel` [-]."""
    return segmented_kernel(l_norm, _TX, _TY, _TE, _TA, 1)


@kernel
def tendon_force_length_integral_kernel(l_norm):
    """∫ of :func:`tendon_force_length_kernel` from l̃_T = 1 to l̃_T [-]."""
    return segmented_kernel(l_norm, _TX, _TY, _TE, _TA, -1)


active_force_length = elementwise(active_force_length_kernel)
active_force_length_slope = elementwise(active_force_length_slope_kernel)
force_velocity = elementwise(force_velocity_kernel)
force_velocity_slope = elementwise(force_velocity_slope_kernel)
fiber_force_length = elementwise(fiber_force_length_kernel)
fiber_force_length_slope = elementwise(fiber_force_length_slope_kernel)
fiber_force_length_integral = elementwise(fiber_force_length_integral_kernel)
tendon_force_length = elementwise(tendon_force_length_kernel)
tendon_force_length_slope = elementwise(tendon_force_length_slope_kernel)
tendon_force_length_integral = elementwise(tendon_force_length_integral_kernel)
