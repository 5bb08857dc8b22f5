"""The arm controller's stiffness-matrix mode: co-activations for a wanted joint stiffness K_q.

:func:`stiffness_schedule` and :func:`matrix_controller` live in
:mod:`antagonist.control.arm_matrix` (so that arm scenario files can select the mode with
``[arm.controller] stiffness_matrix``); this module keeps their earlier import path.
"""

from __future__ import annotations

from antagonist.control.arm_matrix import matrix_controller, stiffness_schedule

__all__ = ["matrix_controller", "stiffness_schedule"]
