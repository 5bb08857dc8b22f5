"""One task of a sweep: a chunk of points simulated, their metrics computed.

A point that fails is recorded with its reason and NaN metrics; the task goes on.
"""

from __future__ import annotations

import numpy as np

from antagonist.analysis.metrics import METRICS, RunView
from antagonist.control.controller import ControllerSpec
from antagonist.errors import ValidationError
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.scenario.core import scenario_from_dict, with_changes

__all__ = ["run_task"]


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
