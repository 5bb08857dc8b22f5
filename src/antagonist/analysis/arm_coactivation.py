"""Which stiffness the arm can have: activations for a wanted K_q, and the reachable ellipses.

The least-effort activations for a wanted K_q at a held posture
(:func:`solve_stiffness_coactivation`, with :func:`arm_statics` and
:func:`least_distance_activations`) live in :mod:`antagonist.model.arm.coactivation`, so that
scenario files can ask for a stiffness matrix; they are re-exported here. Built on them:

* :func:`reachable_ellipses`: which ellipse shapes (orientation, aspect ratio) the arm can
  take at a posture while holding it: for each shape S on a grid, the linear program
  max λ subject to K(a) = λ S, τ(a) = τ_needed, 0 <= a <= 1 (HiGHS); the shape is
  reachable where λ* > 0, and λ* is the largest major axis that shape reaches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from antagonist.errors import ValidationError
from antagonist.model.arm.coactivation import (  # noqa: F401 (re-exported; the tests use the private ones)
    MONO_ARTICULAR,
    ArmStatics,
    CoactivationSolution,
    InfeasibleCoactivation,
    _entries,
    _faces,
    _newton,
    _target,
    arm_statics,
    least_distance_activations,
    solve_stiffness_coactivation,
)
from antagonist.model.arm.parameters import ArmParams
from antagonist.model.arm.stiffness import stiffness_ellipse

__all__ = [
    "ArmStatics",
    "CoactivationSolution",
    "InfeasibleCoactivation",
    "ReachableEllipses",
    "arm_statics",
    "least_distance_activations",
    "reachable_ellipses",
    "solve_stiffness_coactivation",
]


@dataclass(frozen=True)
class ReachableEllipses:
    """Ellipse shapes the arm can take at a posture while holding it (:func:`reachable_ellipses`).

    ``orientations`` (n,) [rad] and ``aspects`` (m,) [-] span the grid; ``reachable`` (n, m)
    marks the shapes some activations in [0, 1] give; ``largest`` (n, m) is the largest
    major axis of that shape [Nm/rad or N/m] (NaN where unreachable). ``sample_orientation``
    and ``sample_aspect`` are the shapes of random activations that hold the posture.
    """

    space: str
    biarticular: bool
    q: np.ndarray
    orientations: np.ndarray
    aspects: np.ndarray
    reachable: np.ndarray
    largest: np.ndarray
    sample_orientation: np.ndarray
    sample_aspect: np.ndarray

    @property
    def fraction(self) -> float:
        """Share of the grid's shapes that are reachable."""
        return float(self.reachable.mean())


def _shape(theta, aspect):
    c, s = math.cos(theta), math.sin(theta)
    # Major axis 1 along (c, s), minor 1/aspect across it.
    return np.array([c * c + s * s / aspect, c * s * (1.0 - 1.0 / aspect), s * s + c * c / aspect])


def reachable_ellipses(
    arm: ArmParams,
    q,
    load_torque=(0.0, 0.0),
    hand_force=(0.0, 0.0),
    *,
    space: str = "endpoint",
    biarticular: bool = True,
    orientations=None,
    aspects=None,
    samples: int = 4000,
    seed: int = 0,
) -> ReachableEllipses:
    """The reachable stiffness-ellipse shapes at posture ``q`` [rad] (module doc).

    ``space`` is ``"endpoint"`` (K_x, N/m, under ``hand_force``) or ``"joint"`` (K_q,
    Nm/rad). Default grid: orientations every 5° from −87.5° to 87.5° (the cells' centres: no
    grid point on an axis, where a diagonal K_q would hit exactly), aspect ratios from 1.13 to
    20 (24 values, log-spaced; none at 1, where every orientation is the same circle).
    ``samples`` random activations (fixed ``seed``) that hold the posture are drawn in
    addition, for a picture of the set.
    """
    from scipy.optimize import linprog

    if space not in ("endpoint", "joint"):
        raise ValidationError("space", f"must be 'endpoint' or 'joint', got {space!r}")
    st = arm_statics(arm, q, load_torque, hand_force)
    theta = np.deg2rad(np.arange(-87.5, 90.0, 5.0)) if orientations is None else np.asarray(orientations, float)
    rho = np.geomspace(1.0, 20.0, 25)[1:] if aspects is None else np.asarray(aspects, float)
    k0, k = (st.endpoint0, st.endpoint) if space == "endpoint" else (st.joint0, st.joint)
    cols = list(range(6)) if biarticular else list(MONO_ARTICULAR)
    n = len(cols)
    c = np.zeros(n + 1)
    c[-1] = -1.0  # maximise λ
    a_eq = np.zeros((5, n + 1))
    a_eq[:2, :n] = st.torque[:, cols]
    a_eq[2:, :n] = _entries(k[cols]).T
    b_eq = np.concatenate([st.needed - st.torque0, -_entries(k0)])
    bounds = [(0.0, 1.0)] * n + [(0.0, None)]
    scale = float(np.abs(_entries(k)).sum(axis=0).max())
    largest = np.full((theta.size, rho.size), np.nan)
    for i, t in enumerate(theta):
        for j, r in enumerate(rho):
            a_eq[2:, n] = -_shape(t, r)
            res = linprog(c, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
            if res.status == 0 and res.x[-1] > 1e-9 * scale:
                largest[i, j] = res.x[-1]
    so, sa = _samples(st, k0, k, cols, samples, seed)
    return ReachableEllipses(space, biarticular, st.q, theta, rho, ~np.isnan(largest), largest, so, sa)


def _samples(st, k0, k, cols, count, seed):
    """Shapes of random activations that hold the posture: box samples projected onto τ(a) = needed."""
    rng = np.random.default_rng(seed)
    t = st.torque[:, cols]
    a = rng.uniform(0.0, 1.0, (count, len(cols)))
    a -= (a @ t.T - (st.needed - st.torque0)) @ np.linalg.pinv(t).T
    a = a[((a >= 0.0) & (a <= 1.0)).all(axis=1)]
    mats = k0 + np.tensordot(a, k[cols], axes=1)
    e = stiffness_ellipse(mats.reshape(-1, 2, 2))
    ok = e.minor > 0.0
    return e.orientation[ok], e.aspect[ok]
