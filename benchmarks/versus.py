"""Two source trees of antagonist timed against each other, interleaved, on one machine.

Usage, from anywhere (the trees are folders holding ``src/antagonist``; a git worktree of
an old commit is one)::

    python benchmarks/versus.py OLD_TREE NEW_TREE            # Fig. 3c and Fig. 8, 7 rounds
    python benchmarks/versus.py OLD_TREE NEW_TREE --batch    # plus the 10,000-variant Fig. 7 batch
    python benchmarks/versus.py OLD_TREE NEW_TREE --rounds 11 --repeats 2

Each tree runs in its own worker process, started with this Python and
``PYTHONPATH=<tree>/src`` (the worker checks that it imported that tree's package). A
worker prepares every workload once, warms it up (compiling or loading the compiled
code), and then times it on request. The rounds alternate A, B, A, B: in each round
every workload is timed in A, then in B, so that a slow spell of a shared machine hits
both. Per round a tree's time is the median of ``--repeats`` x (the workload's base
count) calls; the table gives, over the rounds, the median, min and max per tree, the
ratio B/A of the medians, and the median (min, max) of the rounds' own B/A ratios.

Workloads (the engine alone, inputs prepared once, no signals computed afterwards):

fig3    Fig. 3c (``fig3-high``): constant activations, 5 s at 1 ms (5,000 RK4 steps).
fig8    Fig. 8 (``fig8``): closed loop, 20 s at its scenario's 2 kHz (40,000 steps).
batch   (``--batch``) 10,000 variants of Fig. 7 (6 s; load amplitude and K*_CNS drawn
        with seed 7, as benchmarks/run.py), ``simulate_batch`` on every core.

Entries, the most direct each version has, tried in order (the table says which ran):
``antagonist.engine.prepare.prepare`` + ``antagonist.engine.simulate.run_fixed``
(0.1 after the engine split); ``antagonist.simulation.prepare_fixed_run`` +
``run_prepared`` (earlier); else ``antagonist.simulate`` (which also computes every
signal, so it is slower than the kernel alone). For the batch:
``antagonist.engine.batch.simulate_batch``, ``antagonist.batch.simulate_batch`` or
``antagonist.simulate_batch``.

Agreement: max |α_A − α_B| over the run's samples (fig8 also over t < 2 s, before the
collision; the batch over variants 0, n/2 and n − 1). Both trees get tree B's stored
calibrated V_max as a number (``params.overrides``), so that a version that fits it at
start-up runs the same plant as one that stores it.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BASE = {"fig3": 100, "fig8": 10, "batch": 1}  # calls per repeat in a round
# Tree B's calibrated V_max [m/s], read from it and given to both trees as a number: older
# versions (ae69321) fit it when they start, and the fit's last bits depend on the machine
# (3.6e-15 m/s apart on an AMD EPYC from the value stored since), which alone moves α by ~1e-15 rad.
_READ_V_MAX = """
try:
    from antagonist.model.presets import CALIBRATED_V_MAX as v_max
except ImportError:  # a version that fits it
    import antagonist
    v_max = antagonist.preset("calibrated").extensor.v_max
print(repr(v_max))
"""


def _same_v_max(v_max):
    return {"params.overrides.extensor.v_max": v_max, "params.overrides.flexor.v_max": v_max}


def _stored_v_max(tree):
    env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve() / "src"), PYTHONDONTWRITEBYTECODE="1")
    out = subprocess.run([sys.executable, "-c", _READ_V_MAX], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


STEPS_NOTE = "RK4 steps per run (grid intervals x substeps); the batch: summed over its variants"

# --------------------------------------------------------------------------------------
# The worker: runs inside one tree, answers one JSON line per request.
# --------------------------------------------------------------------------------------


def _kernel_entry(scenario):
    """(call, alpha_of_last_call, steps, entry) for the most direct engine entry of this version."""
    try:
        from antagonist.engine.prepare import prepare
        from antagonist.engine.simulate import run_fixed
    except ImportError:
        pass
    else:
        plan = prepare(scenario)
        states, excitations, control, _, _ = run_fixed(plan)

        def call():
            run_fixed(plan, states, excitations, control)

        steps = int(plan.run.substeps.sum())
        return call, lambda: states[:, 0].copy(), steps, "engine.prepare.prepare + engine.simulate.run_fixed"
    try:
        from antagonist.simulation import prepare_fixed_run, run_prepared
    except ImportError:
        pass
    else:
        run = prepare_fixed_run(scenario)
        out, control, _, _ = run_prepared(run)

        def call():
            run_prepared(run, out, control)

        return call, lambda: out[:, 0].copy(), int(run.substeps.sum()), "simulation.prepare_fixed_run + run_prepared"
    import antagonist as ag

    last = {}

    def call():
        last["res"] = ag.simulate(scenario)

    call()
    return call, lambda: np.asarray(last["res"].alpha, dtype=float), None, "antagonist.simulate (fallback)"


def _batch_entry(n, v_max):
    import antagonist as ag
    from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes

    simulate_batch, entry = None, "antagonist"
    for module in ("antagonist.engine.batch", "antagonist.batch"):
        try:
            simulate_batch = __import__(module, fromlist=["simulate_batch"]).simulate_batch
        except (ImportError, AttributeError):
            continue
        entry = module
        break
    if simulate_batch is None:
        simulate_batch = ag.simulate_batch
    base = with_changes(read_scenario_file(ag.bundled_scenario("fig7")), _same_v_max(v_max))
    rng = np.random.default_rng(7)
    amplitudes, stiffness = rng.uniform(1.0, 3.0, n), rng.uniform(3.0, 8.0, n)
    scenarios = [
        scenario_from_dict(
            with_changes(base, {"loads[0].amplitude": float(a), "controller.stiffness.values[0]": float(k)})
        )
        for a, k in zip(amplitudes, stiffness, strict=True)
    ]
    last = {}
    checks = [0, n // 2, n - 1]

    def call():
        last["res"] = simulate_batch(scenarios)

    simulate_batch(scenarios[:4])  # compile or load the compiled code

    def alpha():
        return np.asarray(last["res"].signals["alpha"])[checks]

    def steps():
        return int(last["res"].info.get("steps", 0)) or None

    return call, alpha, steps, f"{entry.removeprefix('antagonist.')}.simulate_batch"


def _worker(args):
    import antagonist as ag

    tree_src = Path(args.tree).resolve() / "src"
    imported = Path(ag.__file__).resolve()
    if tree_src not in imported.parents:
        raise SystemExit(f"the worker imported {imported}, not the package under {tree_src}")
    work = {}
    for name in args.workloads.split(","):
        if name == "batch":
            call, alpha, steps, entry = _batch_entry(args.batch_size, args.v_max)
            call()
            steps = steps()
        else:
            from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes

            data = read_scenario_file(ag.bundled_scenario("fig3-high" if name == "fig3" else "fig8"))
            scenario = scenario_from_dict(with_changes(data, _same_v_max(args.v_max)))
            call, alpha, steps, entry = _kernel_entry(scenario)
            call()
        np.save(Path(args.tmp) / f"{args.tag}-{name}.npy", alpha())
        work[name] = (call, steps, entry)
    ready = {n: {"steps": s, "entry": e} for n, (_, s, e) in work.items()}
    print(json.dumps({"ready": ready, "version": ag.__version__, "file": str(imported)}), flush=True)
    for line in sys.stdin:
        request = line.split()
        if not request or request[0] == "quit":
            break
        name, calls = request[0], int(request[1])
        call = work[name][0]
        times = []
        for _ in range(calls):
            t0 = time.perf_counter()
            call()
            times.append(time.perf_counter() - t0)
        print(json.dumps({"times": times}), flush=True)


# --------------------------------------------------------------------------------------
# The parent: starts the two workers, alternates them, prints the table.
# --------------------------------------------------------------------------------------


class Worker:
    """One tree's worker process."""

    def __init__(self, tag, tree, workloads, tmp, batch_size, v_max):
        env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve() / "src"), PYTHONDONTWRITEBYTECODE="1")
        cmd = [sys.executable, __file__, "--worker", "--tree", str(tree), "--tag", tag, "--tmp", tmp]
        cmd += ["--workloads", ",".join(workloads), "--batch-size", str(batch_size), "--v-max", repr(v_max)]
        self.tag, self.tree = tag, tree
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.info = self._read()

    def _read(self):
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"the worker for {self.tree} stopped (exit code {self.proc.wait()})")
        return json.loads(line)

    def time(self, name, calls):
        self.proc.stdin.write(f"{name} {calls}\n")
        self.proc.stdin.flush()
        return self._read()["times"]

    def close(self):
        if self.proc.poll() is None:
            self.proc.stdin.write("quit\n")
            self.proc.stdin.close()
            self.proc.wait(timeout=60)


def _revision(tree):
    try:
        rev = subprocess.run(
            ["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(tree), "status", "--porcelain", "--untracked-files=no", "--", "src"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "not a git tree"
    return rev + (" (src modified)" if dirty else "")


def _agreement(tmp, name, sample_rate=None):
    a, b = (np.load(Path(tmp) / f"{tag}-{name}.npy") for tag in "AB")
    if a.shape != b.shape:
        return f"shapes differ: {a.shape} vs {b.shape}"
    text = f"{np.abs(a - b).max():.1e} rad"
    if sample_rate:
        early = round(2.0 * sample_rate)  # samples with t < 2 s
        text += f" (t < 2 s: {np.abs(a[..., :early] - b[..., :early]).max():.1e})"
    return text


def _machine():
    cpu = "unknown CPU"
    with contextlib.suppress(OSError, StopIteration):
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )
    return f"{cpu}, {os.cpu_count()} logical CPUs, Python {sys.version.split()[0]}"


def _load():
    try:
        return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "load average unknown"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old", type=Path, nargs="?", help="tree A (the baseline): a folder with src/antagonist")
    parser.add_argument("new", type=Path, nargs="?", help="tree B: a folder with src/antagonist")
    parser.add_argument("--rounds", type=int, default=7, help="A, B rounds (at least 7; default 7)")
    parser.add_argument("--repeats", type=int, default=1, help="multiplies the calls per round (default 1)")
    parser.add_argument("--batch", action="store_true", help="also time the Fig. 7 batch (slow: ~30 s a call)")
    parser.add_argument("--batch-size", type=int, default=10_000, help="variants in the batch (default 10,000)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--tree", help=argparse.SUPPRESS)
    parser.add_argument("--tag", help=argparse.SUPPRESS)
    parser.add_argument("--tmp", help=argparse.SUPPRESS)
    parser.add_argument("--workloads", help=argparse.SUPPRESS)
    parser.add_argument("--v-max", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return _worker(args)
    if args.old is None or args.new is None:
        parser.error("give two trees: OLD_TREE NEW_TREE")
    for tree in (args.old, args.new):
        if not (tree / "src" / "antagonist" / "__init__.py").is_file():
            parser.error(f"{tree} holds no src/antagonist/__init__.py")
    if args.rounds < 7:
        parser.error(f"--rounds must be >= 7, got {args.rounds}")
    if args.repeats < 1 or args.batch_size < 3:
        parser.error("--repeats must be >= 1 and --batch-size >= 3")
    workloads = ["fig3", "fig8"] + (["batch"] if args.batch else [])
    started = time.perf_counter()
    print(f"machine: {_machine()}; {_load()} at the start", flush=True)
    v_max = _stored_v_max(args.new)
    with tempfile.TemporaryDirectory() as tmp:
        workers = []
        try:
            for tag, tree in (("A", args.old), ("B", args.new)):
                t0 = time.perf_counter()
                workers.append(Worker(tag, tree, workloads, tmp, args.batch_size, v_max))
                info = workers[-1].info
                print(
                    f"{tag}: {tree} ({_revision(tree)}), antagonist {info['version']}, ready in "
                    f"{time.perf_counter() - t0:.1f} s",
                    flush=True,
                )
            rounds = {(w.tag, n): [] for w in workers for n in workloads}
            for r in range(args.rounds):
                for name in workloads:
                    for w in workers:
                        rounds[w.tag, name].append(statistics.median(w.time(name, BASE[name] * args.repeats)))
                print(f"  round {r + 1}/{args.rounds} done", flush=True)
            agreement = {n: _agreement(tmp, n, 2000.0 if n == "fig8" else None) for n in workloads}
            infos = {w.tag: w.info["ready"] for w in workers}
        finally:
            for w in workers:
                w.close()
    print(_table(workloads, rounds, infos, agreement, args))
    print(f"{_load()} at the end; total {time.perf_counter() - started:.0f} s. Steps: {STEPS_NOTE}.")
    return 0


def _table(workloads, rounds, infos, agreement, args):
    def fmt(seconds):
        return f"{seconds * 1e3:,.3f} ms" if seconds < 10 else f"{seconds:,.2f} s"

    lines = [
        f"\n{args.rounds} rounds A, B; per round the median of {args.repeats} x the workload's calls.\n",
        "| workload | tree | entry | steps | median | min | max | µs per step | B/A (medians) "
        "| B/A per round: median (min, max) | max \\|α_A − α_B\\| |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in workloads:
        a, b = rounds["A", name], rounds["B", name]
        paired = [y / x for x, y in zip(a, b, strict=True)]
        for tag, times in (("A", a), ("B", b)):
            info = infos[tag][name]
            med = statistics.median(times)
            steps = info["steps"]
            per_step = f"{med / steps * 1e6:.3f}" if steps else ""
            ratio = f"{med / statistics.median(a):.3f}" if tag == "B" else ""
            per_round = f"{statistics.median(paired):.3f} ({min(paired):.3f}, {max(paired):.3f})" if tag == "B" else ""
            tree = (args.old if tag == "A" else args.new).resolve()
            lines.append(
                f"| {name} | {tag}: {tree.name} | {info['entry']} | {steps or ''} | {fmt(med)} | {fmt(min(times))} "
                f"| {fmt(max(times))} | {per_step} | {ratio} | {per_round} | {agreement[name] if tag == 'B' else ''} |"
            )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
