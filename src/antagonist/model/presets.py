"""Named parameter sets of the plant.

``paper``
    Every value as printed in Tables 1 and 2, gravity on, hard stops on.
``calibrated``
    The paper preset with one change: V_max of both muscles (tied, one value) fitted so
    that the maximal viscosity at full co-activation and low velocity over the working
    range equals Table 1's B_max = 4 Nms/rad. It is computed, not typed in::

        calibrate(preset("paper"), {"max_viscosity": 4.0},
                  free=[("extensor.v_max", "flexor.v_max")])

    which gives V_max ≈ 9.26 m/s (MODEL.md 5.2). Everything else equals ``paper``. The
    result is cached on disk after the first fit (see :func:`calibrated_plant`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from pathlib import Path

from antagonist._version import __version__
from antagonist.analysis.calibration import METRICS, calibrate
from antagonist.errors import ValidationError
from antagonist.model.paper import TABLE_1, TABLE_2
from antagonist.model.parameters import JointParams, MuscleParams, PlantParams, get_path

__all__ = ["PRESETS", "calibrated_plant", "paper_plant", "preset"]

#: Targets and free parameters of the ``calibrated`` preset.
CALIBRATION = {"targets": {"max_viscosity": TABLE_1["B_max"]}, "free": [("extensor.v_max", "flexor.v_max")]}


def paper_plant() -> PlantParams:
    """The plant with every value as printed (Tables 1 and 2, section 2.1)."""
    # JointParams' defaults are Table 1 and the working range of section 2.1.
    return PlantParams(
        joint=JointParams(), extensor=MuscleParams(**TABLE_2["M1"]), flexor=MuscleParams(**TABLE_2["M2"])
    )


@functools.cache
def calibrated_plant() -> PlantParams:
    """The paper plant with V_max fitted to Table 1's B_max (see the module docstring).

    The fit's result is kept in a small on-disk cache (:func:`_cache_file`), keyed by the
    paper parameters, the calibration targets and the package version, because the fit
    needs scipy.optimize, whose import alone takes 0.4 s; a cached result is checked against
    its target before it is used, and refitted if it misses.
    """
    paper = paper_plant()
    key = hashlib.sha256(repr((paper, CALIBRATION, __version__)).encode()).hexdigest()
    cached = _read_cache().get(key)
    if cached is not None:
        try:
            plant = paper.replace(cached)
            if all(abs(METRICS[name](plant) / target - 1) < 1e-9 for name, target in CALIBRATION["targets"].items()):
                return plant
        except (ValidationError, TypeError, ValueError):
            pass
    fit = calibrate(paper, **CALIBRATION)
    if not fit.success:  # pragma: no cover - would mean the model changed
        raise RuntimeError(f"calibration of the 'calibrated' preset failed: {fit.message}")
    values = {path: float(get_path(fit.plant, path)) for group in CALIBRATION["free"] for path in group}
    _write_cache({**_read_cache(), key: values})
    return fit.plant


def _cache_file() -> Path:
    """``$ANTAGONIST_CACHE_DIR`` or ``$XDG_CACHE_HOME/antagonist`` (default ``~/.cache/antagonist``)."""
    root = os.environ.get("ANTAGONIST_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "antagonist"
    )
    return Path(root) / "presets.json"


def _read_cache() -> dict:
    try:
        data = json.loads(_cache_file().read_text(encoding="utf-8"))
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def _write_cache(data: dict) -> None:
    path = _cache_file()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
        tmp.write_text(json.dumps(data, indent=1), encoding="utf-8")
        tmp.replace(path)
    except OSError:  # a read-only home: the preset is simply refitted next time
        pass


PRESETS = {"paper": paper_plant, "calibrated": calibrated_plant}


def preset(name: str) -> PlantParams:
    """The named plant parameter set: ``"paper"`` or ``"calibrated"``."""
    try:
        return PRESETS[name]()
    except (KeyError, TypeError):
        raise ValidationError("params", f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}") from None
