"""Sweep metrics of the delayed closed loop: the linear prediction and the simulated test side by side.

All are *static* (computed from the scenario, not from the sweep's run of it): the
prediction linearises the scenario's delayed loop at rest
(:func:`~antagonist.analysis.delay_stability.delay_stability`), and
:func:`pulse_response_ratio` runs the pulse test of :mod:`antagonist.analysis.delay_check`,
which starts the loop at its own equilibrium (a sweep's run would start wherever the
base scenario's initial state says, a transient that can leave the linear range). A
scenario whose closed loop has no equilibrium at rest gives NaN. They are registered in
:data:`antagonist.analysis.metrics.METRICS`.
"""

from __future__ import annotations

from antagonist.analysis.delay_check import NOISE, pulse_responses
from antagonist.analysis.delay_stability import delay_stability
from antagonist.errors import ValidationError

__all__ = ["delay_prediction", "pulse_response_ratio"]

_cache: dict[int, tuple] = {}  # id(scenario) -> (scenario, result): the static metrics of one point share one analysis
_CACHE_SIZE = 64


def _cached(scenario, key, compute):
    entry = _cache.get(id(scenario))
    if entry is None or entry[0] is not scenario:
        if len(_cache) >= _CACHE_SIZE:
            _cache.clear()
        entry = (scenario, {})
        _cache[id(scenario)] = entry
    if key not in entry[1]:
        try:
            entry[1][key] = compute(scenario)
        except ValidationError:
            entry[1][key] = None
    return entry[1][key]


def delay_prediction(scenario, field: str) -> float:
    """A field of the scenario's :class:`~antagonist.analysis.delay_stability.DelayStability` (NaN: no equilibrium)."""
    result = _cached(scenario, "stability", delay_stability)
    return float("nan") if result is None else float(getattr(result, field))


def pulse_response_ratio(scenario) -> float:
    """The late/early peak ratio of the pulse test of :mod:`~antagonist.analysis.delay_check` [-].

    The scenario's closed loop at rest at its own equilibrium, loads off, a 0.01 Nm pulse of
    20 ms, 10 s: peak |α − α_eq| over 9-10 s over that over 4-5 s (0 below rounding noise,
    inf if the run diverged); above 0.5 the response does not decay. It runs its own
    simulation, whatever the scenario's loads, initial state and duration. NaN without an
    equilibrium at rest.
    """

    def ratio(sc):
        response = pulse_responses(sc, [{}])[0]
        return 0.0 if response.late_peak < NOISE else response.ratio

    result = _cached(scenario, "pulse", ratio)
    return float("nan") if result is None else float(result)
