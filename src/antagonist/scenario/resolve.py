"""Resolution: the step between a scenario as written and a scenario that can be run.

Reading a scenario (:mod:`antagonist.scenario.toml`) only parses and validates. Whatever
needs the physics to become concrete is done here, explicitly: today that is an
``"equilibrium"`` activation (:class:`~antagonist.scenario.model.EquilibriumActivation`),
solved from eq. (11). :func:`~antagonist.scenario.toml.load_scenario` reads and resolves;
the engine resolves before it simulates.
"""

from __future__ import annotations

from antagonist.errors import ValidationError
from antagonist.inputs.loads import constant_tip_force, total_load_mass
from antagonist.inputs.schedule import ActivationSchedule
from antagonist.model import equilibrium
from antagonist.scenario.model import EquilibriumActivation, Scenario

__all__ = ["resolve_scenario"]


def resolve_scenario(scenario: Scenario) -> Scenario:
    """The scenario with every activation concrete; the same object if it already is.

    An :class:`~antagonist.scenario.model.EquilibriumActivation` becomes
    ``ActivationSchedule.constant(a1, a2)``, the missing activation solved by
    :func:`~antagonist.model.equilibrium.solve_equilibrium` at its ``alpha_star`` under the
    scenario's constant tip force (:func:`~antagonist.inputs.loads.constant_tip_force`) and
    tip mass.

    Raises
    ------
    ValidationError
        If the equilibrium needs an activation outside [0, 1]
        (``activation: no feasible equilibrium at alpha_star = ...``).

    Examples
    --------
    >>> import antagonist as ag
    >>> from antagonist.scenario.toml import read_scenario
    >>> sc = read_scenario("fig3-high")
    >>> type(sc.activation).__name__
    'EquilibriumActivation'
    >>> round(resolve_scenario(sc).activation.a2[0], 4)
    0.9791
    """
    act = scenario.activation
    if not isinstance(act, EquilibriumActivation):
        return scenario
    eq = _solve(scenario, act)
    values = {act.given: act.value, act.solve: getattr(eq, act.solve)}
    return scenario.replace(activation=ActivationSchedule.constant(values["a1"], values["a2"]))


def _solve(scenario: Scenario, act: EquilibriumActivation) -> equilibrium.Equilibrium:
    """Solve (11) with the scenario's constant loads; errors keyed as in the scenario file."""
    plant, loads = scenario.plant, scenario.loads
    force, mass = constant_tip_force(loads, plant.joint.length), total_load_mass(loads)
    try:
        eq = equilibrium.solve_equilibrium(
            plant, act.alpha_star, **{act.given: act.value}, load_force=force, load_mass=mass
        )
    except ValidationError as err:
        raise (
            err.under("activation")
            if err.key in ("a1", "a2")
            else ValidationError("activation.alpha_star", err.message)
        ) from None
    if not eq.feasible:
        raise ValidationError("activation", f"no feasible equilibrium at alpha_star = {act.alpha_star:g}: {eq.reason}")
    return eq
