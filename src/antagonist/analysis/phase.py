"""Phase portraits of the joint with constant activations (Fig. 3, bottom).

:func:`phase_portrait` returns the vector field of (7) on a grid of (α, ω); plotting is in
:mod:`antagonist.viz.plotting`. Only constant loads enter the field (a tip force and a tip
mass): it is the field of the autonomous system the trajectory relaxes in.

:func:`phase_portrait_states` does the same for any two states of a scenario's declared
system (:class:`~antagonist.model.states.StateLayout`), e.g. (a1, α) with activation
dynamics on, the other states held fixed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from antagonist.analysis.linear_system import autonomous_loads, held_excitations, operating_point, system_field
from antagonist.engine.prepare import prepare
from antagonist.errors import ValidationError
from antagonist.inputs.loads import constant_tip_force, total_load_mass
from antagonist.model.joint import angular_acceleration
from antagonist.model.parameters import PlantParams
from antagonist.validation import Bounds, check_number

__all__ = ["PhasePortrait", "StatePortrait", "phase_portrait", "phase_portrait_states", "scenario_phase_portrait"]


@dataclass(frozen=True)
class PhasePortrait:
    """The vector field (dα/dt, dω/dt) on a grid.

    Attributes
    ----------
    alpha : ndarray, shape (n_alpha,)
        Grid angles [rad].
    omega : ndarray, shape (n_omega,)
        Grid angular velocities [rad/s].
    d_alpha, d_omega : ndarray, shape (n_omega, n_alpha)
        dα/dt [rad/s] and dω/dt [rad/s²] at each grid point (rows: ω, columns: α).
    a1, a2, load_torque, load_mass : float
        The constant inputs [-, -, Nm, kg].
    """

    alpha: np.ndarray
    omega: np.ndarray
    d_alpha: np.ndarray
    d_omega: np.ndarray
    a1: float
    a2: float
    load_torque: float
    load_mass: float


def phase_portrait(
    plant: PlantParams,
    a1: float,
    a2: float,
    *,
    load_torque: float = 0.0,
    load_mass: float = 0.0,
    alpha_range: tuple[float, float] | None = None,
    omega_range: tuple[float, float] = (-8.0, 8.0),
    n: tuple[int, int] = (41, 41),
) -> PhasePortrait:
    """The vector field of (7) for constant activations and a constant load.

    Parameters
    ----------
    plant : PlantParams
    a1, a2 : float
        Constant activations in [0, 1].
    load_torque : float
        Constant load torque τ_L [Nm] (a tip force F_L gives F_L l).
    load_mass : float
        Tip mass [kg].
    alpha_range : (float, float), optional
        Angle range [rad]; default: the working range widened by 0.2 rad each side.
    omega_range : (float, float)
        Velocity range [rad/s].
    n : (int, int)
        Grid points along α and ω.
    """
    if alpha_range is None:
        alpha_range = (plant.joint.alpha_min - 0.2, plant.joint.alpha_max + 0.2)
    for name, (lo, hi) in (("alpha_range", alpha_range), ("omega_range", omega_range)):
        check_number(f"{name}[0]", lo, Bounds())
        if not check_number(f"{name}[1]", hi, Bounds()) > lo:
            raise ValidationError(name, f"must be increasing, got {(lo, hi)}")
    if any(int(k) < 2 for k in n):
        raise ValidationError("n", f"must be at least 2 points per axis, got {n}")
    alpha = np.linspace(*alpha_range, int(n[0]))
    omega = np.linspace(*omega_range, int(n[1]))
    aa, ww = np.meshgrid(alpha, omega)
    d_omega = angular_acceleration(plant, aa, ww, a1, a2, load_torque, load_mass)
    return PhasePortrait(
        alpha=alpha,
        omega=omega,
        d_alpha=ww.copy(),
        d_omega=d_omega,
        a1=float(a1),
        a2=float(a2),
        load_torque=float(load_torque),
        load_mass=float(load_mass),
    )


def scenario_phase_portrait(scenario, **kwargs) -> PhasePortrait:
    """The phase portrait of a constant-activation scenario's autonomous part.

    Uses the scenario's activations, its tip masses, and those tip forces and torque steps
    that act for the whole run; pulses, sinusoids and obstacles are left out.
    """
    act = scenario.activation
    if not act.is_constant:
        raise ValidationError("activation", "a phase portrait needs constant activations")
    length = scenario.plant.joint.length
    tau = constant_tip_force(scenario.loads, length) * length
    mass = total_load_mass(scenario.loads)
    return phase_portrait(scenario.plant, act.a1[0], act.a2[0], load_torque=tau, load_mass=mass, **kwargs)


@dataclass(frozen=True)
class StatePortrait:
    """The vector field of the declared system projected on two of its states.

    Attributes
    ----------
    x_name, y_name : str
        The two states (horizontal and vertical axis).
    x, y : ndarray, shape (n_x,), (n_y,)
        Grid values, in the states' units (``units``).
    dx, dy : ndarray, shape (n_y, n_x)
        Their rates at each grid point [unit / s] (rows: y, columns: x).
    rates : ndarray, shape (n_y, n_x, n_states)
        The whole dx/dt at each grid point, in ``state_names`` order.
    state_names : tuple of str
        The system's states.
    units : dict
        Unit of each state.
    at : ndarray, shape (n_states,)
        Where the other states are held (its x and y entries are the grid's).
    u : ndarray, shape (2,)
        The excitations (u1, u2) held [-].
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    rates: np.ndarray
    state_names: tuple[str, ...]
    units: dict
    at: np.ndarray
    u: np.ndarray


def phase_portrait_states(scenario, x_name, y_name, x_range, y_range, n=(21, 21), at=None, *, u=None) -> StatePortrait:
    """The vector field of a scenario's declared system on a grid of two of its states.

    The system is the autonomous one of :func:`~antagonist.analysis.linear_system.linearize_system`:
    the excitations held at ``u``, the loads that act for the whole run (unlike
    :func:`scenario_phase_portrait`, this includes obstacles present throughout).

    Parameters
    ----------
    scenario : Scenario
        Open-loop with a constant schedule (for other drives give ``u``).
    x_name, y_name : str
        Two different states of ``scenario``'s layout (``"alpha"``, ``"omega"``, ``"a1"``, ...).
    x_range, y_range : (float, float)
        Increasing ranges of the two states, in their units [rad, rad/s, -].
    n : (int, int)
        Grid points along x and y (at least 2 each).
    at : array_like or mapping, optional
        Values of the other states: a full vector or ``{name: value}`` overriding the
        default, the operating point of :func:`~antagonist.analysis.linear_system.linearize_system`
        (α = ``alpha_star`` or the initial α, ω = 0, activations = u).
    u : (float, float), optional
        Excitations in [0, 1]; default: the constant schedule's (a1, a2).

    Returns
    -------
    StatePortrait

    Examples
    --------
    >>> import antagonist as ag
    >>> sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    >>> on = sc.replace(plant=sc.plant.replace({"activation_dynamics.model": "first_order"}))
    >>> p = ag.phase_portrait_states(on, "a1", "alpha", (0.0, 1.0), (-0.6, 0.2), n=(3, 2))
    >>> p.dx.round(2).tolist()  # d(a1)/dt = (u1 − a1)/τ_a with u1 = 1 [1/s]
    [[66.67, 33.33, 0.0], [66.67, 33.33, 0.0]]
    """
    plan = prepare(scenario)
    names = plan.layout.names
    for key, name in (("x_name", x_name), ("y_name", y_name)):
        if name not in names:
            raise ValidationError(key, f"must be a state of this system ({', '.join(names)}), got {name!r}")
    if x_name == y_name:
        raise ValidationError("y_name", f"must differ from x_name, got {y_name!r} twice")
    for key, (lo, hi) in (("x_range", x_range), ("y_range", y_range)):
        check_number(f"{key}[0]", lo, Bounds())
        if not check_number(f"{key}[1]", hi, Bounds()) > lo:
            raise ValidationError(key, f"must be increasing, got {(lo, hi)}")
    if len(n) != 2 or any(int(k) < 2 for k in n):
        raise ValidationError("n", f"must be at least 2 points per axis, got {n}")
    u = held_excitations(plan.scenario, u)
    point = operating_point(plan, u, at)
    loads = autonomous_loads(plan.scenario)
    xs = np.linspace(*x_range, int(n[0]))
    ys = np.linspace(*y_range, int(n[1]))
    ix, iy = names.index(x_name), names.index(y_name)
    rates = np.empty((ys.size, xs.size, len(names)))
    state = point.copy()
    field = system_field(plan, loads, u)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            state[ix], state[iy] = x, y
            rates[j, i] = field(state)
    return StatePortrait(
        x_name=x_name,
        y_name=y_name,
        x=xs,
        y=ys,
        dx=rates[:, :, ix].copy(),
        dy=rates[:, :, iy].copy(),
        rates=rates,
        state_names=names,
        units=plan.layout.units,
        at=point,
        u=u,
    )
