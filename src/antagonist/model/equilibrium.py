"""Static equilibria, eq. (11), and the stiffness they give.

At ω = 0 and with the load fixed, the balance of (7)

    τ(a1, a2, α*) + τ_stop(α*) − τ_G(α*) − τ_L = 0

is affine in each activation (F_V(0) = 1 in eq. 2), and so is the stiffness K (9). Both
are therefore fixed by the kernels' values at a few corner activations, and:

* :func:`solve_equilibrium` gives a2 from a1 (or a1 from a2) in closed form;
* :func:`solve_coactivation` gives the pair (a1, a2) that holds α* under the load with a
  wanted stiffness (two linear equations in two unknowns);
* :func:`stiffness_range` gives, at each angle, the lowest and highest stiffness any
  balancing pair in [0, 1]² can reach (K is affine along the balance line, so the
  extremes sit where that line leaves the unit square).

A solution outside [0, 1] is returned as computed and marked infeasible, never clipped.
The load is a tip force F_L [N] (τ_L = F_L l, positive pushing the lever down) and a tip
point mass M_L [kg] whose weight enters τ_G (MODEL.md 3, 5.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from antagonist.errors import ValidationError
from antagonist.model.joint import gravity_torque, joint_stiffness, limit_torque, net_torque
from antagonist.model.parameters import PlantParams
from antagonist.validation import Bounds, check_activation, check_array, check_number

__all__ = ["Equilibrium", "StiffnessRange", "solve_coactivation", "solve_equilibrium", "stiffness_range"]

_NON_NEGATIVE = Bounds(ge=0.0)


@dataclass(frozen=True)
class Equilibrium:
    """A static balance of the joint at ``alpha`` (eq. 11).

    Attributes
    ----------
    alpha : float
        Equilibrium angle α* [rad].
    a1, a2 : float
        Activations of the extensor and the flexor [-]; a solved one may lie outside [0, 1].
    feasible : bool
        Both activations lie in [0, 1].
    reason : str
        Empty when feasible, otherwise why not.
    load_force : float
        Tip force F_L [N].
    load_mass : float
        Tip mass M_L [kg].
    load_torque : float
        τ_L = F_L l [Nm].
    gravity_torque : float
        τ_G of lever and tip mass [Nm].
    muscle_torque : float
        Net muscle torque τ at the solution [Nm].
    stiffness : float
        K (9) at the solution, ω = 0 [Nm/rad].
    """

    alpha: float
    a1: float
    a2: float
    feasible: bool
    reason: str
    load_force: float
    load_mass: float
    load_torque: float
    gravity_torque: float
    muscle_torque: float
    stiffness: float


class _Balance:
    """Affine models of τ and K in (a1, a2) at given angles, ω = 0, with the load's torque need."""

    def __init__(self, plant, alpha, load_force, load_mass):
        self.alpha = check_array("alpha", alpha, Bounds(), "rad")
        self.load_force = check_number("load_force", load_force, Bounds(), "N")
        self.load_mass = check_number("load_mass", load_mass, _NON_NEGATIVE, "kg")
        x = self.alpha
        self.tau_load = self.load_force * plant.joint.length
        self.tau_gravity = gravity_torque(plant, x, self.load_mass)
        # The muscles and the stops must supply what gravity and the load take.
        self.need = self.tau_gravity + self.tau_load - limit_torque(plant, x, 0.0)
        t00, t10, t01 = (net_torque(plant, x, 0.0, a1, a2) for a1, a2 in ((0, 0), (1, 0), (0, 1)))
        k00, k10, k01 = (joint_stiffness(plant, x, 0.0, a1, a2) for a1, a2 in ((0, 0), (1, 0), (0, 1)))
        self.t0, self.t1, self.t2 = t00, np.subtract(t10, t00), np.subtract(t01, t00)
        self.k0, self.k1, self.k2 = k00, np.subtract(k10, k00), np.subtract(k01, k00)

    def torque(self, a1, a2):
        return self.t0 + self.t1 * a1 + self.t2 * a2

    def stiffness(self, a1, a2):
        return self.k0 + self.k1 * a1 + self.k2 * a2


def _infeasibility(a1: float, a2: float) -> str:
    for name, muscle, a in (("a1", "extensor", a1), ("a2", "flexor", a2)):
        if not np.isfinite(a):
            return f"{name} is undetermined: the {muscle} produces no active force at this angle"
        if a > 1.0:
            return f"{name} = {a:.4g} > 1: the {muscle} cannot supply the torque even fully activated"
        if a < 0.0:
            return f"{name} = {a:.4g} < 0: the {muscle} would have to push"
    return ""


def _result(b: _Balance, a1: float, a2: float) -> Equilibrium:
    reason = _infeasibility(a1, a2)
    finite = np.isfinite(a1) and np.isfinite(a2)
    return Equilibrium(
        alpha=float(b.alpha),
        a1=float(a1),
        a2=float(a2),
        feasible=not reason,
        reason=reason,
        load_force=b.load_force,
        load_mass=b.load_mass,
        load_torque=float(b.tau_load),
        gravity_torque=float(b.tau_gravity),
        muscle_torque=float(b.torque(a1, a2)) if finite else float("nan"),
        stiffness=float(b.stiffness(a1, a2)) if finite else float("nan"),
    )


def solve_equilibrium(
    plant: PlantParams,
    alpha: float,
    *,
    a1: float | None = None,
    a2: float | None = None,
    load_force: float = 0.0,
    load_mass: float = 0.0,
) -> Equilibrium:
    """Solve (11) for one activation given the other.

    Parameters
    ----------
    plant : PlantParams
    alpha : float
        Equilibrium angle α* [rad].
    a1, a2 : float
        Give exactly one, in [0, 1]; the other is solved for.
    load_force : float
        Tip force F_L [N], positive pushing the lever down.
    load_mass : float
        Tip point mass M_L [kg], >= 0.

    Returns
    -------
    Equilibrium
        With the solved activation as computed (not clipped) and ``feasible`` telling
        whether it lies in [0, 1].

    Examples
    --------
    Table 3, medium activation:

    >>> from antagonist import preset
    >>> eq = solve_equilibrium(preset("paper"), -0.4, a1=0.5, load_force=-15, load_mass=3)
    >>> round(eq.a2, 3), eq.feasible
    (0.597, True)
    """
    if (a1 is None) == (a2 is None):
        raise ValidationError("a1/a2", "give exactly one of a1 and a2; the other is solved for")
    b = _Balance(plant, check_number("alpha", alpha, Bounds(), "rad"), load_force, load_mass)
    with np.errstate(divide="ignore", invalid="ignore"):
        if a1 is not None:
            a1 = float(check_activation("a1", a1))
            a2 = (b.need - b.t0 - b.t1 * a1) / b.t2 if b.t2 != 0 else np.nan
        else:
            a2 = float(check_activation("a2", a2))
            a1 = (b.need - b.t0 - b.t2 * a2) / b.t1 if b.t1 != 0 else np.nan
    return _result(b, float(a1), float(a2))


def solve_coactivation(
    plant: PlantParams, alpha: float, stiffness: float, *, load_force: float = 0.0, load_mass: float = 0.0
) -> Equilibrium:
    """The activations (a1, a2) that hold ``alpha`` under the load with joint stiffness ``stiffness``.

    Solves the torque balance (11) and K(α*, 0, a1, a2) = K* (9) together; both are
    linear in (a1, a2). The pair is returned as computed and marked infeasible when it
    leaves [0, 1]²; :func:`stiffness_range` tells which stiffness values are reachable.

    Parameters
    ----------
    plant : PlantParams
    alpha : float
        Angle α* [rad].
    stiffness : float
        Wanted stiffness K* [Nm/rad].
    load_force, load_mass : float
        As in :func:`solve_equilibrium`.
    """
    k_target = check_number("stiffness", stiffness, Bounds(), "Nm/rad")
    b = _Balance(plant, check_number("alpha", alpha, Bounds(), "rad"), load_force, load_mass)
    matrix = np.array([[b.t1, b.t2], [b.k1, b.k2]], dtype=float)
    rhs = np.array([b.need - b.t0, k_target - b.k0], dtype=float)
    if abs(np.linalg.det(matrix)) < 1e-12 * max(1.0, np.abs(matrix).max() ** 2):
        return _result(b, np.nan, np.nan)
    a1, a2 = np.linalg.solve(matrix, rhs)
    return _result(b, float(a1), float(a2))


@dataclass(frozen=True)
class StiffnessRange:
    """Stiffness reachable while balancing a load, per angle (arrays of the shape of ``alpha``).

    Attributes
    ----------
    alpha : ndarray
        Angles [rad].
    feasible : ndarray of bool
        Some (a1, a2) in [0, 1]² balances the load there.
    k_min, k_max : ndarray
        Lowest and highest K [Nm/rad] over the balancing pairs (NaN where infeasible).
    a_min, a_max : ndarray, shape (..., 2)
        The (a1, a2) giving k_min and k_max.
    """

    alpha: np.ndarray
    feasible: np.ndarray
    k_min: np.ndarray
    k_max: np.ndarray
    a_min: np.ndarray
    a_max: np.ndarray


def stiffness_range(plant: PlantParams, alpha, *, load_force: float = 0.0, load_mass: float = 0.0) -> StiffnessRange:
    """The range of joint stiffness reachable at each angle while holding it under a load.

    Parameters
    ----------
    plant : PlantParams
    alpha : array_like
        Angles [rad].
    load_force, load_mass : float
        As in :func:`solve_equilibrium`.

    Returns
    -------
    StiffnessRange
    """
    b = _Balance(plant, alpha, load_force, load_mass)
    shape = b.alpha.shape
    t0, t1, t2, need = (np.broadcast_to(np.asarray(v, float), shape) for v in (b.t0, b.t1, b.t2, b.need))
    c = need - t0
    # Points where the balance line t1 a1 + t2 a2 = c crosses the four edges of [0, 1]².
    cands = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for fixed in (0.0, 1.0):
            a2 = (c - t1 * fixed) / t2
            cands.append((np.full(shape, fixed), a2))
            a1 = (c - t2 * fixed) / t1
            cands.append((a1, np.full(shape, fixed)))
    tol = 1e-12
    pts = np.stack([np.stack(p, axis=-1) for p in cands], axis=-2)  # (..., 4, 2)
    valid = np.all(np.isfinite(pts) & (pts >= -tol) & (pts <= 1 + tol), axis=-1)
    pts = np.clip(pts, 0.0, 1.0)
    k0, k1, k2 = (np.broadcast_to(np.asarray(v, float), shape)[..., None] for v in (b.k0, b.k1, b.k2))
    k = k0 + k1 * pts[..., 0] + k2 * pts[..., 1]
    k_lo = np.where(valid, k, np.inf)
    k_hi = np.where(valid, k, -np.inf)
    i_lo, i_hi = np.argmin(k_lo, axis=-1), np.argmax(k_hi, axis=-1)
    feasible = valid.any(axis=-1)
    take = np.take_along_axis
    k_min = np.where(feasible, take(k_lo, i_lo[..., None], -1)[..., 0], np.nan)
    k_max = np.where(feasible, take(k_hi, i_hi[..., None], -1)[..., 0], np.nan)
    a_min = np.where(feasible[..., None], take(pts, i_lo[..., None, None], -2)[..., 0, :], np.nan)
    a_max = np.where(feasible[..., None], take(pts, i_hi[..., None, None], -2)[..., 0, :], np.nan)
    return StiffnessRange(alpha=b.alpha, feasible=feasible, k_min=k_min, k_max=k_max, a_min=a_min, a_max=a_max)
