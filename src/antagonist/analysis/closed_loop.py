"""The closed loop at rest: its equilibrium, and the controller's update linearised there.

The operating point is the closed loop of a scenario at rest with its references held at
their values at time ``at`` and every load off but tip masses: τ_L = 0, so the compliant
offset (12) is 0 and the adaptation (17) is gated off (K* = K*_CNS). At rest the position
loop is proportional, so gravity leaves a steady error e = α* − α ≠ 0 (about 0.024 rad
at K*_CNS = 3 Nm/rad); the stiffness PI settles where K_comp = K* (e_K = 0).

:func:`closed_loop_equilibrium` finds that point from the controller's own kernels (the
spindle, the α-motor neurons, the stiffness (9), the plant's acceleration (7));
:func:`controller_jacobian` differentiates one controller update
(:func:`~antagonist.control.kernels.controller_update_kernel`, the code the simulation
runs) with respect to its inputs by central differences: the blocks are affine or
piecewise affine in all inputs but α and ω (through K (9)), so the differences are exact
up to rounding away from a kink; at ω = 0 they give the mean of K's one-sided slopes,
as the plant's linearisation takes the mean viscosity.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from antagonist.control.controller import (
    DELAY_OPTIONS,
    STATE_COUNT,
    STATE_SIZE,
    ControllerSpec,
    alpha_motor_neurons_kernel,
    compliant_reference_kernel,
    controller_update_kernel,
    reciprocal_inhibition_kernel,
    reference_kernel,
    reference_rate_kernel,
    renshaw_kernel,
    spindle_kernel,
)
from antagonist.engine.prepare import prepare
from antagonist.errors import ValidationError
from antagonist.inputs.loads import LoadMass
from antagonist.model.joint import angular_acceleration_kernel, joint_stiffness_kernel

__all__ = [
    "CONTROLLER_INPUTS",
    "CONTROLLER_OUTPUTS",
    "ClosedLoopEquilibrium",
    "closed_loop_equilibrium",
    "controller_jacobian",
    "resting_scenario",
]

#: The inputs of one controller update, in the columns of :func:`controller_jacobian`: the
#: spindle's (α, ω), the stiffness estimate's (α, ω), the measured activations (m1, m2),
#: and the controller's own memory: the PI integral, the previous error, the previous command.
CONTROLLER_INPUTS = ("alpha_s", "omega_s", "alpha_k", "omega_k", "m1", "m2", "integral", "e_prev", "u1_prev", "u2_prev")
#: Its outputs, the rows: the command, and the memory it leaves for the next update.
CONTROLLER_OUTPUTS = ("u1", "u2", "integral", "e_prev", "u1_prev", "u2_prev")
_INTEGRAL, _E_PREV, _A1, _A2 = 0, 1, 4, 5  # the controller state's entries (control/kernels.py)
_STEP = 1e-7  # central-difference step [input units]


@dataclass(frozen=True)
class ClosedLoopEquilibrium:
    """The closed loop at rest (loads off but tip masses).

    Attributes
    ----------
    alpha : float
        Joint angle [rad].
    alpha_star, k_star : float
        The references held [rad, Nm/rad].
    error : float
        e = α* − α [rad] (the proportional loop's steady error).
    a_alpha1, a_alpha2, a_k : float
        α-motor-neuron and co-activation outputs [-].
    u : ndarray, shape (2,)
        The command (a1, a2) [-]; with activation dynamics also the activations.
    integral : float
        The stiffness PI's integral [Nm s/rad].
    k_comp : float
        K (9) at the point [Nm/rad] (= K* when the PI has an integral).
    acceleration : float
        dω/dt at the point [rad/s²], 0 to rounding.
    """

    alpha: float
    alpha_star: float
    k_star: float
    error: float
    a_alpha1: float
    a_alpha2: float
    a_k: float
    u: np.ndarray
    integral: float
    k_comp: float
    acceleration: float


def resting_scenario(scenario):
    """``scenario`` with every load off but tip masses (the operating point's loads)."""
    if not isinstance(scenario.activation, ControllerSpec):
        raise ValidationError("controller", "the closed-loop analysis needs a scenario with a [controller]")
    return scenario.replace(loads=tuple(ld for ld in scenario.loads if isinstance(ld, LoadMass)))


def _references(spec: ControllerSpec, at: float):
    alpha_star = reference_kernel(at, spec.position.table())
    k_star = reference_kernel(at, spec.stiffness.table())
    for name, table in (("position", spec.position.table()), ("stiffness", spec.stiffness.table())):
        if reference_rate_kernel(at, table) != 0.0:
            raise ValidationError(
                f"controller.{name}", f"changes at t = {at:g} s: the closed loop has no equilibrium there"
            )
    if not k_star > 0.0:
        raise ValidationError("controller.stiffness", f"must be > 0 at t = {at:g} s, got {k_star:g} Nm/rad")
    return alpha_star, k_star


def _motor_neurons(alpha, alpha_star, k_star, cc, pc):
    """(e, a_α1, a_α2) at rest at α: no load, so the reference is α* (bounded), and no rate."""
    ref = compliant_reference_kernel(
        alpha_star, 0.0, k_star, cc.offset_sign, cc.bound_reference, pc.alpha_min, pc.alpha_max
    )
    error = ref - alpha
    a_ms = spindle_kernel(error, 0.0, cc.c_p, cc.c_d)
    a1, a2 = alpha_motor_neurons_kernel(ref, a_ms, reciprocal_inhibition_kernel(error), cc.c_ff_alpha, cc.c_p_alpha)
    return error, a1, a2


def _co_activation(alpha, a_alpha1, a_alpha2, k_star, cc, pc):
    """a_K at rest: K_comp = K* with an integral (e_K = 0), else a_K = c_pK (K* − K_comp)."""
    if cc.c_i_k == 0.0 and cc.c_p_k == 0.0:
        return 0.0
    k00 = joint_stiffness_kernel(alpha, 0.0, 0.0, 0.0, pc)
    k10 = joint_stiffness_kernel(alpha, 0.0, 1.0, 0.0, pc) - k00
    k01 = joint_stiffness_kernel(alpha, 0.0, 0.0, 1.0, pc) - k00
    gain = 1.0 / cc.c_p_k if cc.c_i_k == 0.0 else 0.0  # the residual's slope in a_K besides K's

    def residual(a_k):
        a1, a2 = renshaw_kernel(a_alpha1, a_k), renshaw_kernel(a_alpha2, a_k)
        return k00 + k10 * a1 + k01 * a2 - k_star + gain * a_k

    lo, hi = -1.0 - max(a_alpha1, a_alpha2), 1.0
    if residual(lo) > 0.0 or residual(hi) < 0.0:
        return None  # K* is out of reach at this angle
    for _ in range(200):  # bisection: residual is monotone (K grows with each activation)
        mid = 0.5 * (lo + hi)
        if residual(mid) > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


def closed_loop_equilibrium(scenario, *, at: float | None = None) -> ClosedLoopEquilibrium:
    """The closed loop of ``scenario`` at rest with its references at time ``at`` and the loads off.

    Parameters
    ----------
    scenario : Scenario
        With a ``[controller]``; its loads are left out but for tip masses.
    at : float, optional
        When to take the references [s]; default: the end of the run. They must not be
        changing there.

    Returns
    -------
    ClosedLoopEquilibrium
        The equilibrium nearest α* among the angles where the plant balances.
    """
    resting = resting_scenario(scenario)
    at = scenario.duration if at is None else at
    # At rest every delayed signal equals its present value, so the delays leave the
    # equilibrium alone: scenarios that differ only in them (a delay sweep) share one.
    options = dataclasses.replace(
        resting.activation.options, **dict.fromkeys(DELAY_OPTIONS, 0.0), k_comp_activations="command"
    )
    return _equilibrium(resting.replace(activation=dataclasses.replace(resting.activation, options=options)), at)


@functools.lru_cache(maxsize=64)
def _equilibrium(scenario, at: float) -> ClosedLoopEquilibrium:
    plan = prepare(scenario)
    spec, pc = plan.scenario.activation, plan.run.system.plant
    cc = spec.constants()
    alpha_star, k_star = _references(spec, at)

    def point(alpha):
        error, a_alpha1, a_alpha2 = _motor_neurons(alpha, alpha_star, k_star, cc, pc)
        a_k = _co_activation(alpha, a_alpha1, a_alpha2, k_star, cc, pc)
        if a_k is None:
            return error, a_alpha1, a_alpha2, np.nan, (np.nan, np.nan), np.nan
        u = (renshaw_kernel(a_alpha1, a_k), renshaw_kernel(a_alpha2, a_k))
        return error, a_alpha1, a_alpha2, a_k, u, angular_acceleration_kernel(alpha, 0.0, u[0], u[1], 0.0, pc, -1)

    grid = np.linspace(pc.alpha_min, pc.alpha_max, 241)
    f = np.array([point(a)[-1] for a in grid])
    roots, relay = [], False
    for i in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) <= 0.0):  # NaN (K* out of reach) compares false
        lo, hi, f_lo = grid[i], grid[i + 1], f[i]
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            f_mid = point(mid)[-1]
            if np.sign(f_mid) == np.sign(f_lo):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
            if hi - lo < 1e-14:
                break
        alpha = 0.5 * (lo + hi)
        if abs(point(alpha)[-1]) < 1e-6:
            roots.append(alpha)
        else:  # the jump of (15) where e changes sign: the lever would chatter there, a relay
            relay = True
    if not roots:
        why = (
            "the balance lies where e changes sign, on the switch of (15) (a relay, not a smooth equilibrium)"
            if relay
            else "K* out of reach, or the muscles cannot hold the lever"
        )
        raise ValidationError(
            "controller",
            f"the closed loop has no equilibrium at rest in the working range with alpha* = {alpha_star:g} rad "
            f"and K* = {k_star:g} Nm/rad: {why}",
        )
    alpha = min(roots, key=lambda a: abs(a - alpha_star))
    error, a_alpha1, a_alpha2, a_k, u, acc = point(alpha)
    integral = a_k / cc.c_i_k if cc.c_i_k > 0.0 else 0.0
    return ClosedLoopEquilibrium(
        alpha=float(alpha),
        alpha_star=float(alpha_star),
        k_star=float(k_star),
        error=float(error),
        a_alpha1=float(a_alpha1),
        a_alpha2=float(a_alpha2),
        a_k=float(a_k),
        u=np.array(u, dtype=float),
        integral=float(integral),
        k_comp=float(joint_stiffness_kernel(alpha, 0.0, u[0], u[1], pc)),
        acceleration=float(acc),
    )


def controller_update(spec: ControllerSpec, pc, t: float, inputs: np.ndarray, measured: bool) -> np.ndarray:
    """One controller update (not the first) from :data:`CONTROLLER_INPUTS`; returns :data:`CONTROLLER_OUTPUTS`.

    τ_L = 0; the adaptation window is empty (it is gated off without a load).
    """
    cc = spec.constants()
    state = np.zeros(STATE_SIZE)
    state[_INTEGRAL], state[_E_PREV], state[_A1], state[_A2] = inputs[6], inputs[7], inputs[8], inputs[9]
    state[STATE_COUNT] = 1.0
    ring, out = np.zeros(spec.window_samples), np.zeros(10)
    u1, u2 = controller_update_kernel(
        t,
        inputs[0],
        inputs[1],
        0.0,
        inputs[2],
        inputs[3],
        inputs[4],
        inputs[5],
        measured,
        pc,
        cc,
        spec.position.table(),
        spec.stiffness.table(),
        state,
        ring,
        out,
    )
    return np.array([u1, u2, state[_INTEGRAL], state[_E_PREV], state[_A1], state[_A2]])


def equilibrium_inputs(eq: ClosedLoopEquilibrium) -> np.ndarray:
    """:data:`CONTROLLER_INPUTS` at the equilibrium (every delayed signal equals the current one)."""
    return np.array([eq.alpha, 0.0, eq.alpha, 0.0, eq.u[0], eq.u[1], eq.integral, eq.error, eq.u[0], eq.u[1]])


def controller_jacobian(spec: ControllerSpec, pc, eq: ClosedLoopEquilibrium, t: float, measured: bool):
    """∂(outputs)/∂(inputs) of one update at the equilibrium, shape (6, 10), and the outputs there."""
    x0 = equilibrium_inputs(eq)
    base = controller_update(spec, pc, t, x0, measured)
    jac = np.empty((len(CONTROLLER_OUTPUTS), len(CONTROLLER_INPUTS)))
    for j in range(x0.size):
        step = np.zeros(x0.size)
        step[j] = _STEP
        jac[:, j] = (
            controller_update(spec, pc, t, x0 + step, measured) - controller_update(spec, pc, t, x0 - step, measured)
        ) / (2.0 * _STEP)
    return jac, base
