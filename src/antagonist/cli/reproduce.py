"""``antagonist reproduce``: regenerate every figure and table of the paper, with a report."""

from __future__ import annotations

import argparse
import os

from antagonist.cli.common import print_json, say, stdout_to_stderr

# antagonist.experiments.step_pool.MAX_JOBS, spelled out: the parser imports no more than it
# needs. test_reproduce_parallel keeps them equal.
MAX_JOBS = 64


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return os.cpu_count() or 1


def _jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 1 <= value <= MAX_JOBS:
        raise argparse.ArgumentTypeError(f"must be an integer in [1, {MAX_JOBS}], got {text!r}")
    return value


def add_parser(subparsers):
    p = subparsers.add_parser(
        "reproduce",
        help="regenerate every figure and table of the paper, with a report",
        description="Regenerate Figs. 2a, 2b, 3a-c, 7a, 7b and 8 (PNG, SVG and the numbers as CSV) and Tables 1 "
        "and 3, set every number and claim of the paper beside ours in REPORT.md and a self-contained "
        "report.html, show the effect of each of the paper's ambiguities in a figure, and (unless --paper-only) "
        "run the experiments beyond the paper into a section of their own. DIR is checked "
        "before the first step. Every file is written atomically (to a temporary name, then renamed): a run "
        "that fails or is interrupted leaves DIR with complete files only (this run's so far beside older "
        "ones) and no temporary file, and removes DIR again if it made DIR and wrote nothing; REPORT.md and "
        "report.html are written last, so they always belong to a run that finished.",
    )
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: %(default)s)")
    p.add_argument(
        "--params",
        default="both",
        choices=["both", "paper", "calibrated"],
        help="parameter sets (default: %(default)s)",
    )
    p.add_argument(
        "--no-reference-check", action="store_true", help="skip running the reference engine beside the fixed-step one"
    )
    p.add_argument(
        "--jobs",
        type=_jobs,
        default=None,
        metavar="N",
        help=f"processes running the steps at once, 1 to {MAX_JOBS}: this one and N - 1 workers, the workers taking "
        "the longest steps first (default: one per core this process may use); 1 runs every step in this process. "
        "The files and the report are the same whatever N",
    )
    p.add_argument(
        "--paper-only",
        action="store_true",
        help="only the paper's experiments: skip the section beyond the paper (curve families, activation dynamics "
        "and tendons in Fig. 3c, reflex delays and their stability map)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines (they go to stderr)")
    p.add_argument("--json", action="store_true", help="print the files and verdicts as JSON")
    p.set_defaults(run=command)
    return p


#: Most workers started before the experiments are imported (the reproduction has 21 or more steps).
EARLY_WORKERS = 15


def command(args) -> int:
    from antagonist.experiments import step_pool
    from antagonist.outputs import check_folder

    check_folder(args.out)  # before importing the experiments (numba, matplotlib)
    jobs = args.jobs or available_cores()
    step_pool.start_workers(min(jobs - 1, EARLY_WORKERS))  # they import while this process does
    try:
        from antagonist.experiments.reproduction import reproduce

        with stdout_to_stderr(args.json):
            result = reproduce(
                args.out,
                args.params,
                progress=None if args.quiet else say,
                check_reference=not args.no_reference_check,
                jobs=jobs,
                beyond=not args.paper_only,
            )
    finally:
        step_pool.discard_workers()
    if args.json:
        print_json(
            {
                "out": str(result.out),
                "files": [str(p) for p in result.files],
                "wall_time": result.wall_time,
                "claims": result.claims,
            }
        )
    else:
        agree = sum(v == "agrees" for c in result.claims for v in c["verdict"].values())
        total = sum(len(c["verdict"]) for c in result.claims)
        print(f"{agree} of {total} verdicts agree with the paper; report: {result.out / 'REPORT.md'}")
        print(f"total time {result.wall_time:.1f} s")
    return 0
