"""Parameter sweeps: a base scenario, axes over key paths, metrics per run; local or Dask.

A sweep file (TOML, ``docs/sweeps.md``) names a base scenario, the axes (lists, ranges or
seeded random samples over any key path of the scenario file: parameters, gains, loads,
references) and the metrics (:mod:`antagonist.analysis.metrics`). :func:`run_sweep` splits the
points into tasks, runs them in local processes (default) or on a Dask cluster, writes
each finished task to a checkpoint file at once, and assembles the results into an
xarray Dataset (axes as coordinates, metrics with units) saved as NetCDF and CSV.

Nothing is lost: an interrupted sweep (Ctrl-C, a killed worker or process) continues with
``resume=True`` and ends with exactly the dataset of an uninterrupted run, because every
point is simulated deterministically and the dataset is assembled from the checkpoints
in point order, whatever order they finished in. A point that fails (it diverged, or its
values are invalid) is recorded with its reason and NaN metrics; the sweep goes on.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import shutil
import time as _time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from antagonist._version import __version__
from antagonist.analysis.metrics import METRICS, RunView
from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.scenario.bundled import resolve_file
from antagonist.scenario.core import flatten_keys, read_scenario_file, scenario_from_dict, with_changes

__all__ = ["Axis", "MetricSpec", "SweepSpec", "assemble", "load_sweep", "run_sweep", "run_task"]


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


# ---------------------------------------------------------------------------------- tasks


def run_task(spec: SweepSpec, index: int, points: list[dict]) -> dict:
    """Run one task (a chunk of points) and return its metrics and errors (JSON-ready).

    Top-level and picklable: local worker processes and Dask workers call it alike.
    """
    n_metrics = len(spec.metrics)
    values = np.full((len(points), n_metrics), np.nan)
    errors = [""] * len(points)
    scenarios, where = [], []
    for j, changes in enumerate(points):
        try:
            scenarios.append(scenario_from_dict(with_changes(spec.base, {**spec.changes, **changes})))
            where.append(j)
        except ValidationError as err:
            errors[j] = f"invalid point: {err}"
    for k, m in enumerate(spec.metrics):
        metric = METRICS[m.metric]
        if metric.static:
            for j, sc in zip(where, scenarios, strict=True):
                values[j, k] = metric.compute(sc)
    if spec.simulated and scenarios:
        from antagonist.engine.batch import run_variants

        names = sorted({s for m in spec.metrics for s in METRICS[m.metric].signals} | {"alpha"})
        closed = isinstance(scenarios[0].activation, ControllerSpec)
        names = [n for n in names if closed or n not in ("error", "k_star", "k_star_s")]
        for (time, signals, error), j, sc in zip(
            run_variants(scenarios, names, threads=1), where, scenarios, strict=True
        ):
            if error:
                errors[j] = error
                continue
            for k, m in enumerate(spec.metrics):
                metric = METRICS[m.metric]
                if metric.static:
                    continue
                view = RunView(sc, time, signals)
                if m.window is not None:
                    keep = (time >= m.window[0]) & (time <= m.window[1])
                    view = RunView(sc, time[keep], {n: s[keep] for n, s in signals.items()})
                values[j, k] = metric.compute(view) if view.time.size else np.nan
    return {"index": index, "values": values.tolist(), "errors": errors}


# ------------------------------------------------------------------------- checkpoints


class _Checkpoints:
    """One JSON file per finished task, written atomically, plus a manifest naming the sweep."""

    def __init__(self, folder: Path, spec: SweepSpec, resume: bool, restart: bool):
        self.folder = folder
        manifest = folder / "manifest.json"
        fingerprint = spec.fingerprint()
        if folder.exists() and restart:
            shutil.rmtree(folder)
        if folder.exists() and not resume:
            finished = len(list(folder.glob("task-*.json")))
            raise ValidationError(
                "--resume",
                f"{folder} holds {finished} finished task(s) of an interrupted run: continue it with "
                "--resume, or discard them with --restart",
            )
        if folder.exists():
            try:
                found = json.loads(manifest.read_text()).get("fingerprint")
            except (OSError, ValueError):
                found = None
            if found != fingerprint:
                raise ValidationError(
                    "--resume",
                    f"the checkpoints in {folder} belong to another sweep (or another "
                    "version); discard them with --restart",
                )
        folder.mkdir(parents=True, exist_ok=True)
        _atomic_write(
            manifest, json.dumps({"sweep": spec.name, "fingerprint": fingerprint, "tasks": len(spec.tasks())})
        )

    def path(self, index: int) -> Path:
        return self.folder / f"task-{index:06d}.json"

    def done(self) -> set[int]:
        out = set()
        for p in self.folder.glob("task-*.json"):
            try:
                json.loads(p.read_text())
                out.add(int(p.stem.split("-")[1]))
            except (OSError, ValueError):
                p.unlink(missing_ok=True)  # a torn write cannot happen (atomic), but be safe
        return out

    def save(self, result: dict):
        _atomic_write(self.path(result["index"]), json.dumps(result))

    def load(self, index: int) -> dict:
        return json.loads(self.path(index).read_text())


def _atomic_write(path: Path, text: str):
    tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


# ---------------------------------------------------------------------------- running


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` produced."""

    dataset: Any
    files: list[Path]
    wall_time: float
    ran_tasks: int
    resumed_tasks: int
    failed_points: int


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    restart: bool = False,
    progress: bool = True,
    figure: bool = True,
    on_task: Callable[[int], None] | None = None,
) -> SweepOutcome:
    """Run a sweep and write ``out/NAME.nc``, ``out/NAME.csv`` and (if it has one) ``out/NAME.png``.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory; checkpoints go to ``out/NAME.checkpoints``.
    workers : int, optional
        Local worker processes (default: one per core). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``) to run the tasks on.
    resume : bool
        Keep the checkpoints of an interrupted run of the same sweep and run only the rest.
    restart : bool
        Discard the checkpoints of an interrupted run and start over. Without ``resume`` or
        ``restart``, finding checkpoints is an error (nothing finished is thrown away silently).
        The checkpoints are deleted once the outputs are written.
    progress : bool
        Show a progress bar (points, rate, ETA) on stderr.
    """
    started = _time.perf_counter()
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValidationError("--out", f"cannot create the output directory ({err})") from None
    if resume and restart:
        raise ValidationError("--restart", "cannot be combined with --resume")
    checkpoints = _Checkpoints(out / f"{spec.name}.checkpoints", spec, resume, restart)
    tasks = spec.tasks()
    done = checkpoints.done()
    todo = [k for k in range(len(tasks)) if k not in done]
    bar = _progress_bar(len(spec.points()), sum(len(tasks[k]) for k in done), progress)
    try:
        if todo:
            _warm_up(spec)
            runner = _run_on_dask if scheduler else _run_locally
            for result in runner(spec, tasks, todo, workers, scheduler):
                checkpoints.save(result)
                bar.update(len(result["errors"]))
                if on_task is not None:
                    on_task(result["index"])
    finally:
        bar.close()
    dataset = assemble(spec, [checkpoints.load(k) for k in range(len(tasks))])
    files = write_outputs(spec, dataset, out, figure=figure)
    shutil.rmtree(checkpoints.folder, ignore_errors=True)  # the dataset now holds every point
    failed = int(np.count_nonzero(dataset["error"].values.astype(str) != ""))
    return SweepOutcome(dataset, files, _time.perf_counter() - started, len(todo), len(done), failed)


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", disable=not enabled, smoothing=0.1, dynamic_ncols=True)


def _warm_up(spec: SweepSpec):
    """Compile (or load from the cache) the kernels once here, before workers start."""
    if spec.simulated:
        run_task(spec, -1, spec.points()[:1])


def _run_locally(spec, tasks, todo, workers, _scheduler):
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    workers = max(1, int(workers or os.cpu_count() or 1))
    if workers == 1:
        for k in todo:
            yield run_task(spec, k, tasks[k])
        return
    # 'spawn': the parent has started numba's threads; forking after that is unsafe.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        pending = {pool.submit(run_task, spec, k, tasks[k]) for k in todo}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _run_on_dask(spec, tasks, todo, _workers, scheduler):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ValidationError("--scheduler", "needs dask.distributed: pip install 'antagonist[cluster]'") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as err:
        raise ValidationError("--scheduler", f"cannot reach the Dask scheduler at {scheduler!r} ({err})") from None
    try:
        futures = [client.submit(run_task, spec, k, tasks[k], pure=False) for k in todo]
        for future in as_completed(futures):
            yield future.result()
    finally:
        with contextlib.suppress(Exception):
            client.close()


# ----------------------------------------------------------------------------- results


def assemble(spec: SweepSpec, results: list[dict]):
    """The xarray Dataset of a sweep from its task results (in task order)."""
    import xarray as xr

    values = np.concatenate([np.asarray(r["values"], dtype=float).reshape(-1, len(spec.metrics)) for r in results])
    errors = np.array([e for r in results for e in r["errors"]], dtype=object)
    shape, dims = spec.shape, spec.dims
    data = {}
    for k, m in enumerate(spec.metrics):
        metric = METRICS[m.metric]
        attrs = {"units": metric.unit, "description": metric.description, "metric": m.metric}
        if m.window is not None:
            attrs["window"] = f"[{m.window[0]:g}, {m.window[1]:g}] s"
        data[m.name] = (dims, values[:, k].reshape(shape), attrs)
    data["error"] = (dims, errors.reshape(shape).astype(str), {"description": "why a point failed ('' if it ran)"})
    coords = {}
    for i, axis in enumerate(spec.axes):
        vals = np.array(axis.values, dtype=float if not isinstance(axis.values[0], str) else str)
        attrs = {"units": axis.unit, "key_paths": ", ".join(axis.paths)}
        coords[axis.name] = (("point",) if spec.mode == "zip" else (dims[i],), vals, attrs)
    attrs = {
        "sweep": spec.name,
        "description": spec.description,
        "base": spec.base_source,
        "mode": spec.mode,
        "seed": spec.seed,
        "fingerprint": spec.fingerprint(),
        "antagonist_version": __version__,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_outputs(spec: SweepSpec, ds, out: Path, *, figure: bool = True) -> list[Path]:
    """NetCDF, CSV and the figure of a sweep's dataset, each written atomically."""
    nc = out / f"{spec.name}.nc"
    tmp = nc.with_name(nc.name + ".part")
    ds.to_netcdf(tmp, engine="h5netcdf")
    tmp.replace(nc)
    csv = out / f"{spec.name}.csv"
    frame = ds.to_dataframe().reset_index()
    order = [a.name for a in spec.axes] + [m.name for m in spec.metrics] + ["error"]
    text = frame[order].to_csv(index=False, float_format="%.12g", lineterminator="\n")
    _atomic_write(csv, text)
    files = [nc, csv]
    if figure:
        from antagonist.viz.plotting import save_figure

        draw = SWEEP_FIGURES[spec.figure].draw if spec.figure else plot_sweep
        fig = draw(ds, spec)
        files += save_figure(fig, out / spec.name, formats=("png",))
    return files


def plot_sweep(ds, spec: SweepSpec):
    """The generic figure: each metric against the first axis, one line per value of the second;
    a colour map over the first two axes when the second has more than 8 values."""
    from antagonist.viz.plotting import add_caption, pyplot

    plt = pyplot()
    metrics = [m.name for m in spec.metrics]
    x_axis = spec.axes[0]
    heat = spec.mode == "grid" and len(spec.axes) == 2 and len(spec.axes[1].values) > 8
    fig, axes = plt.subplots(
        len(metrics), 1, figsize=(7, (3.2 if heat else 2.6) * len(metrics)), squeeze=False, constrained_layout=True
    )
    for ax, name in zip(axes[:, 0], metrics, strict=True):
        da = ds[name]
        unit = da.attrs.get("units", "")
        label = f"{name}" + (f" [{unit}]" if unit else " [-]")
        if heat:
            y_axis = spec.axes[1]
            mesh = ax.pcolormesh(
                ds[x_axis.name].values,
                ds[y_axis.name].values,
                da.transpose(y_axis.name, x_axis.name).values,
                shading="nearest",
                cmap="viridis",
            )
            fig.colorbar(mesh, ax=ax, label=label)
            ax.set_ylabel(f"{y_axis.name}" + (f" [{y_axis.unit}]" if y_axis.unit else ""))
        elif spec.mode == "zip" or len(spec.axes) == 1:
            xs = ds[x_axis.name].values
            order = np.argsort(xs) if not isinstance(xs[0], str) else np.arange(xs.size)
            ax.plot(xs[order], da.values.reshape(-1)[order], "o-", ms=3)
            ax.set_ylabel(label)
        else:
            other = [d for d in da.dims if d != x_axis.name]
            flat = da.transpose(x_axis.name, *other).values.reshape(len(x_axis.values), -1)
            combos = list(itertools.product(*(ds[d].values for d in other)))
            for j in range(flat.shape[1]):
                ax.plot(
                    ds[x_axis.name].values,
                    flat[:, j],
                    "o-",
                    ms=3,
                    label=", ".join(f"{d} = {v}" for d, v in zip(other, combos[j], strict=True)),
                )
            if flat.shape[1] <= 8:
                ax.legend(fontsize=7)
            ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(f"{x_axis.name}" + (f" [{x_axis.unit}]" if x_axis.unit else ""))
    axes[0, 0].set_title(spec.description or spec.name, fontsize=9)
    add_caption(
        fig,
        f"Sweep '{spec.name}' on the base scenario '{spec.base_source}' (antagonist {__version__}); "
        "NaN (blank) where a point failed: see the dataset's 'error' variable.",
    )
    return fig


from antagonist.viz.sweep_figures import SWEEP_FIGURES  # noqa: E402  (the figures import plot_sweep's helpers)
