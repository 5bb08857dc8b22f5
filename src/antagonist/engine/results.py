"""What a run returns: :class:`SimulationResult`, and its one-screen :class:`RunSummary`."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from antagonist.inputs.loads import load_onsets
from antagonist.outputs import atomic_open, atomic_path, write_text

__all__ = [
    "SIGNAL_LONG_NAMES",
    "SIGNAL_UNITS",
    "SUMMARY_UNITS",
    "PhaseSummary",
    "RunSummary",
    "SimulationResult",
    "flat_fields",
    "limit_excursions",
    "settling_time",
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

#: Unit of each field of :meth:`RunSummary.as_dict` and of its phases (those without one
#: are dimensionless or text).
SUMMARY_UNITS = {
    "duration": "s",
    "final_alpha": "rad",
    "final_omega": "rad/s",
    "alpha_min": "rad",
    "alpha_min_time": "s",
    "alpha_max": "rad",
    "alpha_max_time": "s",
    "omega_max_abs": "rad/s",
    "target": "rad",
    "band": "rad",
    "final_swing": "rad",
    "final_swing_window": "s",
    "limit_max_penetration": "rad",
    "limit_contact_time": "s",
    "stiffness_min": "Nm/rad",
    "stiffness_max": "Nm/rad",
    "adaptation_max": "Nm/rad",
    "start": "s",
    "end": "s",
    "settled_at": "s",
    "peak_deviation": "rad",
    "k_star_max": "Nm/rad",
    "k_star_s_max": "Nm/rad",
}

#: Band around the target angle used for settling [rad].
SETTLING_BAND = 0.02
#: How long the deviation must stay in the band before the end of the record to count as settled [s].
SETTLING_DWELL = 0.2


def limit_excursions(alpha: np.ndarray, joint) -> tuple[int, np.ndarray]:
    """Entries into a joint stop, and the penetration past the working range [rad] at each sample."""
    pen = np.maximum(alpha - joint.alpha_max, 0) + np.maximum(joint.alpha_min - alpha, 0)
    touching = pen > 0
    return int(np.count_nonzero(touching[1:] & ~touching[:-1]) + int(touching[0])), pen


def settling_time(
    time: np.ndarray, deviation: np.ndarray, band: float = SETTLING_BAND, dwell: float = SETTLING_DWELL
) -> float | None:
    """The first time from which |deviation| stays within ``band`` to the end of the record.

    None if it never does, or only in the last ``dwell`` seconds (too short to call settled).
    """
    outside = np.flatnonzero(np.abs(deviation) > band)
    if outside.size == 0:
        return float(time[0])
    if outside[-1] == deviation.size - 1:
        return None
    settled = float(time[outside[-1] + 1])
    return settled if time[-1] - settled >= dwell else None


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
            np.savetxt(fh, data, delimiter=",", fmt="%.12g")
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


@dataclass(frozen=True)
class PhaseSummary:
    """One phase of a run, from one load onset to the next.

    ``settled_at`` is the first time from which the deviation stays within the settling
    band until the phase ends (None: never); ``peak_deviation`` the largest deviation. The
    deviation is |α − α*| in open loop and the controller's |e| in closed loop, where the
    phase also reports the largest K* and K*_S [Nm/rad].
    """

    start: float
    end: float
    settled_at: float | None
    peak_deviation: float
    k_star_max: float | None = None
    k_star_s_max: float | None = None


@dataclass(frozen=True)
class RunSummary:
    """The numbers a user wants first from a run."""

    name: str
    description: str
    params: str
    duration: float
    closed_loop: bool
    final_alpha: float
    final_omega: float
    alpha_min: float
    alpha_min_time: float
    alpha_max: float
    alpha_max_time: float
    omega_max_abs: float
    target: float | None
    band: float
    phases: tuple[PhaseSummary, ...]
    final_swing: float
    final_swing_window: float
    limit_contacts: int
    limit_max_penetration: float
    limit_contact_time: float
    stiffness_min: float
    stiffness_max: float
    gains: str | None
    adaptation_gain: float | None
    adaptation_max: float | None
    saturated_fraction: float
    wall_time: float

    @classmethod
    def of(cls, res: SimulationResult, band: float = SETTLING_BAND) -> RunSummary:
        sc = res.scenario
        t, alpha = res.time, res.alpha
        closed = "error" in res.signals
        target = sc.alpha_star
        dev = np.abs(res.error) if closed else np.abs(alpha - (target if target is not None else alpha[-1]))
        onsets = set(load_onsets(sc.loads))
        if closed:  # reference changes start phases too (Fig. 7's stiffness step, Fig. 8's hold)
            onsets |= {p.start for ref in (sc.activation.position, sc.activation.stiffness) for p in ref.pieces}
        edges = [0.0, *sorted(s for s in onsets if 0 < s < sc.duration), sc.duration]
        phases = []
        for a, b in itertools.pairwise(edges):
            m = (t >= a) & ((t < b) if b < sc.duration else (t <= b))
            if not m.any():
                continue
            tt, dd = t[m], dev[m]
            settled = settling_time(tt, dd, band)
            extra = (
                {"k_star_max": float(res.k_star[m].max()), "k_star_s_max": float(res.k_star_s[m].max())}
                if (closed)
                else {}
            )
            phases.append(PhaseSummary(float(a), float(b), settled, float(dd.max()), **extra))
        window = min(1.0, sc.duration / 5)
        last = t >= t[-1] - window
        pj = sc.plant.joint
        contacts, pen = limit_excursions(alpha, pj)
        touching = pen > 0
        dt = np.diff(t, append=t[-1])
        saturated = (res.a1 >= 1.0) | (res.a2 >= 1.0)
        spec = sc.activation if closed else None
        return cls(
            name=sc.name,
            description=sc.description,
            params=sc.params_label,
            duration=sc.duration,
            closed_loop=closed,
            final_alpha=float(alpha[-1]),
            final_omega=float(res.omega[-1]),
            alpha_min=float(alpha.min()),
            alpha_min_time=float(t[np.argmin(alpha)]),
            alpha_max=float(alpha.max()),
            alpha_max_time=float(t[np.argmax(alpha)]),
            omega_max_abs=float(np.abs(res.omega).max()),
            target=target,
            band=band,
            phases=tuple(phases),
            final_swing=float(np.ptp(alpha[last])),
            final_swing_window=float(window),
            limit_contacts=contacts if pj.limits.enabled else 0,
            limit_max_penetration=float(pen.max()),
            limit_contact_time=float(dt[touching].sum()),
            stiffness_min=float(res.stiffness.min()),
            stiffness_max=float(res.stiffness.max()),
            gains=spec.gains_label if spec else None,
            adaptation_gain=spec.gains.c_s if spec else None,
            adaptation_max=float(res.k_star_s.max()) if closed else None,
            saturated_fraction=float(np.mean(saturated)),
            wall_time=float(res.info.get("wall_time", float("nan"))),
        )

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in ("phases", "wall_time")}
        d["phases"] = [vars(p) for p in self.phases]
        return d

    def text(self) -> str:
        """A one-screen plain-text summary."""
        row = "  {:<15} {}".format
        lines = [
            f"{self.name}: {self.description}" if self.description else self.name,
            row(
                "parameters",
                f"{self.params}"
                + (f"; gains {self.gains}" if self.gains else "")
                + f"; {self.duration:g} s simulated in {self.wall_time:.2f} s",
            ),
            row("final state", f"alpha = {self.final_alpha:+.4f} rad, omega = {self.final_omega:+.4f} rad/s"),
            row(
                "alpha range",
                f"{self.alpha_min:+.4f} rad (t = {self.alpha_min_time:.3f} s) to "
                f"{self.alpha_max:+.4f} rad (t = {self.alpha_max_time:.3f} s)",
            ),
            row("max |omega|", f"{self.omega_max_abs:.3f} rad/s"),
            row("stiffness K", f"{self.stiffness_min:.3f} to {self.stiffness_max:.3f} Nm/rad"),
        ]
        if self.closed_loop:
            lines.append(
                row(
                    "adaptation",
                    f"K*_S up to {self.adaptation_max:.4g} Nm/rad (c_S = {self.adaptation_gain:g}"
                    f", gains '{self.gains}')",
                )
            )
            lines.append(row("saturation", f"a1 or a2 at 1 in {100 * self.saturated_fraction:.1f} % of the samples"))
            lines.append(row("phases", f"position error |e| (settled: within ±{self.band:g} rad for good):"))
        else:
            ref = f"{self.target:+.4f} rad (alpha_star)" if self.target is not None else "the final angle"
            lines.append(row("settling", f"within ±{self.band:g} rad of {ref}:"))
        for p in self.phases:
            when = f"settled at t = {p.settled_at:.3f} s" if p.settled_at is not None else "not settled"
            what = "|e|" if self.closed_loop else "|alpha - target|"
            text = f"    {p.start:7.3f}-{p.end:<7.3f} s  {when:<26} peak {what} = {p.peak_deviation:.4f} rad"
            if p.k_star_max is not None:
                text += f", max K* = {p.k_star_max:.3f} Nm/rad"
            lines.append(text)
        lines.append(
            row(
                "final swing",
                f"peak-to-peak alpha over the last {self.final_swing_window:g} s: {self.final_swing:.4f} rad",
            )
        )
        if self.limit_contacts:
            limits = (
                f"{self.limit_contacts} contact(s), {self.limit_contact_time:.3f} s in contact, "
                f"deepest {self.limit_max_penetration:.4f} rad past the range"
            )
        elif self.limit_max_penetration > 0:
            limits = f"off; the lever left the range by up to {self.limit_max_penetration:.4f} rad"
        else:
            limits = "no contact"
        lines.append(row("joint limits", limits))
        return "\n".join(lines)
