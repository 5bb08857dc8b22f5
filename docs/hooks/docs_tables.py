"""Markdown tables for the generated reference pages, and the check that keeps them honest.

Rows come from the field metadata of the package's validated records (``param(...)`` in
:mod:`antagonist.validation`: unit, doc, source, bounds, choices). The keys a page
documents are compared with the keys the readers accept: each reader names the keys it
allows when it refuses an unknown one (:func:`accepted_keys`), so a key added to or
removed from the code without its page stops the site's build (:class:`DocsDriftError`)
instead of drifting.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Callable, Iterable

COLUMNS = ("key", "type", "unit", "default", "allowed", "choices", "source", "description")

GENERATED_NOTE = (
    "*This page is generated from the code when the site is built ({what}); "
    "it cannot fall behind the version it documents.*"
)

UNKNOWN = "zz_not_a_key"


class DocsDriftError(RuntimeError):
    """The keys a reader accepts differ from the keys a page documents."""


def md(text: str) -> str:
    """Plain text for a Markdown table cell: pipes, asterisks and angle brackets escaped."""
    text = " ".join(str(text).split())
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*").replace("<", "&lt;")


def code(text) -> str:
    return f"`{text}`" if text != "" else ""


def fmt_number(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.6g}"
    return str(x)


def fmt_value(value) -> str:
    """A default as it would be written in TOML."""
    if value is dataclasses.MISSING:
        return "required"
    if value is None:
        return "omitted"
    if isinstance(value, bool | int | float):
        return code(fmt_number(value))
    if isinstance(value, str):
        return code(f'"{value}"')
    if isinstance(value, tuple | list):
        return code("[" + ", ".join(fmt_number(v) for v in value) + "]")
    return md(repr(value))


def type_name(hint) -> str:
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        inner = " or ".join(type_name(m) for m in members)
        return f"{inner} (optional)" if type(None) in args else inner
    if hint is float:
        return "number"
    if hint is bool:
        return "boolean"
    if hint is str:
        return "string"
    if hint is int:
        return "integer"
    if typing.get_origin(hint) is tuple:
        return f"list of {type_name(args[0])}s"
    return getattr(hint, "__name__", str(hint))


def allowed(hint, meta) -> str:
    """The values a field accepts: ``Bounds.describe()`` for numbers, true/false, the choices."""
    from antagonist.validation import Bounds

    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if typing.get_origin(hint) is tuple:
        return "each " + allowed(args[0], meta)
    if len(args) == 1 and type(None) in typing.get_args(hint):
        return allowed(args[0], meta)
    if hint is float:
        return md((meta.get("bounds") or Bounds()).describe())
    if hint is bool:
        return "true or false"
    if hint is str:
        return "one of the choices" if meta.get("choices") else "any string"
    return ""


def table(rows: Iterable[dict], columns=COLUMNS) -> str:
    rows = list(rows)
    head = "| " + " | ".join(columns) + " |\n|" + "---|" * len(columns) + "\n"
    return head + "".join("| " + " | ".join(r.get(c, "") for c in columns) + " |\n" for r in rows)


def field_rows(
    cls, prefix: str, *, defaults: Callable[[str], str] | None = None, skip: tuple[str, ...] = ()
) -> list[dict]:
    """One row per field of the validated dataclass ``cls``, keyed ``prefix + name``.

    Fields that hold another record (a group, e.g. ``JointParams.limits``) are left out:
    their own table lists them. ``defaults(name)``, if given, replaces the field's own
    default (a preset's value, for records whose fields have none).
    """
    hints = typing.get_type_hints(cls)
    rows = []
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if f.name in skip or dataclasses.is_dataclass(hint):
            continue
        meta = f.metadata
        choices = meta.get("choices") or ()
        default = f.default if f.default is not dataclasses.MISSING else dataclasses.MISSING
        rows.append(
            {
                "key": code(prefix + f.name),
                "type": type_name(hint),
                "unit": md(meta.get("unit") or "-"),
                "default": defaults(f.name) if defaults else fmt_value(default),
                "allowed": allowed(hint, meta),
                "choices": ", ".join(code(f'"{c}"') for c in choices),
                "source": md(meta.get("source", "")),
                "description": md(meta.get("doc", "")),
            }
        )
    return rows


def hand_row(key, kind, description, *, unit="", default="", allowed_="", choices=(), source="") -> dict:
    return {
        "key": code(key),
        "type": kind,
        "unit": unit,
        "default": default,
        "allowed": allowed_,
        "choices": ", ".join(code(c) for c in choices),
        "source": source,
        "description": description,
    }


def accepted_keys(build: Callable[[], object], key: str) -> set[str]:
    """The keys a reader accepts at one place, from the message it refuses an unknown key with.

    ``build`` reads a file's data that holds one unknown key at ``key``; the reader's
    ``unknown key; expected one of: a, b, c`` names the keys allowed there.
    """
    from antagonist.errors import ValidationError

    try:
        build()
    except ValidationError as err:
        where, message = err.key, err.message
        if where == key and "expected one of:" in message:
            return {k.strip() for k in message.split("expected one of:", 1)[1].split(",")}
        raise DocsDriftError(f"probing the keys at {key!r}: unexpected error {err}") from None
    raise DocsDriftError(f"probing the keys at {key!r}: an unknown key was accepted")


def check_documented(place: str, documented: Iterable[str], accepted: set[str]):
    documented = set(documented)
    if documented != accepted:
        missing, extra = sorted(accepted - documented), sorted(documented - accepted)
        raise DocsDriftError(
            f"the reference documents other keys at {place} than the reader accepts: "
            f"undocumented {missing}, documented but not accepted {extra}; update docs/hooks/docs_reference.py"
        )


def names(rows) -> list[str]:
    return [r["key"].strip("`").rsplit(".", 1)[-1] for r in rows]
