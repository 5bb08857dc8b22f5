"""Benchmark: antagonist's engines beside the tools a user would pick instead.

Run from the project root (after ``pip install -e ".[bench]"``)::

    python benchmarks/run.py            # the full benchmark (about 10 minutes on 2 cores)
    python benchmarks/run.py --quick    # fewer repetitions and a smaller batch (about 2 minutes)
    python benchmarks/versus.py OLD NEW  # two source trees timed against each other (versus.py)

It prints a markdown table (and writes it with ``--markdown FILE``). Every figure is the
median wall time of at least 5 runs after a warm-up (the full run; ``--quick`` uses 3),
measured in this one process on this machine. Accuracy is max |α − α_ref| over the
run's samples, where α_ref is antagonist's reference engine (scipy solve_ivp, DOP853)
at rtol = atol = 1e-12 on the same model (for the closed loop: the same sampled-data
system). Peers that are not installed are reported as such and skipped.

Besides the median wall time each row gives µs per step, steps per second per core (steps
/ wall / the cores the row used: 1, or the batch's threads), the real-time factor
(simulated time / wall) and two ratios: per simulated ms against ours (the row of the
workload marked "ours") and, for Fig. 3c, per step against the floor (``floor.py``: a
bare kernel of the same model with its constants baked in and no events; it agrees with
ours to 1e-15 rad once it locates the reversals of ω as ours does).

Workloads
---------
fig3-high    Fig. 3c, constant activations, 5 s (calibrated parameters); peers: scipy,
             python-control, MuJoCo, OpenSim 4.6 (``peer_opensim.py``), the floor kernel.
fig8         Fig. 8, closed loop, 20 s, controller at 1 kHz (the library default) and at
             the shipped scenario's 2 kHz.
fig7-batch   N variants of Fig. 7 (6 s each; load amplitude and K*_CNS varied), as one batch.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import floor
import peer_opensim
import peers

import antagonist as ag
from antagonist.engine.batch import simulate_batch
from antagonist.engine.prepare import prepare
from antagonist.engine.simulate import run_fixed
from antagonist.scenario.core import read_scenario_file, scenario_from_dict, with_changes

TIGHT = ag.SolverOptions(engine="reference", rtol=1e-12, atol=1e-12)
ROWS: list[dict] = []


def median_time(fn, repeats: int, warmup: int = 1) -> tuple[float, object]:
    """Median wall time [s] of ``repeats`` calls after ``warmup`` calls, and the last result."""
    out = None
    for _ in range(warmup):
        out = fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def row(workload, tool, wall, steps, sim_time, error, note="", ours=None, cores=1):
    ROWS.append(
        {
            "workload": workload,
            "tool": tool,
            "wall": wall,
            "steps": steps,
            "sim_time": sim_time,
            "error": error,
            "note": note,
            "ours": ours,
            "cores": cores,
        }
    )
    print(
        f"  {tool:<46} {wall * 1e3:10.2f} ms  err {error if error is not None else float('nan'):.1e}  {note}",
        flush=True,
    )


def kernel_runner(scenario):
    """A callable running only the fixed-step kernel for ``scenario`` (inputs prepared once)."""
    plan = prepare(scenario)
    states, excitations, control, _, _ = run_fixed(plan)

    def go():
        run_fixed(plan, states, excitations, control)
        return states[:, 0].copy()

    return go, int(plan.run.substeps.sum())


def with_rate(scenario, rate):
    """The scenario with its controller (and its recording) at ``rate`` [Hz]."""
    spec = scenario.activation
    spec = dataclasses.replace(spec, options=dataclasses.replace(spec.options, sample_rate=rate))
    return scenario.replace(activation=spec, output=dataclasses.replace(scenario.output, sample_rate=rate))


def bench_fig3(repeats):
    print("fig3-high (5 s, constant activations)", flush=True)
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    ref = ag.simulate(sc.replace(solver=TIGHT)).alpha
    go, steps = kernel_runner(sc)
    wall, alpha = median_time(go, repeats * 20)
    row("fig3-high", "antagonist fixed-step kernel (RK4, 1 ms)", wall, steps, 5.0, np.abs(alpha - ref).max(), ours=True)
    ours = wall
    bench_floor(ref, alpha, repeats)
    wall, res = median_time(lambda: ag.simulate(sc), repeats * 5)
    row("fig3-high", "antagonist simulate() (kernel + all signals)", wall, steps, 5.0, np.abs(res.alpha - ref).max())
    wall, res = median_time(lambda: ag.simulate(sc.replace(solver=ag.SolverOptions(engine="reference"))), repeats)
    row(
        "fig3-high",
        "antagonist reference (solve_ivp DOP853, 1e-10)",
        wall,
        res.info["nfev"],
        5.0,
        np.abs(res.alpha - ref).max(),
        "steps = RHS evaluations",
    )
    for label, fn in (
        ("naive solve_ivp RK45, rtol 1e-3 atol 1e-6", lambda: peers.naive_solve_ivp(1e-3, 1e-6)),
        ("naive solve_ivp RK45, 1e-8", lambda: peers.naive_solve_ivp(1e-8, 1e-8)),
        ("naive solve_ivp DOP853, 1e-10", lambda: peers.naive_solve_ivp(1e-10, 1e-10, "DOP853")),
        (
            "python-control input_output_response RK45, 1e-8",
            lambda: peers.python_control(1e-8, 1e-8, "RK45", pulse_input="exact"),
        ),
        (
            "python-control input_output_response DOP853, 1e-10",
            lambda: peers.python_control(1e-10, 1e-10, "DOP853", pulse_input="exact"),
        ),
        ("MuJoCo mj_step RK4, 1 ms (its own muscle model)", lambda: peers.mujoco_lever(1e-3, "RK4")),
        ("MuJoCo mj_step Euler, 1 ms (its own muscle model)", lambda: peers.mujoco_lever(1e-3, "Euler")),
    ):
        try:
            wall, res = median_time(fn, repeats)
        except ImportError as err:
            print(f"  {label}: skipped ({err})", flush=True)
            ROWS.append({"workload": "fig3-high", "tool": label, "skipped": str(err)})
            continue
        note = "steps = RHS evaluations" if "solve_ivp" in label or "control" in label else "steps = mj_step calls"
        if "MuJoCo" in label:
            note += "; error includes the different muscle model"
        row("fig3-high", label, wall, res["steps"], 5.0, np.abs(res["alpha"] - ref).max(), note, ours=ours)
    bench_opensim(ref, repeats, ours)
    for integrator in ("RK4", "Euler"):
        try:
            us = peers.mujoco_step_cost(1e-3, integrator, n=50_000, repeats=max(5, repeats))
        except ImportError:
            continue
        ROWS.append(
            {
                "workload": "fig3-high",
                "tool": f"MuJoCo bare mj_step {integrator} (no Python per step)",
                "wall": us * 1e-6 * 5000,
                "steps": 5000,
                "sim_time": 5.0,
                "error": None,
                "note": "mj_step(m, d) in a loop of 50,000, per step x 5000",
                "ours": ours,
                "cores": 1,
            }
        )
        print(f"  MuJoCo bare mj_step {integrator}: {us:.3f} us/step", flush=True)


def bench_floor(ref, ours_alpha, repeats):
    """The floor kernels (floor.py) beside ours: same model, constants baked in, no engine."""
    out = np.empty(floor.N_STEPS + 1)
    for label, kernel, what in (
        ("floor kernel: RK4 1 ms, constants baked in, no events", floor.floor_kernel, "no_events"),
        ("floor kernel + reversals of omega located as ours", floor.floor_kernel_reversals, "reversals"),
    ):
        wall = floor.floor_step_cost(kernel, repeats=repeats * 40)
        kernel(out)
        agree = np.abs(out - ours_alpha).max()
        row(
            "fig3-high",
            label,
            wall,
            floor.N_STEPS,
            5.0,
            np.abs(out - ref).max(),
            f"floor; its alpha within {agree:.1e} rad of our kernel's",
            ours=None,
        )
        ROWS[-1]["floor"] = what


def bench_opensim(ref, repeats, ours):
    """OpenSim 4.6's Manager on the exported lever (peer_opensim.py)."""
    fixed = "OpenSim 4.6 Manager RK-Merson, fixed 1 ms (its own muscle model)"
    try:
        lever = peer_opensim.OpenSimLever()
    except ImportError as err:
        print(f"  {fixed}: skipped ({err})", flush=True)
        ROWS.append({"workload": "fig3-high", "tool": fixed, "skipped": str(err)})
        return
    grid = np.arange(ref.size) / 1000.0
    for label, kwargs in (
        (fixed, {}),
        ("OpenSim 4.6 Manager RK-Merson, accuracy 1e-6, max step 1 ms", {"accuracy": 1e-6}),
    ):
        wall, res = median_time(lambda kw=kwargs: lever.run(**kw), max(3, repeats // 2 + 1))
        own = lever.own_error(res)
        note = (
            f"steps = integrator steps (5 RHS evaluations each); error is mostly the different muscle model "
            f"(DeGroote-Fregly, far less F-V viscosity), large by construction; vs OpenSim's own "
            f"accuracy-1e-10 run: {own:.1e} rad"
        )
        row("fig3-high", label, wall, res["steps"], 5.0, np.abs(lever.on_grid(res, grid) - ref).max(), note, ours=ours)


def bench_fig8(repeats):
    print("fig8 (20 s, closed loop)", flush=True)
    shipped = ag.load_scenario(ag.bundled_scenario("fig8"))
    for rate in (1000.0, 2000.0):
        sc = with_rate(shipped, rate)
        ref = ag.simulate(sc.replace(solver=TIGHT)).alpha
        go, steps = kernel_runner(sc)
        wall, alpha = median_time(go, repeats * 4)
        row(
            f"fig8 @ {rate / 1000:g} kHz",
            "antagonist fixed-step kernel (RK4 + controller)",
            wall,
            steps,
            20.0,
            np.abs(alpha - ref).max(),
            "1 kHz: the collision is chaotic (docs/controller.md)" if rate == 1000 else "",
            ours=True,
        )
        wall, res = median_time(lambda sc=sc: ag.simulate(sc), repeats)
        row(f"fig8 @ {rate / 1000:g} kHz", "antagonist simulate()", wall, steps, 20.0, np.abs(res.alpha - ref).max())
        wall, res = median_time(
            lambda sc=sc: ag.simulate(sc.replace(solver=ag.SolverOptions(engine="reference"))),
            1 if repeats < 5 else 5,
            warmup=0,
        )
        row(
            f"fig8 @ {rate / 1000:g} kHz",
            "antagonist reference (solve_ivp per sample)",
            wall,
            res.info["nfev"],
            20.0,
            np.abs(res.alpha - ref).max(),
            "steps = RHS evaluations",
        )


def bench_run_command(repeats):
    print("antagonist run fig8 (whole process, compilation cached)", flush=True)
    exe = Path(sys.executable).with_name("antagonist")
    with tempfile.TemporaryDirectory() as tmp:

        def go():
            subprocess.run([str(exe), "run", "fig8", "--out", tmp], check=True, capture_output=True)

        wall, _ = median_time(go, repeats)
    row("antagonist run fig8", "whole process: import, simulate, CSV, JSON, PNG", wall, None, 20.0, None)


def bench_batch(n, repeats):
    print(f"fig7-batch ({n} variants of Fig. 7, 6 s each)", flush=True)
    base = read_scenario_file(ag.bundled_scenario("fig7"))
    rng = np.random.default_rng(7)
    amplitudes, stiffness = rng.uniform(1.0, 3.0, n), rng.uniform(3.0, 8.0, n)
    scenarios = [
        scenario_from_dict(
            with_changes(base, {"loads[0].amplitude": float(a), "controller.stiffness.values[0]": float(k)})
        )
        for a, k in zip(amplitudes, stiffness, strict=True)
    ]
    simulate_batch(scenarios[:4])  # compile
    checks = [0, n // 2, n - 1]
    refs = {i: ag.simulate(scenarios[i].replace(solver=TIGHT)).alpha for i in checks}
    for threads in (1, None):
        subset = scenarios[:2000] if threads == 1 and n > 2000 else scenarios
        wall, res = median_time(lambda s=subset, th=threads: simulate_batch(s, threads=th), repeats, warmup=0)
        err = max(np.abs(res.signals["alpha"][i] - refs[i]).max() for i in checks if i < len(subset))
        label = f"antagonist simulate_batch, {res.info['threads']} thread(s), {len(subset)} variants"
        row(
            "fig7-batch",
            label,
            wall,
            res.info["steps"],
            6.0 * len(subset),
            err,
            "error: 3 variants vs reference",
            ours=threads is None,
            cores=res.info["threads"],
        )


def markdown() -> str:
    """The rows as a markdown table; the ratio compares wall time per simulated ms with ours."""
    head = (
        "| workload | tool | median wall | steps | µs per step | steps/s per core | ns per simulated ms "
        "| real-time factor | × ours (per simulated ms) | × floor (per step) | max \\|Δα\\| vs reference [rad] "
        "| note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    ours = {}
    floor_step = {}
    for r in ROWS:
        if r.get("ours") is True:
            ours[r["workload"]] = r["wall"] / r["sim_time"]  # the last row marked ours wins
        if r.get("floor") == "no_events":
            floor_step[r["workload"]] = r["wall"] / r["steps"]
    for r in ROWS:
        if "skipped" in r:
            lines.append(f"| {r['workload']} | {r['tool']} | skipped: {r['skipped']} | | | | | | | | | |")
            continue
        wall = r["wall"]
        steps = r.get("steps")
        per_step = f"{wall / steps * 1e6:.3f}" if steps else ""
        per_core = f"{steps / wall / r.get('cores', 1):,.0f}" if steps else ""
        per_ms = f"{wall / (r['sim_time'] * 1e3) * 1e9:,.0f}"
        rtf = r["sim_time"] / wall
        rtf = f"{rtf:,.0f}" if rtf >= 10 else f"{rtf:.2g}"
        base = ours.get(r["workload"])
        ratio = f"{wall / r['sim_time'] / base:,.1f}" if base else ""
        fl = floor_step.get(r["workload"])
        x_floor = f"{wall / steps / fl:,.1f}" if fl and steps else ""
        err = "" if r["error"] is None else f"{r['error']:.1e}"
        wall_txt = f"{wall * 1e3:,.2f} ms" if wall < 10 else f"{wall:,.2f} s"
        lines.append(
            f"| {r['workload']} | {r['tool']} | {wall_txt} | {steps or ''} | {per_step} | {per_core} | {per_ms} "
            f"| {rtf} | {ratio} | {x_floor} | {err} | {r.get('note', '')} |"
        )
    return head + "\n".join(lines) + "\n"


def machine() -> str:
    import numba

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = [f"antagonist {ag.__version__}", f"numba {numba.__version__}", f"numpy {np.__version__}"]
    for mod in ("scipy", "control", "mujoco", "opensim"):
        try:
            module = __import__(mod)
            versions.append(f"{mod} {getattr(module, '__version__', None) or module.GetVersion()}")
        except ImportError:
            versions.append(f"{mod} not installed")
    return (
        f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
        f"{platform.system()} {platform.release()}; " + ", ".join(versions)
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 repetitions and a 1,000-variant batch")
    parser.add_argument("--batch", type=int, default=None, help="batch size (default 10,000; --quick: 1,000)")
    parser.add_argument("--markdown", type=Path, default=None, help="also write the table to this file")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else 5
    n = args.batch or (1000 if args.quick else 10_000)
    started = time.perf_counter()
    print(f"machine: {machine()}", flush=True)
    bench_fig3(repeats)
    bench_fig8(repeats)
    bench_run_command(repeats)
    bench_batch(n, repeats)
    table = markdown()
    footer = (
        f"\nMachine: {machine()}. Command: `python benchmarks/run.py{' --quick' if args.quick else ''}`; "
        f"total {time.perf_counter() - started:.0f} s.\n"
    )
    print("\n" + table + footer)
    if args.markdown:
        args.markdown.write_text(table + footer, encoding="utf-8")


if __name__ == "__main__":
    main()
