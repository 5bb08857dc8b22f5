"""The arm controller's stiffness-matrix mode: co-activations for a wanted joint stiffness K_q.

:func:`stiffness_schedule` solves :func:`~antagonist.model.arm.coactivation.solve_stiffness_coactivation`
(least effort, torques balanced at rest, K_q as wanted) at postures along a joint
reference and returns them as the :class:`~antagonist.control.arm_controller.CoactivationSchedule`
of an :class:`~antagonist.control.arm_controller.ArmControllerSpec` with ``mode = "matrix"``;
:func:`matrix_controller` builds that spec. Arm scenario files reach it through
``[arm.controller] stiffness_matrix`` (:mod:`antagonist.scenario.arm`);
:mod:`antagonist.analysis.arm_control` re-exports both names.
"""

from __future__ import annotations

import numpy as np

from antagonist.control.arm_controller import ArmControllerSpec, ArmTrajectory, CoactivationSchedule
from antagonist.control.spec import Reference
from antagonist.model.arm.coactivation import solve_stiffness_coactivation
from antagonist.model.arm.parameters import ArmParams
from antagonist.validation import Bounds, check_number

__all__ = ["matrix_controller", "stiffness_schedule"]


def stiffness_schedule(
    arm: ArmParams, trajectory: ArmTrajectory, stiffness, *, every: float = 0.01, biarticular: bool = True
) -> CoactivationSchedule:
    """Co-activations that give joint stiffness ``stiffness`` (2 x 2 or (K11, K12, K22) [Nm/rad]) along ``trajectory``.

    Solved at the reference postures every ``every`` [s] (and at the last sample), holding
    each at rest without load: the co-activation itself puts no net torque on the joints,
    the reciprocal drive adds the movement's. ``biarticular = False`` keeps the biarticular
    pair out. Raises :class:`~antagonist.model.arm.coactivation.InfeasibleCoactivation`
    where a posture cannot have that stiffness.
    """
    every = check_number("every", every, Bounds(gt=0.0), "s")
    t_end = float(trajectory.t[-1])
    times = np.append(np.arange(0.0, t_end, every), t_end) if t_end > 0.0 else np.zeros(1)
    times = np.unique(times)
    table = trajectory.table()
    q = np.column_stack([np.interp(times, table[:, 0], table[:, 1]), np.interp(times, table[:, 0], table[:, 2])])
    a = np.array([solve_stiffness_coactivation(arm, qi, stiffness, biarticular=biarticular).activations for qi in q])
    return CoactivationSchedule(times, np.clip(a, 0.0, 1.0))


def matrix_controller(
    arm: ArmParams, trajectory: ArmTrajectory, stiffness, gains, *, biarticular: str = "mean", every: float = 0.01,
    **options,
) -> ArmControllerSpec:  # fmt: skip
    """An :class:`ArmControllerSpec` in mode ``"matrix"`` for the wanted K_q ``stiffness`` (:func:`stiffness_schedule`).

    The stiffness references K*_CNS of the spec are the wanted diagonal (they set only the
    offset (12), whose K* they are); ``options`` go to the spec.
    """
    schedule = stiffness_schedule(arm, trajectory, stiffness, every=every, biarticular=biarticular != "none")
    k = np.asarray(stiffness, dtype=float)
    diag = (k[0, 0], k[1, 1]) if k.shape == (2, 2) else (k[0], k[2])
    return ArmControllerSpec(trajectory, tuple(Reference.constant(float(d)) for d in diag), gains, mode="matrix",
                             coactivation=schedule, biarticular=biarticular, **options)  # fmt: skip
