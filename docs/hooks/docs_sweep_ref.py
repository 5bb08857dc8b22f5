"""The sweep file reference: its keys (checked against the reader), the metrics and the figures."""

from __future__ import annotations

from collections.abc import Callable

from docs_scenario_ref import shipped
from docs_tables import GENERATED_NOTE, UNKNOWN, accepted_keys, check_documented, code, hand_row, md, names, table

__all__ = ["sweep_reference"]


def _sweep_probe(data: dict) -> Callable[[], object]:
    from antagonist.experiments.sweep import sweep_from_dict

    return lambda: sweep_from_dict(data)


_SWEEP_TOP = [
    hand_row("sweep", "table", "the base scenario, the metrics and the options ([sweep](#sweep))", default="required"),
    hand_row("set", "table", "key paths changed for every point ([set](#set))", default="none"),
    hand_row("axes", "array of tables", "the axes, `[[axes]]` ([axes](#axes)), at least one", default="required"),
]

_SWEEP_HEAD = [
    hand_row("sweep.name", "string", "output file names", default="the file's name", allowed_="no `/` or `\\`"),
    hand_row("sweep.description", "string", "one line for captions", default='`""`', allowed_="any string"),
    hand_row(
        "sweep.base",
        "string",
        "the base scenario: a shipped scenario's name, or a scenario file relative to the sweep file",
        default="required",
    ),
    hand_row(
        "sweep.mode",
        "string",
        "`grid`: every combination of the axes; `zip`: the axes side by side (all of one length)",
        default='`"grid"`',
        allowed_="one of the choices",
        choices=('"grid"', '"zip"'),
    ),
    hand_row(
        "sweep.chunk_size", "integer", "points per task (and per checkpoint file)", default="`100`", allowed_=">= 1"
    ),
    hand_row("sweep.seed", "integer", "seed of the `random` axes", default="`0`", allowed_="any integer"),
    hand_row(
        "sweep.figure",
        "string",
        "a built-in figure ([figures](#built-in-figures)); omitted: each metric against the first axis",
        default="omitted",
        allowed_="one of the choices",
    ),
    hand_row(
        "sweep.metrics",
        "list",
        "the metrics: names ([metrics](#metrics)) or tables `{ metric, window, name }` ([entries](#metric-entries))",
        default="required",
        allowed_="at least one; names must differ",
    ),
    hand_row(
        "sweep.window",
        "list of 2 numbers",
        "default time window `[start, stop]` of every metric",
        unit="s",
        default="omitted (the whole run)",
        allowed_="start < stop",
    ),
]

_AXIS = [
    hand_row(
        "axes[i].name",
        "string",
        "the coordinate's name in the dataset",
        default="the path's last part",
        allowed_="an identifier; names must differ",
    ),
    hand_row("axes[i].path", "string", "the key path the axis sets (or `paths`)", default="exactly one of path, paths"),
    hand_row(
        "axes[i].paths",
        "list of strings",
        "several key paths set to the same value (or `path`)",
        default="exactly one of path, paths",
    ),
    hand_row("axes[i].unit", "string", "the coordinate's unit", default='`""`', allowed_="any string"),
    hand_row(
        "axes[i].values",
        "list",
        "the values (or `range`, or `random`)",
        default="exactly one of values, range, random",
        allowed_="at least one; all numbers or all strings",
    ),
    hand_row(
        "axes[i].range",
        "table",
        "evenly spaced values ([range](#axesirange))",
        default="exactly one of values, range, random",
    ),
    hand_row(
        "axes[i].random",
        "table",
        "uniform random samples, seeded by `sweep.seed` ([random](#axesirandom))",
        default="exactly one of values, range, random",
    ),
]

_RANGE = [
    hand_row("axes[i].range.start", "number", "first value", default="required", allowed_="finite"),
    hand_row("axes[i].range.stop", "number", "last value (included)", default="required", allowed_="finite"),
    hand_row("axes[i].range.num", "integer", "number of values", default="required", allowed_=">= 1"),
    hand_row(
        "axes[i].range.scale",
        "string",
        "`linear` (numpy `linspace`) or `log` (`geomspace`, positive bounds)",
        default='`"linear"`',
        allowed_="one of the choices",
        choices=('"linear"', '"log"'),
    ),
]

_RANDOM = [
    hand_row("axes[i].random.low", "number", "lower bound", default="required", allowed_="finite"),
    hand_row("axes[i].random.high", "number", "upper bound", default="required", allowed_="finite"),
    hand_row("axes[i].random.n", "integer", "number of samples", default="required", allowed_=">= 1"),
    hand_row(
        "axes[i].random.scale",
        "string",
        "`linear`: uniform; `log`: log-uniform (positive bounds)",
        default='`"linear"`',
        allowed_="one of the choices",
        choices=('"linear"', '"log"'),
    ),
]

_METRIC_ENTRY = [
    hand_row("metric", "string", "a metric's name ([metrics](#metrics))", default="required"),
    hand_row("window", "list of 2 numbers", "time window `[start, stop]`", unit="s", default="`sweep.window`"),
    hand_row(
        "name", "string", "the variable's name in the dataset", default="the metric's name", allowed_="an identifier"
    ),
]


def sweep_reference() -> str:
    """The sweep file reference: its keys (checked against the reader), the metrics and figures."""
    from antagonist.analysis.metrics import METRICS
    from antagonist.viz.sweep_figures import SWEEP_FIGURES

    base = {"base": "fig7", "metrics": ["alpha_ptp"]}
    axis = {"path": "loads[0].amplitude", "values": [1.0]}
    checks = [
        ("the top level", _SWEEP_TOP, {UNKNOWN: 1}, UNKNOWN),
        ("[sweep]", _SWEEP_HEAD, {"sweep": {**base, UNKNOWN: 1}}, f"sweep.{UNKNOWN}"),
        ("[[axes]]", _AXIS, {"sweep": base, "axes": [{**axis, UNKNOWN: 1}]}, f"axes[0].{UNKNOWN}"),
        (
            "axes[i].range",
            _RANGE,
            {"sweep": base, "axes": [{"path": "duration", "range": {UNKNOWN: 1}}]},
            f"axes[0].range.{UNKNOWN}",
        ),
        (
            "axes[i].random",
            _RANDOM,
            {"sweep": base, "axes": [{"path": "duration", "random": {UNKNOWN: 1}}]},
            f"axes[0].random.{UNKNOWN}",
        ),
        (
            "a metric entry",
            _METRIC_ENTRY,
            {"sweep": {**base, "metrics": [{"metric": "alpha_ptp", UNKNOWN: 1}]}, "axes": [axis]},
            f"sweep.metrics[0].{UNKNOWN}",
        ),
    ]
    for place, rows, data, key in checks:
        check_documented(place, names(rows), accepted_keys(_sweep_probe(data), key))
    for row in _SWEEP_HEAD:
        if row["key"] == "`sweep.figure`":
            row["choices"] = ", ".join(code(f'"{f}"') for f in SWEEP_FIGURES)

    columns = ("key", "type", "unit", "default", "allowed", "choices", "description")

    def kind(m) -> str:
        if m.static:
            return "no simulation" + ("; open loop, constant activations and `alpha_star`" if m.open_loop_only else "")
        if m.closed_loop_only:
            return "closed loop only"
        if m.open_loop_only:
            return "open loop only"
        return ""

    metrics = "| metric | unit | description | reads | needs |\n|---|---|---|---|---|\n" + "".join(
        f"| `{m.name}` | {md(m.unit or '-')} | {md(m.description)} | {', '.join(code(s) for s in m.signals)} "
        f"| {kind(m)} |\n"
        for m in METRICS.values()
    )
    from antagonist.analysis.arm_metrics import ARM_METRICS

    arm_metrics = "| metric | unit | description |\n|---|---|---|\n" + "".join(
        f"| `{m.name}` | {md(m.unit or '-')} | {md(m.description)} |\n" for m in ARM_METRICS.values()
    )
    figures = "| figure | a grid over exactly | needs the metrics |\n|---|---|---|\n" + "".join(
        f"| `{name}` | {', '.join(code(a) for a in f.axes)} | {', '.join(code(m) for m in f.metrics)} |\n"
        for name, f in SWEEP_FIGURES.items()
    )
    out = [
        "# Sweep file reference\n",
        GENERATED_NOTE.format(what="the sweep reader's keys, the metric registry and the figure registry") + "\n",
        "Every key a sweep file accepts. The guide, with checkpoints, resuming and clusters, is "
        "[Sweeps](../sweeps.md); the keys an axis or `[set]` can change are the key paths of the "
        "[scenario file reference](scenario-file.md).\n",
        "## Top level\n",
        table(_SWEEP_TOP, columns),
        "## [sweep]\n",
        table(_SWEEP_HEAD, columns),
        "### Metric entries\n",
        "An entry of `sweep.metrics` is a metric's name, or a table:\n",
        table(_METRIC_ENTRY, columns),
        "## [set]\n",
        "A table of key paths and values applied to the base scenario for every point, e.g. "
        '`"controller.gains.c_s" = 100.0`; nested tables are flattened to key paths. A gain '
        "preset name or a constant reference is turned into its table form when a path goes "
        "into it.\n",
        "## [[axes]]\n",
        table(_AXIS, columns),
        "### axes[i].range\n",
        table(_RANGE, columns),
        "### axes[i].random\n",
        table(_RANDOM, columns),
        "## Metrics\n",
        "Every run of a sweep is reduced to these numbers (`antagonist.analysis.metrics.METRICS`). "
        "Deviation means the controller's error e in closed loop, α − α\\* in open loop.\n",
        metrics,
        "### Arm metrics\n",
        "A sweep whose base is an arm scenario (one with `[arm]`) computes these instead, from the "
        "whole run (`antagonist.analysis.arm_metrics.ARM_METRICS`; no windows).\n",
        arm_metrics,
        "## Built-in figures\n",
        "A sweep naming a `figure` must meet its needs, or it is refused when it is read.\n",
        figures,
        "## Shipped sweeps\n",
        "The files in `sweeps/`, each runnable by name (`antagonist sweep adaptive-frequency`).\n",
        shipped("sweep"),
    ]
    return "\n".join(out)
