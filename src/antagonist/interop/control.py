"""The plant as a python-control system: nonlinear, and linearised at an operating point.

`python-control <https://python-control.readthedocs.io>`_ (``pip install
"antagonist[control]"``, version 0.10) designs and analyses controllers for systems given
as state-space models. :func:`to_control` exports a scenario's plant, or a bare
:class:`~antagonist.PlantParams`, as a ``control.NonlinearIOSystem``
ẋ = f(x, u), y = h(x, u); :func:`linearize_control` gives its linearisation at an
operating point as a ``control.StateSpace`` (A, B, C, D) from the package's own exact
Jacobians.

Signals (names as python-control sees them; units in ``sys.params["units"]``):

==========  ============================================  ===================================
kind        names                                         meaning [unit]
==========  ============================================  ===================================
states      ``alpha``, ``omega``                          joint angle [rad], dα/dt [rad/s]
            (+ ``a1``, ``a2`` with activation dynamics)   activations of M1, M2 [-]
inputs      ``a1``, ``a2``                                activations of M1, M2 [-] (a = u)
            (``u1``, ``u2`` with activation dynamics)     excitations of M1, M2 [-]
            ``tau_L``                                     external load torque [Nm]
outputs     ``alpha``, ``omega``, ``K``                   angle [rad], velocity [rad/s],
                                                          joint stiffness (9) [Nm/rad]
==========  ============================================  ===================================

The inputs are the activations themselves when the plant has no activation dynamics (the
paper's model, a = u), and the neural excitations u when it has them (the activations are
then states). ``tau_L`` is positive when it pushes the lever down, as every load torque
of eq. (7); it is added to the loads the system carries from the scenario: the loads
acting unchanged for the whole run (tip forces and torque steps from t = 0 that never
stop, obstacles present throughout) and the tip masses, the autonomous system of
:func:`~antagonist.linearize_system`. Pulses, sinusoids and loads with a time window are
left out: feed them through ``tau_L``. The joint's hard stops are part of the plant and
are included. The system is autonomous: f and h do not depend on t.

f is the engines' own compiled right-hand side
(:func:`antagonist.engine.system.system_rhs`), so a python-control simulation
integrates the same equations as :func:`antagonist.simulate`. Activations and
excitations are evaluated as given, not clipped to [0, 1] (the torque is affine in each
activation, so the slopes at a = 1 are one law on both sides); keep them in [0, 1] for
a physical meaning.

Example: Fig. 3c's plant (Table 3, high co-activation), its equilibrium found by
python-control, and its linearisation there.

>>> import control
>>> import numpy as np
>>> import antagonist as ag
>>> from antagonist.interop import linearize_control, to_control
>>> sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
>>> plant = to_control(sc)
>>> plant.state_labels, plant.input_labels, plant.output_labels
(['alpha', 'omega'], ['a1', 'a2', 'tau_L'], ['alpha', 'omega', 'K'])
>>> u = [1.0, sc.activation.a2[0], 0.0]  # the scenario's constant activations, no extra load
>>> x_eq, u_eq = control.find_eqpt(plant, [0.0, 0.0], u)
>>> x_eq.round(6).tolist()  # Table 3's alpha* = -0.4 rad, at rest
[-0.4, 0.0]
>>> lin = linearize_control(sc)  # at alpha_star, with the scenario's activations
>>> lin.A.round(2).tolist()  # rows (dα/dt, dω/dt), columns (α, ω) [1/s, 1/s²]
[[0.0, 1.0], [-49.51, -7.49]]
>>> lin.B.round(2).tolist()  # columns (a1, a2, tau_L)
[[0.0, 0.0, 0.0], [-54.72, 71.63, -2.33]]
>>> lin.C.round(2).tolist()  # rows (alpha, omega, K)
[[1.0, 0.0], [0.0, 1.0], [10.87, -0.65]]
>>> lin.D.round(2).tolist()
[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.7, 13.8, 0.0]]
>>> wn, zeta, _ = control.damp(lin, doprint=False)
>>> wn.round(2).tolist(), zeta.round(2).tolist()
([7.04, 7.04], [0.53, 0.53])

A step response of the nonlinear system, from Table 3's initial state:

>>> t = np.linspace(0.0, 5.0, 501)
>>> resp = control.input_output_response(plant, t, np.tile(u, (t.size, 1)).T, [0.5, 5.0])
>>> round(float(resp.outputs[0, -1]), 4)  # alpha at t = 5 s [rad]
-0.4
"""

from __future__ import annotations

import numpy as np

from antagonist.analysis.linear_system import autonomous_loads, linearize_system
from antagonist.engine.prepare import prepare
from antagonist.engine.system import system_rhs
from antagonist.errors import ValidationError
from antagonist.inputs.loads import LoadMass, TipForce, TorqueStep
from antagonist.inputs.schedule import ActivationSchedule, ScheduleDrive
from antagonist.model.joint import joint_stiffness_kernel, joint_viscosity_kernel
from antagonist.model.parameters import PlantParams
from antagonist.scenario.model import Scenario

__all__ = ["OUTPUT_NAMES", "STIFFNESS_STEP", "linearize_control", "to_control"]

#: The outputs: angle [rad], angular velocity [rad/s], joint stiffness K (9) [Nm/rad].
OUTPUT_NAMES = ("alpha", "omega", "K")
_OUTPUT_UNITS = ("rad", "rad/s", "Nm/rad")

#: Step [rad] of the central differences in α behind ∂K/∂α and ∂K/∂ω (see :func:`linearize_control`).
STIFFNESS_STEP = 1e-5


def _import_control():
    try:
        import control
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            'antagonist.interop.control needs python-control: pip install "antagonist[control]" '
            '(or pip install "control>=0.10,<1")'
        ) from err
    return control


def _scenario(source, load_force, load_mass) -> Scenario:
    """The scenario whose plant and permanent loads are exported."""
    if isinstance(source, Scenario):
        if load_force is not None or load_mass is not None:
            raise ValidationError(
                "load_force/load_mass", "apply only to a PlantParams; a scenario's loads are taken from the scenario"
            )
        return source
    if isinstance(source, PlantParams):
        loads = (TipForce(force=0.0 if load_force is None else load_force),)
        loads += (LoadMass(mass=load_mass),) if load_mass else ()
        return Scenario(
            plant=source, duration=1.0, activation=ActivationSchedule.constant(0.0, 0.0), loads=loads, name="plant"
        )
    raise TypeError(f"expected a Scenario or a PlantParams (e.g. antagonist.preset('calibrated')), got {source!r}")


class _Plant:
    """f(x, u) and h(x, u) of the exported system, on the engines' compiled kernels."""

    def __init__(self, scenario: Scenario):
        plan = prepare(scenario)
        self.plan = plan
        self.layout = plan.layout
        self.system = plan.run.system
        self.dynamic = self.system.activation_at >= 0
        self.at = self.system.activation_at
        length = plan.scenario.plant.joint.length
        # The permanent loads, plus one constant row at the end that carries the input τ_L.
        extra = np.array(TorqueStep(amplitude=0.0).rows(length), dtype=float)
        self.loads = np.vstack([autonomous_loads(plan.scenario), extra])
        self.state_names = tuple(self.layout.names)
        excitations = ("u1", "u2") if self.dynamic else ("a1", "a2")
        self.input_names = (*excitations, "tau_L")
        self.units = {name: self.layout.units[name] for name in self.state_names}
        self.units.update({excitations[0]: "", excitations[1]: "", "tau_L": "Nm"})
        self.units.update(dict(zip(OUTPUT_NAMES, _OUTPUT_UNITS, strict=True)))

    def activations(self, x, u):
        if self.dynamic:
            return float(x[self.at]), float(x[self.at + 1])
        return float(u[0]), float(u[1])

    def rhs(self, t, x, u, params=None):
        """dx/dt [state unit / s] at state x and input u = (u1 or a1, u2 or a2, τ_L)."""
        u = np.asarray(u, dtype=float)
        loads = self.loads.copy()
        loads[-1, 3] = u[2]
        held = np.array(u[:2])
        drive = ScheduleDrive(np.array([[0.0, held[0], held[1]]]), False)
        dx = np.empty(len(self.state_names))
        system_rhs(0.0, 0.0, np.ascontiguousarray(x, dtype=float), held, self.system, drive, loads, dx)
        return dx

    def outputs(self, t, x, u, params=None):
        """(α [rad], ω [rad/s], K [Nm/rad]) at state x and input u."""
        a1, a2 = self.activations(x, u)
        alpha, omega = float(x[0]), float(x[1])
        return np.array([alpha, omega, joint_stiffness_kernel(alpha, omega, a1, a2, self.system.plant)])


def to_control(source, *, load_force: float | None = None, load_mass: float | None = None, name: str | None = None):
    """The plant as a ``control.NonlinearIOSystem`` (python-control ≥ 0.10).

    Parameters
    ----------
    source : Scenario or PlantParams
        A scenario: its plant (activation dynamics included), tip masses and permanent
        loads (see the module docstring); its drive, initial state and time-limited loads
        are not used. A plant: with the loads below.
    load_force : float, optional
        Only with a PlantParams: a constant tip force F_L [N], positive pushing the lever
        down (τ_L = F_L l); default 0.
    load_mass : float, optional
        Only with a PlantParams: a tip point mass M_L [kg], added to ``plant.tip_mass``;
        default 0.
    name : str, optional
        The system's name; default the scenario's name (``"plant"`` for a PlantParams).

    Returns
    -------
    control.NonlinearIOSystem
        States: the declared state vector (``alpha`` [rad], ``omega`` [rad/s], then
        ``a1``, ``a2`` [-] with activation dynamics). Inputs: ``a1``, ``a2`` [-] (the
        activations; ``u1``, ``u2``, the excitations, with activation dynamics) and
        ``tau_L`` [Nm]. Outputs: ``alpha`` [rad], ``omega`` [rad/s], ``K`` [Nm/rad], the
        joint stiffness (9) at the state and the activations. ``params["units"]`` maps each
        signal name to its unit ("" for the dimensionless activations); the update and
        output functions take no parameters.

    Examples
    --------
    >>> import antagonist as ag
    >>> arm = to_control(ag.preset("calibrated"), load_force=-15.0, load_mass=3.0)
    >>> arm.nstates, arm.ninputs, arm.noutputs, arm.params["units"]["K"]
    (2, 3, 3, 'Nm/rad')
    """
    control = _import_control()
    scenario = _scenario(source, load_force, load_mass)
    plant = _Plant(scenario)
    return control.nlsys(
        plant.rhs,
        plant.outputs,
        states=list(plant.state_names),
        inputs=list(plant.input_names),
        outputs=list(OUTPUT_NAMES),
        name=scenario.name if name is None else name,
        params={"units": dict(plant.units)},
    )


def _stiffness_gradient(pc, alpha, omega, a1, a2, side):
    """(∂K/∂α [Nm/rad²], ∂K/∂ω [Nms/rad²], ∂K/∂a1, ∂K/∂a2 [Nm/rad]) of (9).

    K = r² Σ (F_La'(ΔL_i) F_V(V_i) a_i + F_Lp'(ΔL_i)) F_max,i is affine in α on each piece
    of the force-length curves (F_La and F_Lp are quadratic in ΔL, F_V does not depend on
    α), so its central difference in α is exact to rounding. ∂K/∂ω = ∂B/∂α (both are
    −∂²τ/∂α∂ω), and B is quadratic in α on each piece: its central difference is exact
    too, and B's one-sided values at ω = 0 give the one-sided ∂K/∂ω. K is affine in
    each activation: the slope is the difference of its values at a = 1 and a = 0.
    """
    h = STIFFNESS_STEP
    k, b = joint_stiffness_kernel, joint_viscosity_kernel
    dk_dalpha = (k(alpha + h, omega, a1, a2, pc) - k(alpha - h, omega, a1, a2, pc)) / (2 * h)
    sides = {"mean": (1.0, -1.0), "flexing": (1.0,), "extending": (-1.0,)}[side]
    slopes = [(b(alpha + h, omega, a1, a2, s, pc) - b(alpha - h, omega, a1, a2, s, pc)) / (2 * h) for s in sides]
    dk_domega = sum(slopes) / len(slopes)
    dk_da1 = k(alpha, omega, 1.0, a2, pc) - k(alpha, omega, 0.0, a2, pc)
    dk_da2 = k(alpha, omega, a1, 1.0, pc) - k(alpha, omega, a1, 0.0, pc)
    return dk_dalpha, dk_domega, dk_da1, dk_da2


def linearize_control(
    source,
    x=None,
    u=None,
    *,
    side: str = "mean",
    load_force: float | None = None,
    load_mass: float | None = None,
    name: str | None = None,
):
    """The plant of :func:`to_control` linearised at an operating point, as a ``control.StateSpace``.

    δẋ = A δx + B δu, δy = C δx + D δu, with the states, inputs and outputs of
    :func:`to_control` (and their names).

    * A and the activation (or excitation) columns of B are those of
      :func:`~antagonist.linearize_system`, from closed forms; B's ``tau_L`` column is
      ∂ω̇/∂τ_L = −1/J_tot [rad/s² per Nm], J_tot = J + M_L l².
    * C and D: α and ω are states (rows of the identity). K's row holds ∂K/∂α, ∂K/∂ω and
      ∂K/∂a (in C for activation states, in D for activation inputs); ∂K/∂a is exact (K
      is affine in each activation), ∂K/∂α and ∂K/∂ω are central differences in α with
      the step :data:`STIFFNESS_STEP` = 1e-5 rad, exact to rounding because K is affine
      and the viscosity B quadratic in α on each piece of the force-length curves. K jumps
      where a muscle leaves its active range (|ΔL| = w_L0) and kinks at the passive onset
      (ΔL = 0): within 1e-5 rad of those angles the row mixes both pieces.

    τ_L enters f additively, so the matrices do not depend on its value.

    Parameters
    ----------
    source : Scenario or PlantParams
        As in :func:`to_control`.
    x : array_like or mapping, optional
        The state [rad, rad/s, -, -]: a full vector, or ``{name: value}`` overriding the
        default: α = the scenario's ``alpha_star`` (else its initial α; 0 for a
        PlantParams), ω = 0, activation states = u.
    u : (float, float), optional
        The activations (a1, a2), or the excitations (u1, u2) with activation dynamics;
        default the scenario's constant schedule (required for a PlantParams).
    side : {"mean", "flexing", "extending"}
        The viscosity, and with it ∂ω̇/∂ω and ∂K/∂ω, jumps at ω = 0: the mean of the two
        one-sided slopes (default, as :func:`~antagonist.linearize_system`), the limit
        ω → 0⁺ or ω → 0⁻. python-control's ``linearize`` (forward differences) finds
        the flexing one at ω = 0. Away from ω = 0 the three coincide.
    load_force, load_mass, name
        As in :func:`to_control` (the name gets python-control's suffix ``$linearized``).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import antagonist as ag
    >>> plant = ag.preset("calibrated")
    >>> eq = ag.solve_equilibrium(plant, -0.4, a1=1.0, load_force=-15, load_mass=3)
    >>> lin = linearize_control(plant, {"alpha": -0.4}, (eq.a1, eq.a2), load_force=-15, load_mass=3)
    >>> lin.poles().round(2).tolist()
    [(-3.74+5.96j), (-3.74-5.96j)]
    """
    control = _import_control()
    scenario = _scenario(source, load_force, load_mass)
    if u is None and isinstance(source, PlantParams):
        raise ValidationError("u", "give the activations (a1, a2) to linearise a PlantParams at")
    plant = _Plant(scenario)
    lin = linearize_system(plant.plan.scenario, x, u, side=side)
    n = len(plant.state_names)
    pc = plant.system.plant

    a = lin.jacobian
    b = np.zeros((n, 3))
    b[:, :2] = lin.input_matrix
    b[1, 2] = -1.0 / pc.inertia
    a1, a2 = plant.activations(lin.x, lin.u)
    dk_dalpha, dk_domega, dk_da1, dk_da2 = _stiffness_gradient(pc, float(lin.x[0]), float(lin.x[1]), a1, a2, side)
    c = np.zeros((3, n))
    c[0, 0] = c[1, 1] = 1.0
    c[2, :2] = dk_dalpha, dk_domega
    d = np.zeros((3, 3))
    if plant.dynamic:
        c[2, plant.at : plant.at + 2] = dk_da1, dk_da2
    else:
        d[2, :2] = dk_da1, dk_da2
    return control.ss(
        a,
        b,
        c,
        d,
        states=list(plant.state_names),
        inputs=list(plant.input_names),
        outputs=list(OUTPUT_NAMES),
        name=f"{scenario.name if name is None else name}$linearized",
    )
