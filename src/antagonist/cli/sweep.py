"""``antagonist sweep``: a parameter sweep on local processes or a Dask cluster."""

from __future__ import annotations

import argparse
import math
import os
import sys

from antagonist.cli.common import integer, print_json, say, stdout_to_stderr
from antagonist.errors import ValidationError
from antagonist.outputs import check_folder

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it
#: The failed points listed by --json (all of them are counted, and in the NetCDF file).
MAX_LISTED_FAILURES = 100

# The limits of antagonist.experiments.sweep (spec.MAX_POINTS, executors.MAX_WORKERS and
# MAX_CONNECT_TIMEOUT), spelled out: importing those loads numba, which --help should not
# pay for. test_hardening_sweeps keeps them equal.
MAX_POINTS = 1_000_000
MAX_WORKERS = 256
MAX_CONNECT_TIMEOUT = 600.0


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 1 <= value <= MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"must be an integer in [1, {MAX_WORKERS}], got {text!r}")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value <= MAX_CONNECT_TIMEOUT:
        raise argparse.ArgumentTypeError(f"must be a number of seconds in (0, {MAX_CONNECT_TIMEOUT:g}], got {text!r}")
    return value


def add_parser(subparsers):
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep (local processes or a Dask cluster); NetCDF, CSV and a figure",
        description="Run the sweep in a TOML file (format: docs/sweeps.md) or a shipped one by name "
        "(adaptive-frequency, damping-coactivation, stiffness-range, fig7-grid-10000). Writes DIR/NAME.nc "
        "(an xarray Dataset: axes as coordinates, metrics with units), DIR/NAME.csv and DIR/NAME.png, "
        "checkpointing every finished task in DIR/NAME.checkpoints so that --resume continues an "
        "interrupted run (--restart discards it; the checkpoints are deleted once the outputs are written).",
    )
    p.add_argument("sweep", metavar="SWEEP", help="a sweep TOML file, or the name of a shipped one")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: %(default)s)")
    p.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help=f"local worker processes, 1 to {MAX_WORKERS} (default: one per core, at most one per task)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask distributed scheduler at ADDRESS (tcp://host:port, tls://host:port); "
        "use only a scheduler you trust (docs/sweeps.md)",
    )
    p.add_argument(
        "--connect-timeout",
        type=_seconds,
        default=10.0,
        metavar="SECONDS",
        help="how long to wait for the scheduler to answer (default: %(default)g s)",
    )
    p.add_argument(
        "--max-points",
        type=integer(1),
        default=MAX_POINTS,
        metavar="N",
        help="refuse a sweep of more than N points (default: %(default)d)",
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from its checkpoints")
    p.add_argument("--restart", action="store_true", help="discard the checkpoints of an interrupted run, start over")
    p.add_argument("--no-figure", action="store_true", help="do not draw the PNG")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no log line (both go to stderr)")
    p.add_argument(
        "--json",
        action="store_true",
        help="print the outcome as one JSON object: the files written, the points, tasks and failures "
        f"(the first {MAX_LISTED_FAILURES} failed points with their coordinates and reasons)",
    )
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    if args.resume and args.restart:
        raise ValidationError("--restart", "cannot be combined with --resume")
    check_folder(args.out)  # '' would be the current folder
    from antagonist.experiments.sweep import load_sweep, run_sweep
    from antagonist.experiments.sweep.checkpoints import missing_folders, tidy_interrupted
    from antagonist.experiments.sweep.executors import check_scheduler
    from antagonist.scenario.bundled import resolve_file

    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    spec = load_sweep(resolve_file(args.sweep, "sweep"), max_points=args.max_points)
    workers = min(args.workers or os.cpu_count() or 1, spec.n_tasks)
    header = f"sweep '{spec.name}': {spec.n_points} points in {spec.n_tasks} tasks" + (
        f" on {args.scheduler}" if args.scheduler else f", {workers} worker process(es)"
    )
    created = missing_folders(args.out)
    try:
        with stdout_to_stderr(args.json):
            outcome = run_sweep(
                spec,
                args.out,
                workers=args.workers,
                scheduler=args.scheduler,
                resume=args.resume,
                restart=args.restart,
                progress=not args.quiet,
                figure=not args.no_figure,
                connect_timeout=args.connect_timeout,
                on_start=None if args.quiet else lambda: say(header),  # once nothing more can be refused
            )
    except KeyboardInterrupt:
        if not tidy_interrupted(args.out, spec.name, created):
            print("interrupted; no task had finished, nothing is kept", file=sys.stderr)
            return EXIT_INTERRUPTED
        print(f"interrupted; finished tasks are kept: continue with --resume (--out {args.out})", file=sys.stderr)
        return EXIT_INTERRUPTED
    failed = outcome.failed_points
    if args.json:
        print_json(_outcome_record(spec, outcome, args.out))
        return 0
    if outcome.resumed_tasks:
        print(f"resumed: {outcome.resumed_tasks} task(s) from checkpoints, {outcome.ran_tasks} run now")
    print(f"{spec.n_points} points in {outcome.wall_time:.1f} s; {failed} failed (see the 'error' variable)")
    print("wrote " + ", ".join(str(p) for p in outcome.files))
    return 0


def _outcome_record(spec, outcome, out) -> dict:
    """The ``--json`` document: what was written and what failed, with units."""
    import numpy as np

    ds = outcome.dataset
    errors = ds["error"]
    codes = errors.values.astype(str)
    failures = []
    for index in np.argwhere(codes != "")[:MAX_LISTED_FAILURES]:
        point = errors[tuple(index)]
        failures.append(
            {
                "point": int(np.ravel_multi_index(tuple(index), codes.shape)),
                "at": {name: point.coords[name].item() for name in point.coords},
                "error": str(point.item()),
            }
        )
    units = {name: str(ds[name].attrs.get("units", "")) for name in [*ds.coords, *ds.data_vars] if name != "error"}
    return {
        "sweep": spec.name,
        "out": str(out),
        "files": [str(p) for p in outcome.files],
        "points": spec.n_points,
        "tasks": spec.n_tasks,
        "ran_tasks": outcome.ran_tasks,
        "resumed_tasks": outcome.resumed_tasks,
        "failed_points": outcome.failed_points,
        "failures": failures,
        "failures_listed": len(failures),
        "wall_time": outcome.wall_time,
        "units": {**{k: v for k, v in units.items() if v}, "wall_time": "s"},
    }
