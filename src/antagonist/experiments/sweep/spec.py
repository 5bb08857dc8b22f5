"""A sweep file read and validated: the base scenario, the axes, the metrics (``docs/sweeps.md``).

:func:`load_sweep` turns a TOML file into a :class:`SweepSpec`; every error names the key
that is wrong. The spec lists its points and splits them into tasks; its fingerprint
identifies the results (a resumed run refuses checkpoints of another sweep).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from antagonist._version import __version__
from antagonist.analysis.metrics import METRICS
from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.scenario.bundled import resolve_file
from antagonist.scenario.core import flatten_keys, read_scenario_file, scenario_from_dict, with_changes
from antagonist.viz.sweep_figures import SWEEP_FIGURES

__all__ = ["Axis", "MetricSpec", "SweepSpec", "load_sweep", "sweep_from_dict"]


@dataclass(frozen=True)
class Axis:
    """One dimension of a sweep: the key paths it sets and the values it takes."""

    name: str
    paths: tuple[str, ...]
    values: tuple
    unit: str = ""


@dataclass(frozen=True)
class MetricSpec:
    """An output variable: a registered metric, optionally over a time window [s]."""

    name: str
    metric: str
    window: tuple[float, float] | None = None


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep."""

    name: str
    description: str
    base: dict
    base_source: str
    axes: tuple[Axis, ...]
    mode: str
    metrics: tuple[MetricSpec, ...]
    chunk_size: int = 100
    seed: int = 0
    figure: str | None = None
    changes: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.axes[0].values),) if self.mode == "zip" else tuple(len(a.values) for a in self.axes)

    @property
    def dims(self) -> tuple[str, ...]:
        return ("point",) if self.mode == "zip" else tuple(a.name for a in self.axes)

    def points(self) -> list[dict[str, Any]]:
        """The key-path changes of every point, in row-major order of :attr:`shape`."""
        if self.mode == "zip":
            combos = zip(*(a.values for a in self.axes), strict=True)
        else:
            combos = itertools.product(*(a.values for a in self.axes))
        return [{p: v for a, v in zip(self.axes, combo, strict=True) for p in a.paths} for combo in combos]

    def tasks(self) -> list[list[dict]]:
        pts = self.points()
        return [pts[i : i + self.chunk_size] for i in range(0, len(pts), self.chunk_size)]

    def fingerprint(self) -> str:
        """A hash of everything that determines the results (to refuse resuming another sweep)."""
        text = json.dumps(
            [
                self.base,
                self.changes,
                [(a.name, a.paths, list(a.values)) for a in self.axes],
                self.mode,
                [(m.name, m.metric, m.window) for m in self.metrics],
                self.chunk_size,
                __version__,
            ],
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def simulated(self) -> bool:
        return any(not METRICS[m.metric].static for m in self.metrics)


# ------------------------------------------------------------------------------ loading


_SWEEP_KEYS = {"name", "description", "base", "mode", "chunk_size", "seed", "figure", "metrics", "window"}
_AXIS_KEYS = {"name", "path", "paths", "unit", "values", "range", "random"}


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file; errors name the key that is wrong (exit status 2 on the command line)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValidationError(str(path), "sweep file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ValidationError(str(path), f"cannot read the sweep file ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise ValidationError(str(path), f"invalid TOML: {err}") from None
    return sweep_from_dict(data, path.parent, default_name=path.stem)


def sweep_from_dict(data: dict, folder: Path = Path("."), default_name: str = "sweep") -> SweepSpec:
    for key in data:
        if key not in {"sweep", "set", "axes"}:
            raise ValidationError(key, "unknown key; expected one of: axes, set, sweep")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise ValidationError("sweep", "is required: a table with base, metrics and options")
    for key in head:
        if key not in _SWEEP_KEYS:
            raise ValidationError(f"sweep.{key}", f"unknown key; expected one of: {', '.join(sorted(_SWEEP_KEYS))}")
    if "base" not in head:
        raise ValidationError("sweep.base", "is required: a shipped scenario name or a scenario file")
    base_source = head["base"]
    if not isinstance(base_source, str):
        raise ValidationError("sweep.base", f"must be a scenario name or path, got {base_source!r}")
    base_path = resolve_file(base_source, "scenario", folder)
    base = read_scenario_file(base_path)
    changes = data.get("set", {})
    if not isinstance(changes, dict):
        raise ValidationError("set", f"must be a table of key paths, got {changes!r}")
    changes = flatten_keys(changes)
    try:
        base_scenario = scenario_from_dict(with_changes(base, changes))
    except ValidationError as err:
        raise ValidationError(f"set: {err.key}", err.message) from None

    mode = head.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise ValidationError("sweep.mode", f"must be 'grid' or 'zip', got {mode!r}")
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ValidationError("sweep.seed", f"must be an integer, got {seed!r}")
    chunk = head.get("chunk_size", 100)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValidationError("sweep.chunk_size", f"must be an integer >= 1, got {chunk!r}")
    window = _window(head.get("window"), "sweep.window")

    metrics_data = head.get("metrics")
    if not isinstance(metrics_data, list) or not metrics_data:
        raise ValidationError("sweep.metrics", f"must list at least one metric; known: {', '.join(METRICS)}")
    metrics = tuple(_metric(i, m, window, base_scenario) for i, m in enumerate(metrics_data))
    if len({m.name for m in metrics}) != len(metrics):
        raise ValidationError("sweep.metrics", "metric names must differ (give repeated metrics a 'name')")
    axes_data = data.get("axes")
    if not isinstance(axes_data, list) or not axes_data:
        raise ValidationError("axes", "must list at least one axis ([[axes]] tables)")
    rng = np.random.default_rng(seed)
    axes = tuple(_axis(i, a, rng) for i, a in enumerate(axes_data))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise ValidationError("axes", f"axis names must differ, got {names}")
    if mode == "zip" and len({len(a.values) for a in axes}) > 1:
        raise ValidationError("axes", "in mode 'zip' every axis must have the same number of values")
    for i, axis in enumerate(axes):
        _check_axis_paths(i, axis, base, changes)

    figure = head.get("figure")
    if figure is not None and (not isinstance(figure, str) or figure not in SWEEP_FIGURES):
        raise ValidationError("sweep.figure", f"unknown figure {figure!r}; known: {', '.join(SWEEP_FIGURES)}")
    if figure is not None:
        _check_figure_needs(SWEEP_FIGURES[figure], figure, mode, names, [m.name for m in metrics])
    name = head.get("name", default_name)
    if not isinstance(name, str) or not name or any(c in name for c in "/\\"):
        raise ValidationError("sweep.name", f"must be a file-name-like string, got {name!r}")
    return SweepSpec(
        name=name,
        description=str(head.get("description", "")),
        base=base,
        base_source=str(base_source),
        axes=axes,
        mode=mode,
        metrics=metrics,
        chunk_size=chunk,
        seed=seed,
        figure=figure,
        changes=changes,
    )


def _check_figure_needs(needs, figure: str, mode: str, axes: list[str], metrics: list[str]):
    if mode != "grid" or sorted(axes) != sorted(needs.axes):
        raise ValidationError(
            "sweep.figure",
            f"figure {figure!r} needs a grid over exactly the axes {', '.join(needs.axes)}; "
            f"this sweep has mode {mode!r} and axes {', '.join(axes)} (leave out 'figure' for the generic one)",
        )
    missing = [m for m in needs.metrics if m not in metrics]
    if missing:
        raise ValidationError(
            "sweep.figure", f"figure {figure!r} needs the metrics {', '.join(missing)}, which this sweep lacks"
        )


def _window(value, key):
    if value is None:
        return None
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int | float) for v in value)
        or not value[0] < value[1]
    ):
        raise ValidationError(key, f"must be [start, stop] in seconds with start < stop, got {value!r}")
    return (float(value[0]), float(value[1]))


def _axis(i: int, table, rng) -> Axis:
    key = f"axes[{i}]"
    if not isinstance(table, dict):
        raise ValidationError(key, f"must be a table, got {table!r}")
    for k in table:
        if k not in _AXIS_KEYS:
            raise ValidationError(f"{key}.{k}", f"unknown key; expected one of: {', '.join(sorted(_AXIS_KEYS))}")
    if ("path" in table) == ("paths" in table):
        raise ValidationError(f"{key}.path", "give exactly one of 'path' and 'paths' (key paths the axis sets)")
    paths = [table["path"]] if "path" in table else table["paths"]
    if not isinstance(paths, list) or not paths or not all(isinstance(p, str) and p for p in paths):
        raise ValidationError(f"{key}.paths", f"must be key paths like 'loads[0].amplitude', got {paths!r}")
    sources = [k for k in ("values", "range", "random") if k in table]
    if len(sources) != 1:
        raise ValidationError(f"{key}.values", "give exactly one of 'values', 'range' and 'random'")
    src = sources[0]
    if src == "values":
        values = table["values"]
        if not isinstance(values, list) or not values:
            raise ValidationError(f"{key}.values", "must hold at least one value (the axis is empty)")
        if not all(isinstance(v, int | float | str) and not isinstance(v, bool) for v in values):
            raise ValidationError(f"{key}.values", f"must be numbers or strings, got {values!r}")
        if len({type(v) is str for v in values}) > 1:
            raise ValidationError(f"{key}.values", "must be all numbers or all strings")
    else:
        values = _generated(f"{key}.{src}", table[src], src, rng)
    values = tuple(float(v) if isinstance(v, int | float) else v for v in values)
    name = table.get("name", paths[0].replace("[", "_").replace("]", "").split(".")[-1])
    if not isinstance(name, str) or not name.isidentifier():
        raise ValidationError(f"{key}.name", f"must be an identifier-like name, got {name!r}")
    unit = table.get("unit", "")
    return Axis(name=name, paths=tuple(paths), values=values, unit=str(unit))


def _generated(key, spec, kind, rng) -> np.ndarray:
    if not isinstance(spec, dict):
        raise ValidationError(key, f"must be a table, got {spec!r}")
    if kind == "range":
        known, count = {"start", "stop", "num", "scale"}, "num"
        lo_key, hi_key = "start", "stop"
    else:
        known, count = {"low", "high", "n", "scale"}, "n"
        lo_key, hi_key = "low", "high"
    for k in spec:
        if k not in known:
            raise ValidationError(f"{key}.{k}", f"unknown key; expected one of: {', '.join(sorted(known))}")
    for k in (lo_key, hi_key, count):
        if k not in spec:
            raise ValidationError(f"{key}.{k}", "is required")
    n = spec[count]
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValidationError(f"{key}.{count}", f"must be an integer >= 1 (the axis would be empty), got {n!r}")
    lo, hi = spec[lo_key], spec[hi_key]
    for k, v in ((lo_key, lo), (hi_key, hi)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValidationError(f"{key}.{k}", f"must be a finite number, got {v!r}")
    scale = spec.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ValidationError(f"{key}.scale", f"must be 'linear' or 'log', got {scale!r}")
    if scale == "log" and (lo <= 0 or hi <= 0):
        raise ValidationError(f"{key}.{lo_key}", "a log scale needs positive bounds")
    if kind == "range":
        return np.geomspace(lo, hi, n) if scale == "log" else np.linspace(lo, hi, n)
    u = rng.random(n)
    return np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))) if scale == "log" else lo + u * (hi - lo)


def _check_axis_paths(i: int, axis: Axis, base: dict, changes: dict):
    """A key path that no value can set is a malformed sweep; single bad values are point failures."""
    first_error = None
    for value in axis.values[: min(len(axis.values), 8)]:
        try:
            scenario_from_dict(with_changes(base, {**changes, **dict.fromkeys(axis.paths, value)}))
            return
        except ValidationError as err:
            first_error = first_error or err
    raise ValidationError(f"axes[{i}] ({axis.name})", str(first_error))


def _metric(i: int, item, default_window, base_scenario) -> MetricSpec:
    key = f"sweep.metrics[{i}]"
    if isinstance(item, str):
        item = {"metric": item}
    if not isinstance(item, dict) or "metric" not in item:
        raise ValidationError(
            key, f"must be a metric name or {{ metric = ..., window = [t0, t1], name = ... }}, got {item!r}"
        )
    for k in item:
        if k not in ("metric", "window", "name"):
            raise ValidationError(f"{key}.{k}", "unknown key; expected one of: metric, name, window")
    name = item["metric"]
    if name not in METRICS:
        raise ValidationError(key, f"unknown metric {name!r}; known: {', '.join(METRICS)}")
    metric = METRICS[name]
    if metric.closed_loop_only and not isinstance(base_scenario.activation, ControllerSpec):
        raise ValidationError(key, f"{name} needs a closed-loop base scenario (one with [controller])")
    act = base_scenario.activation
    if metric.open_loop_only and (
        isinstance(act, ControllerSpec) or not act.is_constant or base_scenario.alpha_star is None
    ):
        raise ValidationError(
            key, f"{name} needs an open-loop base scenario with constant activations and alpha_star (a linearisation)"
        )
    window = _window(item.get("window"), f"{key}.window") or default_window
    out = item.get("name", name)
    if not isinstance(out, str) or not out.isidentifier():
        raise ValidationError(f"{key}.name", f"must be an identifier-like name, got {out!r}")
    return MetricSpec(name=out, metric=name, window=None if metric.static else window)
