"""The simulated system, wired in one place.

One state vector ``x`` holds every part's states, laid end to end as the parts declare
them (:class:`~antagonist.model.states.StateLayout`): the joint's mechanics first
(α, ω: eq. 7), then, where a scenario switches them on, the muscles' activations
(a1, a2: :mod:`antagonist.model.activation_dynamics`), then, with compliant tendons,
the fibres' length deviations (ΔL_f,1, ΔL_f,2: :mod:`antagonist.model.tendon`). The drive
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
    limit_torque_in_contact_kernel,
    limit_torque_kernel,
    muscle_force_kernel,
    net_torque_kernel,
)
from antagonist.model.tendon import (
    TendonConstants,
    fibre_equilibrium_kernel,
    series_stiffness_kernel,
    tendon_unit_kernel,
)

__all__ = [
    "MUSCLE_OUTPUTS",
    "OUTPUT_SIGNALS",
    "SystemConstants",
    "contacts_kernel",
    "events_kernel",
    "store_states_kernel",
    "system_outputs_kernel",
    "system_rates_kernel",
    "system_rhs_kernel",
    "system_start_kernel",
]


class SystemConstants(NamedTuple):
    """The system's constants as the kernels see them.

    ``activation_at`` is the index of a1 in the state vector (a2 follows), or -1 when the
    activations are the excitations (no activation dynamics, as in the paper);
    ``tendon_at`` the index of the extensor's fibre length deviation (the flexor's
    follows), or -1 with rigid tendons (the paper).
    """

    plant: PlantConstants
    activation: ActivationConstants
    activation_at: int
    tendon: TendonConstants
    tendon_at: int


@array_kernel
def muscle_activations_kernel(x, u1, u2, sc):
    """The activations (a1, a2) at the muscles: the states, or the excitations themselves."""
    i = sc.activation_at
    if i < 0:
        return u1, u2
    return x[i], x[i + 1]


@array_kernel
def tendon_acceleration_kernel(alpha, omega, a1, a2, f1, f2, tau_load, pc, tc, contacts):
    """dω/dt of eq. (7) with compliant tendons, and the fibres' shortening velocities.

    The muscle torque is r (F_T,2 − F_T,1), the tendons' forces at the fibre states (f1, f2);
    stops and gravity as in :func:`~antagonist.model.joint.angular_acceleration_kernel`.
    Returns (dω/dt, V_f,1, V_f,2).
    """
    r = pc.r
    ft1, v1 = tendon_unit_kernel(pc.extensor.l_off + r * alpha, f1, a1, pc.extensor, tc)
    ft2, v2 = tendon_unit_kernel(pc.flexor.l_off - r * alpha, f2, a2, pc.flexor, tc)
    if contacts < 0:
        stop = limit_torque_kernel(alpha, omega, pc)
    else:
        stop = limit_torque_in_contact_kernel(alpha, omega, pc, contacts & 3)
    tau = r * (ft2 - ft1) + stop
    return (tau - gravity_torque_kernel(alpha, pc) - tau_load) / pc.inertia, v1, v2


@array_kernel
def system_rates_kernel(t, t_window, alpha, omega, s1, s2, f1, f2, command, sc, loads, contacts):
    """The whole system's rates at time t: (dα/dt, dω/dt, ds1/dt, ds2/dt, df1/dt, df2/dt).

    (α, ω) are the joint's states; (s1, s2) the muscles' activations where they are
    states (``sc.activation_at >= 0``), and ignored otherwise (their rates are then 0);
    (f1, f2) the fibres' length deviations where the tendons are compliant
    (``sc.tendon_at >= 0``), ignored otherwise (rates 0).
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
    if sc.tendon_at >= 0:  # compliant tendons: the fibres' lengths are states
        d_omega, v1, v2 = tendon_acceleration_kernel(
            alpha, omega, a1, a2, f1, f2, tau_load, sc.plant, sc.tendon, contacts
        )
        return omega, d_omega, ds1, ds2, -v1, -v2
    return omega, angular_acceleration_kernel(alpha, omega, a1, a2, tau_load, sc.plant, contacts), ds1, ds2, 0.0, 0.0


@array_kernel
def activation_states_kernel(x, sc):
    """(s1, s2) of :func:`system_rates_kernel` from the state vector (0, 0 without activation dynamics)."""
    i = sc.activation_at
    if i < 0:
        return 0.0, 0.0
    return x[i], x[i + 1]


@array_kernel
def fibre_states_kernel(x, sc):
    """(f1, f2) of :func:`system_rates_kernel` from the state vector (0, 0 with rigid tendons)."""
    i = sc.tendon_at
    if i < 0:
        return 0.0, 0.0
    return x[i], x[i + 1]


@array_kernel
def store_states_kernel(x, y0, y1, y2, y3, y4, y5, sc):
    """Write (α, ω, s1, s2, f1, f2) (or their rates) into the state vector (s1, s2 only with activation
    dynamics, f1, f2 only with compliant tendons)."""
    x[0] = y0
    x[1] = y1
    i = sc.activation_at
    if i >= 0:
        x[i] = y2
        x[i + 1] = y3
    j = sc.tendon_at
    if j >= 0:
        x[j] = y4
        x[j + 1] = y5


@array_kernel
def system_rhs_kernel(t, t_window, x, command, sc, loads, contacts, dx):
    """dx/dt of the whole system at time t, written into ``dx``: :func:`system_rates_kernel`
    laid out as the state vector (the joint's states first, then the activations, then the fibres)."""
    s1, s2 = activation_states_kernel(x, sc)
    f1, f2 = fibre_states_kernel(x, sc)
    d_alpha, d_omega, ds1, ds2, df1, df2 = system_rates_kernel(
        t, t_window, x[0], x[1], s1, s2, f1, f2, command, sc, loads, contacts
    )
    store_states_kernel(dx, d_alpha, d_omega, ds1, ds2, df1, df2, sc)


@array_kernel
def system_start_kernel(x, held, sc):
    """At t = 0, after the drive's first sample: activations declared NaN start at u(0),
    fibres declared NaN at rest in balance with their tendons (at α(0) and a(0))."""
    i = sc.activation_at
    if i >= 0:
        if math.isnan(x[i]):
            x[i] = held[0]
        if math.isnan(x[i + 1]):
            x[i + 1] = held[1]
    j = sc.tendon_at
    if j >= 0:
        pc = sc.plant
        a1, a2 = muscle_activations_kernel(x, held[0], held[1], sc)
        if math.isnan(x[j]):
            x[j] = fibre_equilibrium_kernel(pc.extensor.l_off + pc.r * x[0], a1, pc.extensor, sc.tendon)
        if math.isnan(x[j + 1]):
            x[j + 1] = fibre_equilibrium_kernel(pc.flexor.l_off - pc.r * x[0], a2, pc.flexor, sc.tendon)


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
# Where the outputs that evaluate the muscles' curves lie in OUTPUT_SIGNALS: [first, end).
_MUSCLES_FIRST, _MUSCLES_END = 2, 7
#: The :data:`OUTPUT_SIGNALS` that evaluate the muscles' curves, most of the cost of
#: :func:`system_outputs_kernel`.
MUSCLE_OUTPUTS = OUTPUT_SIGNALS[_MUSCLES_FIRST:_MUSCLES_END]


@array_kernel
def system_outputs_kernel(t, x, held, sc, loads, row_owner, out, per_load, muscles):
    """The recorded signals at time t, state x and held command: :data:`OUTPUT_SIGNALS` into
    ``out``, and each load's torque into ``per_load[row_owner[k]]`` (summed over its rows).

    Without ``muscles``, the :data:`MUSCLE_OUTPUTS` are left NaN (the others are the same).
    """
    pc = sc.plant
    r = pc.r
    alpha, omega = x[0], x[1]
    a1, a2 = muscle_activations_kernel(x, held[0], held[1], sc)
    out[0] = a1
    out[1] = a2
    if not muscles:
        for j in range(_MUSCLES_FIRST, _MUSCLES_END):
            out[j] = math.nan
    elif sc.tendon_at >= 0:
        tendon_outputs_kernel(alpha, a1, a2, x[sc.tendon_at], x[sc.tendon_at + 1], pc, sc.tendon, out)
    else:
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


@array_kernel
def tendon_outputs_kernel(alpha, a1, a2, f1, f2, pc, tc, out):
    """Forces, torque, stiffness and viscosity (``out[2:7]``) with compliant tendons.

    The forces are the tendons'; the stiffness is the series one, r² Σ k_m k_t/(k_m + k_t),
    with each fibre's stiffness at its current velocity; the viscosity −∂τ/∂ω is 0: the
    tendons' forces depend on α and the fibre states, not on ω.
    """
    r = pc.r
    d1 = pc.extensor.l_off + r * alpha
    d2 = pc.flexor.l_off - r * alpha
    ft1, v1 = tendon_unit_kernel(d1, f1, a1, pc.extensor, tc)
    ft2, v2 = tendon_unit_kernel(d2, f2, a2, pc.flexor, tc)
    out[2] = ft1
    out[3] = ft2
    out[4] = r * (ft2 - ft1)
    k1 = series_stiffness_kernel(f1, d1 - f1, v1, a1, pc.extensor, tc)
    k2 = series_stiffness_kernel(f2, d2 - f2, v2, a2, pc.flexor, tc)
    out[5] = r * r * (k1 + k2)
    out[6] = 0.0


@loop_kernel
def outputs_over_samples_kernel(t, states, excitations, sc, loads, row_owner, out, per_load, muscles):
    """:func:`system_outputs_kernel` at every recorded sample."""
    for i in range(t.size):
        system_outputs_kernel(t[i], states[i], excitations[i], sc, loads, row_owner, out[i], per_load[i], muscles)


@loop_kernel
def system_rhs(t, t_window, x, held, sc, drive, loads, dx):
    """:func:`system_rhs_kernel` with every contact following the state, callable from Python.

    The drive's command is that of the interval containing ``t_window``, given ``held``.
    """
    system_rhs_kernel(t, t_window, x, drive_command(drive, t_window, held), sc, loads, -1, dx)
