"""Activations for a wanted joint stiffness at a held posture: the arm's statics at rest, solved.

At a fixed posture q and zero velocity every muscle's force is affine in its activation,
F_i = (F_La(ΔL_i) F_V(0) a_i + F_Lp(ΔL_i)) F_max,i, and so are its stiffness k_i and every
quantity built from them: the torques τ(a) = τ_0 + T a, the joint stiffness
K_q(a) = K_0 + Σ_i a_i K_i and the endpoint stiffness K_x(a). :func:`arm_statics` finds
these coefficients (from the closed forms at a = 0 and at each unit activation, exact up
to rounding because the map is affine).

:func:`solve_stiffness_coactivation`: holding the posture against a load (2 torque
equations) with a wanted symmetric K_q (3 entries): 5 equations, 6 activations in [0, 1].
The least-effort solution (min Σ a_i²) of this bounded problem is found exactly
(:func:`least_distance_activations`): by Newton's method on its optimality conditions
a = clip(Aᵀ λ, 0, 1), A a = b, or where that does not converge by trying every face of the
box (3⁶ = 729: each activation at 0, at 1 or free), on which the optimum's free activations
are the least-norm solution of the equations. An infeasible request (the bounded
least-squares residual of ``scipy.optimize.lsq_linear`` above the tolerance) raises
:class:`InfeasibleCoactivation` with that residual.

This is the arm's counterpart of :mod:`antagonist.model.equilibrium` (it lives with the
model so that scenario files can ask for a stiffness matrix); the reachable ellipses built
on it are in :mod:`antagonist.analysis.arm_coactivation`, which re-exports these names.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from antagonist.errors import ValidationError
from antagonist.model.arm import api
from antagonist.model.arm.parameters import ArmParams
from antagonist.validation import Bounds, check_array

__all__ = [
    "MONO_ARTICULAR",
    "ArmStatics",
    "CoactivationSolution",
    "InfeasibleCoactivation",
    "arm_statics",
    "least_distance_activations",
    "solve_stiffness_coactivation",
]

#: Indices of the mono-articular muscles (MUSCLE_NAMES order).
MONO_ARTICULAR = (0, 1, 2, 3)

_ANY = Bounds()


class InfeasibleCoactivation(ValidationError):
    """No activations in [0, 1] give the wanted stiffness and torques; ``residual`` is the smallest miss."""

    def __init__(self, message: str, residual: float):
        super().__init__("stiffness", message)
        self.residual = residual


@dataclass(frozen=True)
class ArmStatics:
    """The affine maps a -> τ, K_q, K_x at a posture, at rest (module doc).

    ``torque0`` (2,) [Nm] and ``torque`` (2, 6) [Nm per unit activation]; ``joint0`` (2, 2)
    and ``joint`` (6, 2, 2) [Nm/rad]; ``endpoint0`` and ``endpoint`` likewise [N/m], under
    the external hand force ``hand_force`` [N]. ``needed`` (2,) [Nm] is the muscle torque
    that holds the posture: g(q) − τ_load − Jᵀ F.
    """

    q: np.ndarray
    hand_force: np.ndarray
    needed: np.ndarray
    torque0: np.ndarray
    torque: np.ndarray
    joint0: np.ndarray
    joint: np.ndarray
    endpoint0: np.ndarray
    endpoint: np.ndarray


def arm_statics(arm: ArmParams, q, load_torque=(0.0, 0.0), hand_force=(0.0, 0.0)) -> ArmStatics:
    """The affine maps of the muscles' torques and stiffness at posture ``q`` [rad].

    ``load_torque`` [Nm] (external joint torques, positive in flexion) and ``hand_force``
    [N] (external force on the hand) are the load the posture is held against.
    """
    q = check_array("q", q, _ANY, "rad")
    tau_load = check_array("load_torque", load_torque, _ANY, "Nm")
    force = check_array("hand_force", hand_force, _ANY, "N")
    if q.shape != (2,) or tau_load.shape != (2,) or force.shape != (2,):
        raise ValidationError("q", "q, load_torque and hand_force must each have 2 components")
    unit = np.vstack([np.zeros(6), np.eye(6)])  # a = 0, then each muscle alone at full activation
    tau = api.arm_muscle_torques(arm, q, 0.0, unit)
    k_q = api.arm_joint_stiffness(arm, q, unit)
    k_x = api.arm_endpoint_stiffness(arm, q, unit, force)
    jac = api.arm_jacobian(arm, q)
    needed = api.arm_gravity(arm, q) - tau_load - jac.T @ force
    return ArmStatics(q, force, needed, tau[0], (tau[1:] - tau[0]).T, k_q[0], k_q[1:] - k_q[0], k_x[0],
                      k_x[1:] - k_x[0])  # fmt: skip


@dataclass(frozen=True)
class CoactivationSolution:
    """Least-effort activations (6,) in [0, 1] and what they give: ``torque`` [Nm], ``stiffness`` K_q [Nm/rad]."""

    activations: np.ndarray
    torque: np.ndarray
    stiffness: np.ndarray
    effort: float


def _target(stiffness) -> np.ndarray:
    k = check_array("stiffness", stiffness, _ANY, "Nm/rad")
    if k.shape == (3,):
        return k
    if k.shape != (2, 2):
        raise ValidationError("stiffness", f"must be a 2 x 2 matrix or (K11, K12, K22) [Nm/rad], got shape {k.shape}")
    if abs(k[0, 1] - k[1, 0]) > 1e-12 * max(1.0, np.abs(k).max()):
        raise ValidationError(
            "stiffness", f"must be symmetric (muscles at rest give a symmetric K_q), got {k.tolist()}"
        )
    return np.array([k[0, 0], k[0, 1], k[1, 1]])


def _entries(m):
    return np.stack([m[..., 0, 0], m[..., 0, 1], m[..., 1, 1]], axis=-1)


def solve_stiffness_coactivation(
    arm: ArmParams, q, stiffness, load_torque=(0.0, 0.0), *, biarticular: bool = True, tol: float = 1e-9
) -> CoactivationSolution:
    """Least-effort activations that hold posture ``q`` against the load with joint stiffness ``stiffness``.

    Parameters
    ----------
    arm : ArmParams
    q : sequence of 2 floats
        Posture [rad] (shoulder, elbow).
    stiffness : 2 x 2 symmetric matrix or (K11, K12, K22)
        Wanted joint stiffness K_q [Nm/rad].
    load_torque : sequence of 2 floats
        External joint torques [Nm] (positive in flexion) the muscles must hold; gravity, if
        on, is added.
    biarticular : bool
        Use the biarticular pair; False holds its activations at 0.
    tol : float
        Largest accepted miss of the 5 equations (Nm and Nm/rad, 2-norm).

    Raises
    ------
    InfeasibleCoactivation
        With the smallest miss any activations in [0, 1] achieve.

    Examples
    --------
    >>> from antagonist.model.arm.parameters import li_todorov_arm
    >>> sol = solve_stiffness_coactivation(li_todorov_arm(), [0.785398, 1.570796], [[8, 2], [2, 8]])
    >>> [round(float(a), 3) for a in sol.activations]
    [0.813, 0.505, 0.676, 0.828, 0.333, 0.881]
    """
    st = arm_statics(arm, q, load_torque)
    cols = list(range(6)) if biarticular else list(MONO_ARTICULAR)
    a_mat = np.vstack([st.torque, _entries(st.joint).T])[:, cols]
    b = np.concatenate([st.needed - st.torque0, _target(stiffness) - _entries(st.joint0)])
    from scipy.optimize import lsq_linear

    fit = lsq_linear(a_mat, b, bounds=(0.0, 1.0), method="bvls", tol=1e-14)
    residual = float(np.linalg.norm(a_mat @ fit.x - b))
    if residual > tol:
        without = " without the biarticular pair"
        raise InfeasibleCoactivation(
            f"no activations in [0, 1] hold q = {np.round(st.q, 6).tolist()} rad against the load with K_q = "
            f"{_target(stiffness).tolist()} Nm/rad (K11, K12, K22){'' if biarticular else without}: the closest "
            f"miss the 5 equations by {residual:.3g} (norm of Nm and Nm/rad)",
            residual,
        )
    best = least_distance_activations(a_mat, b, tol)
    if best is None:  # rounding at a face: the bounded least-squares point is feasible
        best = np.clip(fit.x, 0.0, 1.0)
    act = np.zeros(6)
    act[cols] = best
    k = st.joint0 + np.tensordot(act, st.joint, axes=1)
    return CoactivationSolution(act, st.torque0 + st.torque @ act, k, float(act @ act))


def least_distance_activations(a_mat, b, tol, center=0.0):
    """min ||a − center||² s.t. A a = b, 0 <= a <= 1; None if no such a meets A a = b to ``tol``.

    The optimum satisfies a = clip(center + Aᵀ λ, 0, 1) with A a = b (its KKT conditions,
    sufficient for this convex problem): :func:`_newton` solves that piecewise-linear
    system for λ by Newton's method, which ends in a few steps; where it does not converge
    (degenerate faces), :func:`_faces` tries every face of the box (module doc).
    """
    c = np.broadcast_to(np.asarray(center, dtype=float), (a_mat.shape[1],))
    a = _newton(a_mat, b, tol, c)
    return a if a is not None else _faces(a_mat, b, tol, c)


def _newton(a_mat, b, tol, c, max_steps=60):
    lam = np.zeros(a_mat.shape[0])
    for _ in range(max_steps):
        z = c + a_mat.T @ lam
        a = np.clip(z, 0.0, 1.0)
        r = a_mat @ a - b
        if np.linalg.norm(r) <= 0.1 * tol:
            return a
        free = (z >= 0.0) & (z <= 1.0)  # at a bound: counted free, so that the start λ = 0 moves
        jac = a_mat[:, free] @ a_mat[:, free].T
        lam -= np.linalg.lstsq(jac, r, rcond=None)[0]
    return None


def _faces(a_mat, b, tol, c):
    """On a face (some activations at 0, some at 1, the rest free) the free ones closest to c
    are c + A_F⁺ (b' − A_F c); the optimum is the closest feasible of these candidates."""
    n = a_mat.shape[1]
    best, best_cost = None, math.inf
    for state in itertools.product((0, 1, 2), repeat=n):  # 0: at 0, 1: at 1, 2: free
        a = np.array([1.0 if s == 1 else 0.0 for s in state])
        free = [i for i, s in enumerate(state) if s == 2]
        rhs = b - a_mat @ a
        if free:
            a_free = a_mat[:, free]
            a[free] = c[free] + np.linalg.lstsq(a_free, rhs - a_free @ c[free], rcond=None)[0]
        if a.min() < -1e-12 or a.max() > 1.0 + 1e-12 or np.linalg.norm(a_mat @ a - b) > tol:
            continue
        cost = float((a - c) @ (a - c))
        if cost < best_cost:
            best, best_cost = np.clip(a, 0.0, 1.0), cost
    return best
