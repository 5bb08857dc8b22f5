"""``antagonist sweep``: a parameter sweep on local processes or a Dask cluster."""

from __future__ import annotations

import argparse
import math
import os
import sys

from antagonist.cli.common import integer
from antagonist.errors import ValidationError
from antagonist.outputs import check_folder

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it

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
    p.add_argument("--quiet", action="store_true", help="no progress bar")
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
    print(
        f"sweep '{spec.name}': {spec.n_points} points in {spec.n_tasks} tasks"
        + (f" on {args.scheduler}" if args.scheduler else f", {workers} worker process(es)"),
        flush=True,
    )
    created = missing_folders(args.out)
    try:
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
        )
    except KeyboardInterrupt:
        if not tidy_interrupted(args.out, spec.name, created):
            print("interrupted; no task had finished, nothing is kept", file=sys.stderr)
            return EXIT_INTERRUPTED
        print(f"interrupted; finished tasks are kept: continue with --resume (--out {args.out})", file=sys.stderr)
        return EXIT_INTERRUPTED
    if outcome.resumed_tasks:
        print(f"resumed: {outcome.resumed_tasks} task(s) from checkpoints, {outcome.ran_tasks} run now")
    failed = outcome.failed_points
    print(f"{spec.n_points} points in {outcome.wall_time:.1f} s; {failed} failed (see the 'error' variable)")
    print("wrote " + ", ".join(str(p) for p in outcome.files))
    return 0
