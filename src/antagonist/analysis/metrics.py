"""Scalar metrics of a run, for sweeps (:mod:`antagonist.experiments.sweep`).

Each metric is a function of a :class:`RunView` (the run's scenario and its full-rate
signals) or, for the *static* ones, of the scenario alone (no simulation needed). The
registry :data:`METRICS` holds the documented set; ``docs/sweeps.md`` lists them.

Deviations are measured against the run's target: the controller's error e in closed
loop, α − α* in open loop (α* = the scenario's ``alpha_star``, else the final angle).
A metric can be restricted to a time window ``[t0, t1]`` by the sweep.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from antagonist.analysis.delay_metrics import delay_prediction, pulse_response_ratio
from antagonist.analysis.stability import linearize
from antagonist.engine.results import limit_excursions, settling_time
from antagonist.inputs.loads import constant_tip_force, load_onsets, total_load_mass
from antagonist.model.equilibrium import stiffness_range

__all__ = ["METRICS", "Metric", "RunView"]


@dataclass(frozen=True)
class RunView:
    """A run as metrics see it: its scenario, sample times and named full-rate signals."""

    scenario: object
    time: np.ndarray
    signals: dict

    def __getitem__(self, name):
        return self.signals[name]

    @property
    def closed(self) -> bool:
        return "error" in self.signals

    def deviation(self) -> np.ndarray:
        if self.closed:
            return self.signals["error"]
        target = self.scenario.alpha_star
        alpha = self.signals["alpha"]
        return alpha - (target if target is not None else alpha[-1])


@dataclass(frozen=True)
class Metric:
    """A named scalar: unit, description, the signals it reads, and how to compute it."""

    name: str
    unit: str
    description: str
    signals: tuple[str, ...]
    compute: Callable
    static: bool = False  # computed from the scenario alone, without simulating
    closed_loop_only: bool = False
    open_loop_only: bool = False  # needs constant activations and alpha_star (a linearisation)


def _settling_time(v: RunView) -> float:
    settled = settling_time(v.time, v.deviation())
    return float("nan") if settled is None else settled


def _rms_under_load(v: RunView) -> float:
    loaded = v["load_torque"] != 0.0
    if not loaded.any():
        return float("nan")
    return float(np.sqrt(np.mean(v.deviation()[loaded] ** 2)))


def _effort(v: RunView) -> float:
    total = v["a1"] + v["a2"]
    return float(np.sum(0.5 * (total[1:] + total[:-1]) * np.diff(v.time)))


def _limit_contacts(v: RunView) -> float:
    joint = v.scenario.plant.joint
    return float(limit_excursions(v["alpha"], joint)[0]) if joint.limits.enabled else 0.0


def _penetration(v: RunView) -> float:
    return float(limit_excursions(v["alpha"], v.scenario.plant.joint)[1].max())


def _decay_damping(v: RunView) -> float:
    """Damping ratio estimated from the simulation: logarithmic decrement of successive
    same-sign peaks of α − α* after the last load onset (NaN if fewer than two peaks)."""
    sc = v.scenario
    t0 = max([*load_onsets(sc.loads), 0.0])
    for ld in sc.loads:  # start after a pulse has ended
        if hasattr(ld, "starts") and t0 in ld.starts:
            t0 += ld.duration
    m = v.time >= t0
    x = v.deviation()[m]
    peaks = [i for i in range(1, x.size - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 1e-9]
    if len(peaks) < 2:
        return float("nan")
    delta = np.log(x[peaks[0]] / x[peaks[1]])
    return float(delta / np.sqrt(4 * np.pi**2 + delta**2))


def _constant_loads(sc):
    return constant_tip_force(sc.loads, sc.plant.joint.length), total_load_mass(sc.loads)


def _linear(sc, field_name):
    act = sc.activation
    if not hasattr(act, "a1") or not act.is_constant or sc.alpha_star is None:
        return float("nan")
    force, mass = _constant_loads(sc)
    lin = linearize(sc.plant, sc.alpha_star, act.a1[0], act.a2[0], load_force=force, load_mass=mass)
    return float(getattr(lin, field_name))


def _reachable(sc, which):
    if sc.alpha_star is None:
        return float("nan")
    force, mass = _constant_loads(sc)
    sr = stiffness_range(sc.plant, sc.alpha_star, load_force=force, load_mass=mass)
    return float(getattr(sr, which))


def _m(name, unit, description, signals, fn, **kw):
    return name, Metric(name, unit, description, tuple(signals), fn, **kw)


#: The documented metrics, by name.
METRICS: dict[str, Metric] = dict(
    [
        _m(
            "settling_time",
            "s",
            "first time from which the deviation stays within ±0.02 rad to the end, for at least 0.2 s (NaN: never)",
            ("alpha", "error"),
            _settling_time,
        ),
        _m(
            "max_abs_error",
            "rad",
            "largest |deviation| (closed loop: |e|; open loop: |α − α*|)",
            ("alpha", "error"),
            lambda v: float(np.abs(v.deviation()).max()),
        ),
        _m(
            "rms_error",
            "rad",
            "RMS deviation over the run",
            ("alpha", "error"),
            lambda v: float(np.sqrt(np.mean(v.deviation() ** 2))),
        ),
        _m(
            "rms_error_under_load",
            "rad",
            "RMS deviation while the load torque is nonzero (NaN: never loaded)",
            ("alpha", "error", "load_torque"),
            _rms_under_load,
        ),
        _m("alpha_ptp", "rad", "peak-to-peak joint angle", ("alpha",), lambda v: float(np.ptp(v["alpha"]))),
        _m("final_alpha", "rad", "joint angle at the end", ("alpha",), lambda v: float(v["alpha"][-1])),
        _m(
            "peak_k_star",
            "Nm/rad",
            "largest stiffness set-point K*",
            ("k_star",),
            lambda v: float(v["k_star"].max()),
            closed_loop_only=True,
        ),
        _m(
            "mean_k_star",
            "Nm/rad",
            "mean stiffness set-point K*",
            ("k_star",),
            lambda v: float(v["k_star"].mean()),
            closed_loop_only=True,
        ),
        _m(
            "peak_k_star_s",
            "Nm/rad",
            "largest adaptive stiffness K*_S",
            ("k_star_s",),
            lambda v: float(v["k_star_s"].max()),
            closed_loop_only=True,
        ),
        _m(
            "peak_stiffness",
            "Nm/rad",
            "largest joint stiffness K (9)",
            ("stiffness",),
            lambda v: float(v["stiffness"].max()),
        ),
        _m(
            "mean_stiffness",
            "Nm/rad",
            "mean joint stiffness K (9)",
            ("stiffness",),
            lambda v: float(v["stiffness"].mean()),
        ),
        _m(
            "mean_coactivation",
            "",
            "mean of min(a1, a2)",
            ("a1", "a2"),
            lambda v: float(np.minimum(v["a1"], v["a2"]).mean()),
        ),
        _m("effort", "s", "integral of a1 + a2 over time", ("a1", "a2"), _effort),
        _m("limit_contacts", "", "number of times the lever enters a joint stop", ("alpha",), _limit_contacts),
        _m("max_limit_penetration", "rad", "deepest excursion past the working range", ("alpha",), _penetration),
        _m(
            "damping_ratio_simulated",
            "",
            "damping ratio from the logarithmic decrement after the last load onset",
            ("alpha", "error"),
            _decay_damping,
        ),
        _m(
            "damping_ratio_linear",
            "",
            "damping ratio of the linearisation at α* (constant activations)",
            (),
            lambda sc: _linear(sc, "damping_ratio"),
            static=True,
            open_loop_only=True,
        ),
        _m(
            "natural_frequency_linear",
            "rad/s",
            "natural frequency of the linearisation at α* (constant activations)",
            (),
            lambda sc: _linear(sc, "natural_frequency"),
            static=True,
            open_loop_only=True,
        ),
        _m(
            "delay_spectral_radius",
            "",
            "spectral radius of the delayed sampled closed loop linearised at rest (loads off); < 1: stable",
            (),
            lambda sc: delay_prediction(sc, "spectral_radius"),
            static=True,
            closed_loop_only=True,
        ),
        _m(
            "delay_growth_rate",
            "1/s",
            "growth rate ln(rho)/T of its dominant mode (negative: it decays)",
            (),
            lambda sc: delay_prediction(sc, "growth_rate"),
            static=True,
            closed_loop_only=True,
        ),
        _m(
            "delay_mode_frequency",
            "Hz",
            "frequency of its dominant mode",
            (),
            lambda sc: delay_prediction(sc, "frequency"),
            static=True,
            closed_loop_only=True,
        ),
        _m(
            "pulse_response_ratio",
            "",
            "its own 10 s run at rest from the equilibrium, loads off, a 0.01 Nm pulse of 20 ms at 1 s: peak "
            "|α − α_eq| over 9-10 s over that over 4-5 s; above 0.5 the response does not decay",
            (),
            pulse_response_ratio,
            static=True,
            closed_loop_only=True,
        ),
        _m(
            "k_min_reachable",
            "Nm/rad",
            "lowest stiffness any balancing (a1, a2) gives at α* under the constant load",
            (),
            lambda sc: _reachable(sc, "k_min"),
            static=True,
        ),
        _m(
            "k_max_reachable",
            "Nm/rad",
            "highest stiffness any balancing (a1, a2) gives at α* under the constant load",
            (),
            lambda sc: _reachable(sc, "k_max"),
            static=True,
        ),
    ]
)
