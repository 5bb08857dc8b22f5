"""Smooth segmented quintic Bézier curves, as OpenSim builds and evaluates them.

OpenSim's Millard 2012 curves (``ActiveForceLengthCurve``, ``ForceVelocityCurve``,
``FiberForceLengthCurve``, ``TendonForceLengthCurve``) are each a chain of quintic Bézier
segments (Millard et al. 2013, J Biomech Eng 135:021005; OpenSim's
``SegmentedQuinticBezierToolkit`` and ``SmoothSegmentedFunction``). This module redoes
both halves in the same arithmetic:

* building: :func:`corner_control_points` is ``calcQuinticBezierCornerControlPoints``
  (the six control points of one "corner" between two points with given slopes;
  control points 1 = 2 and 3 = 4, so the curvature is zero at both ends and the chain is
  C2 across segment joins); :class:`SegmentedCurve` holds the chain with its end values
  and slopes (``SmoothSegmentedFunction``'s constructor arguments);
* evaluating (compiled): x(u) and y(u) are quintic polynomials of the curve parameter
  u in [0, 1]; at a given x the segment is found as ``calcIndex`` does, u is solved from
  x(u) = x by Newton's method safeguarded by bisection (OpenSim: Newton from a spline
  guess, to the same tolerance |x(u) − x| <= 100 ε), then y = y(u) and
  dy/dx = (dy/du)/(dx/du). Outside [x0, x1] the curve continues as the straight line
  through its end with the end slope, as OpenSim's does.

The integral ∫ y dx is exact here: on a segment it is ∫ y(u) x'(u) du, a polynomial of
degree 10 in u (OpenSim integrates numerically and fits a spline to the result).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from antagonist._jit import array_kernel

__all__ = ["SegmentedCurve", "corner_control_points", "scale_curviness", "segmented_curve", "segmented_kernel"]

#: OpenSim's tolerance on |x(u) − x| when solving for u (``UTOL``, 100 ε).
U_TOLERANCE = np.finfo(float).eps * 1e2
_ROOT_EPS = math.sqrt(np.finfo(float).eps)  # SimTK::Eps is the double epsilon
_BINOMIAL = (1.0, 5.0, 10.0, 10.0, 5.0, 1.0)


def scale_curviness(curviness: float) -> float:
    """OpenSim's map of a curviness in [0, 1] to the corner parameter in [0.1, 0.9]."""
    return 0.1 + 0.8 * curviness


def corner_control_points(x0, y0, dydx0, x1, y1, dydx1, curviness):
    """The control points ((x0..x5), (y0..y5)) of a corner from (x0, y0) with slope
    ``dydx0`` to (x1, y1) with slope ``dydx1``; ``curviness`` in [0, 1] is already scaled
    (:func:`scale_curviness`). ``calcQuinticBezierCornerControlPoints``, same arithmetic."""
    parallel = abs(dydx0 - dydx1) <= _ROOT_EPS
    x_c = (x1 + x0) / 2 if parallel else (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    y_c = (x_c - x1) * dydx1 + y1
    x0_mid, y0_mid = x0 + curviness * (x_c - x0), y0 + curviness * (y_c - y0)
    x1_mid, y1_mid = x1 + curviness * (x_c - x1), y1 + curviness * (y_c - y1)
    return (x0, x0_mid, x0_mid, x1_mid, x1_mid, x1), (y0, y0_mid, y0_mid, y1_mid, y1_mid, y1)


class SegmentedCurve(NamedTuple):
    """A chain of quintic Bézier segments and its linear continuation outside [x0, x1].

    ``x``, ``y``: control points, shape (segments, 6); ``ends``: (x0, x1, y0, y1, dydx0,
    dydx1); ``area``: shape (segments, 11), the power-basis coefficients (u⁰ first) of
    ∫₀ᵘ y x' du on each segment, plus in column 0 the integral from x0 to the segment's start.
    """

    x: np.ndarray
    y: np.ndarray
    ends: tuple[float, float, float, float, float, float]
    area: np.ndarray


def _power_basis(points) -> np.ndarray:
    """Coefficients (u⁰ first) of the quintic Bézier polynomial with these control points."""
    out = np.zeros(6)
    for i, p in enumerate(points):
        # C(5,i) u^i (1-u)^(5-i) = C(5,i) Σ_k C(5-i,k) (-1)^k u^(i+k)
        for k in range(6 - i):
            out[i + k] += p * _BINOMIAL[i] * math.comb(5 - i, k) * (-1.0) ** k
    return out


def segmented_curve(corners, ends) -> SegmentedCurve:
    """The :class:`SegmentedCurve` of a list of corners (from :func:`corner_control_points`)."""
    x = np.array([c[0] for c in corners], dtype=float)
    y = np.array([c[1] for c in corners], dtype=float)
    area = np.zeros((len(corners), 11))
    start = 0.0
    for s in range(len(corners)):
        py, px = _power_basis(y[s]), _power_basis(x[s])
        integrand = np.polynomial.polynomial.polymul(py, np.polynomial.polynomial.polyder(px))
        coefficients = np.polynomial.polynomial.polyint(integrand)  # zero constant term
        area[s, 1 : coefficients.size] = coefficients[1:]
        area[s, 0] = start
        start += float(np.sum(coefficients))
    for a in (x, y, area):
        a.setflags(write=False)
    return SegmentedCurve(x, y, tuple(float(e) for e in ends), area)


@array_kernel
def _bezier(u, p, s, order):
    """d^order/du^order of the quintic with control points p[s, 0..5] (order 0 or 1).

    ``calcQuinticBezierCurveDerivU``, term for term.
    """
    p0, p1, p2, p3, p4, p5 = p[s, 0], p[s, 1], p[s, 2], p[s, 3], p[s, 4], p[s, 5]
    if order == 0:
        u4 = u
        u3 = u4 * u
        u2 = u3 * u
        u1 = u2 * u
        u0 = u1 * u
        t2 = u1 * 5.0
        t3 = u2 * 10.0
        t4 = u3 * 10.0
        t5 = u4 * 5.0
        t9 = u0 * 5.0
        t10 = u1 * 20.0
        t11 = u2 * 30.0
        t15 = u0 * 10.0
        return (
            p0 * (u0 * (-1.0) + t2 - t3 + t4 - t5 + 1.0)
            + p1 * (t9 - t10 + t11 + u3 * (-20.0) + t5)
            + p2 * (-t15 + u1 * 30.0 - t11 + t4)
            + p3 * (t15 - t10 + t3)
            + p4 * (-t9 + t2)
            + p5 * u0 * 1.0
        )
    t1 = u * u
    t2 = t1 * t1
    t4 = t1 * u
    t5 = t4 * 20.0
    t6 = t1 * 30.0
    t7 = u * 20.0
    t10 = t2 * 25.0
    t11 = t4 * 80.0
    t12 = t1 * 90.0
    t16 = t2 * 50.0
    return (
        p0 * (t2 * (-5.0) + t5 - t6 + t7 - 5.0)
        + p1 * (t10 - t11 + t12 + u * (-40.0) + 5.0)
        + p2 * (-t16 + t4 * 120.0 - t12 + t7)
        + p3 * (t16 - t11 + t6)
        + p4 * (-t10 + t5)
        + p5 * t2 * 5.0
    )


@array_kernel
def _solve_u(x, px, s):
    """The u in [0, 1] with x(u) = x on segment s (x(u) increases along every segment built here)."""
    lo, hi = 0.0, 1.0
    u = (x - px[s, 0]) / (px[s, 5] - px[s, 0])
    u = min(max(u, 0.0), 1.0)
    for _ in range(200):
        f = _bezier(u, px, s, 0) - x
        if abs(f) <= U_TOLERANCE:
            break
        if f > 0.0:
            hi = u
        else:
            lo = u
        df = _bezier(u, px, s, 1)
        step = u - f / df if df > 0.0 else -1.0
        if not (lo < step < hi):
            step = 0.5 * (lo + hi)
        if step == u:
            break
        u = step
    return u


@array_kernel
def segmented_kernel(x, curve_x, curve_y, ends, area, order):
    """A :class:`SegmentedCurve` (passed as its fields) at x: ``order`` 0 the value, 1 dy/dx,
    -1 the integral ∫ y dx from x0 (linear continuation included outside [x0, x1])."""
    x0, x1, y0, y1, dydx0, dydx1 = ends
    n = curve_x.shape[0]
    if x < x0:
        if order == 1:
            return dydx0
        if order == 0:
            return y0 + dydx0 * (x - x0)
        d = x - x0
        return y0 * d + 0.5 * dydx0 * d * d
    if x > x1:
        if order == 1:
            return dydx1
        if order == 0:
            return y1 + dydx1 * (x - x1)
        d = x - x1
        return area[n - 1, 0] + _area(1.0, area, n - 1) + y1 * d + 0.5 * dydx1 * d * d
    s = n - 1  # x == x1: the last segment (calcIndex)
    for i in range(n):
        if curve_x[i, 0] <= x < curve_x[i, 5]:
            s = i
            break
    u = _solve_u(x, curve_x, s)
    if order == 0:
        return _bezier(u, curve_y, s, 0)
    if order == 1:
        return _bezier(u, curve_y, s, 1) / _bezier(u, curve_x, s, 1)
    return area[s, 0] + _area(u, area, s)


@array_kernel
def _area(u, area, s):
    """∫₀ᵘ y x' du on segment s (Horner over the power-basis coefficients 1..10)."""
    total = 0.0
    for k in range(10, 0, -1):
        total = total * u + area[s, k]
    return total * u
