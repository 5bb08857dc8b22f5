"""Excitations from a recorded time series: a CSV file of u(t) read into an :class:`ActivationSchedule`.

The file has a header line and one row per sample: a time column and one column per
muscle (by default ``time``, ``a1``, ``a2``; ``u1``, ``u2`` are taken for ``a1``, ``a2``;
other names through ``columns``). Samples become the schedule's knots; between them the
excitation is interpolated linearly (the default here) or held. Without activation
dynamics the schedule is the activations themselves, with them the excitations u that
drive a (:mod:`antagonist.model.activation_dynamics`). Every value is checked: times
finite and strictly increasing from ≥ 0, excitations in [0, 1]; an error names the file,
the row (1 = the first line after the header) and the column.

In a scenario (docs/scenarios.md)::

    [activation]
    file = "emg.csv"            # relative to the scenario file's folder
    interpolation = "linear"    # or "step"
    columns = { time = "t", a1 = "triceps", a2 = "biceps" }   # optional
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from antagonist.errors import ValidationError
from antagonist.inputs.schedule import ActivationSchedule

__all__ = ["DEFAULT_COLUMNS", "MAX_ROWS", "read_recorded_excitations"]

#: The columns looked up by default, each with the header names taken for it, in order.
DEFAULT_COLUMNS = {"time": ("time", "t"), "a1": ("a1", "u1"), "a2": ("a2", "u2")}

#: The most samples a file may hold (a 1 kHz recording of 10 minutes).
MAX_ROWS = 600_000


def _column(header: list[str], role: str, columns: dict | None, key: str, path: Path) -> int:
    names = (columns[role],) if columns and role in columns else DEFAULT_COLUMNS[role]
    for name in names:
        if name in header:
            return header.index(name)
    wanted = " or ".join(repr(n) for n in names)
    raise ValidationError(key, f"{path.name}: no column {wanted} in the header {header}")


def read_recorded_excitations(
    path: str | Path, *, interpolation: str = "linear", columns: dict | None = None, key: str = "activation.file"
) -> ActivationSchedule:
    """The schedule of the samples in the CSV file ``path``.

    Parameters
    ----------
    path : str or Path
        The CSV file: a header line, then rows of numbers (``,``-separated).
    interpolation : {"linear", "step"}
        Between samples: interpolate linearly, or hold each sample until the next.
    columns : dict, optional
        Header names for the roles ``time`` [s], ``a1`` (extensor) and ``a2`` (flexor) [-],
        e.g. ``{"time": "t", "a1": "triceps"}``; roles left out use :data:`DEFAULT_COLUMNS`.
    key : str
        The key path errors are reported under.

    Raises
    ------
    ValidationError
        A missing or unreadable file, a missing column, a value that is not a number, a
        time that does not increase, an excitation outside [0, 1].
    """
    path = Path(path)
    section = key.rpartition(".")[0]
    where = f"{section}." if section else ""
    if columns is not None:
        if not isinstance(columns, dict):
            raise ValidationError(f"{where}columns", f"must be a table, got {columns!r}")
        for role, name in columns.items():
            if role not in DEFAULT_COLUMNS:
                raise ValidationError(
                    f"{where}columns.{role}", f"unknown role; the roles are {', '.join(DEFAULT_COLUMNS)}"
                )
            if not isinstance(name, str) or not name:
                raise ValidationError(f"{where}columns.{role}", f"must be a column name, got {name!r}")
    if interpolation not in ("linear", "step"):
        raise ValidationError(f"{where}interpolation", f"must be one of 'linear', 'step', got {interpolation!r}")
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise ValidationError(key, f"no such file: {path}") from None
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ValidationError(key, f"cannot read {path}: {err}") from None
    rows = [r for r in rows if r and any(cell.strip() for cell in r)]
    if len(rows) < 2:
        raise ValidationError(key, f"{path.name}: needs a header line and at least one row of samples")
    if len(rows) - 1 > MAX_ROWS:
        raise ValidationError(key, f"{path.name}: at most {MAX_ROWS} rows, got {len(rows) - 1}")
    header = [h.strip() for h in rows[0]]
    index = {role: _column(header, role, columns, key, path) for role in DEFAULT_COLUMNS}
    values = {role: [] for role in DEFAULT_COLUMNS}
    for number, row in enumerate(rows[1:], 1):
        for role, i in index.items():
            try:
                x = float(row[i])
            except (IndexError, ValueError):
                cell = row[i] if i < len(row) else "nothing"
                raise ValidationError(
                    key, f"{path.name}: row {number}, column {header[i]}: not a number: {cell!r}"
                ) from None
            if not math.isfinite(x):
                raise ValidationError(key, f"{path.name}: row {number}, column {header[i]}: must be finite, got {x}")
            if role != "time" and not 0.0 <= x <= 1.0:
                raise ValidationError(
                    key, f"{path.name}: row {number}, column {header[i]}: must be in [0, 1], got {x:g}"
                )
            values[role].append(x)
    times = values["time"]
    if times[0] < 0.0:
        raise ValidationError(
            key, f"{path.name}: row 1, column {header[index['time']]}: must be >= 0 [s], got {times[0]:g}"
        )
    for number in range(1, len(times)):
        if times[number] <= times[number - 1]:
            raise ValidationError(
                key,
                f"{path.name}: row {number + 1}, column {header[index['time']]}: times must increase, "
                f"got {times[number]:g} after {times[number - 1]:g}",
            )
    return ActivationSchedule(
        times=tuple(times), a1=tuple(values["a1"]), a2=tuple(values["a2"]), interpolation=interpolation
    )
