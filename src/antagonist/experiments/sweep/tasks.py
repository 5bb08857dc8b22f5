"""One task of a sweep: a chunk of points simulated, their metrics computed; and the checks
that the tasks of a sweep file can compute anything (its base, its axes, its windows).

A point that fails is recorded with its reason and NaN metrics; the task goes on.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from antagonist.analysis.arm_metrics import ARM_METRICS
from antagonist.analysis.metrics import METRICS, RunView
from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.scenario.arm import arm_scenario_from_dict
from antagonist.scenario.core import scenario_from_dict, with_changes

__all__ = ["base_or_set", "builder", "check_axis_paths", "check_windows", "run_task"]


def builder(kind: str):
    """How a point's TOML data becomes a scenario: the arm's reader or the one joint's."""
    return arm_scenario_from_dict if kind == "arm" else scenario_from_dict


def run_task(spec: SweepSpec, index: int, points: list[dict]) -> dict:
    """Run one task (a chunk of points) and return its metrics and errors (JSON-ready).

    Top-level and picklable: local worker processes and Dask workers call it alike.
    """
    if spec.kind == "arm":
        return _run_arm_task(spec, index, points)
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


def _run_arm_task(spec: SweepSpec, index: int, points: list[dict]) -> dict:
    """:func:`run_task` for an arm base: each point read and run alone (the summary's values, bit for bit)."""
    from antagonist.engine.arm_results import ArmScenarioResult

    values = np.full((len(points), len(spec.metrics)), np.nan)
    errors = [""] * len(points)
    for j, changes in enumerate(points):
        try:
            sc = arm_scenario_from_dict(with_changes(spec.base, {**spec.changes, **changes}))
        except ValidationError as err:
            errors[j] = f"invalid point: {err}"
            continue
        try:
            result = ArmScenarioResult.of(sc)
        except (ValidationError, ArithmeticError, RuntimeError) as err:
            errors[j] = f"the run failed: {err}"
            continue
        if not (np.all(np.isfinite(result.run.q)) and np.all(np.isfinite(result.run.qdot))):
            errors[j] = "the run diverged (non-finite joint state)"
            continue
        values[j] = [ARM_METRICS[m.metric].compute(result) for m in spec.metrics]
    return {"index": index, "values": values.tolist(), "errors": errors}


def check_axis_paths(i: int, axis, base: dict, changes: dict, build=scenario_from_dict):
    """A key path that no value can set is a malformed sweep; single bad values are point failures."""
    first_error = None
    for value in axis.values[: min(len(axis.values), 8)]:
        try:
            build(with_changes(base, {**changes, **dict.fromkeys(axis.paths, value)}))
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


def base_or_set(
    err: ValidationError, base: dict, changes: dict, base_file, build=scenario_from_dict
) -> ValidationError:
    """``err`` of the base with ``[set]``, blamed on the base file if the base alone fails so."""
    try:
        build(base)
    except ValidationError as alone:
        if not changes or alone.key == err.key:
            return ValidationError(f"base ({Path(base_file).name}): {err.key}", err.message)
    return ValidationError(f"set: {err.key}", err.message)
