"""Scenarios: what one run is, how it is written down, and how it becomes runnable.

Layers, each importing only those above it:

* :mod:`antagonist.keypaths`: the key-path language (``loads[1].amplitude``), shared
  with the parameter records;
* :mod:`~antagonist.scenario.model`: the frozen, validated dataclasses
  (:class:`~antagonist.scenario.model.Scenario`, ...);
* :mod:`~antagonist.scenario.resolve`: :func:`~antagonist.scenario.resolve.resolve_scenario`,
  the explicit step that solves what a scenario leaves open (``"equilibrium"`` activations);
* :mod:`~antagonist.scenario.toml`: reading TOML files (validation only), and
  :func:`~antagonist.scenario.toml.load_scenario` (read, then resolve);
* :mod:`~antagonist.scenario.bundled`: the files shipped with the package.

:mod:`~antagonist.scenario.core` re-exports the names it used to define, and this package
the names an earlier README imported from it (``from antagonist.scenario import
read_scenario_file, with_changes, scenario_from_dict``; ``scenario_from_dict`` here resolves,
as it always did).
"""

from antagonist.scenario.core import (
    InitialState,
    OutputOptions,
    Scenario,
    SolverOptions,
    flatten_keys,
    load_scenario,
    read_scenario_file,
    scenario_from_dict,
    with_changes,
)

__all__ = [
    "InitialState",
    "OutputOptions",
    "Scenario",
    "SolverOptions",
    "flatten_keys",
    "load_scenario",
    "read_scenario_file",
    "scenario_from_dict",
    "with_changes",
]
