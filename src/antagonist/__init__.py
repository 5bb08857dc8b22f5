"""antagonist: joints driven by antagonistic Hill-type muscles.

Implements the plant, its static analysis, the simulation (one run, batches, sweeps) and
the bio-inspired controller of "Physiologically based control laws featuring antagonistic
muscle co-activation for stable compliant joint drives". Conventions and every deviation
from the printed paper are documented in ``docs/model.md``.

Each public name is imported from its module when it is first used (``ag.simulate``
loads numpy and numba then), so ``import antagonist`` itself, and the command line's
``--help``, load neither.

Quick start::

    >>> import antagonist as ag
    >>> plant = ag.preset("calibrated")
    >>> round(ag.joint_stiffness(plant, -0.4, 0.0, 1.0, 0.979), 2)
    16.21
"""

from __future__ import annotations

import importlib

from antagonist._version import __version__

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (a tenth of --help's time)
if TYPE_CHECKING:  # what type checkers and the API docs see; at run time __getattr__ imports them
    from antagonist.analysis.arm_coactivation import (
        CoactivationSolution,
        InfeasibleCoactivation,
        ReachableEllipses,
        reachable_ellipses,
        solve_stiffness_coactivation,
    )
    from antagonist.analysis.arm_workspace import WorkspaceStiffness, holding_activations, workspace_stiffness
    from antagonist.analysis.calibration import METRICS, CalibrationResult, calibrate, max_stiffness, max_viscosity
    from antagonist.analysis.linear_system import SystemLinearization, linearize_system
    from antagonist.analysis.phase import StatePortrait, phase_portrait_states
    from antagonist.analysis.stability import Linearization, linearize
    from antagonist.engine.arm import ArmRun, simulate_arm
    from antagonist.engine.arm_batch import ArmBatchRun, simulate_arm_batch
    from antagonist.engine.batch import BatchResult, simulate_batch
    from antagonist.engine.results import RunSummary, SimulationResult
    from antagonist.engine.simulate import simulate
    from antagonist.errors import AntagonistError, SimulationError, ValidationError
    from antagonist.inputs.loads import LoadMass, Obstacle, SineTorque, TipForce, TorquePulses, TorqueStep
    from antagonist.inputs.recorded import read_recorded_excitations
    from antagonist.inputs.schedule import ActivationSchedule
    from antagonist.model.activation_dynamics import ActivationDynamics
    from antagonist.model.arm.api import (
        arm_acceleration,
        arm_coriolis,
        arm_endpoint_stiffness,
        arm_endpoint_viscosity,
        arm_energy,
        arm_gravity,
        arm_hand_position,
        arm_jacobian,
        arm_joint_stiffness,
        arm_joint_viscosity,
        arm_mass_matrix,
        arm_moment_arms,
        arm_muscle_forces,
        arm_muscle_lengths,
        arm_muscle_torques,
        arm_shortening_velocities,
    )
    from antagonist.model.arm.parameters import (
        MUSCLE_NAMES,
        ArmLimits,
        ArmParams,
        ArmSegments,
        MomentArms,
        arm_muscle,
        li_todorov_arm,
    )
    from antagonist.model.arm.stiffness import StiffnessEllipse, stiffness_ellipse
    from antagonist.model.constants import MuscleConstants, PlantConstants
    from antagonist.model.equilibrium import (
        Equilibrium,
        StiffnessRange,
        solve_coactivation,
        solve_equilibrium,
        stiffness_range,
    )
    from antagonist.model.joint import (
        angular_acceleration,
        gravity_torque,
        joint_stiffness,
        joint_viscosity,
        limit_torque,
        muscle_forces,
        net_torque,
        potential_energy,
    )
    from antagonist.model.muscle import (
        force_length_active,
        force_length_active_slope,
        force_length_passive,
        force_length_passive_slope,
        force_velocity,
        force_velocity_slope,
    )
    from antagonist.model.parameters import JointParams, LimitParams, MuscleParams, PlantParams, replace_path
    from antagonist.model.presets import PRESETS, preset
    from antagonist.model.tendon import Tendon
    from antagonist.scenario.bundled import bundled_scenario, bundled_scenarios
    from antagonist.scenario.model import EquilibriumActivation, InitialState, OutputOptions, Scenario, SolverOptions
    from antagonist.scenario.resolve import resolve_scenario
    from antagonist.scenario.toml import load_scenario, read_scenario

#: The module each public name comes from, imported when the name is first used.
_HOMES = {
    "antagonist.analysis.arm_coactivation": (
        "CoactivationSolution",
        "InfeasibleCoactivation",
        "ReachableEllipses",
        "reachable_ellipses",
        "solve_stiffness_coactivation",
    ),
    "antagonist.analysis.arm_workspace": ("WorkspaceStiffness", "holding_activations", "workspace_stiffness"),
    "antagonist.analysis.calibration": ("METRICS", "CalibrationResult", "calibrate", "max_stiffness", "max_viscosity"),
    "antagonist.analysis.linear_system": ("SystemLinearization", "linearize_system"),
    "antagonist.analysis.phase": ("StatePortrait", "phase_portrait_states"),
    "antagonist.analysis.stability": ("Linearization", "linearize"),
    "antagonist.engine.arm": ("ArmRun", "simulate_arm"),
    "antagonist.engine.arm_batch": ("ArmBatchRun", "simulate_arm_batch"),
    "antagonist.engine.batch": ("BatchResult", "simulate_batch"),
    "antagonist.engine.results": ("RunSummary", "SimulationResult"),
    "antagonist.engine.simulate": ("simulate",),
    "antagonist.errors": ("AntagonistError", "SimulationError", "ValidationError"),
    "antagonist.inputs.loads": ("LoadMass", "Obstacle", "SineTorque", "TipForce", "TorquePulses", "TorqueStep"),
    "antagonist.inputs.recorded": ("read_recorded_excitations",),
    "antagonist.inputs.schedule": ("ActivationSchedule",),
    "antagonist.model.activation_dynamics": ("ActivationDynamics",),
    "antagonist.model.arm.api": (
        "arm_acceleration",
        "arm_coriolis",
        "arm_endpoint_stiffness",
        "arm_endpoint_viscosity",
        "arm_energy",
        "arm_gravity",
        "arm_hand_position",
        "arm_jacobian",
        "arm_joint_stiffness",
        "arm_joint_viscosity",
        "arm_mass_matrix",
        "arm_moment_arms",
        "arm_muscle_forces",
        "arm_muscle_lengths",
        "arm_muscle_torques",
        "arm_shortening_velocities",
    ),
    "antagonist.model.arm.parameters": (
        "MUSCLE_NAMES",
        "ArmLimits",
        "ArmParams",
        "ArmSegments",
        "MomentArms",
        "arm_muscle",
        "li_todorov_arm",
    ),
    "antagonist.model.arm.stiffness": ("StiffnessEllipse", "stiffness_ellipse"),
    "antagonist.model.constants": ("MuscleConstants", "PlantConstants"),
    "antagonist.model.equilibrium": (
        "Equilibrium",
        "StiffnessRange",
        "solve_coactivation",
        "solve_equilibrium",
        "stiffness_range",
    ),
    "antagonist.model.joint": (
        "angular_acceleration",
        "gravity_torque",
        "joint_stiffness",
        "joint_viscosity",
        "limit_torque",
        "muscle_forces",
        "net_torque",
        "potential_energy",
    ),
    "antagonist.model.muscle": (
        "force_length_active",
        "force_length_active_slope",
        "force_length_passive",
        "force_length_passive_slope",
        "force_velocity",
        "force_velocity_slope",
    ),
    "antagonist.model.parameters": ("JointParams", "LimitParams", "MuscleParams", "PlantParams", "replace_path"),
    "antagonist.model.presets": ("PRESETS", "preset"),
    "antagonist.model.tendon": ("Tendon",),
    "antagonist.scenario.bundled": ("bundled_scenario", "bundled_scenarios"),
    "antagonist.scenario.model": (
        "EquilibriumActivation",
        "InitialState",
        "OutputOptions",
        "Scenario",
        "SolverOptions",
    ),
    "antagonist.scenario.resolve": ("resolve_scenario",),
    "antagonist.scenario.toml": ("load_scenario", "read_scenario"),
}
_HOME_OF = {name: module for module, names in _HOMES.items() for name in names}

#: The package's modules, reachable as attributes (``antagonist.engine``) as when they
#: were all imported by this file.
_SUBMODULES = frozenset(
    {
        "analysis",
        "batch",
        "cli",
        "control",
        "engine",
        "errors",
        "experiments",
        "inputs",
        "interop",
        "keypaths",
        "model",
        "outputs",
        "scenario",
        "sweep",
        "validation",
        "viz",
    }
)

__all__ = [
    "METRICS",
    "MUSCLE_NAMES",
    "PRESETS",
    "ActivationDynamics",
    "ActivationSchedule",
    "AntagonistError",
    "ArmBatchRun",
    "ArmLimits",
    "ArmParams",
    "ArmRun",
    "ArmSegments",
    "BatchResult",
    "CalibrationResult",
    "CoactivationSolution",
    "Equilibrium",
    "EquilibriumActivation",
    "InfeasibleCoactivation",
    "InitialState",
    "JointParams",
    "LimitParams",
    "Linearization",
    "LoadMass",
    "MomentArms",
    "MuscleConstants",
    "MuscleParams",
    "Obstacle",
    "OutputOptions",
    "PlantConstants",
    "PlantParams",
    "ReachableEllipses",
    "RunSummary",
    "Scenario",
    "SimulationError",
    "SimulationResult",
    "SineTorque",
    "SolverOptions",
    "StatePortrait",
    "StiffnessEllipse",
    "StiffnessRange",
    "SystemLinearization",
    "Tendon",
    "TipForce",
    "TorquePulses",
    "TorqueStep",
    "ValidationError",
    "WorkspaceStiffness",
    "__version__",
    "angular_acceleration",
    "arm_acceleration",
    "arm_coriolis",
    "arm_endpoint_stiffness",
    "arm_endpoint_viscosity",
    "arm_energy",
    "arm_gravity",
    "arm_hand_position",
    "arm_jacobian",
    "arm_joint_stiffness",
    "arm_joint_viscosity",
    "arm_mass_matrix",
    "arm_moment_arms",
    "arm_muscle",
    "arm_muscle_forces",
    "arm_muscle_lengths",
    "arm_muscle_torques",
    "arm_shortening_velocities",
    "bundled_scenario",
    "bundled_scenarios",
    "calibrate",
    "force_length_active",
    "force_length_active_slope",
    "force_length_passive",
    "force_length_passive_slope",
    "force_velocity",
    "force_velocity_slope",
    "gravity_torque",
    "holding_activations",
    "joint_stiffness",
    "joint_viscosity",
    "li_todorov_arm",
    "limit_torque",
    "linearize",
    "linearize_system",
    "load_scenario",
    "max_stiffness",
    "max_viscosity",
    "muscle_forces",
    "net_torque",
    "phase_portrait_states",
    "potential_energy",
    "preset",
    "reachable_ellipses",
    "read_recorded_excitations",
    "read_scenario",
    "replace_path",
    "resolve_scenario",
    "simulate",
    "simulate_arm",
    "simulate_arm_batch",
    "simulate_batch",
    "solve_coactivation",
    "solve_equilibrium",
    "solve_stiffness_coactivation",
    "stiffness_ellipse",
    "stiffness_range",
    "workspace_stiffness",
]


def __getattr__(name: str):
    """A public name, imported from its module on first use (PEP 562), then kept here."""
    module = _HOME_OF.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
