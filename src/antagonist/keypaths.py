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

Limits, so that hostile input gives a one-line error instead of a RecursionError or an
exhausted memory: a key path has at most :data:`MAX_PATH_LENGTH` characters and
:data:`MAX_DEPTH` parts, and :func:`check_tree` refuses data nested deeper than
:data:`MAX_DEPTH` tables and arrays, keys longer than :data:`MAX_PATH_LENGTH` characters or
holding control characters, and integers outside TOML's 64-bit range.
"""

from __future__ import annotations

import copy
import re
from typing import Any

from antagonist.errors import ValidationError

__all__ = [
    "MAX_DEPTH",
    "MAX_PATH_LENGTH",
    "check_overlaps",
    "check_tree",
    "flatten_keys",
    "format_path",
    "parse_path",
    "with_changes",
]

#: Deepest nesting of tables and arrays accepted, and most parts of a key path.
MAX_DEPTH = 32
#: Longest key path, and longest key, in characters.
MAX_PATH_LENGTH = 500

_INT64 = (-(2**63), 2**63 - 1)
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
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
        raise ValidationError(brief(path) if path else "<empty>", "is not a key path like 'loads[1].amplitude'")
    if len(path) > MAX_PATH_LENGTH:
        raise ValidationError(brief(path), f"is longer than {MAX_PATH_LENGTH} characters (a key path)")
    parts: list[str | int] = []
    for segment in path.split("."):
        match = _SEGMENT.fullmatch(segment)
        if match is None:
            raise ValidationError(brief(path), "is not a key path like 'loads[1].amplitude'")
        parts.append(match.group(1))
        parts.extend(int(i) for i in _INDEX.findall(match.group(2)))
    if len(parts) > MAX_DEPTH:
        raise ValidationError(brief(path), f"has {len(parts)} parts; a key path has at most {MAX_DEPTH}")
    return parts


def brief(text, limit: int = 80) -> str:
    """``text`` (or its repr, if not a string) cut to about ``limit`` characters, for messages."""
    text = text if isinstance(text, str) else repr(text)
    text = _CONTROL.sub(lambda m: repr(m.group())[1:-1], text)
    return text if len(text) <= limit else f"{text[: limit - 3]}..."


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

    Lists are values, not descended into. A key path reached twice (a quoted dotted key
    ``"a.b" = 1`` beside a table ``[a] b = 2``) is an error, not a silent overwrite; so is
    nesting deeper than :data:`MAX_DEPTH`.
    """
    out: dict[str, Any] = {}
    stack = [(iter(table.items()), prefix)]  # depth-first, in the order the keys were written
    while stack:
        items, where = stack[-1]
        entry = next(items, None)
        if entry is None:
            stack.pop()
            continue
        key, value = entry
        path = f"{where}.{key}" if where else str(key)
        if isinstance(value, dict):
            if len(stack) >= MAX_DEPTH:
                raise ValidationError(brief(path), f"is nested deeper than {MAX_DEPTH} tables")
            stack.append((iter(value.items()), path))
        elif path in out:
            raise ValidationError(brief(path), "is set twice (once as a dotted key, once in a table); set it once")
        else:
            out[path] = value
    return out


def check_tree(data, where: str = "") -> None:
    """Refuse TOML-like data that no scenario or sweep has: nested deeper than
    :data:`MAX_DEPTH` tables and arrays, a key that is not a string, is longer than
    :data:`MAX_PATH_LENGTH` characters or holds a control character, or an integer outside
    TOML's 64-bit range (which a float conversion would overflow).

    Iterative, so it cannot itself run out of stack; errors name the key path.
    """
    stack = [(data, [], 0)]
    while stack:
        node, parts, depth = stack.pop()
        if isinstance(node, dict | list):
            if depth >= MAX_DEPTH:
                raise ValidationError(_where(where, parts), f"is nested deeper than {MAX_DEPTH} tables and arrays")
            items = node.items() if isinstance(node, dict) else enumerate(node)
            for key, value in items:
                if isinstance(node, dict):
                    if not isinstance(key, str):
                        raise ValidationError(_where(where, parts), f"has a key that is not a string: {brief(key)}")
                    if len(key) > MAX_PATH_LENGTH:
                        raise ValidationError(
                            _where(where, parts), f"has a key longer than {MAX_PATH_LENGTH} characters: {brief(key)!r}"
                        )
                    if _CONTROL.search(key):
                        raise ValidationError(
                            _where(where, parts), f"has a key with a control character: {brief(repr(key))}"
                        )
                if isinstance(value, dict | list) or (type(value) is int and not _INT64[0] <= value <= _INT64[1]):
                    stack.append((value, [*parts, key], depth + 1))
        elif type(node) is int and not _INT64[0] <= node <= _INT64[1]:
            raise ValidationError(_where(where, parts), "is an integer outside the 64-bit range that TOML allows")


def _where(prefix: str, parts: list) -> str:
    text = format_path(parts)
    text = f"{prefix}.{text}" if prefix and text and not text.startswith("[") else prefix + text
    return brief(text or "<top level>", 120)


def check_overlaps(paths: list[tuple[str, str]]) -> None:
    """Refuse key paths, in the order they are applied, of which one would undo another.

    ``paths`` holds ``(key path, where it is set)`` pairs, e.g. ``("duration", "axes[1] (T)")``.
    The same path twice is refused (the first setting would be lost silently, and a sweep
    would label identical runs with different values), and so is a path that a later one
    replaces with a whole table (``controller.gains.c_s`` before ``controller.gains``). A
    path into a table set earlier (``controller.gains`` then ``controller.gains.c_s``) is fine.
    Paths that are not key paths are skipped (setting them reports them).
    """
    seen: dict[tuple, str] = {}
    inside: dict[tuple, tuple[tuple, str]] = {}  # a proper prefix of a path seen -> that path
    for path, label in paths:
        try:
            parts = tuple(parse_path(path))
        except ValidationError:
            continue
        if parts in seen:
            raise ValidationError(label, f"sets {path!r}, which {seen[parts]} sets too; set each key path once")
        if parts in inside:
            old, old_label = inside[parts]
            raise ValidationError(
                label, f"sets {path!r} as a whole, which would undo {old_label} setting {format_path(old)!r}"
            )
        seen[parts] = label
        for i in range(1, len(parts)):
            inside.setdefault(parts[:i], (parts, label))
