"""The recorded signals of a run, computed from its recorded states by the system's kernels."""

from __future__ import annotations

import numpy as np

from antagonist.engine.prepare import RunPlan
from antagonist.engine.system import MUSCLE_OUTPUTS, OUTPUT_SIGNALS, outputs_over_samples_kernel

__all__ = ["MUSCLE_OUTPUTS", "load_signal_names", "run_signals", "signal_names"]


def load_signal_names(loads) -> list[str]:
    """Names of the per-load torque signals: ``tau_<type>``, numbered when a type repeats."""
    kinds = [ld.type_name for ld in loads]
    return [f"tau_{k}" if kinds.count(k) == 1 else f"tau_{k}_{kinds[:i].count(k)}" for i, k in enumerate(kinds)]


def _acting_loads(plan: RunPlan):
    length = plan.scenario.plant.joint.length
    return [ld for ld in plan.scenario.loads if ld.rows(length)]  # a LoadMass acts through tau_G


def signal_names(plan: RunPlan) -> list[str]:
    """Every signal a run of ``plan`` records, in CSV column order (``time`` excluded)."""
    names = ["alpha", "omega", "a1", "a2"]
    if plan.scenario.plant.activation_dynamics.enabled:
        names += ["u1", "u2"]
    if plan.scenario.plant.tendon.enabled:
        names += [s.name for s in plan.layout.states[plan.layout.slices["tendon"]]]
    names += list(OUTPUT_SIGNALS[2:]) + load_signal_names(_acting_loads(plan)) + list(plan.kind.signals)
    return names


def run_signals(plan: RunPlan, samples, states, excitations, control, muscles: bool = True) -> dict[str, np.ndarray]:
    """The named signals of a run from its recorded states, excitations and drive signals.

    The state entries come first (``alpha``, ``omega``), then the activations at the
    muscles (``a1``, ``a2``: the states of the activation dynamics, or the excitations
    when those are off), the excitations ``u1``, ``u2`` when the activation dynamics are
    on, the plant's outputs, each load's torque, and the drive's own signals. Without
    ``muscles``, the outputs that evaluate the muscles' curves (forces, torque, stiffness,
    viscosity: :data:`~antagonist.engine.system.MUSCLE_OUTPUTS`) are left out, and not
    computed; every other signal is the same.
    """
    acting = _acting_loads(plan)
    length = plan.scenario.plant.joint.length
    owner = np.array([i for i, ld in enumerate(acting) for _ in ld.rows(length)], dtype=np.int64)
    n = samples.size
    out = np.empty((n, len(OUTPUT_SIGNALS)))
    per_load = np.empty((n, len(acting)))
    states = np.ascontiguousarray(states)
    excitations = np.ascontiguousarray(excitations)
    run = plan.run
    outputs_over_samples_kernel(samples, states, excitations, run.system, run.loads, owner, out, per_load, muscles)
    signals = {
        "alpha": states[:, 0].copy(),
        "omega": states[:, 1].copy(),
        "a1": out[:, 0].copy(),
        "a2": out[:, 1].copy(),
    }
    if plan.scenario.plant.activation_dynamics.enabled:
        signals["u1"] = excitations[:, 0].copy()
        signals["u2"] = excitations[:, 1].copy()
    if plan.scenario.plant.tendon.enabled:  # the fibres' length deviations
        part = plan.layout.slices["tendon"]
        for j, state in zip(range(part.start, part.stop), plan.layout.states[part], strict=True):
            signals[state.name] = states[:, j].copy()
    skip = () if muscles else MUSCLE_OUTPUTS
    signals.update({name: out[:, j].copy() for j, name in enumerate(OUTPUT_SIGNALS) if j >= 2 and name not in skip})
    for j, name in enumerate(load_signal_names(acting)):
        signals[name] = per_load[:, j].copy()
    for j, name in enumerate(plan.kind.signals):
        signals[name] = control[:, j].copy()
    return signals
