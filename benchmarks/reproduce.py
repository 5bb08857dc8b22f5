"""Benchmark: the wall time of ``antagonist reproduce``, warm, with each number of jobs.

Run from the project root::

    python benchmarks/reproduce.py                        # --jobs 1 and the default, 3 runs each
    python benchmarks/reproduce.py --jobs 1 2 --runs 5
    python benchmarks/reproduce.py --baseline-src OTHER/src   # beside another checkout of the package
    python benchmarks/reproduce.py --baseline-src OTHER/src --paper-only   # the paper's steps only

Each configuration is run once to warm up (the compiled kernels are cached after it),
then ``--runs`` times, the configurations interleaved so that a change in the machine's
load falls on all of them alike. Every run is a fresh process (``python -c`` calling the
command line's ``main``, so that older versions without ``python -m antagonist`` run the
same way), timed from outside: interpreter start, imports and all. Python's bytecode is
cached as by default (``PYTHONDONTWRITEBYTECODE`` is dropped from the runs' environment:
with it, every process compiled the package's modules anew, about 0.1 s each). It prints a markdown
table of the median, the fastest and the slowest wall time, and the speed-up of each
(the first configuration's median over its median), and the median CPU time (user and
system, the workers' included), which the load changes less. The load average is printed
with each run. On a machine shared with other work, the medians are
the numbers to compare, and they say little about an idle machine.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
MAIN = "import sys; from antagonist.cli import main; sys.exit(main(sys.argv[1:]))"


def run_once(src: Path, jobs: int | None, out: Path, extra: tuple[str, ...] = ()) -> tuple[float, float]:
    """One ``reproduce`` into ``out`` with the package in ``src`` (``extra``: more arguments); its wall
    time and its CPU time (user and system, its workers' included) [s]."""
    args = [sys.executable, "-c", MAIN, "reproduce", "--quiet", "--out", str(out), *extra]
    if jobs is not None:
        args += ["--jobs", str(jobs)]
    env = dict(os.environ, PYTHONPATH=str(src))
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # warm: the bytecode cached too, as Python does by default
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(args, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="timed runs of each configuration (default: 3)")
    parser.add_argument(
        "--jobs", type=int, nargs="+", default=[1, 0], help="the --jobs values to time; 0 is the default (all cores)"
    )
    parser.add_argument(
        "--baseline-src", type=Path, default=None, help="also time the package in this src folder, first, as it runs"
    )
    parser.add_argument(
        "--paper-only", action="store_true", help="run this tree with --paper-only (the baseline as it is)"
    )
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    ours = ("--paper-only",) if args.paper_only else ()
    configs = (
        [(f"baseline ({args.baseline_src.name})", args.baseline_src.resolve(), None, ())] if args.baseline_src else []
    )
    for jobs in args.jobs:
        label = ("--jobs default" if jobs == 0 else f"--jobs {jobs}") + (" --paper-only" if ours else "")
        configs.append((label, SRC, jobs or None, ours))
    times: dict[str, list[float]] = {label: [] for label, *_ in configs}
    cpu: dict[str, list[float]] = {label: [] for label, *_ in configs}
    with tempfile.TemporaryDirectory() as tmp:
        for label, src, jobs, extra in configs:
            wall, _ = run_once(src, jobs, Path(tmp) / "warm-up", extra)
            print(f"warm-up {label}: {wall:.1f} s", file=sys.stderr)
        for k in range(args.runs):
            for i, (label, src, jobs, extra) in enumerate(configs):
                wall, used = run_once(src, jobs, Path(tmp) / f"run-{k}-{i}", extra)
                times[label].append(wall)
                cpu[label].append(used)
                load = os.getloadavg()[0]
                print(f"run {k + 1} {label}: {wall:.1f} s wall, {used:.1f} s CPU, load {load:.1f}", file=sys.stderr)
    first = statistics.median(times[configs[0][0]])
    print(f"`antagonist reproduce`, warm, {args.runs} runs each, {os.cpu_count()} cores\n")
    print("| configuration | median wall [s] | fastest [s] | slowest [s] | speed-up over the first | median CPU [s] |")
    print("|---|---|---|---|---|---|")
    for label, *_ in configs:
        t, median = times[label], statistics.median(times[label])
        print(
            f"| {label} | {median:.1f} | {min(t):.1f} | {max(t):.1f} | {first / median:.2f} "
            f"| {statistics.median(cpu[label]):.1f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
