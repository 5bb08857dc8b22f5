"""``antagonist sweep``: a parameter sweep on local processes or a Dask cluster."""

from __future__ import annotations

import os
import sys

from antagonist.cli.common import integer

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it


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
        "--workers", type=integer(1), default=None, metavar="N", help="local worker processes (default: one per core)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask distributed scheduler at ADDRESS (tcp://host:port)",
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from its checkpoints")
    p.add_argument("--restart", action="store_true", help="discard the checkpoints of an interrupted run, start over")
    p.add_argument("--no-figure", action="store_true", help="do not draw the PNG")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.experiments.sweep import load_sweep, run_sweep
    from antagonist.scenario.bundled import resolve_file

    spec = load_sweep(resolve_file(args.sweep, "sweep"))
    points = len(spec.points())
    print(
        f"sweep '{spec.name}': {points} points in {len(spec.tasks())} tasks"
        + (f" on {args.scheduler}" if args.scheduler else f", {args.workers or os.cpu_count()} worker process(es)"),
        flush=True,
    )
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
        )
    except KeyboardInterrupt:
        print(f"interrupted; finished tasks are kept: continue with --resume (--out {args.out})", file=sys.stderr)
        return EXIT_INTERRUPTED
    if outcome.resumed_tasks:
        print(f"resumed: {outcome.resumed_tasks} task(s) from checkpoints, {outcome.ran_tasks} run now")
    print(f"{points} points in {outcome.wall_time:.1f} s; {outcome.failed_points} failed (see the 'error' variable)")
    print("wrote " + ", ".join(str(p) for p in outcome.files))
    return 0
