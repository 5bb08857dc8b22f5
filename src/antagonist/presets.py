"""Named parameter sets of the plant.

``paper``
    Every value as printed in Tables 1 and 2, gravity on, hard stops on.
``calibrated``
    The paper preset with one change: V_max of both muscles (tied, one value) fitted so
    that the maximal viscosity at full co-activation and low velocity over the working
    range equals Table 1's B_max = 4 Nms/rad. It is computed, not typed in::

        calibrate(preset("paper"), {"max_viscosity": 4.0},
                  free=[("extensor.v_max", "flexor.v_max")])

    which gives V_max ≈ 9.26 m/s (MODEL.md 5.2). Everything else equals ``paper``.
"""

from __future__ import annotations

import functools

from .calibration import calibrate
from .errors import ValidationError
from .paper import TABLE_1, TABLE_2, WORKING_RANGE
from .parameters import JointParams, MuscleParams, PlantParams

__all__ = ["PRESETS", "calibrated_plant", "paper_plant", "preset"]

#: Targets and free parameters of the ``calibrated`` preset.
CALIBRATION = {"targets": {"max_viscosity": TABLE_1["B_max"]}, "free": [("extensor.v_max", "flexor.v_max")]}


def paper_plant() -> PlantParams:
    """The plant with every value as printed (Tables 1 and 2, section 2.1)."""
    joint = JointParams(
        radius=TABLE_1["r"],
        inertia=TABLE_1["J"],
        mass=TABLE_1["m"],
        length=TABLE_1["l"],
        alpha_min=WORKING_RANGE[0],
        alpha_max=WORKING_RANGE[1],
    )
    return PlantParams(joint=joint, extensor=MuscleParams(**TABLE_2["M1"]), flexor=MuscleParams(**TABLE_2["M2"]))


@functools.cache
def calibrated_plant() -> PlantParams:
    """The paper plant with V_max fitted to Table 1's B_max (see the module docstring)."""
    fit = calibrate(paper_plant(), **CALIBRATION)
    if not fit.success:  # pragma: no cover - would mean the model changed
        raise RuntimeError(f"calibration of the 'calibrated' preset failed: {fit.message}")
    return fit.plant


PRESETS = {"paper": paper_plant, "calibrated": calibrated_plant}


def preset(name: str) -> PlantParams:
    """The named plant parameter set: ``"paper"`` or ``"calibrated"``."""
    try:
        return PRESETS[name]()
    except (KeyError, TypeError):
        raise ValidationError("params", f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}") from None
