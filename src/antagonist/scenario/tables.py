"""TOML tables to validated dataclasses, with errors that name the key path.

The helpers the scenario reader (:mod:`antagonist.scenario.toml`) builds its sections
with: a dataclass's own ``Class.field`` errors are re-keyed to the TOML key path
(``loads[1].duration``), unknown keys are refused with the keys allowed there, and a
missing required key names its meaning and unit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from antagonist.errors import ValidationError

__all__ = ["build", "construct", "field_doc", "join", "list_of_tables", "reject_unknown", "require_table"]


def construct(cls, fields: dict, path: str):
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


def build(cls, table, path: str, exclude: tuple[str, ...] = ()):
    """The dataclass ``cls`` from a TOML table of its fields (those in ``exclude`` refused)."""
    require_table(path, table)
    known = [f.name for f in dataclasses.fields(cls) if f.name not in exclude]
    reject_unknown(path, table, known)
    missing = [
        f.name
        for f in dataclasses.fields(cls)
        if f.name in known and f.default is dataclasses.MISSING and f.name not in table
    ]
    if missing:
        raise ValidationError(join(path, missing[0]), f"is required ({field_doc(cls, missing[0])})")
    return construct(cls, dict(table), path)


def field_doc(cls, name: str) -> str:
    """A field's description and unit, e.g. ``'tip force [N]'``."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    unit = f.metadata.get("unit")
    return f.metadata.get("doc", name) + (f" [{unit}]" if unit else "")


def join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def require_table(path: str, value):
    if not isinstance(value, dict):
        raise ValidationError(path or "scenario", f"must be a table, got {value!r}")


def list_of_tables(path: str, value) -> list:
    if not isinstance(value, list):
        raise ValidationError(path, f"must be an array of tables ([[{path}]]), got {value!r}")
    return value


def reject_unknown(path: str, table: dict, known: Iterable[str]):
    """Refuse keys not in ``known``; the message lists a set sorted, a sequence in its order
    (a dataclass's fields in declaration order, as the docs list them)."""
    allowed = sorted(known) if isinstance(known, set | frozenset) else list(known)
    for key in table:
        if key not in allowed:
            raise ValidationError(join(path, key), f"unknown key; expected one of: {', '.join(allowed)}")
