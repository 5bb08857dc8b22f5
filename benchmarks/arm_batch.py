"""Benchmark: simulate_arm_batch against a loop of simulate_arm on the two-joint arm.

Run from the project root::

    python benchmarks/arm_batch.py                 # 1000 open-loop and 100 closed-loop variants
    python benchmarks/arm_batch.py --n 200 --closed 20

Open loop: ``--n`` variants of 0.5 s (RK4 at 0.1 ms, rows every 1 ms) with random postures
(shoulder U(0.3, 1.2), elbow U(0.5, 2.0) rad), velocities U(−1, 1) rad/s, activations
U(0, 1) and joint torques U(−1, 1) Nm (seed 15). Closed loop: ``--closed`` variants of the
shipped ``arm-reach`` controller (1.4 s at 1 kHz) with curl fields b from 0 to 20 N s/m
and initial velocities U(−0.1, 0.1) rad/s. Both are run once first (64 or 4 variants) so
that the kernels are compiled or loaded; then each timing is the best of ``--repeats``.
The last line checks that every variant of the batch equals its simulate_arm run bit for
bit. Wall and CPU time (all threads) are printed; on a shared machine the CPU times
compare more fairly.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def _timed(fn, repeats):
    best = None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        best = (wall, cpu, out) if best is None or wall < best[0] else best
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--n", type=int, default=1000, help="open-loop variants")
    parser.add_argument("--closed", type=int, default=100, help="closed-loop variants")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    import numba

    from antagonist.engine.arm import simulate_arm
    from antagonist.engine.arm_batch import simulate_arm_batch
    from antagonist.model.arm.parameters import li_todorov_arm
    from antagonist.scenario.arm import read_arm_scenario

    arm = li_todorov_arm()
    rng = np.random.default_rng(15)
    n = args.n
    q0 = np.column_stack([rng.uniform(0.3, 1.2, n), rng.uniform(0.5, 2.0, n)])
    w0, act, tau = rng.uniform(-1, 1, (n, 2)), rng.uniform(0, 1, (n, 6)), rng.uniform(-1, 1, (n, 2))
    kw = {"duration": 0.5, "record_dt": 1e-3}

    def batch(m=n):
        return simulate_arm_batch(arm, q0[:m], w0[:m], act[:m], load_torque=tau[:m], **kw)

    def loop(m=n):
        return [simulate_arm(arm, q0[i], w0[i], act[i], load_torque=tau[i], **kw) for i in range(m)]

    batch(min(n, 64)), loop(2)
    print(f"threads: {numba.get_num_threads()}")
    bw, bc, b = _timed(batch, args.repeats)
    lw, lc, runs = _timed(loop, args.repeats)
    steps = n * 5000
    print(f"open loop, {n} variants x 0.5 s (5000 RK4 steps each):")
    print(f"  simulate_arm_batch  wall {bw:.3f} s  cpu {bc:.3f} s  ({bw / steps * 1e9:.0f} ns/step wall)")
    print(f"  simulate_arm loop   wall {lw:.3f} s  cpu {lc:.3f} s  ({lw / steps * 1e9:.0f} ns/step wall)")
    print(f"  speed-up            {lw / bw:.2f}x wall, {lc / bc:.2f}x cpu")
    same = all(np.array_equal(r.q, b.q[i]) and np.array_equal(r.qdot, b.qdot[i]) for i, r in enumerate(runs))

    m = args.closed
    if m:
        spec = read_arm_scenario("arm-reach").controller
        fields = np.array([[[0.0, s], [-s, 0.0]] for s in np.linspace(0.0, 20.0, m)])
        wc = rng.uniform(-0.1, 0.1, (m, 2))
        centre = (math.pi / 4, math.pi / 2)

        def cbatch(k=m):
            return simulate_arm_batch(arm, centre, wc[:k], duration=1.4, controller=spec, hand_field=fields[:k])

        def cloop(k=m):
            return [simulate_arm(arm, centre, wc[i], duration=1.4, controller=spec, hand_field=fields[i])
                    for i in range(k)]  # fmt: skip

        cbatch(min(m, 4)), cloop(1)
        bw, bc, cb = _timed(cbatch, args.repeats)
        lw, lc, cruns = _timed(cloop, args.repeats)
        print(f"closed loop (arm-reach's controller), {m} variants x 1.4 s (1400 samples, 14000 RK4 steps each):")
        print(f"  simulate_arm_batch  wall {bw:.3f} s  cpu {bc:.3f} s")
        print(f"  simulate_arm loop   wall {lw:.3f} s  cpu {lc:.3f} s")
        print(f"  speed-up            {lw / bw:.2f}x wall, {lc / bc:.2f}x cpu")
        same &= all(np.array_equal(r.q, cb.q[i]) and np.array_equal(r.activations, cb.activations[i])
                    for i, r in enumerate(cruns))  # fmt: skip
    print(f"every variant equal to its simulate_arm run bit for bit: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
