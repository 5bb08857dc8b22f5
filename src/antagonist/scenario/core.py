"""Compatibility: the names ``antagonist.scenario.core`` used to define, from their new modules.

The scenario code now lives in layers: :mod:`~antagonist.scenario.model` (the dataclasses),
:mod:`~antagonist.scenario.keypaths`, :mod:`~antagonist.scenario.toml` (reading files) and
:mod:`~antagonist.scenario.resolve` (solving what reading leaves open). New code should
import from those.

One difference: :func:`scenario_from_dict` here keeps its old contract and returns a
*resolved* scenario (``"equilibrium"`` activations solved, infeasible ones refused), since
its callers run or analyse the result at once. ``antagonist.scenario.toml.scenario_from_dict``
only validates.
"""

from __future__ import annotations

from typing import Any

from antagonist.keypaths import flatten_keys, with_changes
from antagonist.scenario import toml as _toml
from antagonist.scenario.model import InitialState, OutputOptions, Scenario, SolverOptions
from antagonist.scenario.resolve import resolve_scenario
from antagonist.scenario.toml import load_scenario, read_scenario_file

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


def scenario_from_dict(data: dict[str, Any]) -> Scenario:
    """Build and resolve a :class:`Scenario` from parsed TOML: ``resolve_scenario(toml.scenario_from_dict(data))``."""
    return resolve_scenario(_toml.scenario_from_dict(data))
