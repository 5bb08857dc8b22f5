"""Joint and endpoint stiffness and viscosity of the arm in closed form; the stiffness ellipse.

Joint stiffness (docs/model.md, "The two-joint arm"): K_q = −∂τ/∂q at fixed q̇ and
activations. With τ_j = Σ_i R_ji F_i, ∂ΔL_i/∂q_k = −R_ki and ∂V_i/∂q_k = R'_ki q̇_k,

    K_q,jk = Σ_i R_ji k_i R_ki − Σ_i R_ji b_i R'_ki q̇_k − δ_jk Σ_i R'_ji F_i,

where k_i = ∂F_i/∂ΔL_i (the muscle's own stiffness, active plus passive slope, as eq. (9)
takes it per muscle) and b_i = ∂F_i/∂V_i. With constant arms this is R diag(k) Rᵀ; at
rest (q̇ = 0) the middle term vanishes and K_q is symmetric. Joint viscosity B_q = −∂τ/∂q̇
= −R diag(b) Rᵀ (b_i < 0: B_q is positive semi-definite).

Endpoint stiffness at rest under an external force F on the hand [N] (the load; holding
it takes τ = −Jᵀ F): the hand's force on the environment is F_h = J⁻ᵀ τ, and
K_x = −∂F_h/∂x = J⁻ᵀ (K_q − H(F)) J⁻¹ with H(F)_jk = Σ_l F_l ∂²x_l/∂q_j∂q_k, the Hessian of
the hand position weighted by F (sympy-free derivation: d(J⁻ᵀ) = −J⁻ᵀ dJᵀ J⁻ᵀ and
J⁻ᵀ τ = −F). Endpoint viscosity B_x = J⁻ᵀ B_q J⁻¹.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from antagonist._jit import kernel
from antagonist.model.arm.kernels import (
    N_MUSCLES,
    jacobian_kernel,
    moment_arm_kernel,
    moment_arm_slope_kernel,
    muscle_slopes_kernel,
)

__all__ = ["StiffnessEllipse", "stiffness_ellipse"]


@kernel
def joint_stiffness_kernel(q1, q2, w1, w2, act, ac):
    """K_q = −∂τ/∂q [Nm/rad] as (K11, K12, K21, K22) (module doc)."""
    k11 = k12 = k21 = k22 = 0.0
    for i in range(N_MUSCLES):
        f, kl, kv = muscle_slopes_kernel(i, q1, q2, w1, w2, act[i], 1.0, ac)
        r1, r2 = moment_arm_kernel(0, i, q1, ac), moment_arm_kernel(1, i, q2, ac)
        d1, d2 = moment_arm_slope_kernel(0, i, q1, ac), moment_arm_slope_kernel(1, i, q2, ac)
        v1, v2 = kv * d1 * w1, kv * d2 * w2  # ∂F_i/∂V_i · ∂V_i/∂q_k
        cross = r1 * kl * r2  # once, so that K_q at rest is symmetric to the last bit
        k11 += r1 * kl * r1 - r1 * v1 - d1 * f
        k12 += cross - r1 * v2
        k21 += cross - r2 * v1
        k22 += r2 * kl * r2 - r2 * v2 - d2 * f
    return k11, k12, k21, k22


@kernel
def joint_viscosity_kernel(q1, q2, w1, w2, act, side, ac):
    """B_q = −∂τ/∂q̇ [Nms/rad] as (B11, B12, B21, B22); ``side`` where a muscle's V = 0 (see muscle_slopes_kernel)."""
    b11 = b12 = b22 = 0.0
    for i in range(N_MUSCLES):
        _, _, kv = muscle_slopes_kernel(i, q1, q2, w1, w2, act[i], side, ac)
        r1, r2 = moment_arm_kernel(0, i, q1, ac), moment_arm_kernel(1, i, q2, ac)
        b11 -= r1 * kv * r1
        b12 -= r1 * kv * r2
        b22 -= r2 * kv * r2
    return b11, b12, b12, b22


@kernel
def to_endpoint_kernel(q1, q2, a11, a12, a21, a22, ac):
    """J⁻ᵀ A J⁻¹ for a joint-space matrix A."""
    j11, j12, j21, j22 = jacobian_kernel(q1, q2, ac)
    det = j11 * j22 - j12 * j21
    # J⁻¹ = [[p11, p12], [p21, p22]]
    p11, p12, p21, p22 = j22 / det, -j12 / det, -j21 / det, j11 / det
    # A J⁻¹
    c11 = a11 * p11 + a12 * p21
    c12 = a11 * p12 + a12 * p22
    c21 = a21 * p11 + a22 * p21
    c22 = a21 * p12 + a22 * p22
    # (J⁻¹)ᵀ (A J⁻¹)
    return (p11 * c11 + p21 * c21, p11 * c12 + p21 * c22, p12 * c11 + p22 * c21, p12 * c12 + p22 * c22)


@kernel
def endpoint_stiffness_kernel(q1, q2, act, fx, fy, ac):
    """K_x [N/m] at rest under the external hand force (fx, fy) [N], as (K11, K12, K21, K22) (module doc)."""
    k11, k12, k21, k22 = joint_stiffness_kernel(q1, q2, 0.0, 0.0, act, ac)
    c1, s1 = ac.l1 * math.cos(q1), ac.l1 * math.sin(q1)
    c12, s12 = ac.l2 * math.cos(q1 + q2), ac.l2 * math.sin(q1 + q2)
    h11 = -fx * (c1 + c12) - fy * (s1 + s12)
    h12 = -fx * c12 - fy * s12
    return to_endpoint_kernel(q1, q2, k11 - h11, k12 - h12, k21 - h12, k22 - h12, ac)


@kernel
def endpoint_viscosity_kernel(q1, q2, act, side, ac):
    """B_x = J⁻ᵀ B_q J⁻¹ [Ns/m] at rest."""
    b11, b12, b21, b22 = joint_viscosity_kernel(q1, q2, 0.0, 0.0, act, side, ac)
    return to_endpoint_kernel(q1, q2, b11, b12, b21, b22, ac)


class StiffnessEllipse(NamedTuple):
    """The ellipse of a 2 x 2 stiffness matrix: the restoring force of unit displacements.

    Its semi-axes are the eigenvalues of the symmetric part (K + Kᵀ)/2; ``orientation``
    [rad] is the angle of the major axis from the first axis, in (−π/2, π/2]; ``area`` =
    π · major · minor; ``aspect`` = major / minor. Units: those of K (N/m or Nm/rad).
    """

    orientation: np.ndarray
    major: np.ndarray
    minor: np.ndarray
    area: np.ndarray
    aspect: np.ndarray


def stiffness_ellipse(k) -> StiffnessEllipse:
    """The stiffness ellipse of ``k``, an array of shape (..., 2, 2).

    Examples
    --------
    >>> e = stiffness_ellipse([[3.0, 0.0], [0.0, 1.0]])
    >>> float(e.orientation), float(e.major), float(e.minor), float(e.aspect)
    (0.0, 3.0, 1.0, 3.0)
    """
    k = np.asarray(k, dtype=float)
    if k.shape[-2:] != (2, 2):
        raise ValueError(f"k must have shape (..., 2, 2), got {k.shape}")
    a, c = k[..., 0, 0], k[..., 1, 1]
    b = 0.5 * (k[..., 0, 1] + k[..., 1, 0])
    mean, half = 0.5 * (a + c), 0.5 * (a - c)
    radius = np.hypot(half, b)
    major, minor = mean + radius, mean - radius
    orientation = 0.5 * np.arctan2(2.0 * b, a - c)
    orientation = np.where(orientation <= -0.5 * np.pi, orientation + np.pi, orientation)
    with np.errstate(divide="ignore", invalid="ignore"):
        aspect = np.where(minor > 0.0, major / minor, np.inf)
    out = StiffnessEllipse(orientation, major, minor, np.pi * major * minor, aspect)
    if k.ndim == 2:
        return StiffnessEllipse(*(float(x) for x in out))
    return out
