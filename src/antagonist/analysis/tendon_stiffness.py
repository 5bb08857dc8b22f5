"""Static analysis with compliant tendons: fibre equilibria, equilibrium torque, series stiffness.

With a tendon in series (:mod:`antagonist.model.tendon`) each muscle-tendon unit at rest
(fibre velocity 0) carries F_T(ΔL_mt − ΔL_f) = F_max (a F_La(ΔL_f) + F_Lp(ΔL_f)): its
fibre length ΔL_f follows from the musculotendon deviation ΔL_mt of eq. (1). The joint's
equilibrium torque is τ_eq = r (F_T,2 − F_T,1), and differentiating the balance gives the
series stiffness of each unit, dF_T/dΔL_mt = k_m k_t / (k_m + k_t), so

    K = −dτ_eq/dα = r² Σ k_m k_t / (k_m + k_t),

the generalisation of eq. (9) (whose terms are the k_m: k_t → ∞ gives it back).
The functions here take a :class:`~antagonist.model.parameters.PlantParams` (its
``tendon`` field; a rigid one is treated as the DeGroote tendon it would be with
``model = "degroote2016"``) and numpy arrays broadcast together.
"""

from __future__ import annotations

import numpy as np

from antagonist._jit import loop_kernel
from antagonist.model.tendon import fibre_equilibrium_kernel, series_stiffness_kernel, tendon_force_kernel
from antagonist.validation import check_activation, check_array

__all__ = ["equilibrium_fibre_lengths", "equilibrium_tendon_torque", "series_joint_stiffness"]


@loop_kernel
def _equilibria_kernel(alpha, a1, a2, pc, tc, out):
    """Per point: fibre lengths (0, 1), tendon forces [N] (2, 3), series stiffnesses [N/m] (4, 5)."""
    r = pc.r
    for i in range(alpha.size):
        for k in range(2):
            m = pc.extensor if k == 0 else pc.flexor
            d = m.l_off + r * alpha[i] if k == 0 else m.l_off - r * alpha[i]
            a = a1[i] if k == 0 else a2[i]
            f = fibre_equilibrium_kernel(d, a, m, tc)
            out[i, k] = f
            out[i, 2 + k] = m.f_max * tendon_force_kernel(d - f, tc)
            out[i, 4 + k] = series_stiffness_kernel(f, d - f, 0.0, a, m, tc)


def _equilibria(plant, alpha, a1, a2):
    alpha = check_array("alpha", alpha, unit="rad")
    a1 = check_activation("a1", a1)
    a2 = check_activation("a2", a2)
    alpha, a1, a2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (alpha, a1, a2)))
    shape = alpha.shape
    flat = [np.ascontiguousarray(v).ravel() for v in (alpha, a1, a2)]
    out = np.empty((flat[0].size, 6))
    tendon = plant.tendon.constants()
    _equilibria_kernel(*flat, plant.constants(), tendon._replace(model=1.0), out)
    return [out[:, j].reshape(shape) for j in range(6)]


def equilibrium_fibre_lengths(plant, alpha, a1, a2) -> tuple[np.ndarray, np.ndarray]:
    """(ΔL_f,1, ΔL_f,2) [m]: each fibre at rest in balance with its tendon at angle ``alpha`` [rad]."""
    f1, f2, *_ = _equilibria(plant, alpha, a1, a2)
    return f1, f2


def equilibrium_tendon_torque(plant, alpha, a1, a2) -> np.ndarray:
    """τ_eq = r (F_T,2 − F_T,1) [Nm] with both fibres at rest (gravity and loads not included)."""
    _, _, t1, t2, _, _ = _equilibria(plant, alpha, a1, a2)
    return plant.joint.radius * (t2 - t1)


def series_joint_stiffness(plant, alpha, a1, a2) -> np.ndarray:
    """K = r² Σ k_m k_t / (k_m + k_t) [Nm/rad] at the fibres' equilibrium, in closed form.

    Examples
    --------
    >>> import antagonist as ag
    >>> plant = ag.preset("calibrated").replace({"tendon.model": "degroote2016"})
    >>> k = float(series_joint_stiffness(plant, -0.4, 1.0, 1.0))
    >>> 0.0 < k  # not below the rigid K at this angle: the fibres sit at other lengths
    True
    """
    *_, k1, k2 = _equilibria(plant, alpha, a1, a2)
    return plant.joint.radius**2 * (k1 + k2)
