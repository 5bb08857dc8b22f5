"""Scenario and sweep files shipped with the package (``antagonist/scenarios``, ``antagonist/sweeps``)."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from antagonist.errors import ValidationError

__all__ = [
    "bundled_catalogue",
    "bundled_scenario",
    "bundled_scenarios",
    "bundled_sweep",
    "bundled_sweeps",
    "resolve_file",
]

_MAX_NAME = 4096  # the longest path most systems take (PATH_MAX)


def bundled_scenarios() -> list[str]:
    """Names of the shipped scenarios, e.g. ``["fig3-high", "fig3-low", ...]``."""
    root = resources.files("antagonist") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def bundled_scenario(name: str) -> Path:
    """Path of a shipped scenario file by name (without ``.toml``)."""
    path = resources.files("antagonist") / "scenarios" / f"{name}.toml"
    if not path.is_file():
        raise ValidationError(
            "scenario", f"no shipped scenario named {_brief(name)}; shipped: {', '.join(bundled_scenarios())}"
        )
    return Path(str(path))


def bundled_sweeps() -> list[str]:
    """Names of the shipped sweep files (the built-in analyses)."""
    root = resources.files("antagonist") / "sweeps"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def bundled_sweep(name: str) -> Path:
    """Path of a shipped sweep file by name (without ``.toml``)."""
    path = resources.files("antagonist") / "sweeps" / f"{name}.toml"
    if not path.is_file():
        shipped = ", ".join(bundled_sweeps())
        raise ValidationError("sweep", f"no shipped sweep named {_brief(name)}; shipped: {shipped}")
    return Path(str(path))


def bundled_catalogue() -> dict[str, list[dict[str, str]]]:
    """The shipped scenarios and sweeps with their descriptions.

    ``{"scenarios": [{"name": ..., "description": ...}, ...], "sweeps": [...]}``, each list
    sorted by name; the description is the file's ``description`` (a sweep's
    ``sweep.description``), "" if it has none. Reads the TOML only: nothing is validated
    or imported beyond the standard library.
    """
    root = resources.files("antagonist")
    out: dict[str, list[dict[str, str]]] = {}
    for kind, folder, names in (
        ("scenarios", "scenarios", bundled_scenarios()),
        ("sweeps", "sweeps", bundled_sweeps()),
    ):
        rows = []
        for name in names:
            try:
                data = tomllib.loads((root / folder / f"{name}.toml").read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
                data = {}
            table = data.get("sweep", {}) if kind == "sweeps" else data
            description = table.get("description", "") if isinstance(table, dict) else ""
            rows.append({"name": name, "description": description if isinstance(description, str) else ""})
        out[kind] = rows
    return out


def _brief(name: str) -> str:
    return repr(name if len(name) <= 60 else name[:57] + "...")


def resolve_file(text: str, kind: str, folder: Path | None = None) -> Path:
    """A file named on the command line or in a sweep: a path if it looks like one (``.toml``,
    a ``/``, or an existing file, relative to ``folder``), else a shipped ``kind`` by name."""
    if not isinstance(text, str) or not text or "\0" in text or len(text) > _MAX_NAME:
        raise ValidationError(
            kind,
            f"must be a file path or a shipped {kind}'s name (no NUL, at most {_MAX_NAME} characters), "
            f"got {_brief(text) if isinstance(text, str) else repr(text)[:60]}",
        )
    path = Path(text) if folder is None or Path(text).is_absolute() else Path(folder) / text
    try:
        exists = path.exists()
    except OSError:  # e.g. a name too long for the file system: read it as a path, and fail there
        exists = True
    if path.suffix == ".toml" or exists or "/" in text:
        return path
    return bundled_scenario(text) if kind == "scenario" else bundled_sweep(text)
