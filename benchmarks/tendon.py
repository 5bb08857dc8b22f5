"""Compliant tendons: the cost of the stiff fibre mode, and what the rigid default costs now.

Prints, for the bundled ``fig3-high-tendon`` scenario over its first 0.5 s, the wall time
of the reference engine with Radau (the scenario's own solver) and of the fixed RK4
engine at the stable step the engine names (its up-front check), with the largest |Δα|
between them; and the fixed engine's time for the rigid ``fig3-high`` and ``fig8`` runs
(best of 40, compiled code warm), to compare with an older checkout of the package.

Run: python benchmarks/tendon.py
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

import antagonist as ag
from antagonist.engine.prepare import prepare
from antagonist.engine.simulate import run_fixed
from antagonist.errors import ValidationError


def _best(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high-tendon")).replace(duration=0.5)
    fixed = sc.replace(solver=dataclasses.replace(sc.solver, engine="fixed"))
    try:
        prepare(fixed)
        raise SystemExit("expected the fixed engine to refuse its default 1 ms step")
    except ValidationError as err:
        dt = float(err.message.split("solver.dt <= ")[1].split(" s")[0])
    fixed = fixed.replace(solver=dataclasses.replace(fixed.solver, dt=dt))
    ref_run, fixed_run = ag.simulate(sc), ag.simulate(fixed)
    t_ref = _best(lambda: ag.simulate(sc), 3)
    t_fixed = _best(lambda: ag.simulate(fixed), 3)
    diff = np.max(np.abs(ref_run.alpha - fixed_run.alpha))
    print(f"fig3-high-tendon, 0.5 s: Radau {t_ref:.2f} s; fixed RK4 at dt = {dt:g} s "
          f"({0.5 / dt:.3g} steps) {t_fixed:.2f} s; max |dalpha| {diff:.2e} rad")  # fmt: skip
    for name in ("fig3-high", "fig8"):
        plan = prepare(ag.load_scenario(ag.bundled_scenario(name)))
        print(f"{name} (rigid), fixed engine: best of 40 {_best(lambda p=plan: run_fixed(p), 40) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
