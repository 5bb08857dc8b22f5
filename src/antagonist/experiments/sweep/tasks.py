"""One task of a sweep: a chunk of points simulated, their metrics computed; and the checks
that the tasks of a sweep file can compute anything (its base, its axes, its windows).

A point that fails is recorded with its reason and NaN metrics; the task goes on.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from antagonist.analysis.metrics import METRICS, RunView
from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.scenario.core import scenario_from_dict, with_changes

__all__ = ["base_or_set", "check_axis_paths", "check_windows", "run_task"]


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


def check_axis_paths(i: int, axis, base: dict, changes: dict):
    """A key path that no value can set is a malformed sweep; single bad values are point failures."""
    first_error = None
    for value in axis.values[: min(len(axis.values), 8)]:
        try:
            scenario_from_dict(with_changes(base, {**changes, **dict.fromkeys(axis.paths, value)}))
            return
        except ValidationError as err:
            first_error = first_error or err
    raise ValidationError(f"axes[{i}] ({axis.name})", str(first_error))


def check_windows(metrics, items: list, duration: float, axes):
    """A window must overlap [0, duration] (the longest duration an axis gives): outside it
    no sample falls in the window and the metric would be NaN at every point, silently."""
    longest = duration
    for axis in axes:
        if "duration" in axis.paths:
            longest = max([longest, *(v for v in axis.values if isinstance(v, float) and math.isfinite(v))])
    for i, m in enumerate(metrics):
        if m.window is None or (m.window[0] < longest and m.window[1] > 0.0):
            continue
        own = isinstance(items[i], dict) and "window" in items[i]
        key = f"sweep.metrics[{i}].window ({m.name})" if own else f"sweep.window ({m.name})"
        raise ValidationError(
            key, f"must overlap [0, {longest:g}] s, the run's duration, got [{m.window[0]:g}, {m.window[1]:g}]"
        )


def base_or_set(err: ValidationError, base: dict, changes: dict, base_file) -> ValidationError:
    """``err`` of the base with ``[set]``, blamed on the base file if the base alone fails so."""
    try:
        scenario_from_dict(base)
    except ValidationError as alone:
        if not changes or alone.key == err.key:
            return ValidationError(f"base ({Path(base_file).name}): {err.key}", err.message)
    return ValidationError(f"set: {err.key}", err.message)
