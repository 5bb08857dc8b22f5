"""Benchmark: the lane kernel against the prange kernel on a 10,000-variant Fig. 7 batch.

Run from the project root::

    python benchmarks/batch_lanes.py                      # this checkout: lanes, prange, the sweep
    python benchmarks/batch_lanes.py --baseline OLD/src   # and an older checkout's src/ side by side
    python benchmarks/batch_lanes.py --n 2000 --no-sweep  # quicker
    python benchmarks/batch_lanes.py --check-simd         # does the stage loop compile to SIMD?

The variants are those of ``benchmarks/run.py``'s fig7-batch: Fig. 7 (6 s, closed loop
at 1 kHz) with the load amplitude drawn from U(1, 3) Nm and the first K*_CNS level from
U(3, 8) Nm/rad (seed 7). Timed: ``simulate_batch(scenarios)`` (preparation, kernels and
the alpha signal; the scenarios are built before), the median of ``--repeats`` runs
after a warm-up run of 64 variants (which compiles or loads the kernels). The prange
kernel (one variant per thread) is what ``simulate_batch`` runs for the variants the
lane kernel does not take; here every variant is sent to it. The accuracy line compares
every variant's alpha from the two kernels. ``antagonist sweep fig7-grid-10000`` is timed
end to end as a process (imports, compiled-code cache, 40 tasks on the local workers,
NetCDF, CSV, figure). Wall and CPU time are printed (CPU: all threads and worker processes);
on a machine shared with other work the CPU times compare more fairly than the wall times.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Runs under any checkout's src/ (the older import paths still exist as aliases).
BATCH = textwrap.dedent("""
    import json, statistics, sys, time
    import numpy as np
    import antagonist as ag
    from antagonist.batch import simulate_batch
    from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes

    n, repeats, mode = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    base = read_scenario_file(ag.bundled_scenario("fig7"))
    rng = np.random.default_rng(7)
    amplitudes, stiffness = rng.uniform(1.0, 3.0, n), rng.uniform(3.0, 8.0, n)
    changes = [{"loads[0].amplitude": float(a), "controller.stiffness.values[0]": float(k)}
               for a, k in zip(amplitudes, stiffness)]
    scenarios = [scenario_from_dict(with_changes(base, c)) for c in changes]

    def timed(run):
        simulate_batch(scenarios[:64])  # compiles or loads the kernels
        walls, cpus, out = [], [], None
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            out = run()
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
        return (statistics.median(walls), statistics.median(cpus)), out

    report = {"n": n, "steps": None}
    (wall, cpu), res = timed(lambda: simulate_batch(scenarios))
    report.update(wall=wall, cpu=cpu, steps=res.info["steps"], threads=res.info["threads"])
    report["failed"] = sum(map(bool, res.errors))
    if mode == "both":
        import antagonist.engine.lane_batch as lane_batch

        lane_batch.MIN_LANE_GROUP = 10**12  # every group to the prange kernel
        (report["prange_wall"], report["prange_cpu"]), ref = timed(lambda: simulate_batch(scenarios))
        diff = np.abs(res.signals["alpha"] - ref.signals["alpha"])
        report["max_diff"] = float(np.nanmax(diff))
        report["bitwise"] = int(np.sum(np.all(res.signals["alpha"] == ref.signals["alpha"], axis=1)))
    print("RESULT " + json.dumps(report))
""")

SIMD = textwrap.dedent("""
    import re
    import numpy as np
    import antagonist as ag
    from antagonist.engine.batch import simulate_batch
    from antagonist.engine import lanes
    from antagonist.scenario.core import read_scenario_file, scenario_from_dict, with_changes

    base = read_scenario_file(ag.bundled_scenario("fig7"))
    simulate_batch([scenario_from_dict(with_changes(base, {"loads[0].amplitude": 1.0 + 0.01 * v})) for v in range(32)])
    for name in ("stage_pass", "end_pass", "events_pass"):
        asm = "".join(getattr(lanes, name).inspect_asm().values())
        counts = {op: len(re.findall(op, asm)) for op in ("ymm", "zmm", "vmulpd", "vaddpd", "vdivpd", "vdivsd")}
        print(f"  {name}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
""")


def run_python(code: str, args: list[str], src: Path, env_extra: dict | None = None) -> str:
    env = {**os.environ, "PYTHONPATH": str(src), **(env_extra or {})}
    done = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        sys.exit(f"benchmark process failed ({src}):\n{done.stderr[-3000:]}")
    return done.stdout


def batch(src: Path, n: int, repeats: int, mode: str) -> dict:
    out = run_python(BATCH, [str(n), str(repeats), mode], src)
    return json.loads(next(line for line in out.splitlines() if line.startswith("RESULT "))[7:])


def sweep(src: Path) -> tuple[float, float]:
    """Wall and CPU time [s] (its worker processes included) of ``antagonist sweep fig7-grid-10000``."""
    code = "import sys; from antagonist.cli import main; sys.exit(main(sys.argv[1:]))"
    with tempfile.TemporaryDirectory() as out:
        t, before = time.perf_counter(), os.times()
        run_python(code, ["sweep", "fig7-grid-10000", "--out", out, "--quiet"], src)
        after = os.times()
        return time.perf_counter() - t, (after.children_user - before.children_user) + (
            after.children_system - before.children_system
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="variants (default 10000)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per kernel (median; default 3)")
    parser.add_argument("--baseline", type=Path, help="the src/ folder of another checkout to time side by side")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep")
    parser.add_argument("--check-simd", action="store_true", help="count SIMD instructions of the vector passes")
    args = parser.parse_args()
    src = ROOT / "src"
    rows = {}
    print(f"fig7 batch, {args.n} variants of 6 s (6000 RK4 steps + 6000 controller samples each)", flush=True)
    here = batch(src, args.n, args.repeats, "both")
    rows["lanes"] = ("this checkout: simulate_batch (lane kernel)", here["wall"], here["cpu"])
    rows["prange"] = ("this checkout: simulate_batch (prange kernel only)", here["prange_wall"], here["prange_cpu"])
    print(f"  {here['threads']} threads; {here['failed']} failed variants", flush=True)
    print(
        f"  accuracy: max |alpha(lanes) - alpha(prange)| = {here['max_diff']:.3g} rad over all variants; "
        f"{here['bitwise']} of {args.n} equal bit for bit",
        flush=True,
    )
    if args.baseline:
        old = batch(args.baseline, args.n, args.repeats, "one")
        rows["baseline"] = ("baseline: simulate_batch", old["wall"], old["cpu"])
    if not args.no_sweep:
        rows["sweep"] = ("this checkout: antagonist sweep fig7-grid-10000", *sweep(src))
        if args.baseline:
            rows["baseline sweep"] = ("baseline: antagonist sweep fig7-grid-10000", *sweep(args.baseline))
    print(f"\n  {'':<56} {'wall':>9} {'CPU':>9}")
    for label, wall, cpu in rows.values():
        print(f"  {label:<56} {wall:8.2f}s {cpu:8.2f}s")
    steps = here["steps"]
    print(f"\n  lane kernel: {here['cpu'] / steps * 1e9:.0f} ns CPU per simulated step and variant")

    def ratio(slow, fast):
        return f"{rows[slow][1] / rows[fast][1]:.2f}x wall, {rows[slow][2] / rows[fast][2]:.2f}x CPU"

    print(f"  lane kernel vs prange kernel: {ratio('prange', 'lanes')}")
    if args.baseline:
        print(f"  lane kernel vs baseline simulate_batch: {ratio('baseline', 'lanes')}")
        if not args.no_sweep:
            print(f"  sweep vs baseline sweep: {ratio('baseline sweep', 'sweep')}")
    if args.check_simd:
        print("\nSIMD instructions in the vector passes (compiled afresh in a temporary cache):")
        with tempfile.TemporaryDirectory() as cache:
            print(run_python(SIMD, [], src, {"NUMBA_CACHE_DIR": cache}), end="")
    print(f"\n(median of {args.repeats} runs after a warm-up; total wall {time.perf_counter() - STARTED:.0f} s)")


STARTED = time.perf_counter()

if __name__ == "__main__":
    main()
