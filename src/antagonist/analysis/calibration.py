"""Fitting plant parameters to target joint properties (how the ``calibrated`` preset is made).

The paper says its muscle parameters were "selected ... based on the values of elbow
joint stiffness and viscosity" of Table 1 (K_max = 35 Nm/rad, B_max = 4 Nms/rad), but
with the printed V_max = 150 m/s the model's B_max is 0.25 Nms/rad (MODEL.md 5.2).
:func:`calibrate` fits any free parameters (key paths, optionally tied together) to any
targets among :data:`METRICS` by least squares; the ``calibrated`` preset is one call of
it, and anyone can re-run it with other targets or free parameters.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from antagonist.errors import ValidationError
from antagonist.model.joint import joint_stiffness, joint_viscosity
from antagonist.model.parameters import PlantParams, get_path, replace_path
from antagonist.validation import Bounds, check_activation, check_number

__all__ = ["METRICS", "CalibrationResult", "calibrate", "max_stiffness", "max_viscosity"]

_GRID = 2001


def _maximise_over_range(fn: Callable[[np.ndarray], np.ndarray], plant: PlantParams):
    """Max of ``fn(alpha)`` over the working range: a dense grid, then two zooms around its best point.

    Each zoom evaluates 201 points over the two grid cells around the best one, so the
    maximiser is located to (range / 2000) / 100² ≈ 5e-8 rad with three vectorised calls;
    the range's ends are grid points (the maxima of Table 1's quantities sit there).
    ``scipy.optimize.minimize_scalar(method="bounded")`` is no substitute: it never
    evaluates the ends, so it misses those maxima (K_max by 1.6e-6 relative at its default
    tolerance, 1e-8 at xatol = 1e-10), and it finds a local maximum only.
    """
    lo, hi = plant.joint.alpha_min, plant.joint.alpha_max
    grid = np.linspace(lo, hi, _GRID)
    for _ in range(3):
        values = fn(grid)
        i = int(np.argmax(values))
        best = (float(values[i]), float(grid[i]))
        grid = np.linspace(grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)], 201)
    return best


def max_stiffness(plant: PlantParams, activation: float = 1.0) -> tuple[float, float]:
    """Largest K (9) over the working range at ω = 0 and co-activation a1 = a2 = ``activation``.

    Returns
    -------
    (K_max [Nm/rad], alpha at the maximum [rad])
    """
    a = float(check_activation("activation", activation))
    return _maximise_over_range(lambda x: joint_stiffness(plant, x, 0.0, a, a), plant)


def max_viscosity(plant: PlantParams, activation: float = 1.0) -> tuple[float, float]:
    """Largest B over the working range at co-activation ``activation`` and "low velocity".

    Low velocity is read as ω -> 0; since B jumps at ω = 0 the larger of the two one-sided
    values is taken at each angle (with Table 2 that is the ω -> 0⁻ side).

    Returns
    -------
    (B_max [Nms/rad], alpha at the maximum [rad])
    """
    a = float(check_activation("activation", activation))

    def both_sides(x):
        return np.maximum(
            joint_viscosity(plant, x, 0.0, a, a, side=1.0), joint_viscosity(plant, x, 0.0, a, a, side=-1.0)
        )

    return _maximise_over_range(both_sides, plant)


#: Target quantities :func:`calibrate` can fit, each ``f(plant) -> value``.
METRICS: dict[str, Callable[[PlantParams], float]] = {
    "max_stiffness": lambda plant: max_stiffness(plant)[0],
    "max_viscosity": lambda plant: max_viscosity(plant)[0],
}


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    plant : PlantParams
        The fitted plant.
    values : dict
        Fitted value of each free parameter group (keyed by its first key path).
    achieved : dict
        Each target metric evaluated on the fitted plant.
    targets : dict
        The targets asked for.
    success : bool
        Whether the optimiser converged and every target is met to 1e-6 relative.
    message : str
        The optimiser's message.
    """

    plant: PlantParams
    values: dict
    achieved: dict
    targets: dict
    success: bool
    message: str


def calibrate(
    plant: PlantParams, targets: Mapping[str, float], free: Sequence[str | Sequence[str]]
) -> CalibrationResult:
    """Fit free plant parameters so that joint metrics reach their targets.

    Parameters
    ----------
    plant : PlantParams
        Starting point; parameters not listed in ``free`` stay as they are.
    targets : mapping
        Metric name (a key of :data:`METRICS`) -> target value, e.g.
        ``{"max_viscosity": 4.0}`` [Nms/rad] or ``{"max_stiffness": 35.0, "max_viscosity": 4.0}``.
    free : sequence
        Free parameters as key paths (``"extensor.f_max"``); a tuple of key paths is one
        parameter shared by all of them (``("extensor.v_max", "flexor.v_max")``).
        Positive parameters are fitted on a log scale.

    Returns
    -------
    CalibrationResult

    Examples
    --------
    >>> from antagonist import preset
    >>> fit = calibrate(preset("paper"), {"max_viscosity": 4.0},
    ...                 free=[("extensor.v_max", "flexor.v_max")])
    >>> round(fit.values["extensor.v_max"], 2)
    9.26
    """
    if not targets:
        raise ValidationError("targets", "must name at least one metric")
    for name, value in targets.items():
        if name not in METRICS:
            raise ValidationError(f"targets.{name}", f"unknown metric; choose from {', '.join(METRICS)}")
        check_number(f"targets.{name}", value, Bounds(gt=0.0))
    groups = [(g,) if isinstance(g, str) else tuple(g) for g in free]
    if not groups or any(not g for g in groups):
        raise ValidationError("free", "must list at least one key path")
    start = []
    for g in groups:
        values = {get_path(plant, p) for p in g}  # raises on unknown paths
        start.append(float(get_path(plant, g[0])))
        if len(values) > 1:
            raise ValidationError("free", f"tied parameters {g} start from different values {values}")
    log_scale = [x > 0 for x in start]
    x0 = np.array([np.log(x) if log else x for x, log in zip(start, log_scale, strict=True)])

    def build(x):
        out = plant
        for g, xi, log in zip(groups, x, log_scale, strict=True):
            for p in g:
                out = replace_path(out, p, float(np.exp(xi) if log else xi))
        return out

    names = list(targets)

    def residuals(x):
        try:
            candidate = build(x)
        except ValidationError:
            return np.full(len(names), 1e6)
        return np.array([METRICS[n](candidate) / targets[n] - 1.0 for n in names])

    from scipy import optimize

    fit = optimize.least_squares(
        residuals, x0, method="trf", x_scale=1.0, diff_step=1e-7, xtol=1e-14, ftol=1e-14, gtol=1e-14
    )
    fitted = build(fit.x)
    achieved = {n: METRICS[n](fitted) for n in names}
    met = all(abs(achieved[n] / targets[n] - 1.0) < 1e-6 for n in names)
    return CalibrationResult(
        plant=fitted,
        values={g[0]: float(get_path(fitted, g[0])) for g in groups},
        achieved=achieved,
        targets=dict(targets),
        success=bool(fit.success and met),
        message=str(fit.message),
    )
