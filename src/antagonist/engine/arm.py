"""Simulate the two-joint arm: held activations and joint torques, two integrators, or in closed loop.

Open loop: the activations of the six muscles and the external joint torques are held
constant over the run; the state is (q1, q2, q̇1, q̇2). Both integrators call the same
compiled right-hand side (:func:`~antagonist.model.arm.kernels.forward_dynamics_kernel`):

* ``method="rk4"``: classical fixed-step RK4 in one compiled loop (step ``dt``);
* ``method="DOP853"`` (or any of ``solve_ivp``'s): scipy's adaptive integrator with the
  given tolerances, the reference.

The stops switch (MODEL.md 1), so a run that reaches them is accurate to the step only.

Closed loop: with ``controller`` (an :class:`~antagonist.control.arm_controller.ArmControllerSpec`)
the activations come from the arm's controller at its sample rate, held between samples,
and RK4 runs ``dt`` steps in between (:mod:`antagonist.engine.arm_loop`); ``hand_field``
adds a velocity-dependent hand force F = B ẋ.

Activation dynamics (``arm.activation_dynamics``, or the ``activation_dynamics`` argument;
off by default): the state grows to (q1, q2, q̇1, q̇2, a_1..a_6), each a_i following its
excitation u_i (the held activations, or the controller's commands) by the one-joint
model's first-order law (:func:`~antagonist.model.activation_dynamics.activation_rate_kernel`,
:func:`arm_dynamic_rates`), integrated by the same RK4 (or ``solve_ivp``) with the joints.
Off, the run is the 4-state one, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from antagonist._jit import array_kernel, loop_kernel
from antagonist.control.arm_controller import ArmControllerSpec
from antagonist.engine.arm_loop import ArmLoopRun, run_arm_loop
from antagonist.errors import SimulationError, ValidationError
from antagonist.model.activation_dynamics import ActivationDynamics, activation_rate_kernel
from antagonist.model.arm.kernels import forward_dynamics_kernel
from antagonist.model.arm.parameters import ArmParams
from antagonist.model.arm.tendon import check_rk4_step, fibre_start_kernel, tendon_rates_kernel
from antagonist.validation import Bounds, check_activation, check_array, check_number

__all__ = ["ArmLoopRun", "ArmRun", "arm_dynamic_rates", "arm_rates", "run_arm_rk4", "simulate_arm"]


@array_kernel
def arm_rates(x, act, tau, ac, out):
    """Write dx/dt of x = (q1, q2, q̇1, q̇2) into ``out``."""
    out[0] = x[2]
    out[1] = x[3]
    out[2], out[3] = forward_dynamics_kernel(x[0], x[1], x[2], x[3], act, tau[0], tau[1], ac)


@array_kernel
def arm_dynamic_rates(x, u, tau, ac, adc, out):
    """Write dx/dt of x = (q1, q2, q̇1, q̇2, a_1..a_6) into ``out``: the muscles see the states a_i,
    which follow the excitations ``u`` by :func:`~antagonist.model.activation_dynamics.activation_rate_kernel`."""
    out[0] = x[2]
    out[1] = x[3]
    out[2], out[3] = forward_dynamics_kernel(x[0], x[1], x[2], x[3], x[4:], tau[0], tau[1], ac)
    for i in range(6):
        out[4 + i] = activation_rate_kernel(u[i], x[4 + i], adc)


@loop_kernel
def arm_tendon_rates(x, u, tau, ac, adc, tc, out):
    """Write dx/dt of x = (q1, q2, q̇1, q̇2, [a_1..a_6,] ΔL_f,1..ΔL_f,6) into ``out``: compliant tendons
    (:func:`~antagonist.model.arm.tendon.tendon_rates_kernel`), with or without activation dynamics."""
    tendon_rates_kernel(x, u, tau[0], tau[1], ac, adc, tc, out)


@array_kernel
def _stage(x, act, tau, ac, adc, tc, out):
    if tc.model != 0.0:
        arm_tendon_rates(x, act, tau, ac, adc, tc, out)
    elif adc.model == 0.0:
        arm_rates(x, act, tau, ac, out)
    else:
        arm_dynamic_rates(x, act, tau, ac, adc, out)


@loop_kernel
def run_arm_rk4(x0, act, tau, dt, n_steps, record_every, ac, adc, tc, out):
    """Classical RK4 from ``x0`` (4 states, 6 more with activation dynamics ``adc`` on, 6 more with
    compliant tendons ``tc``); every ``record_every``-th state into the rows of ``out``. ``act``:
    held activations, or excitations."""
    n = x0.size
    x = x0.copy()
    k1, k2, k3, k4, y = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    out[0] = x
    row = 1
    for step in range(1, n_steps + 1):
        _stage(x, act, tau, ac, adc, tc, k1)
        for i in range(n):
            y[i] = x[i] + 0.5 * dt * k1[i]
        _stage(y, act, tau, ac, adc, tc, k2)
        for i in range(n):
            y[i] = x[i] + 0.5 * dt * k2[i]
        _stage(y, act, tau, ac, adc, tc, k3)
        for i in range(n):
            y[i] = x[i] + dt * k3[i]
        _stage(y, act, tau, ac, adc, tc, k4)
        for i in range(n):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if step % record_every == 0:
            out[row] = x
            row += 1


@dataclass(frozen=True)
class ArmRun:
    """A run of the arm: ``t`` (n,) [s], ``q`` (n, 2) [rad], ``qdot`` (n, 2) [rad/s].

    ``a`` (n, 6): the muscles' activation states with activation dynamics on (the held
    ``activations`` are then the excitations u), None without; ``fibres`` (n, 6) [m]: the
    fibre length deviations ΔL_f,i with compliant tendons, None with rigid ones.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    method: str
    a: np.ndarray | None = None
    fibres: np.ndarray | None = None

    units: ClassVar[dict[str, str]] = {"t": "s", "q": "rad", "qdot": "rad/s", "a": "", "fibres": "m"}


def simulate_arm(
    arm: ArmParams,
    q0,
    qdot0=(0.0, 0.0),
    activations=0.0,
    duration: float = 1.0,
    *,
    load_torque=(0.0, 0.0),
    method: str = "rk4",
    dt: float = 1e-4,
    record_dt: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    controller: ArmControllerSpec | None = None,
    hand_field=None,
    activation_dynamics: ActivationDynamics | None = None,
    a0=None,
) -> ArmRun | ArmLoopRun:
    """Integrate the arm from (q0, q̇0) for ``duration`` [s] with held activations and joint torques.

    Parameters
    ----------
    arm : ArmParams
    q0, qdot0 : sequence of 2 floats
        Initial angles [rad] (shoulder, elbow) and angular velocities [rad/s].
    activations : float or sequence of 6 floats
        Held activations in [0, 1] (MUSCLE_NAMES order); with activation dynamics, the held
        excitations u.
    duration : float
        Length of the run [s].
    load_torque : sequence of 2 floats
        Held external joint torques [Nm], positive in flexion.
    method : str
        ``"rk4"`` (compiled, fixed step ``dt`` [s]) or a ``solve_ivp`` method (``"DOP853"``).
    record_dt : float, optional
        Spacing of the recorded samples [s]; a multiple of ``dt`` for RK4. Default: ``dt``
        for RK4, 1 ms for ``solve_ivp``.
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    controller : ArmControllerSpec, optional
        Close the loop: ``activations`` is ignored, the controller sends them at its sample
        rate (held between samples); ``dt`` must divide the sample period; RK4 only. Returns
        an :class:`ArmLoopRun` (one row per controller sample).
    hand_field : 2 x 2 array, optional
        B [N s/m] of a hand force F = B ẋ (e.g. the curl field [[0, 13], [-13, 0]]),
        closed loop only.
    activation_dynamics : ActivationDynamics, optional
        Replaces ``arm.activation_dynamics`` (default: the arm's, off unless set). When on,
        the six activations are states following the excitations (the held ``activations``,
        or the controller's commands) by the one-joint model's law; the run's ``a`` holds them.
    a0 : float or sequence of 6 floats, optional
        Initial activation states in [0, 1], with activation dynamics only; default the
        first excitations (the held ones, or the controller's first command).
    """
    if not isinstance(arm, ArmParams):
        raise TypeError(f"arm must be an ArmParams, got {arm!r}")
    if activation_dynamics is not None:
        if not isinstance(activation_dynamics, ActivationDynamics):
            raise TypeError(f"activation_dynamics must be an ActivationDynamics, got {activation_dynamics!r}")
        arm = dataclasses.replace(arm, activation_dynamics=activation_dynamics)
    dynamic = arm.activation_dynamics.enabled
    adc = arm.activation_dynamics.constants()
    tc = arm.tendon.constants()
    if a0 is not None and not dynamic:
        raise ValidationError("a0", "initial activations need activation dynamics (ActivationDynamics(model=...))")
    x0 = np.concatenate([check_array("q0", q0, Bounds(), "rad"), check_array("qdot0", qdot0, Bounds(), "rad/s")])
    x0 = np.array(x0, dtype=float, order="C")
    if x0.shape != (4,):
        raise ValidationError("q0", "q0 and qdot0 must have 2 components each (shoulder, elbow)")
    start = None if a0 is None else np.broadcast_to(check_activation("a0", a0), (6,))
    # Fresh writeable arrays: a read-only view would compile the kernels again as another type.
    act = np.array(np.broadcast_to(check_activation("activations", activations), (6,)), dtype=float, order="C")
    tau = np.array(np.broadcast_to(check_array("load_torque", load_torque, Bounds(), "Nm"), (2,)), dtype=float)
    duration = check_number("duration", duration, Bounds(gt=0.0), "s")
    if controller is not None:
        if record_dt is not None:
            raise ValidationError("record_dt", "the closed loop records every controller sample; leave record_dt out")
        return _closed_loop(arm, controller, x0, tau, duration, method, dt, hand_field, start)
    if hand_field is not None:
        raise ValidationError("hand_field", "a hand force field needs the closed loop (give a controller)")
    ac, tc = arm.constants(), arm.tendon.constants()
    x0 = open_loop_start(x0, act, start, ac, adc, tc)
    if method == "rk4":
        dt = check_number("dt", dt, Bounds(gt=0.0), "s")
        n_steps = max(1, round(duration / dt))
        dt = duration / n_steps
        check_rk4_step(arm, dt, "dt")
        every = (
            1 if record_dt is None else max(1, round(check_number("record_dt", record_dt, Bounds(gt=0.0), "s") / dt))
        )
        out = np.empty((n_steps // every + 1, x0.size))
        run_arm_rk4(x0, act, tau, dt, n_steps, every, ac, adc, tc, out)
        return _arm_run(np.arange(out.shape[0]) * (every * dt), out, "rk4", arm)
    from scipy.integrate import solve_ivp

    record = 1e-3 if record_dt is None else check_number("record_dt", record_dt, Bounds(gt=0.0), "s")
    n = max(1, math.floor(duration / record + 1e-9))
    t_eval = np.append(np.arange(n + 1) * record, duration) if n * record < duration * (1 - 1e-12) else None
    t_eval = np.arange(n + 1) * (duration / n) if t_eval is None else t_eval
    rates = np.empty(x0.size)

    def rhs(_t, x):
        _stage(np.ascontiguousarray(x), act, tau, ac, adc, tc, rates)
        return rates.copy()

    sol = solve_ivp(rhs, (0.0, duration), x0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise SimulationError(f"the arm run with {method} failed: {sol.message}")
    return _arm_run(sol.t, sol.y.T, method, arm)


def open_loop_start(x0, act, a0, ac, adc, tc) -> np.ndarray:
    """The open loop's initial state: (q, q̇), then a (``a0``, default the held ``act``) with activation
    dynamics, then the fibres at rest in balance with their tendons with compliant tendons."""
    parts = [x0]
    if adc.model != 0.0:
        parts.append(act if a0 is None else np.asarray(a0, dtype=float))
    if tc.model != 0.0:
        parts.append(np.full(6, np.nan))
    x = np.ascontiguousarray(np.concatenate(parts))
    if tc.model != 0.0:
        fibre_start_kernel(x, np.ascontiguousarray(x[4:10]) if adc.model != 0.0 else act, x.size - 6, ac, tc)
    return x


def _arm_run(t, states, method, arm) -> ArmRun:
    """An :class:`ArmRun` from the states (n, 4 [+ 6] [+ 6]) at times ``t``."""
    dynamic, tendon = arm.activation_dynamics.enabled, arm.tendon.enabled
    a = states[:, 4:10].copy() if dynamic else None
    fibres = states[:, -6:].copy() if tendon else None
    return ArmRun(t, states[:, :2].copy(), states[:, 2:4].copy(), method, a, fibres)


def _closed_loop(arm, controller, x0, tau, duration, method, dt, hand_field, a0):
    if not isinstance(controller, ArmControllerSpec):
        raise TypeError(f"controller must be an ArmControllerSpec, got {controller!r}")
    if method != "rk4":
        raise ValidationError("method", f"the closed loop runs with 'rk4' only, got {method!r}")
    period = 1.0 / controller.options.sample_rate
    dt = check_number("dt", dt, Bounds(gt=0.0, le=period), "s")
    substeps = round(period / dt)
    if abs(substeps * dt - period) > 1e-9 * period:
        raise ValidationError("dt", f"must divide the controller's sample period {period:g} s, got {dt:g} s")
    check_rk4_step(arm, dt, "dt")
    field = np.zeros((2, 2)) if hand_field is None else check_array("hand_field", hand_field, Bounds(), "N s/m")
    if field.shape != (2, 2):
        raise ValidationError("hand_field", f"must be a 2 x 2 matrix [N s/m], got shape {field.shape}")
    return run_arm_loop(arm, controller, x0, tau, field, duration, substeps, a0)
