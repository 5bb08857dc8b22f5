"""Scenario files: TOML in, a validated :class:`~antagonist.scenario.model.Scenario` out.

Reading parses and validates, nothing else (format in ``docs/scenarios.md``)::

    read_scenario_file(path)   # the TOML as a dict, "name" defaulting to the file's stem
    scenario_from_dict(data)   # a validated Scenario, possibly unresolved
    read_scenario(path)        # both: a file or a shipped scenario's name -> Scenario
    load_scenario(path)        # read_scenario, then resolve_scenario: ready to run

A scenario is *unresolved* when an activation is ``"equilibrium"``: it then holds an
:class:`~antagonist.scenario.model.EquilibriumActivation`, solved from eq. (11) only by
:func:`~antagonist.scenario.resolve.resolve_scenario` (which the engine calls too).
Errors name the key path: ``loads[1].duration: must be > 0 [s], got -0.02``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from antagonist.errors import ValidationError
from antagonist.inputs.loads import LOAD_TYPES, Load
from antagonist.inputs.recorded import read_recorded_excitations
from antagonist.inputs.schedule import ActivationSchedule
from antagonist.keypaths import check_tree, flatten_keys, with_changes
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.parameters import PlantParams
from antagonist.model.presets import PRESETS, preset
from antagonist.model.tendon import Tendon
from antagonist.scenario.bundled import resolve_file
from antagonist.scenario.controller_table import controller_from_table
from antagonist.scenario.model import EquilibriumActivation, InitialState, OutputOptions, Scenario, SolverOptions
from antagonist.scenario.resolve import resolve_scenario
from antagonist.scenario.tables import build, construct, list_of_tables, read_toml, reject_unknown, require_table

__all__ = ["SCHEMA_VERSION", "load_scenario", "read_scenario", "read_scenario_file", "scenario_from_dict"]

#: The scenario file format this version reads (top-level key ``schema``, optional).
SCHEMA_VERSION = 1

_TOP_KEYS = {
    "schema",
    "name",
    "description",
    "duration",
    "params",
    "initial",
    "activation",
    "controller",
    "loads",
    "output",
    "solver",
    "alpha_star",
}


def read_scenario_file(path: str | Path) -> dict[str, Any]:
    """The parsed TOML of a scenario file (``name`` defaulting to the file's stem), not yet validated.

    Raises
    ------
    ValidationError
        If the file is missing, unreadable, not a regular file, larger than
        :data:`~antagonist.scenario.tables.MAX_FILE_BYTES`, not valid TOML, or nested deeper
        than :data:`~antagonist.keypaths.MAX_DEPTH` tables and arrays.
    """
    path = Path(path)
    data = read_toml(path, "scenario")
    data.setdefault("name", path.stem)
    activation = data.get("activation")
    if isinstance(activation, dict) and isinstance(activation.get("file"), str):
        # a recorded excitation's file is relative to the scenario file's folder
        activation["file"] = str(path.parent / Path(activation["file"]).expanduser())
    return data


def read_scenario(path: str | Path, *, params: str | None = None, gains: str | None = None) -> Scenario:
    """Read and validate a scenario file, without resolving it (no physics is computed).

    Parameters
    ----------
    path : str or Path
        The file, or the name of a shipped scenario (``"fig3-high"``; a string that looks
        like a path, ends in ``.toml`` or names an existing file is a path).
    params : str, optional
        A preset name that replaces the file's ``params.preset``.
    gains : str, optional
        A gain preset name that replaces the file's ``controller.gains`` (closed loop only).

    Returns
    -------
    Scenario
        Possibly unresolved: an ``"equilibrium"`` activation is an
        :class:`~antagonist.scenario.model.EquilibriumActivation`.

    Raises
    ------
    ValidationError
        If the file is missing, is not valid TOML, or any value is wrong; the message
        names the file and the key path.
    """
    file = resolve_file(path, "scenario") if isinstance(path, str) else Path(path)
    data = read_scenario_file(file)
    changes = {}
    if params is not None:
        changes["params.preset"] = params
    if gains is not None:
        if not isinstance(data.get("controller"), dict):
            raise ValidationError("--gains", f"{path} has no [controller] section: gains apply to closed-loop runs")
        data["controller"]["gains"] = gains
    return scenario_from_dict(with_changes(data, changes))


def load_scenario(path: str | Path, *, params: str | None = None, gains: str | None = None) -> Scenario:
    """Read, validate and resolve a scenario file: a scenario ready to run.

    :func:`read_scenario` followed by :func:`~antagonist.scenario.resolve.resolve_scenario`;
    the same parameters. An ``"equilibrium"`` activation comes back solved, as
    ``ActivationSchedule.constant(a1, a2)``.

    Raises
    ------
    ValidationError
        As :func:`read_scenario`, and if an equilibrium is infeasible
        (``activation: no feasible equilibrium at alpha_star = ...``).
    """
    return resolve_scenario(read_scenario(path, params=params, gains=gains))


def scenario_from_dict(data: dict[str, Any]) -> Scenario:
    """Build a :class:`Scenario` from the parsed TOML structure (see ``docs/scenarios.md``).

    Validation only: an ``"equilibrium"`` activation stays unsolved
    (:func:`~antagonist.scenario.resolve.resolve_scenario` solves it).
    """
    require_table("", data)
    check_tree(data)  # data from Python, not only from a file: no recursion on hostile nesting
    _check_schema(data)
    if "arm" in data:  # say what the file is, not that `arm` is an unknown key
        raise ValidationError("arm", "this is an arm scenario (a top-level [arm] table); `antagonist run` runs it, "
                              "antagonist.scenario.arm.read_arm_scenario reads it")  # fmt: skip
    reject_unknown("", data, _TOP_KEYS)
    if "duration" not in data:
        raise ValidationError("duration", "is required (length of the run [s])")
    plant, label = _plant(data.get("params", {}))
    loads = tuple(_load(i, item) for i, item in enumerate(list_of_tables("loads", data.get("loads", []))))
    if ("activation" in data) == ("controller" in data):
        raise ValidationError(
            "activation", "give exactly one of [activation] (open loop) and [controller] (closed loop)"
        )
    if "controller" in data:
        activation, alpha_star = controller_from_table(data["controller"]), data.get("alpha_star")
    else:
        activation, alpha_star = _activation(data["activation"], data.get("alpha_star"))
    fields = {
        "plant": plant,
        "params_label": label,
        "duration": data["duration"],
        "activation": activation,
        "loads": loads,
        "alpha_star": alpha_star,
        "initial": build(InitialState, data.get("initial", {}), "initial"),
        "output": build(OutputOptions, data.get("output", {}), "output"),
        "solver": build(SolverOptions, data.get("solver", {}), "solver"),
    }
    for key in ("name", "description"):
        if key in data:
            fields[key] = data[key]
    return construct(Scenario, fields, "")


def _check_schema(data: dict):
    """Files without ``schema`` are version 1; any other version is refused, not guessed at."""
    if "schema" not in data:
        return
    version = data["schema"]
    if type(version) is not int or version != SCHEMA_VERSION:
        raise ValidationError("schema", f"unsupported scenario schema {version!r}; this version reads {SCHEMA_VERSION}")


#: The shorthand tables of ``[params]``: each is ``overrides.<name>`` with its own keys.
_SHORTHANDS = {
    "activation_dynamics": [f.name for f in dataclasses.fields(ActivationDynamics)],
    "tendon": [f.name for f in dataclasses.fields(Tendon)],
}


def _plant(table) -> tuple[PlantParams, str]:
    """``[params]``: a preset, ``overrides`` by key path, and ``activation_dynamics`` and
    ``tendon``, shorthands for ``overrides.activation_dynamics`` and ``overrides.tendon``."""
    require_table("params", table)
    reject_unknown("params", table, {"preset", "overrides", *_SHORTHANDS})
    name = table.get("preset", "paper")
    if not isinstance(name, str) or name not in PRESETS:
        raise ValidationError("params.preset", f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}")
    plant = preset(name)
    overrides = table.get("overrides", {})
    require_table("params.overrides", overrides)
    try:
        overridden = flatten_keys(overrides)
    except ValidationError as err:
        raise err.under("params.overrides") from None
    for key, value in overridden.items():
        try:
            plant = plant.replace({key: value})
        except ValidationError as err:
            raise err.under("params.overrides") from None
    shorthands = False
    for part, keys in _SHORTHANDS.items():
        values = table.get(part, {})
        require_table(f"params.{part}", values)
        reject_unknown(f"params.{part}", values, keys)
        shorthands |= bool(values)
        for key, value in values.items():
            path = f"{part}.{key}"
            if path in overridden:
                raise ValidationError(f"params.{path}", f"is also set as params.overrides.{path}; set it once")
            try:
                plant = plant.replace({path: value})
            except ValidationError as err:
                raise err.under("params") from None
    return plant, name + (" + overrides" if overrides or shorthands else "")


def _load(i: int, table) -> Load:
    path = f"loads[{i}]"
    require_table(path, table)
    kind = table.get("type")
    if not isinstance(kind, str) or kind not in LOAD_TYPES:
        raise ValidationError(f"{path}.type", f"must be one of {', '.join(LOAD_TYPES)}, got {kind!r}")
    fields = {k: v for k, v in table.items() if k != "type"}
    return build(LOAD_TYPES[kind], fields, path)


def _activation(table, alpha_star) -> tuple[ActivationSchedule | EquilibriumActivation, Any]:
    """The open-loop activations; ``a2 = "equilibrium"`` (or a1) is kept as an
    :class:`EquilibriumActivation` at ``alpha_star``, to be solved when resolved."""
    if table is None:
        raise ValidationError("activation", "is required: a table with a1 and a2")
    require_table("activation", table)
    if "file" in table:
        return _recorded(table), table.get("alpha_star", alpha_star)
    reject_unknown("activation", table, {"a1", "a2", "times", "interpolation", "alpha_star", "file", "columns"})
    if "columns" in table:
        raise ValidationError("activation.columns", "applies only with activation.file (a recorded excitation)")
    if "alpha_star" in table:
        alpha_star = table["alpha_star"]
    table = dict(table)
    table.pop("alpha_star", None)
    solve = [k for k in ("a1", "a2") if table.get(k) == "equilibrium"]
    if solve:
        return _equilibrium(table, solve, alpha_star), alpha_star
    for key in ("a1", "a2"):
        if key not in table:
            raise ValidationError(f"activation.{key}", "is required (activation in [0, 1], or a list with times)")
    if "times" not in table:
        for key in ("a1", "a2"):
            if isinstance(table[key], list):
                raise ValidationError(f"activation.{key}", "a list of values needs 'times'")
        table = {
            "times": [0.0],
            "a1": [table["a1"]],
            "a2": [table["a2"]],
            **({"interpolation": table["interpolation"]} if "interpolation" in table else {}),
        }
    else:
        for key in ("a1", "a2"):
            if not isinstance(table[key], list):
                table[key] = [table[key]] * (len(table["times"]) if isinstance(table["times"], list) else 1)
    return build(ActivationSchedule, table, "activation"), alpha_star


def _recorded(table) -> ActivationSchedule:
    """``[activation] file = "u.csv"``: a recorded time series (:mod:`antagonist.inputs.recorded`)."""
    reject_unknown("activation", table, {"file", "interpolation", "columns", "alpha_star"})
    file = table["file"]
    if not isinstance(file, str) or not file:
        raise ValidationError("activation.file", f"must be the path of a CSV file, got {file!r}")
    return read_recorded_excitations(
        file, interpolation=table.get("interpolation", "linear"), columns=table.get("columns"), key="activation.file"
    )


def _equilibrium(table: dict, solve: list[str], alpha_star) -> EquilibriumActivation:
    if len(solve) == 2:
        raise ValidationError("activation", "only one of a1 and a2 can be 'equilibrium'")
    if alpha_star is None:
        raise ValidationError(
            "activation.alpha_star", "is required when an activation is 'equilibrium' (the angle to hold [rad])"
        )
    if "times" in table:
        raise ValidationError(f"activation.{solve[0]}", "'equilibrium' needs constant activations (no times)")
    given = "a2" if solve[0] == "a1" else "a1"
    if given not in table:
        raise ValidationError(f"activation.{given}", "is required")
    if table.get("interpolation", "step") not in ("step", "linear"):  # moot for constants, but checked
        raise ValidationError(
            "activation.interpolation", f"must be one of 'step', 'linear', got {table['interpolation']!r}"
        )
    try:
        return EquilibriumActivation(given=given, value=table[given], alpha_star=alpha_star)
    except ValidationError as err:
        field = err.key.rpartition(".")[2]
        raise ValidationError(f"activation.{given if field == 'value' else field}", err.message) from None
