"""What a run returns: :class:`SimulationResult` (its one-screen :class:`RunSummary` is in
:mod:`antagonist.engine.summary`, and importable from here)."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from antagonist.engine.summary import (
    SETTLING_BAND,
    SUMMARY_UNITS,
    PhaseSummary,
    RunSummary,
    limit_excursions,
    settling_time,
)
from antagonist.outputs import atomic_open, atomic_path, write_text

__all__ = [
    "SETTLING_BAND",
    "SIGNAL_LONG_NAMES",
    "SIGNAL_UNITS",
    "SUMMARY_UNITS",
    "PhaseSummary",
    "RunSummary",
    "SimulationResult",
    "flat_fields",
    "limit_excursions",
    "settling_time",
    "write_columns",
    "write_csv_rows",
]

#: Unit of every recorded signal; per-load torques ``tau_<type>`` are in Nm.
SIGNAL_UNITS = {
    "time": "s",
    "alpha": "rad",
    "omega": "rad/s",
    "a1": "",
    "a2": "",
    "u1": "",
    "u2": "",
    "force_extensor": "N",
    "force_flexor": "N",
    "muscle_torque": "Nm",
    "stiffness": "Nm/rad",
    "viscosity": "Nms/rad",
    "gravity_torque": "Nm",
    "limit_torque": "Nm",
    "load_torque": "Nm",
    "reference": "rad",
    "compliant_reference": "rad",
    "error": "rad",
    "k_star_cns": "Nm/rad",
    "k_star_s": "Nm/rad",
    "k_star": "Nm/rad",
    "k_comp": "Nm/rad",
    "a_alpha1": "",
    "a_alpha2": "",
    "a_k": "",
}

#: A short description of every recorded signal (the ``long_name`` of :meth:`SimulationResult.to_xarray`);
#: per-load torques ``tau_<type>`` are "load torque (<type>)".
SIGNAL_LONG_NAMES = {
    "time": "time",
    "alpha": "joint angle",
    "omega": "joint angular velocity",
    "a1": "extensor (M1) activation",
    "a2": "flexor (M2) activation",
    "u1": "extensor (M1) excitation",
    "u2": "flexor (M2) excitation",
    "force_extensor": "extensor (M1) muscle force",
    "force_flexor": "flexor (M2) muscle force",
    "muscle_torque": "net muscle torque tau (8)",
    "stiffness": "joint stiffness K (9)",
    "viscosity": "joint viscosity B",
    "gravity_torque": "gravity torque tau_G",
    "limit_torque": "joint limit torque",
    "load_torque": "total load torque tau_L",
    "reference": "position reference alpha*",
    "compliant_reference": "compliant position reference alpha* + delta alpha",
    "error": "position error e",
    "k_star_cns": "stiffness reference of the CNS K*_CNS",
    "k_star_s": "adapted stiffness K*_S",
    "k_star": "stiffness reference K*",
    "k_comp": "computed joint stiffness K_comp",
    "a_alpha1": "position command a_alpha1 (extensor)",
    "a_alpha2": "position command a_alpha2 (flexor)",
    "a_k": "stiffness command a_K",
}


def flat_fields(value, prefix: str = "") -> dict[str, Any]:
    """Every leaf field of a (nested) dataclass by its path, e.g. ``{"plant.joint.length": 0.3,
    "loads[0].amplitude": 15.0, ...}``.

    Dataclasses are walked by :func:`dataclasses.fields`, tuples and lists by index
    (``loads[0]``), dicts by key; numpy arrays become lists and anything else (numbers,
    strings, None, enums) is a leaf as it is.
    """
    out: dict[str, Any] = {}
    _flatten(value, prefix, out, 0)
    return out


def _flatten(value, path: str, out: dict, depth: int) -> None:
    if depth > 50:  # a cycle or a hostile nesting: keep the repr
        out[path] = repr(value)
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            _flatten(getattr(value, f.name), f"{path}.{f.name}" if path else f.name, out, depth + 1)
    elif isinstance(value, list | tuple):
        if not value:
            out[path] = []
        for i, item in enumerate(value):
            _flatten(item, f"{path}[{i}]", out, depth + 1)
    elif isinstance(value, dict):
        if not value:
            out[path] = {}
        for key, item in value.items():
            _flatten(item, f"{path}.{key}" if path else str(key), out, depth + 1)
    elif isinstance(value, np.ndarray):
        out[path] = value.tolist()
    elif isinstance(value, np.generic):
        out[path] = value.item()
    else:
        out[path] = value


def _json_leaf(value):
    """A flattened field as JSON: non-finite floats as strings, unknown objects by repr."""
    if isinstance(value, bool) or value is None or isinstance(value, int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, list):
        return [_json_leaf(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _json_leaf(v) for k, v in value.items()}
    return repr(value)


@dataclass(frozen=True)
class SimulationResult:
    """Samples of one run.

    Units: the CSV written by :meth:`to_csv` has bare column names (``time,alpha,...``);
    the unit of each column is in the JSON written beside it (:meth:`write_metadata`,
    its ``units`` entry), in :attr:`units`, and in the ``units`` attribute of each
    variable of :meth:`to_xarray` (with a ``long_name``).

    Like scipy's ``OdeResult``: :attr:`t` is the time, :attr:`y` the state vector (shape
    ``(n_states, n_samples)``, rows in the order of ``info["states"]``, e.g. alpha, omega,
    a1, a2), :attr:`success` is True and :attr:`message` says the run finished (a run
    that fails raises :class:`~antagonist.errors.SimulationError` instead of returning).

    Attributes
    ----------
    time : ndarray, shape (n,)
        Sample times [s].
    signals : dict of str to ndarray
        Every recorded signal, shape (n,) each, in the order of the CSV columns; also
        reachable as attributes (``result.alpha``) and items (``result["alpha"]``).
        ``alpha``, ``omega``: the state; ``a1``, ``a2``: activations; ``muscle_torque``:
        τ (8); ``stiffness``: K (9) at the actual state; ``viscosity``: B at the actual
        state (the ω -> 0⁺ side where ω = 0); ``gravity_torque``, ``limit_torque``;
        ``load_torque``: total τ_L, and ``tau_<type>`` per load.
    units : dict of str to str
        Unit of each signal.
    scenario : Scenario
        What produced it.
    info : dict
        Engine, solver statistics, switch times and wall time.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    scenario: Any
    info: dict = field(default_factory=dict)

    def __getattr__(self, name: str):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(f"{type(self).__name__} has no attribute or signal {name!r}")

    def __getitem__(self, name: str) -> np.ndarray:
        return self.time if name == "time" else self.signals[name]

    @property
    def names(self) -> list[str]:
        """Column names: ``time`` then every signal."""
        return ["time", *self.signals]

    def unit(self, name: str) -> str:
        return self.units.get(name, "Nm" if name.startswith("tau_") else "")

    def long_name(self, name: str) -> str:
        """A short description of a signal ("joint angle", "joint stiffness K (9)")."""
        if name in SIGNAL_LONG_NAMES:
            return SIGNAL_LONG_NAMES[name]
        if name.startswith("tau_"):
            return f"load torque ({name[4:]})"
        return self._state_docs().get(name, name)

    def _state_docs(self) -> dict[str, str]:
        """The docs of the run's state declarations (a custom part's states included)."""
        try:
            from antagonist.engine.prepare import system_layout

            return {s.name: s.doc for s in system_layout(self.scenario).states if s.doc}
        except Exception:  # a scenario the layout cannot describe: the names will do
            return {}

    @property
    def t(self) -> np.ndarray:
        """The sample times [s] (scipy's ``OdeResult.t``)."""
        return self.time

    @property
    def y(self) -> np.ndarray:
        """The state vector at each sample, shape ``(n_states, n_samples)``, rows in the order
        of ``info["states"]`` (scipy's ``OdeResult.y``)."""
        states = self.info.get("states") or [n for n in ("alpha", "omega", "a1", "a2") if n in self.signals]
        return np.vstack([self.signals[name] for name in states])

    @property
    def success(self) -> bool:
        """Always True: a run that fails raises instead of returning a result."""
        return True

    @property
    def message(self) -> str:
        return "the run finished"

    def scenario_attrs(self) -> dict[str, str]:
        """The scenario as netCDF-ready attributes: name, description, params_label and
        ``scenario_fields``, a JSON object of every field by its path."""
        sc = self.scenario
        fields = {k: _json_leaf(v) for k, v in flat_fields(sc).items()}
        return {
            "scenario": str(sc.name),
            "description": str(sc.description),
            "params_label": str(sc.params_label),
            "scenario_fields": json.dumps(fields),
        }

    def to_xarray(self):
        """The samples as an xarray Dataset.

        One variable per signal on the ``time`` coordinate (units "s"), each with the
        attributes ``units`` and ``long_name``; the Dataset's attributes hold the scenario
        (:meth:`scenario_attrs`), the engine and the state names, strings and numbers only,
        so that :meth:`to_netcdf` can write them.
        """
        import xarray as xr

        data = {
            name: ("time", values, {"units": self.unit(name), "long_name": self.long_name(name)})
            for name, values in self.signals.items()
        }
        time = ("time", self.time, {"units": "s", "long_name": "time"})
        attrs = self.scenario_attrs()
        attrs["engine"] = str(self.info.get("engine", ""))
        attrs["states"] = ", ".join(self.info.get("states", []))
        return xr.Dataset(data, coords={"time": time}, attrs=attrs)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write :meth:`to_xarray` as NetCDF (HDF5), atomically (see :meth:`to_csv`)."""
        path = Path(path)
        ds = self.to_xarray()
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
        return path

    def to_dataframe(self):
        """The samples as a pandas DataFrame indexed by time; units in ``df.attrs["units"]``."""
        import pandas as pd

        df = pd.DataFrame(self.signals, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = {name: self.unit(name) for name in self.names}
        return df

    def to_csv(self, path: str | Path) -> Path:
        """Write the samples as CSV (header: column names; 12 significant digits).

        Written atomically (:mod:`antagonist.outputs`): a failed or interrupted write
        leaves the previous file, if any, and no temporary file.
        """
        path = Path(path)
        data = np.column_stack([self.time, *self.signals.values()])
        with atomic_open(path) as fh:
            fh.write(",".join(self.names) + "\n")
            write_csv_rows(fh, data)
        return path

    def summary(self) -> RunSummary:
        return RunSummary.of(self)

    def metadata(self) -> dict:
        """Units, engine information and the summary, JSON-ready."""
        info = {k: v for k, v in self.info.items() if k != "wall_time"}
        return {
            "scenario": self.scenario.name,
            "description": self.scenario.description,
            "params": self.scenario.params_label,
            "units": {n: self.unit(n) for n in self.names},
            "info": info,
            "summary": self.summary().as_dict(),
        }

    def write_metadata(self, path: str | Path) -> Path:
        """Write :meth:`metadata` as indented JSON, atomically (see :meth:`to_csv`)."""
        return write_text(path, json.dumps(_jsonable(self.metadata()), indent=2) + "\n")


#: The format of every CSV value: 12 significant digits (``%g``: ``nan``, ``inf``, ``-0``).
CSV_FORMAT = "%.12g"
#: Rows formatted per write by :func:`write_csv_rows`.
CSV_BLOCK_ROWS = 1024


def write_csv_rows(fh, data: np.ndarray) -> None:
    """Write the rows of the 2-D float array ``data`` to the text file ``fh`` as CSV lines.

    The bytes are those of ``np.savetxt(fh, data, delimiter=",", fmt=CSV_FORMAT)``, which
    formats each row with one ``%`` over a tuple of numpy floats; here one ``%`` formats a
    block of :data:`CSV_BLOCK_ROWS` rows at once, over the same values as Python floats
    (the same ``%g`` conversion), in about two thirds of the time.
    """
    data = np.asarray(data, dtype=float)
    if data.ndim != 2:
        raise ValueError(f"write_csv_rows needs a 2-D array, got shape {data.shape}")
    line = ",".join([CSV_FORMAT] * data.shape[1]) + "\n"
    for start in range(0, data.shape[0], CSV_BLOCK_ROWS):
        block = data[start : start + CSV_BLOCK_ROWS]
        fh.write((line * block.shape[0]) % tuple(block.ravel().tolist()))


def write_columns(path: Path, columns: dict[str, np.ndarray]) -> Path:
    """Equal-length columns as CSV (12 significant digits, the bytes of ``np.savetxt``), written atomically."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with atomic_open(path) as fh:
        fh.write(",".join(names) + "\n")
        write_csv_rows(fh, data)
    return path


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value
