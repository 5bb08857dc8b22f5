"""Scenario files shipped with the package (``antagonist/scenarios/*.toml``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import ValidationError

__all__ = ["bundled_scenario", "bundled_scenarios"]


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
