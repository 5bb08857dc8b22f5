"""Scalar metrics of a two-joint arm run, for sweeps over arm scenarios (``docs/sweeps.md``).

Each metric is a function of an :class:`~antagonist.engine.arm_results.ArmScenarioResult`
(the scenario and its run). The hand metrics are the fields of its
:meth:`~antagonist.engine.arm_results.ArmScenarioResult.summary`, so a sweep's value equals
the single run's summary bit for bit. :func:`metric_registry` gives a sweep the registry of
its base scenario's kind: :data:`ARM_METRICS` for an arm, :data:`~antagonist.analysis.metrics.METRICS`
for the one joint.
"""

from __future__ import annotations

import numpy as np

from antagonist.analysis.metrics import METRICS, Metric

__all__ = ["ARM_METRICS", "metric_registry"]

# (flexor, extensor) columns of the six activations (MUSCLE_NAMES order): shoulder, elbow, biarticular
_PAIRS = ((0, 1), (2, 3), (4, 5))


def _summary(field: str):
    def compute(result) -> float:
        value = result.summary()[field]
        return float("nan") if value is None else value

    return compute


def _mean_coactivation(result) -> float:
    act = result.activations()
    return float(np.mean([np.minimum(act[:, f], act[:, e]).mean() for f, e in _PAIRS]))


def _m(name, unit, description, fn):
    return name, Metric(name, unit, description, (), fn)


#: The documented arm metrics, by name (NaN where the run has no target: open loop).
ARM_METRICS: dict[str, Metric] = dict(
    [
        _m("final_hand_error", "m", "|hand - target| at the end (closed loop)", _summary("final_hand_error")),
        _m(
            "max_deviation",
            "m",
            "largest distance of the hand from the straight segment from its start to the target (closed loop)",
            _summary("max_deviation"),
        ),
        _m("max_hand_speed", "m/s", "largest hand speed between output samples", _summary("max_hand_speed")),
        _m("final_hand_x", "m", "hand x at the end (shoulder at the origin)", _summary("final_hand_x")),
        _m("final_hand_y", "m", "hand y at the end (shoulder at the origin)", _summary("final_hand_y")),
        _m(
            "mean_coactivation",
            "",
            "mean over the run's rows and the three muscle pairs (shoulder, elbow, biarticular) of "
            "min(a_flexor, a_extensor)",
            _mean_coactivation,
        ),
    ]
)


def metric_registry(kind: str) -> dict[str, Metric]:
    """The metrics a sweep over ``kind`` ("joint" or "arm") scenarios can compute."""
    return ARM_METRICS if kind == "arm" else METRICS
