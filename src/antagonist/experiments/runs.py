"""The paper's experiments as runs: the shipped scenarios with a chosen preset, each simulated once.

:class:`Runs` is the cache the reproduction shares between its figures, the paper's claims
and the ambiguities' effects, so no experiment is simulated twice. The scenario helpers
load the shipped Fig. 3, 7 and 8 scenarios with a parameter preset (and a gain preset).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antagonist.engine.simulate import simulate
from antagonist.model.paper import TABLE_3
from antagonist.scenario.bundled import bundled_scenario
from antagonist.scenario.core import load_scenario

__all__ = [
    "CASES",
    "FIG3_CASES",
    "REFERENCE_CHECKS",
    "SHIPPED_GAINS",
    "TABLE3_LOAD",
    "Runs",
    "closed_loop_scenario",
    "fig3_scenario",
    "reference_engine_check",
    "reference_engine_gap",
    "reference_engine_sentence",
]

#: Fig. 3 panel letter -> activation case of Table 3.
FIG3_CASES = {"a": "low", "b": "medium", "c": "high"}
#: The activation cases of Table 3, from the lowest co-activation.
CASES = ("low", "medium", "high")
#: The gain preset of the shipped closed-loop scenarios.
SHIPPED_GAINS = "sample-sum"
#: The constant load of Table 3 (tip force and tip mass), as keyword arguments of the equilibrium solver.
TABLE3_LOAD = {"load_force": TABLE_3["load_force"], "load_mass": TABLE_3["load_mass"]}


def fig3_scenario(case: str, params: str = "calibrated"):
    """The shipped scenario of Fig. 3 for ``case`` ('low', 'medium' or 'high')."""
    return load_scenario(bundled_scenario(f"fig3-{case}"), params=params)


def closed_loop_scenario(name: str, params: str = "calibrated", gains: str = SHIPPED_GAINS):
    """The shipped scenario ``fig7`` or ``fig8`` with the given plant and gain presets."""
    return load_scenario(bundled_scenario(name), params=params, gains=gains)


class Runs:
    """The experiments, each simulated once and shared by figures, claims and the report."""

    def __init__(self, params: tuple[str, ...]):
        self.params = params
        self._cache: dict = {}

    def get(self, key, make):
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def fig3(self, case, params):
        return self.get(("fig3", case, params), lambda: simulate(fig3_scenario(case, params)))

    def fig3_without_impulse(self, case, params):
        def make():
            sc = fig3_scenario(case, params)
            return simulate(sc.replace(loads=tuple(ld for ld in sc.loads if ld.type_name != "torque_pulses")))

        return self.get(("fig3-no-impulse", case, params), make)

    def fig3_without_stops(self, case, params):
        def make():
            sc = fig3_scenario(case, params)
            return simulate(sc.replace(plant=sc.plant.replace({"joint.limits.enabled": False})))

        return self.get(("fig3-no-stops", case, params), make)

    def closed(self, name, params, gains=SHIPPED_GAINS, **options):
        """A closed-loop run; ``options`` replace controller options (e.g. ``offset_sign``)."""
        key = (name, params, gains, tuple(sorted(options.items())))

        def make():
            sc = closed_loop_scenario(name, params, gains)
            if options:
                spec = sc.activation
                sc = sc.replace(
                    activation=dataclasses.replace(spec, options=dataclasses.replace(spec.options, **options))
                )
            if name == "fig8":  # record every controller sample
                sc = sc.replace(output=dataclasses.replace(sc.output, sample_rate=sc.activation.options.sample_rate))
            return simulate(sc)

        return self.get(key, make)


#: The runs compared on the fixed-step and the reference engine, in the report's order.
REFERENCE_CHECKS = ("Fig. 3c", "Fig. 7")


def reference_engine_gap(label: str) -> str:
    """The run ``label`` (one of :data:`REFERENCE_CHECKS`) on both engines: how far apart, as a clause."""
    if label not in REFERENCE_CHECKS:
        raise ValueError(f"label must be one of {', '.join(REFERENCE_CHECKS)}, got {label!r}")
    from antagonist.scenario.core import SolverOptions

    sc = fig3_scenario("high", "calibrated") if label == "Fig. 3c" else closed_loop_scenario("fig7", "calibrated")
    fixed = simulate(sc)
    ref = simulate(sc.replace(solver=SolverOptions(engine="reference")))
    return f"{label}: max |α_fixed − α_reference| = {np.abs(fixed.alpha - ref.alpha).max():.1e} rad"


def reference_engine_sentence(gaps) -> str:
    """The report's sentence on the engines, from the clauses of :func:`reference_engine_gap`."""
    return (
        "figures use the compiled fixed-step engine; against the reference engine (solve_ivp, DOP853, "
        "rtol = atol = 1e-10): " + "; ".join(gaps) + "."
    )


def reference_engine_check() -> str:
    """Fig. 3c and Fig. 7 on the fixed-step engine and on the reference engine: how far apart, as a sentence."""
    return reference_engine_sentence([reference_engine_gap(label) for label in REFERENCE_CHECKS])
