"""TOML files read safely, and TOML tables to validated dataclasses, with errors that name the key path.

:func:`read_toml` reads a scenario or sweep file as hostile input: a regular file only (not
a FIFO or a device, which could block or never end), at most :data:`MAX_FILE_BYTES`, its
nesting checked on the raw text before parsing (``tomllib`` recurses on nested arrays and
is quadratic in the parts of a dotted key) and on the parsed data after
(:func:`antagonist.keypaths.check_tree`). Every refusal is a one-line
:class:`~antagonist.errors.ValidationError`.

The other helpers are what the scenario reader (:mod:`antagonist.scenario.toml`) builds
its sections with: a dataclass's own ``Class.field`` errors are re-keyed to the TOML key
path (``loads[1].duration``), unknown keys are refused with the keys allowed there, and a
missing required key names its meaning and unit.
"""

from __future__ import annotations

import dataclasses
import os
import re
import stat
import tomllib
from collections.abc import Iterable
from pathlib import Path

from antagonist.errors import ValidationError
from antagonist.keypaths import MAX_DEPTH, brief, check_tree

__all__ = [
    "FILE_NAME_RULE",
    "MAX_FILE_BYTES",
    "build",
    "check_file_name",
    "check_identifier",
    "check_text",
    "construct",
    "field_doc",
    "join",
    "list_of_tables",
    "read_bytes",
    "read_toml",
    "reject_unknown",
    "require_table",
]

#: Largest scenario or sweep file read [bytes]; the shipped ones are a few hundred.
MAX_FILE_BYTES = 1_000_000

_KINDS = [
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
]


def read_bytes(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes.

    Checked with ``stat`` before opening and again on the open descriptor (the path may
    have been swapped in between), opened without blocking (a FIFO swapped in cannot hang
    the open), and read only up to ``limit + 1`` bytes (a file that grows is still cut).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        Saying why, if it is not a regular file, is too large or cannot be read.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    if "\0" in os.fspath(path):
        raise ValueError("cannot be read (a NUL in its name)")
    try:
        _check_regular(os.stat(path), limit)
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise
    except OSError as err:
        raise ValueError(f"cannot be read ({err.strerror or err})") from None
    try:
        _check_regular(os.fstat(fd), limit)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 16, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as err:
        raise ValueError(f"cannot be read ({err.strerror or err})") from None
    finally:
        os.close(fd)
    if size > limit:
        raise ValueError(f"is larger than {limit:,} bytes, the limit")
    return b"".join(chunks)


def _check_regular(st: os.stat_result, limit: int):
    """ValueError (the message says why) unless ``st`` is a regular file of at most ``limit`` bytes."""
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _KINDS if test(st.st_mode)), "not a regular file")
        raise ValueError(f"is {kind}, not a regular file")
    if st.st_size > limit:
        raise ValueError(f"is larger than {limit:,} bytes, the limit")


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed TOML of the ``what`` file (``"scenario"``, ``"sweep"``) at ``path``, checked
    for kind, size and nesting (see the module's docstring).

    Raises
    ------
    ValidationError
        Naming the file (or the key path, for data nested too deeply) and the limit.
    """
    path = Path(path)
    shown = brief(str(path), 300)  # control characters escaped
    try:
        raw = read_bytes(path, MAX_FILE_BYTES)
    except FileNotFoundError:
        raise ValidationError(shown, f"{what} file not found") from None
    except ValueError as err:
        raise ValidationError(shown, f"{err} (a {what} file)") from None
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as err:
        raise ValidationError(shown, f"cannot read the {what} file (not UTF-8: {err.reason})") from None
    where = _too_deep(text)
    if where is not None:
        line = text.count("\n", 0, where) + 1
        raise ValidationError(
            f"{shown}, line {line}",
            f"keys, arrays or inline tables nested deeper than {MAX_DEPTH} levels (the limit of a {what} file)",
        )
    try:
        data = tomllib.loads(text)
    except RecursionError:  # prevented by _too_deep, but never a traceback
        raise ValidationError(shown, f"invalid TOML: nested deeper than {MAX_DEPTH} levels") from None
    except tomllib.TOMLDecodeError as err:
        raise ValidationError(shown, f"invalid TOML: {brief(str(err), 200)}") from None
    except ValueError:  # Python's limit on the digits of an integer (4300) refused one
        raise ValidationError(shown, "invalid TOML: an integer of thousands of digits") from None
    check_tree(data)
    return data


# What matters for nesting, outside strings and comments: brackets and braces, the dots of
# keys, '=' (a key ends), ',' (in an inline table a key starts again), newlines, quotes, '#'.
_TOKEN = re.compile(r"""[\[\]{}.=,\n"'#]""")
_STRING_END = {  # from just after the opening quote(s) to just after the closing ones
    '"""': re.compile(r'(?:[^"\\]|\\.|"(?!""))*(?:"""|\Z)"{0,2}', re.DOTALL),
    "'''": re.compile(r"(?:[^']|'(?!''))*(?:'''|\Z)'{0,2}"),
    '"': re.compile(r'(?:[^"\\\n]|\\.)*"?'),
    "'": re.compile(r"[^'\n]*'?"),
}


def _too_deep(text: str, limit: int = MAX_DEPTH) -> int | None:
    """The offset where ``text`` nests arrays or inline tables deeper than ``limit``, or has
    a key (``a.b.c = 1``, ``[a.b.c]``) of more than ``limit`` parts; None if it does not.

    A linear scan of the raw text that knows just enough TOML (strings, comments, keys
    versus values) to measure that; syntax errors are left to the parser.
    """
    stack: list[str] = []  # "[" an array, "{" an inline table
    key, header, parts, pos = True, False, 1, 0
    while (m := _TOKEN.search(text, pos)) is not None:
        c, pos = m.group(), m.end()
        if c in "\"'":
            quote = c * 3 if text.startswith(c * 2, pos) else c
            pos = _STRING_END[quote].match(text, pos + len(quote) - 1).end()
        elif c == "#":
            end = text.find("\n", pos)
            pos = len(text) if end < 0 else end
        elif c == "\n":
            if not stack:
                key, header, parts = True, False, 1
        elif key and c == ".":
            parts += 1
            if parts > limit:
                return m.start()
        elif header:
            continue  # the brackets of [table] and [[array.of.tables]]
        elif key and not stack and c == "[":
            header = True
        elif key and c == "=":
            key, parts = False, 1
        elif c in "[{":
            stack.append(c)
            if len(stack) > limit:
                return m.start()
            key, parts = c == "{", 1
        elif c in "]}":
            if stack:
                stack.pop()
            key = False
        elif c == "," and stack and stack[-1] == "{":
            key, parts = True, 1
    return None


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


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
_FILE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")  # no leading dot: never '.', '..' or hidden
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

#: What a name that becomes a file name may be (:func:`check_file_name`).
FILE_NAME_RULE = "a file-name-like word: letters, digits, '.', '_' or '-', not starting with '.'"


def check_text(key: str, value, limit: int, allow: str = "") -> str:
    """``value`` if it is a string of at most ``limit`` characters without control
    characters (but those in ``allow``, e.g. ``"\\t\\n"``); else a ValidationError."""
    if not isinstance(value, str):
        raise ValidationError(key, f"must be a string, got {brief(repr(value))}")
    if len(value) > limit or any(c not in allow for c in _CONTROL.findall(value)):
        raise ValidationError(key, f"must be at most {limit} characters, without control characters")
    return value


def check_file_name(key: str, value, limit: int = 100) -> str:
    """``value`` if it can name output files: :data:`FILE_NAME_RULE`, at most ``limit`` characters."""
    if not isinstance(value, str) or len(value) > limit or not _FILE_NAME.fullmatch(value):
        raise ValidationError(key, f"must be {FILE_NAME_RULE}, at most {limit} characters; got {brief(repr(value))}")
    return value


def check_identifier(key: str, value, limit: int = 100) -> str:
    """``value`` if it is an ASCII identifier (a variable's name) of at most ``limit`` characters."""
    if not isinstance(value, str) or len(value) > limit or not _IDENTIFIER.fullmatch(value):
        raise ValidationError(
            key, f"must be an identifier-like name of at most {limit} characters, got {brief(repr(value))}"
        )
    return value
