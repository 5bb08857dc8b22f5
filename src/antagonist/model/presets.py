"""Named parameter sets of the plant.

``paper``
    Every value as printed in Tables 1 and 2, gravity on, hard stops on.
``calibrated``
    The paper preset with one change: V_max of both muscles (tied, one value) fitted so
    that the maximal viscosity at full co-activation and low velocity over the working
    range equals Table 1's B_max = 4 Nms/rad (MODEL.md 5.2)::

        calibrate(preset("paper"), {"max_viscosity": 4.0},
                  free=[("extensor.v_max", "flexor.v_max")])

    gives V_max = 9.264345909447941 m/s. That value is stored here (:data:`CALIBRATED_V_MAX`)
    rather than refitted when the preset is asked for, so that looking up a preset never
    runs an optimiser or touches a disk cache; ``tests/test_presets.py`` re-runs the fit
    and checks that it still lands on the stored value. Everything else equals ``paper``.
"""

from __future__ import annotations

import functools

from antagonist.errors import ValidationError
from antagonist.model.paper import TABLE_1, TABLE_2
from antagonist.model.parameters import JointParams, MuscleParams, PlantParams

__all__ = ["CALIBRATED_V_MAX", "CALIBRATION", "PRESETS", "calibrated_plant", "paper_plant", "preset"]

#: Targets and free parameters of the ``calibrated`` preset (:func:`antagonist.calibrate`'s arguments).
CALIBRATION = {"targets": {"max_viscosity": TABLE_1["B_max"]}, "free": [("extensor.v_max", "flexor.v_max")]}

#: V_max [m/s] of both muscles in the ``calibrated`` preset: the result of the fit above
#: (``calibrate(paper_plant(), **CALIBRATION)``), written with all its digits.
CALIBRATED_V_MAX = 9.264345909447941


# The presets are frozen (immutable all the way down), so one instance of each serves every
# caller: building and validating one took 0.6 ms, paid by every scenario file read (a
# sweep of 10,000 points read 10,000).
@functools.cache
def paper_plant() -> PlantParams:
    """The plant with every value as printed (Tables 1 and 2, section 2.1)."""
    # JointParams' defaults are Table 1 and the working range of section 2.1.
    return PlantParams(
        joint=JointParams(), extensor=MuscleParams(**TABLE_2["M1"]), flexor=MuscleParams(**TABLE_2["M2"])
    )


@functools.cache
def calibrated_plant() -> PlantParams:
    """The paper plant with V_max set to the fit of Table 1's B_max (see the module docstring)."""
    return paper_plant().replace({"extensor.v_max": CALIBRATED_V_MAX, "flexor.v_max": CALIBRATED_V_MAX})


PRESETS = {"paper": paper_plant, "calibrated": calibrated_plant}


def preset(name: str) -> PlantParams:
    """The named plant parameter set: ``"paper"`` or ``"calibrated"``."""
    try:
        return PRESETS[name]()
    except (KeyError, TypeError):
        raise ValidationError("params", f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}") from None
