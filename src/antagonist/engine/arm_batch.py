"""Many variants of the two-joint arm in one compiled call, spread over every core.

:func:`simulate_arm_batch` is :func:`~antagonist.engine.arm.simulate_arm` over a leading
axis of variants: initial postures and velocities, held activations (or excitations),
held joint torques, initial activation states and, in closed loop, hand fields, each given
once for all variants or once per variant. One parallel compiled loop (numba ``prange``,
:func:`~antagonist._jit.parallel_kernel`) runs each variant with the very kernel
``simulate_arm`` runs (:func:`~antagonist.engine.arm.run_arm_rk4`, or the closed loop's
:func:`~antagonist.engine.arm_loop.run_loop_kernel`), so every variant is bit for bit its
``simulate_arm`` run. The arm (and the controller, in closed loop) is the same for all
variants: its constants are one record of the compiled call. Open loop runs with RK4
only (the reference ``solve_ivp`` stays one run at a time). A closed-loop variant that
diverges keeps its message in ``errors`` and NaN from the sample it stopped at; the others
are unaffected.
"""

from __future__ import annotations

import dataclasses
import time as _time
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import prange
from numba.typed import List

from antagonist._jit import parallel_kernel
from antagonist.control.arm_controller import ArmControllerSpec
from antagonist.control.kernels import CONTROLLER_SIGNALS
from antagonist.engine.arm import open_loop_start, run_arm_rk4
from antagonist.engine.arm_loop import arm_divergence_message, loop_inputs, loop_samples, loop_start, run_loop_kernel
from antagonist.errors import ValidationError
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.arm.parameters import ArmParams
from antagonist.validation import Bounds, check_activation, check_array, check_number

__all__ = ["ArmBatchRun", "simulate_arm_batch"]

#: Largest memory the recorded arrays of one batch may take [MB] (default of ``max_memory``).
MAX_MEMORY = 2000.0
_MB = 1e6


# The constant records ride in a one-element typed List: numba's parallel loop cannot take
# a NamedTuple that holds tuples (the arm's moment arms, its muscles) as an argument of its body.
@parallel_kernel
def _open_many(x0s, acts, taus, dt, n_steps, every, records, out):
    for i in prange(x0s.shape[0]):
        ac, adc, tc = records[0]
        run_arm_rk4(x0s[i], acts[i], taus[i], dt, n_steps, every, ac, adc, tc, out[i])


@parallel_kernel
def _closed_many(x0s, taus, fields, start, substeps, n, records, traj, kref1, kref2, coact, ring, limit, xs, acts, sig,
                 status):  # fmt: skip
    for i in prange(x0s.shape[0]):
        ac, adc, tc, ccs, lc = records[0]
        code, joint, k = run_loop_kernel(x0s[i], taus[i], fields[i], start, substeps, n, ac, adc, tc, ccs, lc, traj,
                                         kref1, kref2, coact, ring, limit, xs[i], acts[i], sig[i])  # fmt: skip
        status[i, 0], status[i, 1], status[i, 2] = code, joint, k


@dataclass(frozen=True)
class ArmBatchRun:
    """The runs of :func:`simulate_arm_batch` on one time axis.

    ``t`` (m,) [s]; ``q``, ``qdot`` (n, m, 2) [rad, rad/s], n the variants; ``a`` (n, m, 6) the
    activation states with activation dynamics, else None; ``fibres`` (n, m, 6) [m] the fibre
    length deviations with compliant tendons, else None; closed loop only (else None):
    ``activations`` (n, m, 6) the commands, ``controller`` (n, m, 2, 10) each joint's
    CONTROLLER_SIGNALS. ``errors``: per variant, "" if it ran, else why it stopped (its rows
    from there are NaN). ``info``: wall time [s], threads, variants.
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    a: np.ndarray | None = None
    fibres: np.ndarray | None = None
    activations: np.ndarray | None = None
    controller: np.ndarray | None = None
    errors: tuple[str, ...] = ()
    info: dict = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        """(n,) True where the variant ran to the end."""
        return np.array([not e for e in self.errors], dtype=bool)


def _per_variant(key, value, width, n, check, unit=""):
    """``value`` as a C array (n, width): one row for all variants, or one per variant."""
    x = check(key, value) if check is check_activation else check(key, value, Bounds(), unit)
    if x.ndim <= 1:
        x = np.broadcast_to(x, (width,)) if x.ndim == 0 else x
        if x.shape != (width,):
            raise ValidationError(key, f"must have {width} components, or ({n}, {width}) for {n} variants; got "
                                  f"shape {x.shape}")  # fmt: skip
        x = np.broadcast_to(x, (n, width))
    if x.shape != (n, width):
        raise ValidationError(key, f"must have shape ({n}, {width}) (one row per variant) or ({width},), got {x.shape}")
    return np.array(x, dtype=float, order="C")


def _variants(*values) -> int:
    """The number of variants: the leading axis of the (value, ndim per variant) given per variant (1 if none is)."""
    counts = {np.shape(v)[0] for v, ndim in values if v is not None and np.ndim(v) == ndim}
    if len(counts) > 1:
        raise ValidationError("q0", f"the arguments given per variant disagree on their number: {sorted(counts)}")
    return counts.pop() if counts else 1


def simulate_arm_batch(
    arm: ArmParams,
    q0,
    qdot0=(0.0, 0.0),
    activations=0.0,
    duration: float = 1.0,
    *,
    load_torque=(0.0, 0.0),
    dt: float = 1e-4,
    record_dt: float | None = None,
    controller: ArmControllerSpec | None = None,
    hand_field=None,
    activation_dynamics: ActivationDynamics | None = None,
    a0=None,
    max_memory: float = MAX_MEMORY,
) -> ArmBatchRun:
    """Run many arm variants in one parallel compiled call; each is its :func:`simulate_arm` run, bit for bit.

    Parameters
    ----------
    arm : ArmParams
        The same arm for every variant.
    q0, qdot0 : array, shape (2,) or (n, 2)
        Initial angles [rad] and angular velocities [rad/s]: one for all, or one row per variant.
    activations : float, array (6,) or (n, 6)
        Held activations in [0, 1] (excitations with activation dynamics); ignored in closed loop.
    duration, dt, record_dt : float
        As :func:`~antagonist.engine.arm.simulate_arm` [s] (RK4).
    load_torque : array, shape (2,) or (n, 2)
        Held external joint torques [Nm], positive in flexion.
    controller : ArmControllerSpec, optional
        Close the loop, the same controller for every variant (one row per controller sample).
    hand_field : array, shape (2, 2) or (n, 2, 2), optional
        B [N s/m] of the hand force F = B ẋ, closed loop only.
    activation_dynamics : ActivationDynamics, optional
        Replaces ``arm.activation_dynamics``, as in ``simulate_arm``.
    a0 : float, array (6,) or (n, 6), optional
        Initial activation states (activation dynamics only; default as in ``simulate_arm``).
    max_memory : float
        Refuse a batch whose recorded arrays would take more [MB].

    Examples
    --------
    >>> import numpy as np
    >>> from antagonist.model.arm.parameters import li_todorov_arm
    >>> q0 = np.column_stack([np.linspace(0.5, 1.0, 4), np.full(4, 1.5)])
    >>> runs = simulate_arm_batch(li_todorov_arm(), q0, activations=0.2, duration=0.1, record_dt=0.01)
    >>> runs.q.shape
    (4, 11, 2)
    """
    from antagonist.engine.arm import simulate_arm

    if not isinstance(arm, ArmParams):
        raise TypeError(f"arm must be an ArmParams, got {arm!r}")
    closed = controller is not None
    n = _variants((q0, 2), (qdot0, 2), (activations, 2), (load_torque, 2), (a0, 2), (hand_field, 3))
    q = _per_variant("q0", q0, 2, n, check_array, "rad")
    w = _per_variant("qdot0", qdot0, 2, n, check_array, "rad/s")
    act = _per_variant("activations", activations, 6, n, check_activation)
    tau = _per_variant("load_torque", load_torque, 2, n, check_array, "Nm")
    starts = None if a0 is None else _per_variant("a0", a0, 6, n, check_activation)
    # the first variant through simulate_arm's own checks (arm, method, dt, the controller, ...), briefly
    first = {"load_torque": tau[0], "dt": dt, "activation_dynamics": activation_dynamics,
             "a0": None if starts is None else starts[0]}  # fmt: skip
    duration = check_number("duration", duration, Bounds(gt=0.0), "s")
    if closed:
        fields = np.zeros((n, 2, 2)) if hand_field is None else check_array("hand_field", hand_field, Bounds(), "N s/m")
        fields = np.array(np.broadcast_to(fields, (n, 2, 2)) if fields.shape == (2, 2) else fields, order="C")
        if fields.shape != (n, 2, 2):
            raise ValidationError("hand_field", f"must have shape (2, 2) or ({n}, 2, 2), got {fields.shape}")
        simulate_arm(arm, q[0], w[0], duration=min(duration, 1.0 / controller.options.sample_rate),
                     controller=controller, hand_field=fields[0], **first)  # fmt: skip
    else:
        if hand_field is not None:
            raise ValidationError("hand_field", "a hand force field needs the closed loop (give a controller)")
        simulate_arm(arm, q[0], w[0], act[0], duration=min(duration, dt), **first)
    if activation_dynamics is not None:
        arm = dataclasses.replace(arm, activation_dynamics=activation_dynamics)
    # each variant's initial state as simulate_arm makes it (fibres at rest, start activations)
    if closed:
        x0 = np.array([loop_start(arm, np.concatenate([q[i], w[i]]), None if starts is None else starts[i])
                       for i in range(n)])  # fmt: skip
    else:
        ac, adc, tc = arm.constants(), arm.activation_dynamics.constants(), arm.tendon.constants()
        x0 = np.array([open_loop_start(np.concatenate([q[i], w[i]]), act[i], None if starts is None else starts[i],
                                       ac, adc, tc) for i in range(n)])  # fmt: skip
    x0 = np.ascontiguousarray(x0)
    start = arm.activation_dynamics.enabled and starts is None
    return (_closed if closed else _open)(arm, controller, x0, act, tau, fields if closed else None, duration, dt,
                                          record_dt, start, max_memory)  # fmt: skip


def _check_memory(values: float, max_memory: float):
    limit = check_number("max_memory", max_memory, Bounds(gt=0.0), "MB")
    if values * 8 > limit * _MB:
        raise ValidationError("max_memory", f"the batch would record about {values * 8 / _MB:.3g} MB, more than "
                              f"{limit:g} MB; run fewer variants, shorten the runs or record less often")  # fmt: skip


def _open(arm, _controller, x0, act, tau, _fields, duration, dt, record_dt, _start, max_memory):
    n_steps = max(1, round(duration / dt))
    dt = duration / n_steps
    every = 1 if record_dt is None else max(1, round(check_number("record_dt", record_dt, Bounds(gt=0.0), "s") / dt))
    rows = n_steps // every + 1
    _check_memory(x0.shape[0] * rows * x0.shape[1], max_memory)
    out = np.empty((x0.shape[0], rows, x0.shape[1]))
    start = _time.perf_counter()
    records = List([(arm.constants(), arm.activation_dynamics.constants(), arm.tendon.constants())])
    _open_many(x0, act, tau, dt, n_steps, every, records, out)
    wall = _time.perf_counter() - start
    return ArmBatchRun(np.arange(rows) * (every * dt), out[:, :, :2].copy(), out[:, :, 2:4].copy(),
                       *_parts(arm, out), errors=("",) * x0.shape[0], info=_info(wall, x0.shape[0]))  # fmt: skip


def _closed(arm, controller, x0, _act, tau, fields, duration, dt, _record_dt, start_at_command, max_memory):
    period = 1.0 / controller.options.sample_rate
    substeps = round(period / dt)
    n, m, nx = x0.shape[0], loop_samples(controller, duration), x0.shape[1]
    _check_memory(n * m * (nx + 6 + 2 * len(CONTROLLER_SIGNALS)), max_memory)
    xs, acts = np.full((n, m + 1, nx), np.nan), np.full((n, m, 6), np.nan)
    sig = np.full((n, m, 2, len(CONTROLLER_SIGNALS)), np.nan)
    status = np.zeros((n, 3), dtype=np.int64)
    flat = np.ascontiguousarray(fields.reshape(n, 4))
    begin = _time.perf_counter()
    ac, adc, tc, ccs, lc, *tables = loop_inputs(arm, controller)
    _closed_many(x0, tau, flat, start_at_command, substeps, m, List([(ac, adc, tc, ccs, lc)]), *tables, xs, acts, sig,
                 status)  # fmt: skip
    wall = _time.perf_counter() - begin
    errors = []
    for i, (code, joint, k) in enumerate(status):
        if code == 0:
            errors.append("")
            continue
        errors.append(arm_divergence_message(controller, int(code), int(joint), int(k), xs[i, k], sig[i, k]))
        xs[i, k + 1 :], acts[i, k + 1 :], sig[i, k + 1 :] = np.nan, np.nan, np.nan
    t = np.arange(m) * controller.constants()[0][0].dt
    a, fibres = _parts(arm, xs[:, :m])
    return ArmBatchRun(t, xs[:, :m, :2].copy(), xs[:, :m, 2:4].copy(), a, fibres, acts, sig, tuple(errors),
                       _info(wall, n))  # fmt: skip


def _parts(arm, states):
    """(a, fibres) of the states (n, m, 4 [+ 6] [+ 6]), None where the arm has no such part."""
    a = states[:, :, 4:10].copy() if arm.activation_dynamics.enabled else None
    return a, (states[:, :, -6:].copy() if arm.tendon.enabled else None)


def _info(wall: float, n: int) -> dict:
    return {"wall_time": wall, "threads": numba.get_num_threads(), "variants": n}
