"""A sweep file read and validated: the base scenario, the axes, the metrics (``docs/sweeps.md``).

:func:`load_sweep` turns a TOML file into a :class:`SweepSpec`; every error names the key
that is wrong. The spec lists its points and splits them into tasks (computed per task,
never all at once); its fingerprint identifies the results (a resumed run refuses
checkpoints of another sweep).

Limits, checked before anything is computed or written: at most ``max_points`` points
(:data:`MAX_POINTS` unless raised), and those below it; ``name`` names the output files, so
it is a file-name-like word.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from antagonist._version import __version__
from antagonist.analysis.arm_metrics import metric_registry
from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.experiments.sweep.values import generated
from antagonist.keypaths import brief, check_overlaps
from antagonist.scenario.arm import is_arm_scenario
from antagonist.scenario.bundled import resolve_file
from antagonist.scenario.core import flatten_keys, read_scenario_file, with_changes
from antagonist.scenario.tables import FILE_NAME_RULE, check_file_name, check_identifier, check_text, read_toml
from antagonist.viz.sweep_figures import SWEEP_FIGURES

__all__ = ["MAX_POINTS", "Axis", "MetricSpec", "SweepSpec", "load_sweep", "sweep_from_dict"]

#: Default limit on the points of a sweep (``--max-points`` or ``max_points=`` raise it).
MAX_POINTS = 1_000_000
#: The other limits: axes, metrics, key paths of one axis, points of one task, characters of a name.
MAX_AXES, MAX_METRICS, MAX_PATHS, MAX_CHUNK, MAX_NAME = 32, 64, 32, 10_000, 100

_RESERVED = ("error", "point")  # the dataset's own variable and zip dimension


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
    kind: str = "joint"  # "arm": the base is an arm scenario (ARM_METRICS, arm runs)

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.axes[0].values),) if self.mode == "zip" else tuple(len(a.values) for a in self.axes)

    @property
    def dims(self) -> tuple[str, ...]:
        return ("point",) if self.mode == "zip" else tuple(a.name for a in self.axes)

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def n_tasks(self) -> int:
        return -(-self.n_points // self.chunk_size)

    def task(self, index: int) -> list[dict[str, Any]]:
        """The key-path changes of the points of task ``index`` (``chunk_size`` points in
        row-major order of :attr:`shape`), computed without listing the others."""
        start = index * self.chunk_size
        return [self._point(i) for i in range(start, min(start + self.chunk_size, self.n_points))]

    def _point(self, i: int) -> dict[str, Any]:
        if self.mode == "zip":
            picks = [a.values[i] for a in self.axes]
        else:
            picks = []
            for axis in reversed(self.axes):
                i, j = divmod(i, len(axis.values))
                picks.append(axis.values[j])
            picks.reverse()
        return {p: v for a, v in zip(self.axes, picks, strict=True) for p in a.paths}

    def points(self) -> list[dict[str, Any]]:
        """The key-path changes of every point, in row-major order of :attr:`shape`."""
        return [self._point(i) for i in range(self.n_points)]

    def tasks(self) -> list[list[dict]]:
        return [self.task(k) for k in range(self.n_tasks)]

    def fingerprint(self) -> str:
        """A hash of everything that determines the results (to refuse resuming another sweep)."""
        parts = [self.base, self.changes, [(a.name, a.paths, list(a.values)) for a in self.axes], self.mode]
        parts += [[(m.name, m.metric, m.window) for m in self.metrics], self.chunk_size, __version__]
        return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]

    @property
    def simulated(self) -> bool:
        return any(not metric_registry(self.kind)[m.metric].static for m in self.metrics)


# ------------------------------------------------------------------------------ loading


_SWEEP_KEYS = {"name", "description", "base", "mode", "chunk_size", "seed", "figure", "metrics", "window"}
_AXIS_KEYS = {"name", "path", "paths", "unit", "values", "range", "random"}


def load_sweep(path: str | Path, *, max_points: int = MAX_POINTS) -> SweepSpec:
    """Read and validate a sweep file; errors name the key that is wrong (exit status 2 on the command line).

    ``max_points`` limits the number of points (default :data:`MAX_POINTS`): a larger sweep
    is refused before anything runs.
    """
    path = Path(path)
    return sweep_from_dict(read_toml(path, "sweep"), path.parent, default_name=path.stem, max_points=max_points)


def sweep_from_dict(
    data: dict, folder: Path = Path("."), default_name: str = "sweep", *, max_points: int = MAX_POINTS
) -> SweepSpec:
    if isinstance(max_points, bool) or not isinstance(max_points, int) or max_points < 1:
        raise ValidationError("max_points", f"must be an integer >= 1, got {max_points!r}")
    for key in data:
        if key not in {"sweep", "set", "axes"}:
            raise ValidationError(brief(key), "unknown key; expected one of: axes, set, sweep")
    from antagonist.experiments.sweep.tasks import (  # tasks imports this module
        base_or_set,
        builder,
        check_axis_paths,
        check_windows,
    )

    head = data.get("sweep")
    if not isinstance(head, dict):
        raise ValidationError("sweep", "is required: a table with base, metrics and options")
    for key in head:
        if key not in _SWEEP_KEYS:
            raise ValidationError(f"sweep.{key}", f"unknown key; expected one of: {', '.join(sorted(_SWEEP_KEYS))}")
    name = _name(head.get("name"), default_name)
    description = check_text("sweep.description", head.get("description", ""), 10_000, allow="\t\n")
    if "base" not in head:
        raise ValidationError("sweep.base", "is required: a shipped scenario name or a scenario file")
    base_source = head["base"]
    if not isinstance(base_source, str) or not base_source or "\0" in base_source or len(base_source) > 4096:
        raise ValidationError("sweep.base", f"must be a scenario name or path, got {brief(repr(base_source))}")
    base_file = resolve_file(base_source, "scenario", folder)
    base = read_scenario_file(base_file)
    if isinstance(base, dict) and ("sweep" in base or "axes" in base):
        raise ValidationError("sweep.base", f"{brief(repr(base_source))} is a sweep file, not a scenario file")
    kind = "arm" if is_arm_scenario(base) else "joint"
    build, registry = builder(kind), metric_registry(kind)
    changes = data.get("set", {})
    if not isinstance(changes, dict):
        raise ValidationError("set", f"must be a table of key paths, got {brief(repr(changes))}")
    try:
        changes = flatten_keys(changes)
        base_scenario = build(with_changes(base, changes))
    except ValidationError as err:
        raise base_or_set(err, base, changes, base_file, build) from None

    mode = head.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise ValidationError("sweep.mode", f"must be 'grid' or 'zip', got {brief(repr(mode))}")
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValidationError("sweep.seed", f"must be an integer >= 0, got {brief(repr(seed))}")
    chunk = head.get("chunk_size", 100)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= MAX_CHUNK:
        raise ValidationError("sweep.chunk_size", f"must be an integer in [1, {MAX_CHUNK}], got {brief(repr(chunk))}")
    window = _window(head.get("window"), "sweep.window")

    metrics_data = head.get("metrics")
    if not isinstance(metrics_data, list) or not metrics_data or len(metrics_data) > MAX_METRICS:
        raise ValidationError("sweep.metrics", f"must list 1 to {MAX_METRICS} metrics; known: {', '.join(registry)}")
    metrics = tuple(_metric(i, m, window, base_scenario, registry) for i, m in enumerate(metrics_data))
    if len({m.name for m in metrics}) != len(metrics):
        raise ValidationError("sweep.metrics", "metric names must differ (give repeated metrics a 'name')")
    axes_data = data.get("axes")
    if not isinstance(axes_data, list) or not axes_data or len(axes_data) > MAX_AXES:
        raise ValidationError("axes", f"must list 1 to {MAX_AXES} axes ([[axes]] tables)")
    rng = np.random.default_rng(seed)
    axes: list[Axis] = []
    for i, a in enumerate(axes_data):
        # the room left for this axis's values: the limit, over the points of the axes before (grid)
        room = max_points if mode == "zip" else max_points // math.prod(len(b.values) for b in axes)
        axes.append(_axis(i, a, rng, room, max_points))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise ValidationError("axes", f"axis names must differ, got {names}")
    if mode == "zip" and len({len(a.values) for a in axes}) > 1:
        raise ValidationError("axes", "in mode 'zip' every axis must have the same number of values")
    check_overlaps(
        [(p, f"set.{p}") for p in changes]
        + [(p, _path_key(i, a, j)) for i, a in enumerate(axes) for j, p in enumerate(a.paths)]
    )
    for i, axis in enumerate(axes):
        if axis.name in [m.name for m in metrics]:
            raise ValidationError(f"axes[{i}].name", f"{axis.name!r} is also a metric's name; names must differ")
        check_axis_paths(i, axis, base, changes, build)

    check_windows(metrics, metrics_data, base_scenario.duration, axes)

    figure = head.get("figure")
    if figure is not None and (not isinstance(figure, str) or figure not in SWEEP_FIGURES):
        raise ValidationError(
            "sweep.figure", f"unknown figure {brief(repr(figure))}; known: {', '.join(SWEEP_FIGURES)}"
        )
    if figure is not None:
        _check_figure_needs(SWEEP_FIGURES[figure], figure, mode, names, [m.name for m in metrics])
    return SweepSpec(name, description, base, base_source, tuple(axes), mode, metrics, chunk, seed, figure, changes,
                     kind)  # fmt: skip


def _name(value, default: str) -> str:
    """``sweep.name`` (or the file's name): it names the output files."""
    if value is not None:
        return check_file_name("sweep.name", value, MAX_NAME)
    try:
        return check_file_name("sweep.name", default, MAX_NAME)
    except ValidationError:
        raise ValidationError(
            "sweep.name", f"the file name {brief(repr(default))} cannot name the outputs ({FILE_NAME_RULE}); give one"
        ) from None


def _identifier(key: str, value) -> str:
    check_identifier(key, value, MAX_NAME)
    if value in _RESERVED:
        raise ValidationError(key, f"{value!r} is reserved (the dataset uses it); choose another name")
    return value


def _path_key(i: int, axis: Axis, j: int) -> str:
    return f"axes[{i}].path ({axis.name})" if len(axis.paths) == 1 else f"axes[{i}].paths[{j}] ({axis.name})"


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


def _finite(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _window(value, key):
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 2 and all(map(_finite, value)) and value[0] < value[1]):
        raise ValidationError(
            key, f"must be [start, stop] in seconds, finite, with start < stop, got {brief(repr(value))}"
        )
    return (float(value[0]), float(value[1]))


def _axis(i: int, table, rng, room: int, max_points: int) -> Axis:
    key = f"axes[{i}]"
    if not isinstance(table, dict):
        raise ValidationError(key, f"must be a table, got {brief(repr(table))}")
    for k in table:
        if k not in _AXIS_KEYS:
            raise ValidationError(f"{key}.{k}", f"unknown key; expected one of: {', '.join(sorted(_AXIS_KEYS))}")
    if ("path" in table) == ("paths" in table):
        raise ValidationError(f"{key}.path", "give exactly one of 'path' and 'paths' (key paths the axis sets)")
    paths = [table["path"]] if "path" in table else table["paths"]
    if not (isinstance(paths, list) and 1 <= len(paths) <= MAX_PATHS and all(isinstance(p, str) and p for p in paths)):
        raise ValidationError(
            f"{key}.paths", f"must be 1 to {MAX_PATHS} key paths like 'loads[0].amplitude', got {brief(repr(paths))}"
        )
    sources = [k for k in ("values", "range", "random") if k in table]
    if len(sources) != 1:
        raise ValidationError(f"{key}.values", "give exactly one of 'values', 'range' and 'random'")
    src = sources[0]
    too_many = f"the sweep would have more than {max_points:,} points, the limit (raise it with --max-points)"
    if src == "values":
        values = table["values"]
        if not isinstance(values, list) or not values:
            raise ValidationError(f"{key}.values", "must hold at least one value (the axis is empty)")
        if len(values) > room:
            raise ValidationError(f"{key}.values", f"has {len(values):,} values: {too_many}")
        if not all(isinstance(v, int | float | str) and not isinstance(v, bool) for v in values):
            raise ValidationError(f"{key}.values", f"must be numbers or strings, got {brief(repr(values))}")
        if len({type(v) is str for v in values}) > 1:
            raise ValidationError(f"{key}.values", "must be all numbers or all strings")
        for j, v in enumerate(values):
            if isinstance(v, str):
                check_text(f"{key}.values[{j}]", v, 200)
    else:
        values = generated(f"{key}.{src}", table[src], src, rng, room, too_many)
    values = tuple(float(v) if isinstance(v, int | float) else v for v in values)
    default = paths[0].replace("[", "_").replace("]", "").split(".")[-1]
    name = _identifier(f"{key}.name", table.get("name", default))
    unit = check_text(f"{key}.unit", table.get("unit", ""), 100)
    return Axis(name=name, paths=tuple(paths), values=values, unit=unit)


def _metric(i: int, item, default_window, base_scenario, registry) -> MetricSpec:
    key = f"sweep.metrics[{i}]"
    if isinstance(item, str):
        item = {"metric": item}
    if not isinstance(item, dict) or "metric" not in item:
        raise ValidationError(
            key, f"must be a metric name or {{ metric = ..., window = [t0, t1], name = ... }}, got {brief(repr(item))}"
        )
    for k in item:
        if k not in ("metric", "window", "name"):
            raise ValidationError(f"{key}.{k}", "unknown key; expected one of: metric, name, window")
    name = item["metric"]
    if not isinstance(name, str):
        raise ValidationError(f"{key}.metric", f"must be a metric's name (a string), got {brief(repr(name))}")
    if name not in registry:
        raise ValidationError(key, f"unknown metric {brief(repr(name))}; known: {', '.join(registry)}")
    metric = registry[name]
    if metric.closed_loop_only and not isinstance(base_scenario.activation, ControllerSpec):
        raise ValidationError(key, f"{name} needs a closed-loop base scenario (one with [controller])")
    act = getattr(base_scenario, "activation", None)  # None: an ArmScenario (no such arm metrics)
    if metric.open_loop_only and (
        isinstance(act, ControllerSpec) or not act.is_constant or base_scenario.alpha_star is None
    ):
        raise ValidationError(
            key, f"{name} needs an open-loop base scenario with constant activations and alpha_star (a linearisation)"
        )
    window = _window(item.get("window"), f"{key}.window") or default_window
    if window is not None and act is None:
        raise ValidationError(f"{key}.window" if "window" in item else "sweep.window",
                              "arm metrics take the whole run; leave out the window")  # fmt: skip
    out = _identifier(f"{key}.name", item.get("name", name))
    return MetricSpec(name=out, metric=name, window=None if metric.static else window)
