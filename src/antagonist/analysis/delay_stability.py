"""Stability of the sampled closed loop with reflex-loop delays, predicted from its linearisation.

The closed loop is a sampled-data system: at each controller sample t_k the controller
reads its (delayed) measurements and sends a command, which reaches the muscles
``delay_efferent`` later and is held until the next sample. With every delay a whole
number d of samples, the loop is a finite-dimensional discrete-time system whose state
at t_k is

* the plant's state x_k (α, ω; with activation dynamics also a1, a2);
* the controller's memory (the PI integral, the previous error, the previous command);
* the delay lines: (α, ω) of the last max(d_spindle, d_stiffness) samples, the commands
  of the last samples the efferent delay (and a ``delayed`` K_comp) needs, and, with
  activation dynamics and ``k_comp_activations = "delayed"``, the activations of the
  last d_stiffness samples: each a shift register.

Linearised at the closed loop's equilibrium at rest
(:func:`~antagonist.analysis.closed_loop.closed_loop_equilibrium`), one sample maps
z_k to z_(k+1) = M z_k with

* the plant's exact zero-order-hold discretisation over one sample T: x_(k+1) = Φ x_k + Γ u_k
  with [[Φ, Γ], [0, I]] = exp([[A, B], [0, 0]] T) and (A, B) of
  :func:`~antagonist.analysis.linear_system.linearize_system` (the mean viscosity at ω = 0);
* the controller's update linearised (:func:`~antagonist.analysis.closed_loop.controller_jacobian`);
* the shift registers.

The loop is asymptotically stable where the spectral radius ρ(M) < 1. The dominant mode
(the eigenvalue z of largest modulus) grows or decays at ln|z| / T [1/s] and oscillates at
|arg z| / (2π T) [Hz]. :func:`delay_margin` scans the delay in whole samples.

The load path (``delay_load``) has no effect here: at rest with the loads off τ_L = 0.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from antagonist.analysis.closed_loop import ClosedLoopEquilibrium, resting_scenario
from antagonist.analysis.delay_loop import DelayedLoop
from antagonist.analysis.dense import eigenvalues
from antagonist.control.controller import DELAY_OPTIONS, K_COMP_ACTIVATIONS, MAX_DELAY
from antagonist.errors import ValidationError

__all__ = ["DELAY_PATHS", "DelayMargin", "DelayStability", "delay_margin", "delay_stability", "with_delays"]

#: The paths :func:`delay_margin` can scan, by short name.
DELAY_PATHS = {name.removeprefix("delay_"): name for name in DELAY_OPTIONS}


@dataclass(frozen=True)
class DelayStability:
    """The delayed sampled closed loop linearised at rest.

    Attributes
    ----------
    delays : dict
        Each path's delay [s] (``spindle``, ``load``, ``stiffness``, ``efferent``).
    k_comp_activations : str
        Which activations the stiffness estimate uses (``ControllerOptions``).
    sample_period : float
        T [s].
    equilibrium : ClosedLoopEquilibrium
    states : int
        Size of the discrete-time state vector (plant, controller memory, delay lines).
    eigenvalues : ndarray of complex
        Of M, by decreasing modulus [-].
    spectral_radius : float
        max |z| [-]; below 1: asymptotically stable.
    dominant_eigenvalue : complex
        The z of largest modulus (the one with Im z >= 0 of a pair).
    growth_rate : float
        ln|z| / T of the dominant mode [1/s]; negative: it decays.
    frequency : float
        |arg z| / (2π T) of the dominant mode [Hz]; 0 for a real mode, 1/(2T) at z < 0.
    stable : bool
        spectral_radius < 1.
    """

    delays: dict
    k_comp_activations: str
    sample_period: float
    equilibrium: ClosedLoopEquilibrium
    states: int
    eigenvalues: np.ndarray
    spectral_radius: float
    dominant_eigenvalue: complex
    growth_rate: float
    frequency: float
    stable: bool


def _samples(options) -> dict:
    return {name.removeprefix("delay_"): options.delay_samples(name) for name in DELAY_OPTIONS}


def _analyse(loop: DelayedLoop, d: dict, source: str) -> DelayStability:
    m = loop.matrix(d, source)
    z = eigenvalues(m).astype(complex)
    z = z[np.lexsort((-z.imag, -np.abs(z)))]
    top = z[0] if z[0].imag >= 0.0 else complex(z[0].real, -z[0].imag)
    rho = float(abs(top))
    with np.errstate(divide="ignore"):
        growth = float(np.log(rho) / loop.period) if rho > 0.0 else -np.inf
    return DelayStability(
        delays={path: d[path] * loop.period for path in DELAY_PATHS},
        k_comp_activations=source,
        sample_period=loop.period,
        equilibrium=loop.eq,
        states=m.shape[0],
        eigenvalues=z,
        spectral_radius=rho,
        dominant_eigenvalue=complex(top),
        growth_rate=growth,
        frequency=float(abs(np.angle(top)) / (2.0 * np.pi * loop.period)),
        stable=rho < 1.0,
    )


def delay_stability(scenario, *, at: float | None = None) -> DelayStability:
    """Spectral radius and dominant mode of the scenario's delayed closed loop at rest.

    Parameters
    ----------
    scenario : Scenario
        Closed loop; its controller's ``delay_*`` options and ``k_comp_activations`` are
        used, its loads left out but tip masses.
    at : float, optional
        When to take the references [s] (default: the end of the run).

    Returns
    -------
    DelayStability
    """
    options = resting_scenario(scenario).activation.options
    return _analyse(DelayedLoop(scenario, at), _samples(options), options.k_comp_activations)


@dataclass(frozen=True)
class DelayMargin:
    """The delay margin along a set of paths, every listed path delayed by the same d.

    Attributes
    ----------
    paths : tuple of str
        The paths scanned (``spindle``, ``load``, ``stiffness``, ``efferent``); the
        others keep the scenario's delays.
    k_comp_activations : str
    sample_period : float
        T [s].
    delays : ndarray
        The delays scanned [s], whole samples from 0.
    unstable_roots : ndarray of int
        At each, the eigenvalues of M on or outside the unit circle (0: stable).
    margin : float
        The largest delay up to which every scanned delay is stable [s]; NaN if the loop
        is unstable without delay.
    critical : float
        The smallest scanned delay that is unstable [s] (margin + T); NaN if none is.
    at_margin, at_critical : DelayStability or None
        The full analysis at those two delays (None where there is none).
    """

    paths: tuple
    k_comp_activations: str
    sample_period: float
    delays: np.ndarray
    unstable_roots: np.ndarray
    margin: float
    critical: float
    at_margin: DelayStability | None
    at_critical: DelayStability | None

    @property
    def critical_frequency(self) -> float:
        """The dominant mode's frequency at the critical delay [Hz] (NaN if none)."""
        return self.at_critical.frequency if self.at_critical is not None else float("nan")


def _source(scenario, k_comp_activations):
    if k_comp_activations is None:
        return resting_scenario(scenario).activation.options.k_comp_activations
    if k_comp_activations not in K_COMP_ACTIVATIONS:
        raise ValidationError(
            "k_comp_activations", f"must be one of {', '.join(K_COMP_ACTIVATIONS)}, got {k_comp_activations!r}"
        )
    return k_comp_activations


def delay_margin(
    scenario,
    paths=("spindle", "load", "stiffness", "efferent"),
    *,
    max_delay: float = MAX_DELAY,
    k_comp_activations: str | None = None,
    stop_at_first: bool = True,
    at: float | None = None,
) -> DelayMargin:
    """Scan the delay of ``paths`` in whole samples from 0 to ``max_delay`` [s].

    Each delay is tested by the argument principle
    (:meth:`~antagonist.analysis.delay_loop.DelayedLoop.unstable_roots`); the margin and
    the critical delay get the full eigenvalue analysis. ``k_comp_activations``
    overrides the scenario's choice. With ``stop_at_first`` the scan ends at the first
    unstable delay.
    """
    paths = tuple(paths)
    unknown = [p for p in paths if p not in DELAY_PATHS]
    if unknown or not paths:
        raise ValidationError("paths", f"must name some of {', '.join(DELAY_PATHS)}, got {paths!r}")
    if isinstance(max_delay, bool) or not isinstance(max_delay, int | float) or not 0.0 <= max_delay <= MAX_DELAY:
        raise ValidationError("max_delay", f"must be in [0, {MAX_DELAY:g}] [s], got {max_delay!r}")
    source = _source(scenario, k_comp_activations)
    loop = DelayedLoop(scenario, at)
    base = _samples(loop.spec.options)
    top = int(np.floor(max_delay / loop.period + 1e-9))
    counts = []
    for d in range(top + 1):
        counts.append(loop.unstable_roots({**base, **dict.fromkeys(paths, d)}, source))
        if stop_at_first and counts[-1]:
            break
    counts = np.array(counts, dtype=int)
    delays = np.arange(counts.size) * loop.period
    unstable = np.flatnonzero(counts > 0)
    first = int(unstable[0]) if unstable.size else -1
    last_stable = counts.size - 1 if first < 0 else first - 1

    def full(d):
        return None if d < 0 else _analyse(loop, {**base, **dict.fromkeys(paths, d)}, source)

    return DelayMargin(
        paths=paths,
        k_comp_activations=source,
        sample_period=loop.period,
        delays=delays,
        unstable_roots=counts,
        margin=float(delays[last_stable]) if last_stable >= 0 else float("nan"),
        critical=float(delays[first]) if first >= 0 else float("nan"),
        at_margin=full(last_stable),
        at_critical=full(first),
    )


def with_delays(scenario, delays: dict, k_comp_activations: str | None = None):
    """``scenario`` with the controller's delays set (``{path: seconds}``) and, if given, the K_comp choice."""
    spec = scenario.activation
    changes = {DELAY_PATHS[path]: float(value) for path, value in delays.items()}
    if k_comp_activations is not None:
        changes["k_comp_activations"] = k_comp_activations
    options = dataclasses.replace(spec.options, **changes)
    return scenario.replace(activation=dataclasses.replace(spec, options=options))
