"""Does the delayed closed loop's simulated response decay? The test the linear prediction is measured against.

The protocol: the closed loop at rest at its equilibrium (the references held at their
values at ``at``, the loads off but tip masses, α(0) = the equilibrium's α), a torque
pulse at t = 1 s (0.01 Nm for 20 ms by default: small enough to stay in the linear
range), a 10 s run. The response *stops decaying* when the peak |α − α_eq| over the last
second is above half the peak over 4-5 s (and above rounding noise, :data:`NOISE`), or the
run diverges. (α_eq, not the reference
α*: the proportional position loop holds the lever a steady error away from α*.) An
unstable loop settles on a limit cycle within seconds, so early and late peaks alone
would not tell; a stable one has decayed by a factor ρ^(5 s / T) between the two windows.

The stiffness PI starts in steady state (``integral_start = "steady"``): with α(0) at the
equilibrium and the delay lines filled with the first sample, the loop starts exactly at
rest, and the pulse is the only perturbation. (From a zero integral, the start is a
co-activation transient large enough to leave the linear range at K*_CNS = 10 Nm/rad.)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from antagonist.analysis.closed_loop import ClosedLoopEquilibrium, closed_loop_equilibrium, resting_scenario
from antagonist.analysis.delay_stability import DELAY_PATHS, with_delays
from antagonist.control.controller import MAX_DELAY, Reference
from antagonist.errors import ValidationError
from antagonist.inputs.loads import TorquePulses

__all__ = ["PulseResponse", "probe_scenario", "pulse_responses", "simulated_onset"]

_EARLY, _LATE = (4.0, 5.0), (9.0, 10.0)  # the two windows [s]
_DURATION, _PULSE_AT = 10.0, 1.0  # [s]
#: Below this |α − α_eq| [rad] the response has died out: rounding noise (the equilibrium and
#: the run agree to about 1e-14 rad), whose late/early ratio means nothing.
NOISE = 1e-9


@dataclass(frozen=True)
class PulseResponse:
    """The delayed loop's response to a pulse at rest.

    Attributes
    ----------
    delays : dict
        Each path's delay [s].
    early_peak, late_peak : float
        Peak |α − α_eq| over 4-5 s and over 9-10 s [rad] (NaN if the run diverged).
    ratio : float
        late_peak / early_peak [-] (inf if the run diverged).
    decays : bool
        The run finished, and ratio <= 0.5 or the late peak is below :data:`NOISE`.
    error : str
        Why the run stopped ("" if it finished).
    """

    delays: dict
    early_peak: float
    late_peak: float
    ratio: float
    decays: bool
    error: str


def probe_scenario(scenario, *, pulse: float = 0.01, pulse_duration: float = 0.02, at: float | None = None):
    """The protocol's scenario: ``scenario``'s closed loop at rest at its equilibrium, one pulse at 1 s, 10 s.

    Returns (scenario, equilibrium).
    """
    eq = closed_loop_equilibrium(scenario, at=at)
    resting = resting_scenario(scenario)
    spec = dataclasses.replace(
        resting.activation,
        position=Reference.constant(eq.alpha_star),
        stiffness=Reference.constant(eq.k_star),
        options=dataclasses.replace(resting.activation.options, integral_start="steady"),
    )
    pulses = TorquePulses(amplitude=pulse, duration=pulse_duration, starts=(_PULSE_AT,))
    initial = dataclasses.replace(resting.initial, alpha=eq.alpha, omega=0.0)
    probe = resting.replace(
        activation=spec, loads=(*resting.loads, pulses), duration=_DURATION, initial=initial, alpha_star=None
    )
    return probe, eq


def _response(time, alpha, eq: ClosedLoopEquilibrium, delays: dict, error: str) -> PulseResponse:
    if error:
        return PulseResponse(delays, float("nan"), float("nan"), float("inf"), False, error)
    dev = np.abs(alpha - eq.alpha)
    early = float(dev[(time >= _EARLY[0]) & (time <= _EARLY[1])].max())
    late = float(dev[(time >= _LATE[0]) & (time <= _LATE[1])].max())
    ratio = late / early if early > 0.0 else (0.0 if late == 0.0 else float("inf"))
    return PulseResponse(delays, early, late, ratio, ratio <= 0.5 or late < NOISE, "")


def pulse_responses(
    scenario, delay_sets, *, k_comp_activations=None, pulse=0.01, pulse_duration=0.02, at=None
) -> list[PulseResponse]:
    """The protocol run once per entry of ``delay_sets`` (each ``{path: seconds}``), in a batch."""
    from antagonist.engine.batch import run_variants

    probe, eq = probe_scenario(scenario, pulse=pulse, pulse_duration=pulse_duration, at=at)
    variants, sets = [], []
    for delays in delay_sets:
        variants.append(with_delays(probe, delays, k_comp_activations))
        sets.append(dict(delays))
    runs = run_variants(variants, ["alpha"], threads=1)
    return [
        _response(time, None if signals is None else signals["alpha"], eq, d, error)
        for (time, signals, error), d in zip(runs, sets, strict=True)
    ]


def simulated_onset(
    scenario,
    paths=("spindle", "load", "stiffness", "efferent"),
    *,
    max_delay: float = MAX_DELAY,
    k_comp_activations=None,
    pulse: float = 0.01,
    pulse_duration: float = 0.02,
    at=None,
    batch: int = 8,
):
    """The smallest delay of ``paths`` (all the same, whole samples from 0) at which the response stops decaying.

    Returns (onset [s] or NaN if every delay up to ``max_delay`` decays, the responses simulated).
    """
    paths = tuple(paths)
    if not paths or any(p not in DELAY_PATHS for p in paths):
        raise ValidationError("paths", f"must name some of {', '.join(DELAY_PATHS)}, got {paths!r}")
    period = 1.0 / resting_scenario(scenario).activation.options.sample_rate
    top = int(np.floor(max_delay / period + 1e-9))
    responses = []
    for start in range(0, top + 1, batch):
        sets = [dict.fromkeys(paths, d * period) for d in range(start, min(top, start + batch - 1) + 1)]
        chunk = pulse_responses(
            scenario, sets, k_comp_activations=k_comp_activations, pulse=pulse, pulse_duration=pulse_duration, at=at
        )
        responses += chunk
        for d, r in zip(range(start, start + len(chunk)), chunk, strict=True):
            if not r.decays:
                return d * period, responses
    return float("nan"), responses
