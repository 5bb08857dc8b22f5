"""The arm in closed loop with its controller: a sampled-data system, compiled.

As the one-joint loop (docs/controller.md): at each controller sample (1 kHz by default)
the controller (:func:`~antagonist.control.arm_kernels.arm_controller_step_kernel`) reads
the joints' state and the measured external joint torques and sends six activations, held
(zero-order hold) while classical RK4 integrates the arm over the sample in ``substeps``
steps. External loads: held joint torques and a velocity-dependent hand force field
F = B ẋ [N] (B [N s/m], e.g. a curl field), applied as joint torques Jᵀ F and evaluated at
every stage of RK4; the controller's load sensors (the Golgi tendon organs of (12), (17))
measure their sum at the sample, as τ_L in the sign of the paper's (7) (τ_L = −τ_ext: positive
where the load opposes flexion), so that the compliant offset (12) yields to it as the
one-joint controller does. A run stops with
:class:`~antagonist.errors.SimulationError` as the one-joint loop does (state not finite,
|q̇| > 1e4 rad/s, an α-motor-neuron or stiffness output beyond ``activation_limit``).
With the arm's activation dynamics on, the commands are excitations: the state carries the
six activations, which follow them (:func:`~antagonist.engine.arm.arm_dynamic_rates`'s law).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from antagonist._jit import array_kernel, kernel, loop_kernel
from antagonist.control.arm_controller import ArmControllerSpec
from antagonist.control.arm_kernels import ARM_STATE_SIZE, arm_controller_step_kernel, arm_divergence_kernel
from antagonist.control.kernels import CONTROLLER_SIGNALS, divergence_message
from antagonist.errors import SimulationError
from antagonist.model.activation_dynamics import activation_rate_kernel
from antagonist.model.arm.kernels import forward_dynamics_kernel, jacobian_kernel
from antagonist.model.arm.tendon import fibre_start_kernel, tendon_rates_kernel

__all__ = [
    "ArmLoopRun",
    "arm_divergence_message",
    "field_torque_kernel",
    "loop_inputs",
    "loop_samples",
    "run_arm_loop",
    "run_loop_kernel",
]


@kernel
def field_torque_kernel(q1, q2, w1, w2, tau, field, ac):
    """Joint torques [Nm] of the held torques ``tau`` plus Jᵀ B ẋ, ẋ = J q̇, B = ``field`` (B11, B12, B21, B22)."""
    j11, j12, j21, j22 = jacobian_kernel(q1, q2, ac)
    vx, vy = j11 * w1 + j12 * w2, j21 * w1 + j22 * w2
    fx, fy = field[0] * vx + field[1] * vy, field[2] * vx + field[3] * vy
    return tau[0] + j11 * fx + j21 * fy, tau[1] + j12 * fx + j22 * fy


@array_kernel
def _rates(x, act, tau, field, ac, adc, tc, out):
    t1, t2 = field_torque_kernel(x[0], x[1], x[2], x[3], tau, field, ac)
    if tc.model != 0.0:  # compliant tendons (and activation dynamics, if on)
        tendon_rates_kernel(x, act, t1, t2, ac, adc, tc, out)
        return
    out[0] = x[2]
    out[1] = x[3]
    if adc.model == 0.0:
        out[2], out[3] = forward_dynamics_kernel(x[0], x[1], x[2], x[3], act, t1, t2, ac)
        return
    # activation dynamics: the muscles see the states a_i, which follow the commands (the excitations)
    out[2], out[3] = forward_dynamics_kernel(x[0], x[1], x[2], x[3], x[4:], t1, t2, ac)
    for i in range(6):
        out[4 + i] = activation_rate_kernel(act[i], x[4 + i], adc)


@loop_kernel
def run_loop_kernel(x0, tau, field, start_at_command, substeps, n_samples, ac, adc, tc, ccs, lc, traj, kref1, kref2,
                    coact, ring_size, limit, xs, acts, sig):  # fmt: skip
    """Fill xs (n+1, 4 or 10), acts (n, 6), sig (n, 2, 10); return (code, joint, sample) (code 0: finished).

    With activation dynamics and ``start_at_command``, the activation states start at the
    first command (the excitations u(0)); with compliant tendons, fibre states given as NaN
    start at rest in balance with their tendons at the first activations.
    """
    dt_c = ccs[0].dt
    h = dt_c / substeps
    nx = x0.size
    state = np.zeros(ARM_STATE_SIZE)
    ring = np.zeros((2, ring_size))
    act = np.zeros(6)
    measured = np.zeros(2)
    k1, k2, k3, k4, y = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
    x = x0.copy()
    xs[0] = x
    for k in range(n_samples):
        e1, e2 = field_torque_kernel(x[0], x[1], x[2], x[3], tau, field, ac)
        measured[0], measured[1] = -e1, -e2  # τ_L in the sign of (7): positive opposes flexion
        arm_controller_step_kernel(k * dt_c, x, measured, ac, ccs, lc, traj, kref1, kref2, coact, state, ring, act,
                                   sig[k])  # fmt: skip
        acts[k] = act
        if k == 0:
            if start_at_command:
                x[4:10] = act
            if tc.model != 0.0:  # fibres at rest with their tendons, at the first activations
                fibre_start_kernel(x, x[4:10] if adc.model != 0.0 else act, nx - 6, ac, tc)
            xs[0] = x
        code, joint = arm_divergence_kernel(x, sig[k], limit)
        if code != 0:
            return code, joint, k
        for _ in range(substeps):
            _rates(x, act, tau, field, ac, adc, tc, k1)
            for i in range(nx):
                y[i] = x[i] + 0.5 * h * k1[i]
            _rates(y, act, tau, field, ac, adc, tc, k2)
            for i in range(nx):
                y[i] = x[i] + 0.5 * h * k2[i]
            _rates(y, act, tau, field, ac, adc, tc, k3)
            for i in range(nx):
                y[i] = x[i] + h * k3[i]
            _rates(y, act, tau, field, ac, adc, tc, k4)
            for i in range(nx):
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        xs[k + 1] = x
    return 0, 0, n_samples


@dataclass(frozen=True)
class ArmLoopRun:
    """A closed-loop run of the arm, one row per controller sample.

    ``t`` (n,) [s], ``q`` (n, 2) [rad], ``qdot`` (n, 2) [rad/s] at the samples;
    ``activations`` (n, 6) the commands sent there (MUSCLE_NAMES order; with activation
    dynamics the excitations u); ``controller`` (n, 2, 10) each joint's CONTROLLER_SIGNALS
    (:meth:`signal`); ``a`` (n, 6) the activation states at the samples with activation
    dynamics on, else None; ``fibres`` (n, 6) [m] the fibre length deviations with compliant
    tendons, else None.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    activations: np.ndarray
    controller: np.ndarray
    method: str = "rk4"
    a: np.ndarray | None = None
    fibres: np.ndarray | None = None

    units: ClassVar[dict[str, str]] = {"t": "s", "q": "rad", "qdot": "rad/s", "activations": "", "a": "",
                                       "fibres": "m"}  # fmt: skip

    def signal(self, name: str, joint: int) -> np.ndarray:
        """One controller signal (CONTROLLER_SIGNALS: reference, ..., k_star, k_comp, a_k) of joint 0 or 1."""
        if name not in CONTROLLER_SIGNALS:
            raise ValueError(f"unknown controller signal {name!r}; choose one of: {', '.join(CONTROLLER_SIGNALS)}")
        return self.controller[:, joint, CONTROLLER_SIGNALS.index(name)]


def loop_inputs(arm, controller: ArmControllerSpec):
    """The arguments of :func:`run_loop_kernel` that come from the arm and the controller, in its order."""
    ccs, lc = controller.constants()
    kref = [np.ascontiguousarray(r.table()) for r in controller.stiffness]
    return (arm.constants(), arm.activation_dynamics.constants(), arm.tendon.constants(), ccs, lc,
            controller.trajectory.table(), kref[0], kref[1], controller.coactivation_table(), controller.window_samples,
            controller.options.activation_limit)  # fmt: skip


def arm_divergence_message(controller: ArmControllerSpec, code: int, joint: int, k: int, x, sig) -> str:
    """Why a closed loop stopped at sample ``k`` (the one-joint message, with the joint's name)."""
    name = ("shoulder", "elbow")[joint]
    msg = divergence_message(code, k * controller.constants()[0][0].dt, x[joint], x[2 + joint], sig[joint],
                             controller.options.activation_limit)  # fmt: skip
    return msg.replace("state alpha", f"{name}: q").replace("omega =", "qdot =")


def run_arm_loop(arm, controller: ArmControllerSpec, x0, tau, field, duration: float, substeps: int,
                 a0=None) -> ArmLoopRun:  # fmt: skip
    """Run the closed loop (module doc); inputs already checked by :func:`~antagonist.engine.arm.simulate_arm`.

    With ``arm.activation_dynamics`` on, ``a0`` (6,) are the initial activation states, or
    None to start them at the first command.
    """
    x0 = loop_start(arm, x0, a0)
    n = loop_samples(controller, duration)
    xs, acts, sig = np.empty((n + 1, x0.size)), np.zeros((n, 6)), np.zeros((n, 2, len(CONTROLLER_SIGNALS)))
    field = np.ascontiguousarray(field, dtype=float).reshape(4)
    start = arm.activation_dynamics.enabled and a0 is None
    code, joint, k = run_loop_kernel(x0, tau, field, start, substeps, n, *loop_inputs(arm, controller), xs, acts,
                                     sig)  # fmt: skip
    if code != 0:
        raise SimulationError(arm_divergence_message(controller, int(code), int(joint), int(k), xs[k], sig[k]))
    t = np.arange(n) * controller.constants()[0][0].dt
    a = xs[:n, 4:10].copy() if arm.activation_dynamics.enabled else None
    fibres = xs[:n, -6:].copy() if arm.tendon.enabled else None
    return ArmLoopRun(t, xs[:n, :2].copy(), xs[:n, 2:4].copy(), acts, sig, a=a, fibres=fibres)


def loop_start(arm, x0, a0=None) -> np.ndarray:
    """The closed loop's initial state: (q, q̇), then a (``a0``, or zeros that the first command replaces)
    with activation dynamics, then NaN fibres (set at rest in the loop) with compliant tendons."""
    parts = [x0]
    if arm.activation_dynamics.enabled:
        parts.append(np.zeros(6) if a0 is None else np.asarray(a0, dtype=float))
    if arm.tendon.enabled:
        parts.append(np.full(6, np.nan))
    return np.ascontiguousarray(np.concatenate(parts))


def loop_samples(controller: ArmControllerSpec, duration: float) -> int:
    """Controller samples of a closed loop of ``duration`` [s]."""
    return max(1, round(duration * controller.options.sample_rate))
