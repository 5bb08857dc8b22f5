"""Key paths: one language for addressing a value inside a scenario or a parameter record.

A key path is a dotted list of names, each optionally followed by list indices::

    duration
    initial.alpha
    params.overrides.extensor.v_max
    loads[1].amplitude
    controller.stiffness.values[1]

Names are TOML bare keys (letters, digits, ``_`` and ``-``); indices count from 0. The
same paths are used by sweep axes, by ``[set]`` tables and by the Python API.

Two sides read them:

* TOML structures (nested dicts and lists), here: :func:`parse_path` splits a path,
  :func:`with_changes` sets values in a copy of a scenario's TOML data and
  :func:`flatten_keys` turns nested tables back into paths;
* parameter dataclasses: :func:`antagonist.model.parameters.replace_path` and
  ``get_path`` address fields of :class:`~antagonist.model.parameters.PlantParams`. They
  take the dotted part of this language (no indices: the plant has no lists), which is
  what ``params.overrides`` passes on.

>>> parse_path("loads[1].amplitude")
['loads', 1, 'amplitude']
>>> format_path(["controller", "stiffness", "values", 0])
'controller.stiffness.values[0]'
"""

from __future__ import annotations

import copy
import re
from typing import Any

from antagonist.errors import ValidationError

__all__ = ["flatten_keys", "format_path", "parse_path", "with_changes"]

_SEGMENT = re.compile(r"([A-Za-z0-9_-]+)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


def parse_path(path: str) -> list[str | int]:
    """``"loads[1].amplitude"`` -> ``["loads", 1, "amplitude"]``.

    Raises
    ------
    ValidationError
        If ``path`` is not a key path: empty, an empty segment (``"a..b"``, a leading or
        trailing dot), an index without a name before it, or a bad index (``"a[-1]"``).
    """
    if not isinstance(path, str) or not path:
        raise ValidationError(str(path) if path else "<empty>", "is not a key path like 'loads[1].amplitude'")
    parts: list[str | int] = []
    for segment in path.split("."):
        match = _SEGMENT.fullmatch(segment)
        if match is None:
            raise ValidationError(path, "is not a key path like 'loads[1].amplitude'")
        parts.append(match.group(1))
        parts.extend(int(i) for i in _INDEX.findall(match.group(2)))
    return parts


def format_path(parts) -> str:
    """The inverse of :func:`parse_path`: ``["loads", 1, "amplitude"]`` -> ``"loads[1].amplitude"``."""
    text = ""
    for p in parts:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else p)
    return text


# A scalar that a key path descends into is promoted to the table form it abbreviates:
# `gains = "paper"` is `{ preset = "paper" }`, `position = -0.3` is `{ value = -0.3 }`.
_PROMOTE = {"gains": "preset", "position": "value", "stiffness": "value"}


def with_changes(data: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of a scenario's TOML structure with the values at the given key paths set.

    Key paths name TOML keys: ``"duration"``, ``"initial.alpha"``,
    ``"params.overrides.extensor.v_max"``, ``"controller.gains.c_s"``, ``"loads[1].amplitude"``,
    ``"controller.stiffness.values[1]"``. Missing tables along the way are created; list
    indices must exist. The result is validated only when built
    (:func:`antagonist.scenario.toml.scenario_from_dict`).

    >>> with_changes({"loads": [{"type": "torque_step", "amplitude": 1.0}]}, {"loads[0].amplitude": 2.0})
    {'loads': [{'type': 'torque_step', 'amplitude': 2.0}]}
    """
    out = copy.deepcopy(data)
    for path, value in changes.items():
        _set(out, parse_path(path), value, path)
    return out


def _set(root: dict, parts: list[str | int], value, path: str):
    node = root
    for i, part in enumerate(parts[:-1]):
        where = format_path(parts[: i + 1])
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
            raise ValidationError(path, f"no such entry (the list has {len(node) if isinstance(node, list) else 0})")
    elif not isinstance(node, dict):
        raise ValidationError(path, "cannot be set: its parent is not a table")
    node[last] = value


def flatten_keys(table: dict, prefix: str = "") -> dict[str, Any]:
    """Nested TOML tables as dotted key paths: ``{"a": {"b": 1}}`` -> ``{"a.b": 1}``.

    Lists are values, not descended into.
    """
    out = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(flatten_keys(value, path))
        else:
            out[path] = value
    return out
