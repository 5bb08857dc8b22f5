"""Phase portraits of the joint with constant activations (Fig. 3, bottom).

:func:`phase_portrait` returns the vector field of (7) on a grid of (α, ω); plotting is in
:mod:`antagonist.viz.plotting`. Only constant loads enter the field (a tip force and a tip
mass): it is the field of the autonomous system the trajectory relaxes in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from antagonist.errors import ValidationError
from antagonist.inputs.loads import constant_tip_force, total_load_mass
from antagonist.model.joint import angular_acceleration
from antagonist.model.parameters import PlantParams
from antagonist.validation import Bounds, check_number

__all__ = ["PhasePortrait", "phase_portrait", "scenario_phase_portrait"]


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
