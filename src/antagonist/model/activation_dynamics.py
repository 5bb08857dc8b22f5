"""Muscle activation dynamics: neural excitation u -> muscle activation a.

The paper's muscles have none: the activation a of eq. (2) follows the command at once
(``model = "none"``, the default, so every result of the paper is unchanged). Two
first-order laws from the literature can be switched on per scenario:

``"first_order"``
    ȧ = (u − a) · (u/τ_a + (1 − u)/τ_d), the form of He, Levine & Loeb (1991) and
    Winters (1995) used by Thelen (2003) and OpenSim's ``FirstOrderMuscleActivationDynamics``.
    Its rate is u/τ_a + (1 − u)/τ_d, so a step of u from 0 to 1 gives exactly
    a(t) = 1 − exp(−t/τ_a), and a step from 1 to 0 gives a(t) = exp(−t/τ_d).
``"degroote2016"``
    De Groote et al. (2016), eq. (1)-(2), the form of OpenSim's
    ``DeGrooteFregly2016Muscle``: ȧ = [f/(τ_a (0.5 + 1.5a)) + (1 − f)(0.5 + 1.5a)/τ_d] (u − a),
    f = ½ tanh(b (u − a)) + ½, a smooth blend of activation and deactivation.

Both have the steady state a = u, so the equilibria (11) are those of the paper's model.
With either on, the activations (a1, a2) are states of the simulated system, declared by
:func:`activation_states`; the controller and the schedules give the excitations (u1, u2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from antagonist._jit import inline_kernel, kernel
from antagonist.model.states import StateDecl
from antagonist.validation import Bounds, Validated, param

__all__ = [
    "ACTIVATION_MODELS",
    "ActivationConstants",
    "ActivationDynamics",
    "activation_rate_kernel",
    "activation_rate_slopes_kernel",
    "activation_states",
]

#: Model names and the code the kernels see.
ACTIVATION_MODELS = {"none": 0.0, "first_order": 1.0, "degroote2016": 2.0}

_TIME_CONSTANT = Bounds(gt=0.0, le=1.0)


@dataclass(frozen=True)
class ActivationDynamics(Validated):
    """Activation dynamics of both muscles (off by default: a = u, as in the paper).

    Defaults are OpenSim 4's ``Thelen2003Muscle`` time constants (Thelen 2003:
    τ_a = 15 ms, τ_d = 50 ms) and De Groote et al. (2016)'s smoothing b = 10.
    """

    model: str = param(
        "none",
        doc="'none' (a = u, the paper), 'first_order' (Thelen 2003 / Winters 1995) or 'degroote2016'",
        choices=tuple(ACTIVATION_MODELS),
    )
    tau_act: float = param(
        0.015,
        unit="s",
        source="Thelen 2003; OpenSim Thelen2003Muscle",
        doc="activation time constant τ_a",
        bounds=_TIME_CONSTANT,
    )
    tau_deact: float = param(
        0.050,
        unit="s",
        source="Thelen 2003; OpenSim Thelen2003Muscle",
        doc="deactivation time constant τ_d",
        bounds=_TIME_CONSTANT,
    )
    smoothing: float = param(
        10.0,
        unit="",
        source="De Groote et al. 2016",
        doc="tanh smoothing b of 'degroote2016'",
        bounds=Bounds(gt=0.0, le=1e4),
    )

    @property
    def enabled(self) -> bool:
        return self.model != "none"

    def constants(self) -> ActivationConstants:
        return ActivationConstants(ACTIVATION_MODELS[self.model], self.tau_act, self.tau_deact, self.smoothing)


class ActivationConstants(NamedTuple):
    """:class:`ActivationDynamics` as the kernels see it (``model`` as its code)."""

    model: float
    tau_act: float
    tau_deact: float
    smoothing: float


@inline_kernel
def activation_rate_kernel(u, a, ac):
    """da/dt [1/s] for excitation ``u`` and activation ``a``, both in [0, 1]."""
    if ac.model == 1.0:
        return (u - a) * (u / ac.tau_act + (1.0 - u) / ac.tau_deact)
    if ac.model == 2.0:
        f = 0.5 * math.tanh(ac.smoothing * (u - a)) + 0.5
        s = 0.5 + 1.5 * a
        return (f / (ac.tau_act * s) + (1.0 - f) * s / ac.tau_deact) * (u - a)
    return 0.0


@kernel
def activation_rate_slopes_kernel(u, a, ac):
    """(∂ȧ/∂a, ∂ȧ/∂u) [1/s] of :func:`activation_rate_kernel`.

    ``"first_order"``, ȧ = (u − a) g with g = u/τ_a + (1 − u)/τ_d:

        ∂ȧ/∂a = −g,    ∂ȧ/∂u = g + (u − a) (1/τ_a − 1/τ_d);

    at a steady state (a = u) ∂ȧ/∂a = −(u/τ_a + (1 − u)/τ_d), the mode −1/τ of the law.

    ``"degroote2016"``, ȧ = R (u − a) with R = f/(τ_a s) + (1 − f) s/τ_d,
    f = ½ tanh(b (u − a)) + ½, s = 0.5 + 1.5 a; with f' = ½ b (1 − tanh²(b (u − a))) and
    D = 1/(τ_a s) − s/τ_d:

        ∂R/∂u = f' D,    ∂R/∂a = −f' D − 1.5 f/(τ_a s²) + 1.5 (1 − f)/τ_d,
        ∂ȧ/∂a = ∂R/∂a (u − a) − R,    ∂ȧ/∂u = ∂R/∂u (u − a) + R.

    ``"none"``: (0, 0).
    """
    if ac.model == 1.0:
        g = u / ac.tau_act + (1.0 - u) / ac.tau_deact
        return -g, g + (u - a) * (1.0 / ac.tau_act - 1.0 / ac.tau_deact)
    if ac.model == 2.0:
        th = math.tanh(ac.smoothing * (u - a))
        f = 0.5 * th + 0.5
        df = 0.5 * ac.smoothing * (1.0 - th * th)
        s = 0.5 + 1.5 * a
        rate = f / (ac.tau_act * s) + (1.0 - f) * s / ac.tau_deact
        d = 1.0 / (ac.tau_act * s) - s / ac.tau_deact
        dr_du = df * d
        dr_da = -df * d - 1.5 * f / (ac.tau_act * s * s) + 1.5 * (1.0 - f) / ac.tau_deact
        return dr_da * (u - a) - rate, dr_du * (u - a) + rate
    return 0.0, 0.0


def activation_states(a1: float | None, a2: float | None) -> tuple[StateDecl, ...]:
    """The part's states: the activations of M1 and M2; None starts one at the first excitation u(0)."""
    nan = float("nan")
    return (
        StateDecl("a1", "", nan if a1 is None else float(a1), 0.0, 1.0, "activation of the extensor M1"),
        StateDecl("a2", "", nan if a2 is None else float(a2), 0.0, 1.0, "activation of the flexor M2"),
    )
