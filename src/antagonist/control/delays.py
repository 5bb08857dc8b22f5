"""Reflex-loop delays: the controller's delay lines, and its sample as the engines call it.

Beyond the paper (docs/controller.md, "Reflex-loop delays"). Each path has its own
transport delay, a whole number of controller samples (``ControllerOptions.delay_*``):

* afferent: the spindle's α and ω (``delay_spindle``), the load torque of (12) and
  (17) (``delay_load``), the stiffness estimate's inputs (``delay_stiffness``: α and ω of
  K_comp, and the muscles' activations when ``k_comp_activations = "delayed"``);
* efferent: the motor command (a1, a2) on its way to the muscles (``delay_efferent``).

All delay lines share one ring of :data:`HISTORY_ROW` floats per sample in the
controller's memory, ``1 + longest delay`` rows long: what was measured at the sample
(α, ω, τ_L), the activations the muscles had (``m``: the command ``delay_efferent`` ago,
or the activation states when those are part of the state vector) and the command sent
(``u``). A signal delayed by d samples is read from the row written d samples earlier,
so it equals the undelayed signal shifted by exactly d samples. Before t = 0 the loop is
taken to have rested in its first sample: the first row fills the whole ring, so for the
first d samples a delayed signal holds its value at t = 0.

At the first sample there is no earlier activation to measure: K_comp uses the command
there, whatever ``k_comp_activations`` says.
"""

from __future__ import annotations

import math

from antagonist._jit import array_kernel
from antagonist.control.kernels import STATE_COUNT, STATE_SIZE, controller_update_kernel, divergence_kernel
from antagonist.errors import ValidationError

__all__ = [
    "DELAY_OPTIONS",
    "HISTORY_ROW",
    "K_COMP_ACTIVATIONS",
    "MAX_DELAY",
    "check_whole_samples",
    "controller_command",
    "controller_sample",
    "history_read_kernel",
    "history_write_kernel",
]

#: The longest reflex-loop delay of each path [s].
MAX_DELAY = 0.1
#: The delay options of :class:`ControllerOptions`, one per path.
DELAY_OPTIONS = ("delay_spindle", "delay_load", "delay_stiffness", "delay_efferent")
#: The choices of ``k_comp_activations``, in the order of ``ControllerConstants.k_comp_source``.
K_COMP_ACTIVATIONS = ("command", "muscles", "delayed")


def check_whole_samples(key: str, delay: float, rate: float) -> None:
    """Refuse a delay that is not a whole number of controller samples, naming the nearest valid ones."""
    n = delay * rate
    if abs(n - round(n)) <= 1e-9 * max(1.0, n):
        return
    period = 1.0 / rate
    valid = [k * period for k in (math.floor(n), math.ceil(n)) if k * period <= MAX_DELAY * (1 + 1e-12)]
    nearest = " and ".join(f"{v:.10g}" for v in valid)
    raise ValidationError(
        key,
        f"must be a whole number of controller samples (1/{rate:g} Hz = {period * 1e3:.6g} ms), got {delay:.10g} s "
        f"({n:.6g} samples); the nearest valid value{'s are' if len(valid) > 1 else ' is'} {nearest} s",
    )


#: Floats per row of the delay lines' ring: α, ω, τ_L, m1, m2, u1, u2.
HISTORY_ROW = 7
_ALPHA, _OMEGA, _TAU, _M1, _M2, _U1, _U2 = range(HISTORY_ROW)
#: The state vector's entries before the muscles' activations (the joint's α, ω), when those are states.
_ACTIVATIONS_AT = 2


@array_kernel
def history_write_kernel(history, rows, k, column, value):
    """Write ``value`` into ``column`` of the row of sample ``k``; at k = 0 into every row (the rest before t = 0)."""
    if k == 0:
        for j in range(rows):
            history[j * HISTORY_ROW + column] = value
    else:
        history[(k % rows) * HISTORY_ROW + column] = value


@array_kernel
def history_read_kernel(history, rows, k, delay, column):
    """``column`` as written at sample ``k − delay`` (0 <= delay < rows)."""
    return history[((k - delay + rows) % rows) * HISTORY_ROW + column]


def controller_command(drive, t_window, held):
    """Between samples the controller's output is held (zero-order hold): constants over the interval."""
    return held[0], 0.0, held[1], 0.0, 0.0, 0.0


def controller_sample(drive, t, x, tau_load, pc, memory, row, held):
    """One controller sample at state x (α = x[0], ω = x[1]) and measured load torque.

    ``memory`` holds the controller state (:data:`~antagonist.control.kernels.STATE_SIZE`
    floats), the adaptation window's ring, then the delay lines' ring (``drive.history``
    rows); ``row`` receives the :data:`~antagonist.control.kernels.CONTROLLER_SIGNALS`;
    ``held`` the command as it reaches the muscles (``delay_efferent`` late). Returns a
    :func:`~antagonist.control.kernels.divergence_kernel` code.
    """
    cc = drive.cc
    rows = drive.history
    state = memory[:STATE_SIZE]
    ring = memory[STATE_SIZE : STATE_SIZE + drive.window]
    history = memory[STATE_SIZE + drive.window :]
    k = int(state[STATE_COUNT])
    dynamic = x.shape[0] >= _ACTIVATIONS_AT + 2  # the muscles' activations are states
    history_write_kernel(history, rows, k, _ALPHA, x[0])
    history_write_kernel(history, rows, k, _OMEGA, x[1])
    history_write_kernel(history, rows, k, _TAU, tau_load)
    d_spindle, d_stiffness, d_efferent = int(cc.delay_spindle), int(cc.delay_stiffness), int(cc.delay_efferent)
    alpha_s = history_read_kernel(history, rows, k, d_spindle, _ALPHA)
    omega_s = history_read_kernel(history, rows, k, d_spindle, _OMEGA)
    tau_s = history_read_kernel(history, rows, k, int(cc.delay_load), _TAU)
    alpha_k = history_read_kernel(history, rows, k, d_stiffness, _ALPHA)
    omega_k = history_read_kernel(history, rows, k, d_stiffness, _OMEGA)

    # The activations of K_comp (9): the command (0), the muscles' now (1), or those delay_stiffness ago (2).
    source = int(cc.k_comp_source)
    if source == 2 and d_stiffness == 0:
        source = 1
    measured = (k > 0) & ((source == 2) | ((source == 1) & (dynamic | (d_efferent > 0))))
    m1 = m2 = 0.0
    if measured and source == 2:
        m1 = history_read_kernel(history, rows, k, d_stiffness, _M1)
        m2 = history_read_kernel(history, rows, k, d_stiffness, _M2)
    elif measured and dynamic:
        m1, m2 = x[_ACTIVATIONS_AT], x[_ACTIVATIONS_AT + 1]
    elif measured:
        m1 = history_read_kernel(history, rows, k, d_efferent, _U1)
        m2 = history_read_kernel(history, rows, k, d_efferent, _U2)

    a1, a2 = controller_update_kernel(
        t,
        alpha_s,
        omega_s,
        tau_s,
        alpha_k,
        omega_k,
        m1,
        m2,
        measured,
        pc,
        cc,
        drive.position,
        drive.stiffness,
        state,
        ring,
        row,
    )
    history_write_kernel(history, rows, k, _U1, a1)
    history_write_kernel(history, rows, k, _U2, a2)
    held[0] = history_read_kernel(history, rows, k, d_efferent, _U1)
    held[1] = history_read_kernel(history, rows, k, d_efferent, _U2)
    # What the muscles have from this sample on, for a later 'delayed' K_comp.
    if dynamic and math.isfinite(x[_ACTIVATIONS_AT]) and math.isfinite(x[_ACTIVATIONS_AT + 1]):
        history_write_kernel(history, rows, k, _M1, x[_ACTIVATIONS_AT])
        history_write_kernel(history, rows, k, _M2, x[_ACTIVATIONS_AT + 1])
    else:  # without activation dynamics (or before the activations start, at t = 0): the command held
        history_write_kernel(history, rows, k, _M1, held[0])
        history_write_kernel(history, rows, k, _M2, held[1])
    return divergence_kernel(x[0], x[1], row, drive.limit)
