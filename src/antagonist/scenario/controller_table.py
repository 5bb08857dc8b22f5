"""The ``[controller]`` table of a scenario file: gains, options and the two references."""

from __future__ import annotations

import dataclasses

from antagonist.control.controller import (
    GAIN_PRESETS,
    ControllerGains,
    ControllerOptions,
    ControllerSpec,
    Reference,
    ReferencePiece,
)
from antagonist.errors import ValidationError
from antagonist.scenario.tables import build, construct, list_of_tables, reject_unknown, require_table
from antagonist.validation import Bounds, check_number

__all__ = ["controller_from_table"]

_ANY = Bounds()
_OPTION_KEYS = {f.name for f in dataclasses.fields(ControllerOptions)}


def controller_from_table(table) -> ControllerSpec:
    """The closed-loop controller: gains, options and the two references."""
    require_table("controller", table)
    reject_unknown("controller", table, {"gains", "position", "stiffness"} | _OPTION_KEYS)
    for key in ("position", "stiffness"):
        if key not in table:
            raise ValidationError(f"controller.{key}", f"is required (the {key} reference)")
    gains, label = _gains(table.get("gains", "paper"))
    options = build(ControllerOptions, {k: v for k, v in table.items() if k in _OPTION_KEYS}, "controller")
    fields = {
        "position": _reference(table["position"], "controller.position"),
        "stiffness": _reference(table["stiffness"], "controller.stiffness"),
        "gains": gains,
        "options": options,
        "gains_label": label,
    }
    return construct(ControllerSpec, fields, "controller")


def _gains(value) -> tuple[ControllerGains, str]:
    """``gains = "paper"`` (a preset) or a table ``{ preset = "paper", c_s = 250.0 }``."""
    if isinstance(value, str):
        table = {"preset": value}
    else:
        require_table("controller.gains", value)
        table = dict(value)
    name = table.pop("preset", "paper")
    if not isinstance(name, str) or name not in GAIN_PRESETS:
        raise ValidationError(
            "controller.gains" + ("" if isinstance(value, str) else ".preset"),
            f"unknown gain preset {name!r}; choose one of: {', '.join(GAIN_PRESETS)}",
        )
    known = {f.name for f in dataclasses.fields(ControllerGains)}
    reject_unknown("controller.gains", table, known)
    try:
        gains = dataclasses.replace(GAIN_PRESETS[name], **table)
    except ValidationError as err:
        raise ValidationError("controller.gains." + err.key.split(".", 1)[1], err.message) from None
    return gains, name + (" + overrides" if table else "")


def _reference(value, path: str) -> Reference:
    """A reference: a number (constant), ``{times, values}`` (steps), ``{pieces = [...]}``,
    or one piece's table ``{value, slope, amplitude, frequency, phase}``."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        pieces = [ReferencePiece(value=check_number(path, value, _ANY))]
    elif isinstance(value, dict) and ("times" in value or "values" in value):
        reject_unknown(path, value, {"times", "values"})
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
        reject_unknown(path, value, {"pieces"})
        pieces = [
            build(ReferencePiece, item, f"{path}.pieces[{i}]")
            for i, item in enumerate(list_of_tables(f"{path}.pieces", value["pieces"]))
        ]
    elif isinstance(value, dict):
        pieces = [build(ReferencePiece, value, path)]
    else:
        raise ValidationError(
            path,
            f"must be a number, a table of steps (times, values), a table of pieces, "
            f"or one piece's table, got {value!r}",
        )
    return construct(Reference, {"pieces": tuple(pieces)}, path)
