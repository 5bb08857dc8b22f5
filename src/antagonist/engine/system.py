"""The simulated system, wired in one place.

One state vector ``x`` holds every part's states, laid end to end as the parts declare
them (:class:`~antagonist.model.states.StateLayout`): the joint's mechanics first
(α, ω: eq. 7), then, where a scenario switches them on, the muscles' activations
(a1, a2: :mod:`antagonist.model.activation_dynamics`). The drive
(:mod:`antagonist.engine.drives`: a schedule or a controller) gives the excitations
(u1, u2); the loads come from the load table (:mod:`antagonist.inputs.loads`).

The kernels here are the only place those pieces meet. Both engines, the batch runner
and the recorded signals call them:

* :func:`system_rhs_kernel` fills dx/dt, each part its slice;
* :func:`system_start_kernel` sets what starts from the first command (a(0) = u(0));
* :func:`contacts_kernel` / :func:`events_kernel` say where the right-hand side is not
  smooth (contacts, reversals), for the fixed-step engine;
* :func:`system_outputs_kernel` computes the recorded signals from a state and a command.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from antagonist._jit import array_kernel, loop_kernel
from antagonist.engine.drives import drive_command
from antagonist.inputs.loads import (
    CONTACT_BIT_OFFSET,
    MAX_CONTACT_ROWS,
    external_torque_kernel,
    load_torque_kernel,
    obstacle_contact_kernel,
)
from antagonist.inputs.schedule import piece_value_kernel
from antagonist.model.activation_dynamics import ActivationConstants, activation_rate_kernel
from antagonist.model.constants import PlantConstants
from antagonist.model.joint import (
    angular_acceleration_kernel,
    gravity_torque_kernel,
    joint_stiffness_kernel,
    joint_viscosity_kernel,
    limit_contact_kernel,
    limit_torque_kernel,
    muscle_force_kernel,
    net_torque_kernel,
)

__all__ = [
    "OUTPUT_SIGNALS",
    "SystemConstants",
    "contacts_kernel",
    "events_kernel",
    "system_outputs_kernel",
    "system_rates_kernel",
    "system_rhs_kernel",
    "system_start_kernel",
]


class SystemConstants(NamedTuple):
    """The system's constants as the kernels see them.

    ``activation_at`` is the index of a1 in the state vector (a2 follows), or -1 when the
    activations are the excitations (no activation dynamics, as in the paper).
    """

    plant: PlantConstants
    activation: ActivationConstants
    activation_at: int


@array_kernel
def muscle_activations_kernel(x, u1, u2, sc):
    """The activations (a1, a2) at the muscles: the states, or the excitations themselves."""
    i = sc.activation_at
    if i < 0:
        return u1, u2
    return x[i], x[i + 1]


@array_kernel
def system_rates_kernel(t, t_window, alpha, omega, s1, s2, command, sc, loads, contacts):
    """The whole system's rates at time t: (dα/dt, dω/dt, ds1/dt, ds2/dt).

    (α, ω) are the joint's states; (s1, s2) the muscles' activations where they are
    states (``sc.activation_at >= 0``), and ignored otherwise (their rates are then 0).
    ``command`` is the drive's command over the current grid interval (six numbers, see
    :mod:`antagonist.engine.drives`); ``t_window`` (a time strictly inside the current
    segment between switch times) decides which loads are active. ``contacts = -1`` lets
    every contact (stops, obstacles) follow the state; a word from
    :func:`contacts_kernel` holds them fixed, which the fixed-step engine does over a step
    so that each step sees one smooth right-hand side.

    Scalars in, scalars out, so that the fixed-step engine's RK4 step keeps its stages in
    registers; :func:`system_rhs_kernel` is the same rates laid out as the state vector.
    """
    u1, u2 = piece_value_kernel(t, command)
    if sc.activation_at >= 0:  # activation dynamics: the muscles' activations are states
        ds1 = activation_rate_kernel(u1, s1, sc.activation)
        ds2 = activation_rate_kernel(u2, s2, sc.activation)
        a1, a2 = s1, s2
    else:
        ds1, ds2 = 0.0, 0.0
        a1, a2 = u1, u2
    # Joint mechanics (7).
    tau_load = external_torque_kernel(t, t_window, alpha, omega, loads, contacts)
    return omega, angular_acceleration_kernel(alpha, omega, a1, a2, tau_load, sc.plant, contacts), ds1, ds2


@array_kernel
def activation_states_kernel(x, sc):
    """(s1, s2) of :func:`system_rates_kernel` from the state vector (0, 0 without activation dynamics)."""
    i = sc.activation_at
    if i < 0:
        return 0.0, 0.0
    return x[i], x[i + 1]


@array_kernel
def system_rhs_kernel(t, t_window, x, command, sc, loads, contacts, dx):
    """dx/dt of the whole system at time t, written into ``dx``: :func:`system_rates_kernel`
    laid out as the state vector (the joint's states first, then the activations)."""
    s1, s2 = activation_states_kernel(x, sc)
    d_alpha, d_omega, ds1, ds2 = system_rates_kernel(t, t_window, x[0], x[1], s1, s2, command, sc, loads, contacts)
    dx[0] = d_alpha
    dx[1] = d_omega
    i = sc.activation_at
    if i >= 0:
        dx[i] = ds1
        dx[i + 1] = ds2


@array_kernel
def system_start_kernel(x, held, sc):
    """At t = 0, after the drive's first sample: activations declared NaN start at u(0)."""
    i = sc.activation_at
    if i >= 0:
        if math.isnan(x[i]):
            x[i] = held[0]
        if math.isnan(x[i + 1]):
            x[i + 1] = held[1]


@array_kernel
def contacts_kernel(t_window, alpha, omega, sc, loads):
    """The contact word at (α, ω): bits 0-1 the pushing stop (1 upper, 2 lower), bit 2 + k
    whether obstacle row k of the load table pushes (k < MAX_CONTACT_ROWS).

    Where the word changes, the right-hand side has a kink or (with damping, at impact) a
    jump: the fixed-step engine locates those instants.
    """
    word = limit_contact_kernel(alpha, omega, sc.plant)
    for k in range(min(loads.shape[0], MAX_CONTACT_ROWS)):
        if obstacle_contact_kernel(loads, k, t_window, alpha, omega):
            word |= 1 << (k + CONTACT_BIT_OFFSET)
    return word


# Event bits for the direction of motion: F_V's slope jumps at ω = 0, a kink in the
# right-hand side. |ω| below AT_REST counts as neither, so that a lever at rest, whose ω
# jitters around 0 by rounding, does not trigger an event every step.
MOVING_UP = 1 << 62
MOVING_DOWN = 1 << 61
MOTION = MOVING_UP | MOVING_DOWN
assert CONTACT_BIT_OFFSET + MAX_CONTACT_ROWS <= 61, "contact bits would collide with the motion bits"
AT_REST = 1e-9  # rad/s


@array_kernel
def events_kernel(t_window, alpha, omega, sc, loads):
    """The contact word plus the direction of motion: where it changes, the right-hand side is not smooth."""
    word = contacts_kernel(t_window, alpha, omega, sc, loads)
    if omega > AT_REST:
        return word | MOVING_UP
    if omega < -AT_REST:
        return word | MOVING_DOWN
    return word


#: The signals :func:`system_outputs_kernel` computes, in its order.
OUTPUT_SIGNALS = (
    "a1",
    "a2",
    "force_extensor",
    "force_flexor",
    "muscle_torque",
    "stiffness",
    "viscosity",
    "gravity_torque",
    "limit_torque",
    "load_torque",
)


@array_kernel
def system_outputs_kernel(t, x, held, sc, loads, row_owner, out, per_load):
    """The recorded signals at time t, state x and held command: :data:`OUTPUT_SIGNALS` into
    ``out``, and each load's torque into ``per_load[row_owner[k]]`` (summed over its rows)."""
    pc = sc.plant
    r = pc.r
    alpha, omega = x[0], x[1]
    a1, a2 = muscle_activations_kernel(x, held[0], held[1], sc)
    out[0] = a1
    out[1] = a2
    out[2] = muscle_force_kernel(pc.extensor.l_off + r * alpha, -r * omega, a1, pc.extensor)
    out[3] = muscle_force_kernel(pc.flexor.l_off - r * alpha, r * omega, a2, pc.flexor)
    out[4] = net_torque_kernel(alpha, omega, a1, a2, pc)
    out[5] = joint_stiffness_kernel(alpha, omega, a1, a2, pc)
    out[6] = joint_viscosity_kernel(alpha, omega, a1, a2, 1.0, pc)
    out[7] = gravity_torque_kernel(alpha, pc)
    out[8] = limit_torque_kernel(alpha, omega, pc)
    for j in range(per_load.shape[0]):
        per_load[j] = 0.0
    total = 0.0
    for k in range(loads.shape[0]):
        tau = load_torque_kernel(loads, k, t, t, alpha, omega)
        per_load[row_owner[k]] += tau
        total += tau
    out[9] = total


@loop_kernel
def outputs_over_samples_kernel(t, states, excitations, sc, loads, row_owner, out, per_load):
    """:func:`system_outputs_kernel` at every recorded sample."""
    for i in range(t.size):
        system_outputs_kernel(t[i], states[i], excitations[i], sc, loads, row_owner, out[i], per_load[i])


@loop_kernel
def system_rhs(t, t_window, x, held, sc, drive, loads, dx):
    """:func:`system_rhs_kernel` with every contact following the state, callable from Python.

    The drive's command is that of the interval containing ``t_window``, given ``held``.
    """
    system_rhs_kernel(t, t_window, x, drive_command(drive, t_window, held), sc, loads, -1, dx)
