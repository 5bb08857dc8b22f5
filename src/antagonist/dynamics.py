"""Right-hand sides of the simulated system, as kernels shared by every engine.

The plant (7) is wired to its inputs here and nowhere else: the activations come from an
open-loop schedule (:mod:`antagonist.activation`) or from a controller, the load torque
from the load table (:mod:`antagonist.loads`).
"""

from __future__ import annotations

from ._jit import kernel
from .activation import activation_kernel
from .joint import angular_acceleration_kernel
from .loads import external_torque_kernel

__all__ = ["open_loop_rhs_kernel", "plant_rhs_kernel"]


@kernel
def plant_rhs_kernel(t, t_window, alpha, omega, a1, a2, pc, loads):
    """(dα/dt, dω/dt) of (7) with given activations and the load table ``loads``."""
    tau_load = external_torque_kernel(t, t_window, alpha, omega, loads)
    return omega, angular_acceleration_kernel(alpha, omega, a1, a2, tau_load, pc)


@kernel
def open_loop_rhs_kernel(t, t_window, alpha, omega, pc, loads, schedule, linear):
    """(dα/dt, dω/dt) with the activations of a schedule table."""
    a1, a2 = activation_kernel(t, t_window, schedule, linear)
    return plant_rhs_kernel(t, t_window, alpha, omega, a1, a2, pc, loads)
