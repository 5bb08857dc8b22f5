"""Linear stability of the joint with constant activations (section 4).

The state is x = (α, ω) and (7) reads

    dα/dt = ω,    dω/dt = (τ + τ_stop − τ_G − τ_L) / (J + M_L l²).

Its Jacobian at a point with ω = 0 is

    A = [[0, 1], [−K_eff / J_tot, −B / J_tot]],  K_eff = K − ∂τ_stop/∂α − ∂(−τ_G)/∂α,

with K from (9) and B from Appendix B (corrected). Gravity adds (m l/2 + M_L l) g · (−sin α)
to K_eff: it stiffens the joint below the horizontal. B jumps at ω = 0, so (7) is
piecewise linear near rest: one Jacobian for ω > 0 (``*_flexing``), one for ω < 0
(``*_extending``). A small oscillation spends half of each cycle on either side, so its
decay per cycle is that of the mean viscosity to first order; the headline
``eigenvalues``, ``damping_ratio`` and ``jacobian`` use that mean, and both one-sided sets
are reported too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from antagonist.model.joint import angular_acceleration, joint_stiffness, joint_viscosity, limit_contact_kernel
from antagonist.model.parameters import PlantParams
from antagonist.validation import Bounds, check_activation, check_number

__all__ = ["Linearization", "joint_slopes", "linearize"]


@dataclass(frozen=True)
class Linearization:
    """The joint linearised at rest at ``alpha`` with constant activations.

    Attributes
    ----------
    alpha, a1, a2, load_force, load_mass : float
        The operating point [rad, -, -, N, kg].
    residual_acceleration : float
        dω/dt at the point [rad/s²]; 0 (to rounding) at an equilibrium.
    inertia : float
        J + M_L l² [kg m²].
    stiffness : float
        K (9) [Nm/rad].
    effective_stiffness : float
        K_eff including gravity and the stops [Nm/rad].
    viscosity_flexing, viscosity_extending : float
        B for ω -> 0⁺ and ω -> 0⁻ [Nms/rad].
    viscosity : float
        Their mean [Nms/rad].
    jacobian, jacobian_flexing, jacobian_extending : ndarray, shape (2, 2)
    eigenvalues, eigenvalues_flexing, eigenvalues_extending : ndarray of complex, shape (2,)
        [1/s].
    natural_frequency : float
        sqrt(K_eff / J_tot) [rad/s]; NaN if K_eff <= 0.
    damping_ratio : float
        B / (2 sqrt(K_eff J_tot)) with the mean B [-]; NaN if K_eff <= 0.
    stable : bool
        Asymptotically stable on both sides: every eigenvalue of both one-sided
        Jacobians has a negative real part.
    """

    alpha: float
    a1: float
    a2: float
    load_force: float
    load_mass: float
    residual_acceleration: float
    inertia: float
    stiffness: float
    effective_stiffness: float
    viscosity_flexing: float
    viscosity_extending: float
    viscosity: float
    jacobian: np.ndarray
    jacobian_flexing: np.ndarray
    jacobian_extending: np.ndarray
    eigenvalues: np.ndarray
    eigenvalues_flexing: np.ndarray
    eigenvalues_extending: np.ndarray
    natural_frequency: float
    damping_ratio: float
    stable: bool


def _stop_pushes(pc, alpha: float, omega: float) -> bool:
    """Whether a hard stop pushes at (α, ω); at rest, wherever the lever is past a stop."""
    if omega == 0.0:
        return bool(pc.limits_on and not (pc.alpha_min <= alpha <= pc.alpha_max))
    return limit_contact_kernel(alpha, omega, pc) != 0


def joint_slopes(plant: PlantParams, pc, alpha: float, omega: float, a1: float, a2: float):
    """The pieces of the joint's Jacobian at (α, ω) with activations (a1, a2).

    Returns ``(K, K_eff, B_flexing, B_extending, B_stop)``: K (9) [Nm/rad]; K_eff = K −
    gravity_moment · sin α (+ the stop's stiffness in contact) [Nm/rad]; B for ω → 0⁺ and
    ω → 0⁻ (equal where ω ≠ 0) [Nms/rad]; the stop's damping in contact (else 0)
    [Nms/rad]. ``pc`` is ``plant.constants(load_mass)``. So ∂ω̇/∂α = −K_eff / J_tot and
    ∂ω̇/∂ω = −(B + B_stop) / J_tot (loads aside).
    """
    k = joint_stiffness(plant, alpha, omega, a1, a2)
    b_plus = joint_viscosity(plant, alpha, omega, a1, a2, side=1.0)
    b_minus = joint_viscosity(plant, alpha, omega, a1, a2, side=-1.0)
    # Slopes of the other torques of (7): gravity, d(−τ_G)/dα = gravity_moment · sin α
    # (so −sin α adds to K_eff), and the stops where α is outside the working range.
    k_eff = k - pc.gravity_moment * np.sin(alpha)
    b_stop = 0.0
    if _stop_pushes(pc, alpha, omega):
        k_eff += pc.limit_stiffness
        b_stop = pc.limit_damping
    return k, k_eff, b_plus, b_minus, b_stop


def linearize(
    plant: PlantParams, alpha: float, a1: float, a2: float, *, load_force: float = 0.0, load_mass: float = 0.0
) -> Linearization:
    """Linearise the dynamics (7) at rest at ``alpha`` with constant activations.

    Parameters
    ----------
    plant : PlantParams
    alpha : float
        Operating angle [rad]; normally an equilibrium from
        :func:`~antagonist.model.equilibrium.solve_equilibrium`.
    a1, a2 : float
        Constant activations in [0, 1].
    load_force : float
        Constant tip force F_L [N] (τ_L = F_L l).
    load_mass : float
        Tip point mass M_L [kg].

    Returns
    -------
    Linearization

    Examples
    --------
    >>> from antagonist import preset
    >>> lin = linearize(preset("calibrated"), -0.4, 1.0, 0.979, load_force=-15, load_mass=3)
    >>> lin.stable, round(lin.damping_ratio, 2)
    (True, 0.53)
    """
    alpha = check_number("alpha", alpha, Bounds(), "rad")
    a1 = float(check_activation("a1", a1))
    a2 = float(check_activation("a2", a2))
    load_force = check_number("load_force", load_force, Bounds(), "N")
    pc = plant.constants(load_mass)
    tau_load = load_force * pc.length
    residual = angular_acceleration(plant, alpha, 0.0, a1, a2, tau_load, load_mass)
    k, k_eff, b_plus, b_minus, b_stop = joint_slopes(plant, pc, alpha, 0.0, a1, a2)

    def jac(b):
        return np.array([[0.0, 1.0], [-k_eff / pc.inertia, -(b + b_stop) / pc.inertia]])

    b_mean = 0.5 * (b_plus + b_minus)
    jacs = [jac(b) for b in (b_mean, b_plus, b_minus)]
    eigs = [np.linalg.eigvals(j).astype(complex) for j in jacs]
    if k_eff > 0:
        wn = float(np.sqrt(k_eff / pc.inertia))
        zeta = float((b_mean + b_stop) / (2.0 * np.sqrt(k_eff * pc.inertia)))
    else:
        wn = zeta = float("nan")
    stable = bool(all(np.all(e.real < 0) for e in eigs[1:]))
    return Linearization(
        alpha=alpha,
        a1=a1,
        a2=a2,
        load_force=load_force,
        load_mass=float(load_mass),
        residual_acceleration=float(residual),
        inertia=pc.inertia,
        stiffness=float(k),
        effective_stiffness=float(k_eff),
        viscosity_flexing=float(b_plus),
        viscosity_extending=float(b_minus),
        viscosity=float(b_mean),
        jacobian=jacs[0],
        jacobian_flexing=jacs[1],
        jacobian_extending=jacs[2],
        eigenvalues=eigs[0],
        eigenvalues_flexing=eigs[1],
        eigenvalues_extending=eigs[2],
        natural_frequency=wn,
        damping_ratio=zeta,
        stable=stable,
    )
