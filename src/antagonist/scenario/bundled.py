"""Scenario and sweep files shipped with the package (``antagonist/scenarios``, ``antagonist/sweeps``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from antagonist.errors import ValidationError

__all__ = ["bundled_scenario", "bundled_scenarios", "bundled_sweep", "bundled_sweeps", "resolve_file"]


def bundled_scenarios() -> list[str]:
    """Names of the shipped scenarios, e.g. ``["fig3-high", "fig3-low", ...]``."""
    root = resources.files("antagonist") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def bundled_scenario(name: str) -> Path:
    """Path of a shipped scenario file by name (without ``.toml``)."""
    path = resources.files("antagonist") / "scenarios" / f"{name}.toml"
    if not path.is_file():
        raise ValidationError(
            "scenario", f"no shipped scenario named {name!r}; shipped: {', '.join(bundled_scenarios())}"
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
        raise ValidationError("sweep", f"no shipped sweep named {name!r}; shipped: {shipped}")
    return Path(str(path))


def resolve_file(text: str, kind: str, folder: Path | None = None) -> Path:
    """A file named on the command line or in a sweep: a path if it looks like one (``.toml``,
    a ``/``, or an existing file, relative to ``folder``), else a shipped ``kind`` by name."""
    path = Path(text) if folder is None or Path(text).is_absolute() else Path(folder) / text
    if path.suffix == ".toml" or path.exists() or "/" in text:
        return path
    return bundled_scenario(text) if kind == "scenario" else bundled_sweep(text)
