"""Right-hand sides of the simulated system, as kernels shared by every engine.

The plant (7) is wired to its inputs here and nowhere else: the activations come from an
open-loop schedule (:mod:`antagonist.inputs.schedule`) or from a controller, the load torque
from the load table (:mod:`antagonist.inputs.loads`).
"""

from __future__ import annotations

from antagonist._jit import array_kernel
from antagonist.inputs.loads import (
    CONTACT_BIT_OFFSET,
    MAX_CONTACT_ROWS,
    external_torque_kernel,
    obstacle_contact_kernel,
)
from antagonist.inputs.schedule import activation_kernel
from antagonist.model.joint import angular_acceleration_kernel, limit_contact_kernel

__all__ = ["contacts_kernel", "rhs_kernel"]


@array_kernel
def rhs_kernel(t, t_window, alpha, omega, a1, a2, pc, loads, schedule, linear, use_schedule, contacts):
    """(dα/dt, dω/dt) of (7): the plant, its activations and its loads wired together.

    The activations are (a1, a2) as given (a controller's held output) or, with
    ``use_schedule``, those of the schedule table at t (``linear``: interpolated). The load
    torque comes from the load table. ``contacts = -1`` lets every contact (stops,
    obstacles) follow the state; a contact word from :func:`contacts_kernel` holds them
    fixed instead, which the fixed-step engine does over a step so that each step sees
    one smooth right-hand side.
    """
    if use_schedule:
        a1, a2 = activation_kernel(t, t_window, schedule, linear)
    tau_load = external_torque_kernel(t, t_window, alpha, omega, loads, contacts)
    return omega, angular_acceleration_kernel(alpha, omega, a1, a2, tau_load, pc, contacts)


@array_kernel
def contacts_kernel(t_window, alpha, omega, pc, loads):
    """The contact word at (α, ω): bits 0-1 the pushing stop (1 upper, 2 lower), bit 2 + k
    whether obstacle row k of the load table pushes (k < MAX_CONTACT_ROWS).

    Where the word changes, the right-hand side has a kink or (with damping, at impact) a
    jump: the fixed-step engine locates those instants.
    """
    word = limit_contact_kernel(alpha, omega, pc)
    for k in range(min(loads.shape[0], MAX_CONTACT_ROWS)):
        if obstacle_contact_kernel(loads, k, t_window, alpha, omega):
            word |= 1 << (k + CONTACT_BIT_OFFSET)
    return word
