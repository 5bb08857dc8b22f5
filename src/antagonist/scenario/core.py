"""A scenario: everything one simulation needs, as one validated, frozen object.

A :class:`Scenario` holds the plant, the initial state, the duration, the activation
source, the loads, and output and solver options. It is built in Python or read from a
TOML file (:func:`load_scenario`, format in ``docs/scenarios.md``); either way the same
validation applies, and errors from a file name the key path that is wrong::

    loads[1].duration: must be > 0 [s], got -0.02
"""

from __future__ import annotations

import copy
import dataclasses
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from antagonist.control.controller import (
    GAIN_PRESETS,
    ControllerGains,
    ControllerOptions,
    ControllerSpec,
    Reference,
    ReferencePiece,
)
from antagonist.errors import ValidationError
from antagonist.inputs.loads import LOAD_TYPES, Load, constant_tip_force, total_load_mass
from antagonist.inputs.schedule import ActivationSchedule
from antagonist.model.equilibrium import solve_equilibrium
from antagonist.model.parameters import PlantParams
from antagonist.model.presets import PRESETS, preset
from antagonist.validation import Bounds, Validated, check_number, param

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

_ANY = Bounds()
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


@dataclass(frozen=True)
class InitialState(Validated):
    """State at t = 0."""

    alpha: float = param(0.0, unit="rad", doc="joint angle", bounds=_ANY)
    omega: float = param(0.0, unit="rad/s", doc="angular velocity", bounds=_ANY)


@dataclass(frozen=True)
class OutputOptions(Validated):
    """What a run records."""

    sample_rate: float = param(1000.0, unit="Hz", doc="rate of the recorded samples", bounds=Bounds(gt=0.0, le=1e6))


@dataclass(frozen=True)
class SolverOptions(Validated):
    """How the plant is integrated.

    ``engine = "fixed"`` (the default) is the compiled RK4 engine (:mod:`antagonist.engine.fixed_step`)
    with steps of at most ``dt``, aligned to every switch time and sample, contacts located;
    ``engine = "reference"`` uses scipy's ``solve_ivp`` (``method``, tight ``rtol`` and
    ``atol``), restarted at every switch time (and at every controller sample). The two
    agree to better than 2e-5 rad on the shipped scenarios (tests/test_fixed_step.py).
    """

    engine: str = param(
        "fixed", doc="'fixed' (compiled RK4, the default) or 'reference' (solve_ivp)", choices=("fixed", "reference")
    )
    method: str = param(
        "DOP853", doc="solve_ivp method of the reference engine", choices=("DOP853", "RK45", "Radau", "LSODA", "BDF")
    )
    rtol: float = param(1e-10, doc="relative tolerance", bounds=Bounds(gt=0.0, lt=1.0))
    atol: float = param(1e-10, doc="absolute tolerance", bounds=Bounds(gt=0.0))
    max_step: float | None = param(None, unit="s", doc="largest step (none: no limit)", bounds=Bounds(gt=0.0))
    dt: float = param(1e-3, unit="s", doc="largest RK4 step of the fixed engine", bounds=Bounds(gt=0.0, le=1.0))


@dataclass(frozen=True)
class Scenario(Validated):
    """One simulation run, fully specified.

    Attributes
    ----------
    plant : PlantParams
        Joint and muscles.
    duration : float
        Length of the run [s].
    activation : ActivationSchedule
        Where the activations come from.
    initial : InitialState
        State at t = 0.
    loads : tuple of Load
        External loads (:mod:`antagonist.inputs.loads`), including any tip mass.
    alpha_star : float or None
        The angle the run should hold [rad], used by summaries (settling); None: none.
    name, description : str
        For file names, captions and summaries.
    params_label : str
        Which parameter set the plant is (a preset name, plus "+ overrides").
    output, solver : OutputOptions, SolverOptions
    """

    plant: PlantParams = param(doc="joint and muscles")
    duration: float = param(unit="s", doc="length of the run", bounds=Bounds(gt=0.0, le=1e5))
    activation: ActivationSchedule | ControllerSpec = param(doc="open-loop schedule or closed-loop controller")
    initial: InitialState = param(InitialState(), doc="state at t = 0")
    loads: tuple[Load, ...] = param((), doc="external loads")
    alpha_star: float | None = param(None, unit="rad", doc="angle the run should hold", bounds=_ANY)
    name: str = param("scenario", doc="short name, used for output files")
    description: str = param("", doc="one line shown in summaries and captions")
    params_label: str = param("custom", doc="parameter set, for captions")
    output: OutputOptions = param(OutputOptions(), doc="what the run records")
    solver: SolverOptions = param(SolverOptions(), doc="how the plant is integrated")

    def _check(self):
        if not _NAME.fullmatch(self.name):
            raise ValidationError(
                "Scenario.name",
                f"must be a file-name-like word (letters, digits, '.', '_', '-'; no path), got {self.name!r}",
            )
        if isinstance(self.activation, ControllerSpec):
            spec = self.activation
            rate = spec.options.sample_rate
            samples = self.duration * rate
            if abs(samples - round(samples)) > 1e-6:
                raise ValidationError(
                    "Scenario.duration",
                    f"must be a whole number of controller samples (1/{rate:g} s), got {self.duration:g} s",
                )
            ratio = rate / self.output.sample_rate
            if ratio > 1 and abs(ratio - round(ratio)) > 1e-9:
                raise ValidationError(
                    "Scenario.output.sample_rate",
                    f"must divide the controller's rate {rate:g} Hz "
                    f"(closed-loop runs record every n-th sample), got {self.output.sample_rate:g}",
                )
            # K*_CNS divides the offset (12): it must stay positive. A piece's lowest value is at
            # least value − |amplitude| + min(0, slope · its length).
            pieces = spec.stiffness.pieces
            for i, p in enumerate(pieces):
                end = pieces[i + 1].start if i + 1 < len(pieces) else self.duration
                low = p.value - abs(p.amplitude) + min(0.0, p.slope * max(0.0, end - p.start))
                if low <= 0:
                    raise ValidationError(
                        "controller.stiffness",
                        f"must stay > 0 [Nm/rad] over the run; piece {i} (from t = {p.start:g} s) can reach {low:g}",
                    )

    @property
    def load_mass(self) -> float:
        """Total tip mass of the :class:`~antagonist.inputs.loads.LoadMass` loads [kg]."""
        return total_load_mass(self.loads)

    def replace(self, **changes) -> Scenario:
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------------------- TOML files


def read_scenario_file(path: str | Path) -> dict[str, Any]:
    """The parsed TOML of a scenario file (``name`` defaulting to the file's stem), not yet validated.

    Raises
    ------
    ValidationError
        If the file is missing, unreadable or not valid TOML.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValidationError(str(path), "scenario file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValidationError(str(path), f"cannot read the scenario file ({err})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValidationError(str(path), f"invalid TOML: {err}") from None
    data.setdefault("name", path.stem)
    return data


def load_scenario(path: str | Path, *, params: str | None = None, gains: str | None = None) -> Scenario:
    """Read and validate a scenario TOML file.

    Parameters
    ----------
    path : str or Path
        The file.
    params : str, optional
        A preset name that replaces the file's ``params.preset``.
    gains : str, optional
        A gain preset name that replaces the file's ``controller.gains`` (closed loop only).

    Raises
    ------
    ValidationError
        If the file is missing, is not valid TOML, or any value is wrong; the message
        names the file and the key path.
    """
    data = read_scenario_file(path)
    changes = {}
    if params is not None:
        changes["params.preset"] = params
    if gains is not None:
        if not isinstance(data.get("controller"), dict):
            raise ValidationError("--gains", f"{path} has no [controller] section: gains apply to closed-loop runs")
        data["controller"]["gains"] = gains
    return scenario_from_dict(with_changes(data, changes))


def _parse_path(path: str) -> list[str | int]:
    """``"loads[1].amplitude"`` -> ``["loads", 1, "amplitude"]``."""
    parts: list[str | int] = []
    for segment in path.split("."):
        name, _, rest = segment.partition("[")
        if not name and not parts:
            raise ValidationError(path, "is not a key path like 'loads[1].amplitude'")
        if name:
            parts.append(name)
        while rest:
            index, _, rest = rest.partition("]")
            if not index.isdigit() or (rest and not rest.startswith("[")):
                raise ValidationError(path, "is not a key path like 'loads[1].amplitude'")
            parts.append(int(index))
            rest = rest[1:]
    if not parts or any(p == "" for p in parts):
        raise ValidationError(path, "is not a key path like 'loads[1].amplitude'")
    return parts


# A scalar that a key path descends into is promoted to the table form it abbreviates:
# `gains = "paper"` is `{ preset = "paper" }`, `position = -0.3` is `{ value = -0.3 }`.
_PROMOTE = {"gains": "preset", "position": "value", "stiffness": "value"}


def with_changes(data: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of a scenario's TOML structure with the values at the given key paths set.

    Key paths name TOML keys: ``"duration"``, ``"initial.alpha"``,
    ``"params.overrides.extensor.v_max"``, ``"controller.gains.c_s"``, ``"loads[1].amplitude"``,
    ``"controller.stiffness.values[1]"``. Missing tables along the way are created; list
    indices must exist. The result is validated only when built (:func:`scenario_from_dict`).
    """
    out = copy.deepcopy(data)
    for path, value in changes.items():
        parts = _parse_path(path)
        node = out
        for i, part in enumerate(parts[:-1]):
            where = _format_path(parts[: i + 1])
            nxt = parts[i + 1]
            if isinstance(part, int):
                if not isinstance(node, list) or part >= len(node):
                    size = len(node) if isinstance(node, list) else 0
                    raise ValidationError(where, f"no such entry (the list has {size})")
                child = node[part]
            else:
                if not isinstance(node, dict):
                    raise ValidationError(where, "cannot be set: its parent is not a table")
                child = node.get(part)
                if child is None:
                    child = [] if isinstance(nxt, int) else {}
                    node[part] = child
                elif not isinstance(child, dict | list) and part in _PROMOTE and isinstance(nxt, str):
                    child = {_PROMOTE[part]: child}
                    node[part] = child
            node = child
        last = parts[-1]
        if isinstance(last, int):
            if not isinstance(node, list) or last >= len(node):
                raise ValidationError(
                    path, f"no such entry (the list has {len(node) if isinstance(node, list) else 0})"
                )
        elif not isinstance(node, dict):
            raise ValidationError(path, "cannot be set: its parent is not a table")
        node[last] = value
    return out


def _format_path(parts) -> str:
    text = ""
    for p in parts:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else p)
    return text


_TOP_KEYS = {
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


def scenario_from_dict(data: dict[str, Any]) -> Scenario:
    """Build a :class:`Scenario` from the parsed TOML structure (see ``docs/scenarios.md``)."""
    _require_table("", data)
    _reject_unknown("", data, _TOP_KEYS)
    if "duration" not in data:
        raise ValidationError("duration", "is required (length of the run [s])")
    plant, label = _plant(data.get("params", {}))
    loads = tuple(_load(i, item) for i, item in enumerate(_list("loads", data.get("loads", []))))
    if ("activation" in data) == ("controller" in data):
        raise ValidationError(
            "activation", "give exactly one of [activation] (open loop) and [controller] (closed loop)"
        )
    if "controller" in data:
        activation, alpha_star = _controller(data["controller"]), data.get("alpha_star")
    else:
        activation, alpha_star = _activation(data["activation"], plant, loads, data.get("alpha_star"))
    fields = {
        "plant": plant,
        "params_label": label,
        "duration": data["duration"],
        "activation": activation,
        "loads": loads,
        "alpha_star": alpha_star,
        "initial": _build(InitialState, data.get("initial", {}), "initial"),
        "output": _build(OutputOptions, data.get("output", {}), "output"),
        "solver": _build(SolverOptions, data.get("solver", {}), "solver"),
    }
    for key in ("name", "description"):
        if key in data:
            fields[key] = data[key]
    return _construct(Scenario, fields, "")


def _construct(cls, fields: dict, path: str):
    """``cls(**fields)``, with errors re-keyed from ``Class.field`` to the TOML key path."""
    try:
        return cls(**fields)
    except ValidationError as err:
        prefix = f"{cls.__name__}."
        if err.key.startswith(prefix):
            rest = err.key[len(prefix) :]
            raise ValidationError(f"{path}.{rest}" if path else rest, err.message) from None
        raise
    except TypeError as err:  # a value of an unexpected type reached a constructor
        raise ValidationError(path or "scenario", str(err)) from None


def _build(cls, table, path: str, exclude: tuple[str, ...] = ()):
    _require_table(path, table)
    known = [f.name for f in dataclasses.fields(cls) if f.name not in exclude]
    _reject_unknown(path, table, set(known))
    missing = [
        f.name
        for f in dataclasses.fields(cls)
        if f.name in known and f.default is dataclasses.MISSING and f.name not in table
    ]
    if missing:
        raise ValidationError(_join(path, missing[0]), f"is required ({_field_doc(cls, missing[0])})")
    return _construct(cls, dict(table), path)


def _field_doc(cls, name: str) -> str:
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    unit = f.metadata.get("unit")
    return f.metadata.get("doc", name) + (f" [{unit}]" if unit else "")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _require_table(path: str, value):
    if not isinstance(value, dict):
        raise ValidationError(path or "scenario", f"must be a table, got {value!r}")


def _list(path: str, value) -> list:
    if not isinstance(value, list):
        raise ValidationError(path, f"must be an array of tables ([[{path}]]), got {value!r}")
    return value


def _reject_unknown(path: str, table: dict, known: set[str]):
    for key in table:
        if key not in known:
            raise ValidationError(_join(path, key), f"unknown key; expected one of: {', '.join(sorted(known))}")


def flatten_keys(table: dict, prefix: str = "") -> dict[str, Any]:
    """Nested TOML tables as dotted key paths: ``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    out = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(flatten_keys(value, path))
        else:
            out[path] = value
    return out


def _plant(table) -> tuple[PlantParams, str]:
    _require_table("params", table)
    _reject_unknown("params", table, {"preset", "overrides"})
    name = table.get("preset", "paper")
    if not isinstance(name, str) or name not in PRESETS:
        raise ValidationError("params.preset", f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}")
    plant = preset(name)
    overrides = table.get("overrides", {})
    _require_table("params.overrides", overrides)
    for key, value in flatten_keys(overrides).items():
        try:
            plant = plant.replace({key: value})
        except ValidationError as err:
            raise err.under("params.overrides") from None
    return plant, name + (" + overrides" if overrides else "")


def _load(i: int, table) -> Load:
    path = f"loads[{i}]"
    _require_table(path, table)
    kind = table.get("type")
    if not isinstance(kind, str) or kind not in LOAD_TYPES:
        raise ValidationError(f"{path}.type", f"must be one of {', '.join(LOAD_TYPES)}, got {kind!r}")
    fields = {k: v for k, v in table.items() if k != "type"}
    return _build(LOAD_TYPES[kind], fields, path)


def _activation(table, plant, loads, alpha_star):
    """The open-loop activations; ``a2 = "equilibrium"`` (or a1) solves (11) at ``alpha_star``."""
    if table is None:
        raise ValidationError("activation", "is required: a table with a1 and a2")
    _require_table("activation", table)
    _reject_unknown("activation", table, {"a1", "a2", "times", "interpolation", "alpha_star"})
    if "alpha_star" in table:
        alpha_star = table["alpha_star"]
    table = dict(table)
    table.pop("alpha_star", None)
    solve = [k for k in ("a1", "a2") if table.get(k) == "equilibrium"]
    if solve:
        if len(solve) == 2:
            raise ValidationError("activation", "only one of a1 and a2 can be 'equilibrium'")
        if alpha_star is None:
            raise ValidationError(
                "activation.alpha_star", "is required when an activation is 'equilibrium' (the angle to hold [rad])"
            )
        if "times" in table:
            raise ValidationError(f"activation.{solve[0]}", "'equilibrium' needs constant activations (no times)")
        other = "a2" if solve[0] == "a1" else "a1"
        if other not in table:
            raise ValidationError(f"activation.{other}", "is required")
        eq = _equilibrium(plant, loads, alpha_star, other, table[other])
        table[solve[0]] = getattr(eq, solve[0])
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
    schedule = _build(ActivationSchedule, table, "activation")
    return schedule, alpha_star


def _equilibrium(plant, loads, alpha_star, given: str, value):
    """Solve (11) with the scenario's constant loads (:func:`~antagonist.inputs.loads.constant_tip_force`, tip masses)."""
    force, mass = constant_tip_force(loads, plant.joint.length), total_load_mass(loads)
    try:
        eq = solve_equilibrium(plant, alpha_star, **{given: value}, load_force=force, load_mass=mass)
    except ValidationError as err:
        raise (
            err.under("activation")
            if err.key in ("a1", "a2")
            else ValidationError("activation.alpha_star", err.message)
        ) from None
    if not eq.feasible:
        raise ValidationError("activation", f"no feasible equilibrium at alpha_star = {alpha_star:g}: {eq.reason}")
    return eq


_OPTION_KEYS = {f.name for f in dataclasses.fields(ControllerOptions)}


def _controller(table) -> ControllerSpec:
    """The closed-loop controller: gains, options and the two references."""
    _require_table("controller", table)
    _reject_unknown("controller", table, {"gains", "position", "stiffness"} | _OPTION_KEYS)
    for key in ("position", "stiffness"):
        if key not in table:
            raise ValidationError(f"controller.{key}", f"is required (the {key} reference)")
    gains, label = _gains(table.get("gains", "paper"))
    options = _build(ControllerOptions, {k: v for k, v in table.items() if k in _OPTION_KEYS}, "controller")
    fields = {
        "position": _reference(table["position"], "controller.position"),
        "stiffness": _reference(table["stiffness"], "controller.stiffness"),
        "gains": gains,
        "options": options,
        "gains_label": label,
    }
    return _construct(ControllerSpec, fields, "controller")


def _gains(value) -> tuple[ControllerGains, str]:
    """``gains = "paper"`` (a preset) or a table ``{ preset = "paper", c_s = 250.0 }``."""
    if isinstance(value, str):
        table = {"preset": value}
    else:
        _require_table("controller.gains", value)
        table = dict(value)
    name = table.pop("preset", "paper")
    if not isinstance(name, str) or name not in GAIN_PRESETS:
        raise ValidationError(
            "controller.gains" + ("" if isinstance(value, str) else ".preset"),
            f"unknown gain preset {name!r}; choose one of: {', '.join(GAIN_PRESETS)}",
        )
    known = {f.name for f in dataclasses.fields(ControllerGains)}
    _reject_unknown("controller.gains", table, known)
    try:
        gains = dataclasses.replace(GAIN_PRESETS[name], **table)
    except ValidationError as err:
        raise ValidationError("controller.gains." + err.key.split(".", 1)[1], err.message) from None
    return gains, name + (" + overrides" if table else "")


def _reference(value, path: str) -> Reference:
    """A reference: a number (constant), ``{times, values}`` (steps), ``{pieces = [...]}``,
    or one piece's table ``{value, slope, amplitude, frequency, phase}``."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        pieces = [ReferencePiece(value=value)]
    elif isinstance(value, dict) and ("times" in value or "values" in value):
        _reject_unknown(path, value, {"times", "values"})
        times, values = value.get("times"), value.get("values")
        if not isinstance(times, list) or not isinstance(values, list) or len(times) != len(values) or not times:
            raise ValidationError(path, "steps need equally long, non-empty lists 'times' [s] and 'values'")
        starts = [check_number(f"{path}.times[{i}]", t, Bounds(ge=0.0), "s") for i, t in enumerate(times)]
        if starts[0] != 0.0:
            raise ValidationError(
                f"{path}.times[0]", f"must be 0 [s] (the first step starts the run), got {starts[0]:g}"
            )
        for i in range(1, len(starts)):
            if starts[i] <= starts[i - 1]:
                raise ValidationError(
                    f"{path}.times[{i}]", f"must be > times[{i - 1}] = {starts[i - 1]:g} [s], got {starts[i]:g}"
                )
        pieces = [
            ReferencePiece(start=t, value=check_number(f"{path}.values[{i}]", v, _ANY))
            for i, (t, v) in enumerate(zip(starts, values, strict=True))
        ]
    elif isinstance(value, dict) and "pieces" in value:
        _reject_unknown(path, value, {"pieces"})
        pieces = [
            _build(ReferencePiece, item, f"{path}.pieces[{i}]")
            for i, item in enumerate(_list(f"{path}.pieces", value["pieces"]))
        ]
    elif isinstance(value, dict):
        pieces = [_build(ReferencePiece, value, path)]
    else:
        raise ValidationError(
            path,
            f"must be a number, a table of steps (times, values), a table of pieces, "
            f"or one piece's table, got {value!r}",
        )
    return _construct(Reference, {"pieces": tuple(pieces)}, path)
