"""The arm's stiffness across its workspace at chosen co-activation levels.

A co-activation level c ∈ [0, 1] is made concrete as the activations closest to c (all six
muscles, least squares) that hold the posture against the load at rest: min ||a − c||²
subject to τ(a) = needed, 0 <= a <= 1 (solved exactly as in
:func:`~antagonist.analysis.arm_coactivation.least_distance_activations`). At each posture
and level :func:`workspace_stiffness` returns those activations, the joint stiffness K_q,
the endpoint stiffness K_x (under the hand force of the load) and the points of the arm,
for :func:`~antagonist.viz.arm_figures.draw_workspace_ellipses`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from antagonist.analysis.arm_coactivation import arm_statics, least_distance_activations
from antagonist.errors import ValidationError
from antagonist.model.arm import api
from antagonist.model.arm.parameters import ArmParams
from antagonist.validation import Bounds, check_array

__all__ = ["WorkspaceStiffness", "holding_activations", "workspace_stiffness"]


def holding_activations(arm: ArmParams, q, level: float, load_torque=(0.0, 0.0), hand_force=(0.0, 0.0)) -> np.ndarray:
    """The activations (6,) closest to ``level`` that hold posture ``q`` [rad] at rest against the load.

    Raises
    ------
    ValidationError
        If no activations in [0, 1] hold the posture.
    """
    c = check_array("level", level, Bounds(ge=0.0, le=1.0))
    st = arm_statics(arm, q, load_torque, hand_force)
    a = least_distance_activations(st.torque, st.needed - st.torque0, 1e-9, c)
    if a is None:
        raise ValidationError("q", f"no activations in [0, 1] hold the posture {np.round(st.q, 6).tolist()} rad")
    return a


@dataclass(frozen=True)
class WorkspaceStiffness:
    """Stiffness at ``postures`` (n, 2) [rad] for each of ``levels`` (m,).

    ``activations`` (m, n, 6); ``joint`` K_q (m, n, 2, 2) [Nm/rad]; ``endpoint`` K_x
    (m, n, 2, 2) [N/m]; ``hand`` and ``elbow`` (n, 2) [m], the shoulder at the origin.
    """

    postures: np.ndarray
    levels: np.ndarray
    activations: np.ndarray
    joint: np.ndarray
    endpoint: np.ndarray
    hand: np.ndarray
    elbow: np.ndarray


def workspace_stiffness(arm: ArmParams, postures, levels=(0.2, 1.0), hand_force=(0.0, 0.0)) -> WorkspaceStiffness:
    """K_q and K_x at each posture (n, 2) [rad] and co-activation level, holding against ``hand_force`` [N]."""
    q = check_array("postures", postures, Bounds(), "rad")
    if q.ndim != 2 or q.shape[1] != 2:
        raise ValidationError("postures", f"must have shape (n, 2) [rad], got {q.shape}")
    lv = np.atleast_1d(check_array("levels", levels, Bounds(ge=0.0, le=1.0)))
    act = np.array([[holding_activations(arm, p, c, hand_force=hand_force) for p in q] for c in lv])
    joint = api.arm_joint_stiffness(arm, q[None], act)
    endpoint = api.arm_endpoint_stiffness(arm, q[None], act, hand_force)
    elbow = np.column_stack([arm.segments.upper_length * np.cos(q[:, 0]), arm.segments.upper_length * np.sin(q[:, 0])])
    return WorkspaceStiffness(q, lv, act, joint, endpoint, api.arm_hand_position(arm, q), elbow)
