"""Linearisation of the declared system, whatever states a scenario switches on.

The simulated system is one state vector x laid out by its parts
(:class:`~antagonist.model.states.StateLayout`: the joint's α, ω, then, with activation
dynamics on, the activations a1, a2), driven by the two excitations u = (u1, u2):

    ẋ = f(x, u).

:func:`linearize_system` returns A = ∂f/∂x and B = ∂f/∂u at an operating point, by block,
each from its closed form rather than by finite differences:

* the joint (eq. 7): ∂ω̇/∂α = −K_eff / J_tot and ∂ω̇/∂ω = −B / J_tot, the pieces of
  :func:`~antagonist.analysis.stability.linearize` (K from (9), the one-sided viscosity,
  gravity and the stops), plus the slopes of any obstacle pushing at the point;
* the joint's dependence on the activations: τ is affine in each activation, so
  ∂τ/∂a_i = τ(a_i = 1) − τ(a_i = 0) at the fixed state, exactly;
* the activation dynamics ȧ_i = g(u_i, a_i): ∂g/∂a and ∂g/∂u from the law's closed form
  (:func:`activation_rate_slopes_kernel`).

Without activation dynamics a = u, and the joint's ∂ω̇/∂a_i are B's entries. The system is
the autonomous one a trajectory relaxes in: the excitations held at u, and the loads that
act unchanged for the whole run (tip forces and torque steps from t = 0 that never stop,
obstacles present throughout, tip masses); pulses, sinusoids and loads with a window are
left out, as in :func:`~antagonist.analysis.phase.scenario_phase_portrait`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from antagonist.analysis.stability import joint_slopes
from antagonist.engine.prepare import prepare
from antagonist.engine.system import system_rhs
from antagonist.errors import ValidationError
from antagonist.inputs.loads import Obstacle, TipForce, TorqueStep, load_table, obstacle_contact_kernel
from antagonist.inputs.schedule import ActivationSchedule
from antagonist.model.activation_dynamics import activation_rate_slopes_kernel
from antagonist.model.joint import net_torque
from antagonist.validation import Bounds, check_activation, check_number

__all__ = [
    "INPUT_NAMES",
    "SystemLinearization",
    "activation_rate_slopes_kernel",
    "autonomous_loads",
    "held_excitations",
    "linearize_system",
    "operating_point",
    "system_field",
]

#: The inputs of B's columns: the excitations of the extensor M1 and the flexor M2.
INPUT_NAMES = ("u1", "u2")
_SIDES = ("mean", "flexing", "extending")


# ------------------------------------------------------------ activation dynamics slopes


# ------------------------------------------------------------------- the autonomous system


def _permanent(load) -> bool:
    return getattr(load, "start", 0.0) == 0.0 and getattr(load, "stop", None) is None


def autonomous_loads(scenario) -> np.ndarray:
    """The load table of the loads acting unchanged for the whole run (see the module docstring)."""
    kept = [ld for ld in scenario.loads if isinstance(ld, TipForce | TorqueStep | Obstacle) and _permanent(ld)]
    return load_table(kept, scenario.plant.joint.length)


def _default_excitations(scenario) -> np.ndarray:
    act = scenario.activation
    if not isinstance(act, ActivationSchedule) or not act.is_constant:
        raise ValidationError(
            "u", "the scenario has no constant schedule: give the excitations (u1, u2) to linearise at"
        )
    return np.array([act.a1[0], act.a2[0]], dtype=float)


def held_excitations(scenario, u=None) -> np.ndarray:
    """The excitations (u1, u2) to hold: ``u`` checked, or the scenario's constant schedule."""
    if u is None:
        return _default_excitations(scenario)
    u = np.asarray(u, dtype=float)
    if u.shape != (2,):
        raise ValidationError("u", f"must be the two excitations (u1, u2), got shape {u.shape}")
    return np.array([float(check_activation(name, v)) for name, v in zip(INPUT_NAMES, u, strict=True)])


def operating_point(plan, u: np.ndarray, x=None) -> np.ndarray:
    """The state vector to linearise at (or to hold the other states of a phase portrait at).

    Default: α = the scenario's ``alpha_star`` if set, else its initial α; ω = 0; the
    activations (if they are states) = the excitations ``u``. ``x`` may be a full vector in
    ``plan.layout`` order, or a mapping ``{name: value}`` that overrides named entries of the
    default.
    """
    layout, scenario = plan.layout, plan.scenario
    point = np.array(plan.run.x0, dtype=float)
    point[0] = scenario.initial.alpha if scenario.alpha_star is None else scenario.alpha_star
    point[1] = 0.0
    if "activation_dynamics" in layout.slices:
        point[layout.slices["activation_dynamics"]] = u
    if x is None:
        return point
    if isinstance(x, Mapping):
        for name, value in x.items():
            if name not in layout.names:
                raise ValidationError(name, f"is not a state of this system; states: {', '.join(layout.names)}")
            point[layout.index(name)] = check_number(name, value, Bounds(), layout.units[name])
        return point
    x = np.asarray(x, dtype=float)
    if x.shape != point.shape:
        raise ValidationError("x", f"must have one value per state {layout.names}, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValidationError("x", f"must be finite, got {x}")
    return x.copy()


def system_field(plan, loads: np.ndarray, u: np.ndarray):
    """x -> f(x, u): dx/dt of the system with the excitations held at u and the load table ``loads``."""
    drive = ActivationSchedule.constant(*u).record()
    held = np.array(u, dtype=float)
    sc = plan.run.system

    def field(x: np.ndarray) -> np.ndarray:
        dx = np.empty(len(plan.layout))
        system_rhs(0.0, 0.0, np.ascontiguousarray(x, dtype=float), held, sc, drive, loads, dx)
        return dx

    return field


# ------------------------------------------------------------------------- linearisation


@dataclass(frozen=True)
class SystemLinearization:
    """The declared system ẋ = f(x, u) linearised at an operating point (x, u).

    Attributes
    ----------
    state_names : tuple of str
        The states in vector order (rows and columns of A), e.g. ``("alpha", "omega", "a1", "a2")``.
    state_units : tuple of str
        Their units ("rad", "rad/s", "" ...).
    input_names : tuple of str
        ``("u1", "u2")``: the columns of B.
    x : ndarray, shape (n,)
        The operating point, in the states' units.
    u : ndarray, shape (2,)
        The excitations held [-].
    residual : ndarray, shape (n,)
        f(x, u) [state unit / s]; 0 (to rounding) at an equilibrium.
    side : str
        Which Jacobian the headline fields use: ``"mean"``, ``"flexing"`` or ``"extending"``.
    jacobian : ndarray, shape (n, n)
        A = ∂f/∂x [1/s, in the units of row state / column state]; at ω = 0 with the
        viscosity chosen by ``side``.
    jacobian_mean, jacobian_flexing, jacobian_extending : ndarray, shape (n, n)
        A with the mean viscosity, with its limit ω → 0⁺ and with its limit ω → 0⁻ (the
        three coincide where ω ≠ 0).
    input_matrix : ndarray, shape (n, 2)
        B = ∂f/∂u [state unit / s per unit excitation]; one-sided issues do not arise.
    eigenvalues : ndarray of complex, shape (n,)
        Of ``jacobian`` [1/s], sorted by decreasing real part, then decreasing imaginary part.
    eigenvectors : ndarray of complex, shape (n, n)
        Column k belongs to ``eigenvalues[k]`` (unit norm).
    eigenvalues_flexing, eigenvalues_extending : ndarray of complex, shape (n,)
        Of the one-sided Jacobians [1/s], sorted likewise.
    natural_frequency : ndarray, shape (n,)
        |λ| of each mode [rad/s].
    damping_ratio : ndarray, shape (n,)
        −Re λ / |λ| of each mode [-] (the convention of MATLAB's and python-control's
        ``damp``): ζ of the pair for a complex pair; for a real mode 1 if it decays, −1 if it
        grows; NaN for λ = 0.
    stable : bool
        Every eigenvalue of both one-sided Jacobians has a negative real part (meaningful
        at an equilibrium, where ``residual`` is 0).

    Examples
    --------
    >>> import antagonist as ag
    >>> lin = ag.linearize_system(ag.load_scenario(ag.bundled_scenario("fig3-high")))
    >>> lin.jacobian.round(2).tolist()  # rows (dα/dt, dω/dt), columns (α, ω) [1/s, 1/s²]
    [[0.0, 1.0], [-49.51, -7.49]]
    >>> lin.input_matrix.round(2).tolist()  # columns (u1, u2) [rad/s² per unit excitation]
    [[0.0, 0.0], [-54.72, 71.63]]
    >>> lin.natural_frequency.round(2).tolist()  # [rad/s]
    [7.04, 7.04]
    """

    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    input_names: tuple[str, ...]
    x: np.ndarray
    u: np.ndarray
    residual: np.ndarray
    side: str
    jacobian: np.ndarray
    jacobian_mean: np.ndarray
    jacobian_flexing: np.ndarray
    jacobian_extending: np.ndarray
    input_matrix: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    eigenvalues_flexing: np.ndarray
    eigenvalues_extending: np.ndarray
    natural_frequency: np.ndarray
    damping_ratio: np.ndarray
    stable: bool


def _sorted_modes(a: np.ndarray):
    values, vectors = np.linalg.eig(a)
    values = values.astype(complex)
    order = np.lexsort((-values.imag, -values.real))
    return values[order], vectors[:, order].astype(complex)


def _joint_blocks(plan, loads, x, a, n):
    """The joint's rows of A for each side (mean, flexing, extending) and ∂ω̇/∂(a1, a2)."""
    plant, pc = plan.scenario.plant, plan.run.system.plant
    alpha, omega = float(x[0]), float(x[1])
    a1, a2 = float(a[0]), float(a[1])
    _, k_eff, b_plus, b_minus, b_stop = joint_slopes(plant, pc, alpha, omega, a1, a2)
    # Obstacles in contact: τ_L = K_o (α − angle) + c_o ω (rows 4 and 5 of the load table).
    k_obstacle = c_obstacle = 0.0
    for k in range(loads.shape[0]):
        if obstacle_contact_kernel(loads, k, 0.0, alpha, omega):
            k_obstacle += loads[k, 4]
            c_obstacle += loads[k, 5]
    rows = []
    for b in (0.5 * (b_plus + b_minus), b_plus, b_minus):
        a_rows = np.zeros((2, n))
        a_rows[0, 1] = 1.0
        a_rows[1, 0] = -(k_eff + k_obstacle) / pc.inertia
        a_rows[1, 1] = -(b + b_stop + c_obstacle) / pc.inertia
        rows.append(a_rows)
    # τ is affine in each activation: its slope is the difference of the two ends.
    d_a1 = (net_torque(plant, alpha, omega, 1.0, a2) - net_torque(plant, alpha, omega, 0.0, a2)) / pc.inertia
    d_a2 = (net_torque(plant, alpha, omega, a1, 1.0) - net_torque(plant, alpha, omega, a1, 0.0)) / pc.inertia
    return rows, np.array([d_a1, d_a2])


def linearize_system(scenario, x=None, u=None, *, side: str = "mean") -> SystemLinearization:
    """Linearise the scenario's declared system ẋ = f(x, u) at an operating point.

    Parameters
    ----------
    scenario : Scenario
        Open-loop with a constant schedule (for other drives give ``u``). Its states are
        those :func:`~antagonist.engine.prepare.prepare` lays out: (α, ω), plus (a1, a2) when
        ``plant.activation_dynamics`` is on.
    x : array_like or mapping, optional
        The state [rad, rad/s, -, -, ...]: a full vector in layout order, or ``{name:
        value}`` overriding entries of the default, the scenario's equilibrium: α =
        ``alpha_star`` if set (else the initial α), ω = 0, activations = u.
    u : (float, float), optional
        Excitations (u1, u2) in [0, 1]; default: the constant schedule's (a1, a2).
    side : {"mean", "flexing", "extending"}
        The viscosity jumps at ω = 0; the headline ``jacobian``, ``eigenvalues``,
        ``natural_frequency`` and ``damping_ratio`` use its mean (as
        :class:`~antagonist.analysis.stability.Linearization` does), its limit ω → 0⁺
        (flexing) or ω → 0⁻ (extending). All three Jacobians are returned.

    Returns
    -------
    SystemLinearization

    Examples
    --------
    >>> import antagonist as ag
    >>> sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    >>> lin = ag.linearize_system(sc)
    >>> lin.state_names, lin.stable, round(float(lin.damping_ratio[0]), 2)
    (('alpha', 'omega'), True, 0.53)
    >>> on = sc.replace(plant=sc.plant.replace({"activation_dynamics.model": "first_order"}))
    >>> lin = ag.linearize_system(on)
    >>> lin.state_names
    ('alpha', 'omega', 'a1', 'a2')
    >>> lin.eigenvalues.real.round(1).tolist()
    [-3.7, -3.7, -65.7, -66.7]
    """
    if side not in _SIDES:
        raise ValidationError("side", f"must be one of {', '.join(_SIDES)}, got {side!r}")
    plan = prepare(scenario)
    layout = plan.layout
    unknown = [part for part in layout.slices if part not in ("joint", "activation_dynamics")]
    if unknown:
        raise NotImplementedError(f"no Jacobian block for the part(s) {', '.join(unknown)}")
    assert layout.slices["joint"] == slice(0, 2), "the joint's states come first"
    n = len(layout)
    u = held_excitations(plan.scenario, u)
    x = operating_point(plan, u, x)
    loads = autonomous_loads(plan.scenario)

    dynamic = "activation_dynamics" in layout.slices
    at = layout.slices["activation_dynamics"].start if dynamic else -1
    activations = x[at : at + 2] if dynamic else u
    joint_rows, d_omega_da = _joint_blocks(plan, loads, x, activations, n)

    b = np.zeros((n, 2))
    lower = np.zeros((n - 2, n))  # the rows below the joint's
    if dynamic:
        for i in range(2):
            d_a, d_u = activation_rate_slopes_kernel(u[i], x[at + i], plan.run.system.activation)
            lower[at - 2 + i, at + i] = d_a
            b[at + i, i] = d_u
    jacobians = []
    for rows in joint_rows:
        a = np.vstack([rows, lower])
        if dynamic:
            a[1, at : at + 2] = d_omega_da
        jacobians.append(a)
    if not dynamic:
        b[1, :] = d_omega_da

    chosen = jacobians[_SIDES.index(side)]
    eigenvalues, eigenvectors = _sorted_modes(chosen)
    one_sided = [_sorted_modes(a)[0] for a in jacobians[1:]]
    wn = np.abs(eigenvalues)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(wn > 0, -eigenvalues.real / wn, np.nan)
    return SystemLinearization(
        state_names=layout.names,
        state_units=tuple(s.unit for s in layout.states),
        input_names=INPUT_NAMES,
        x=x,
        u=u,
        residual=system_field(plan, loads, u)(x),
        side=side,
        jacobian=chosen,
        jacobian_mean=jacobians[0],
        jacobian_flexing=jacobians[1],
        jacobian_extending=jacobians[2],
        input_matrix=b,
        eigenvalues=eigenvalues,
        eigenvectors=eigenvectors,
        eigenvalues_flexing=one_sided[0],
        eigenvalues_extending=one_sided[1],
        natural_frequency=wn,
        damping_ratio=zeta,
        stable=bool(all(np.all(e.real < 0) for e in one_sided)),
    )
