"""Arm scenario files: a top-level ``[arm]`` table, a validated :class:`ArmScenario` out.

The two-joint arm's counterpart of :mod:`antagonist.scenario.toml` (format in
``docs/scenarios.md``, "Arm scenarios"); one-joint files are read there, untouched. A file
is an arm scenario when it has a top-level ``[arm]`` table (:func:`is_arm_scenario`)::

    schema = 1
    duration = 1.4
    [arm.initial]
    q = [0.785398, 1.570796]
    [arm.controller]
    stiffness = 1.0
    reach = { target = [0.1, 0.0], start = 0.3, duration = 0.5 }
    [arm.field]
    matrix = [[0.0, 13.0], [-13.0, 0.0]]

Every value goes through the records that check it (:class:`~antagonist.model.arm.parameters.ArmParams`,
:class:`~antagonist.control.arm_controller.ArmControllerSpec`, ...), and every error names
the key path: ``arm.controller.biarticular: must be one of 'none', 'mean', 'coactivation', got 'x'``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from antagonist.control.arm_controller import (
    ArmControllerSpec,
    ArmTrajectory,
    CoactivationSchedule,
    arm_gains,
    minimum_jerk_reach,
)
from antagonist.control.arm_matrix import stiffness_schedule
from antagonist.control.controller import GAIN_PRESETS
from antagonist.control.spec import ControllerOptions, Reference
from antagonist.errors import ValidationError
from antagonist.keypaths import check_tree, flatten_keys
from antagonist.model.arm import api
from antagonist.model.arm.parameters import MUSCLE_NAMES, ArmParams
from antagonist.model.arm.tendon import check_rk4_step
from antagonist.model.parameters import replace_path
from antagonist.scenario.bundled import resolve_file
from antagonist.scenario.controller_table import _reference
from antagonist.scenario.model import check_stiffness_stays_positive
from antagonist.scenario.tables import check_file_name, check_text, construct, reject_unknown, require_table
from antagonist.scenario.toml import SCHEMA_VERSION, read_scenario_file
from antagonist.validation import Bounds, check_number

__all__ = ["ARM_DT", "ArmReach", "ArmScenario", "arm_scenario_from_dict", "is_arm_scenario", "read_arm_scenario"]

#: The RK4 step of an arm scenario's run [s] (simulate_arm's default; ``[solver] dt`` changes it).
ARM_DT = 1e-4
#: The central posture [rad] (shoulder 45°, elbow 90°): the default initial posture.
CENTRE = (math.pi / 4, math.pi / 2)

_TOP = ("schema", "name", "description", "duration", "arm", "output")
_ARM = ("params", "initial", "activation", "controller", "field", "solver")
_CONTROLLER = ("mode", "biarticular", "stiffness", "stiffness_matrix", "gains", "adaptation", "load_offset",
               "sample_rate", "reach", "reference", "coactivation", "feed_forward_origin")  # fmt: skip
#: The largest |entry| of a wanted stiffness matrix [Nm/rad] (far above the arm's ~11 Nm/rad at full co-activation).
_K_MATRIX = Bounds(ge=-1e4, le=1e4)
_ANY = Bounds()


@dataclass(frozen=True)
class ArmReach:
    """A straight minimum-jerk reach: hand offset ``target`` (dx, dy) [m], ``start`` [s], ``duration`` [s]."""

    target: tuple[float, float]
    start: float
    duration: float


@dataclass(frozen=True, eq=False)
class ArmScenario:
    """One run of the two-joint arm, as an arm scenario file describes it (all values validated).

    ``activations`` (6 values in [0, 1], MUSCLE_NAMES order) for an open-loop run, or
    ``controller`` for a closed loop; ``reach`` is the reach the controller's trajectory
    was made from (None for a joint reference); ``field`` the hand field B [N s/m] (2 x 2)
    or None; ``sample_rate`` [Hz] the rows of the written signals; ``dt`` [s] the RK4 step;
    ``stiffness_matrix`` the wanted K_q [Nm/rad] the controller's schedule was solved for
    (mode ``"matrix"`` from the file's ``stiffness_matrix``), else None.
    """

    name: str
    description: str
    arm: ArmParams
    params_label: str
    q0: tuple[float, float]
    qdot0: tuple[float, float]
    duration: float
    activations: tuple[float, ...] | None = None
    controller: ArmControllerSpec | None = None
    reach: ArmReach | None = None
    field: tuple[tuple[float, float], tuple[float, float]] | None = None
    sample_rate: float = 1000.0
    dt: float = ARM_DT
    stiffness_matrix: tuple[tuple[float, float], tuple[float, float]] | None = None

    def target_hand(self) -> np.ndarray | None:
        """Where the hand should end [m]: the reference's last posture's hand; None in open loop."""
        if self.controller is None:
            return None
        return api.arm_hand_position(self.arm, self.controller.trajectory.q[-1])


def is_arm_scenario(data) -> bool:
    """Whether parsed scenario TOML is an arm scenario (it has a top-level ``arm`` key)."""
    return isinstance(data, dict) and "arm" in data


def read_arm_scenario(path: str | Path) -> ArmScenario:
    """Read and validate an arm scenario file, or a shipped one by name (``"arm-reach"``)."""
    file = resolve_file(path, "scenario") if isinstance(path, str) else Path(path)
    return arm_scenario_from_dict(read_scenario_file(file))


def arm_scenario_from_dict(data: dict[str, Any]) -> ArmScenario:
    """An :class:`ArmScenario` from parsed TOML (see the module's docstring)."""
    require_table("", data)
    check_tree(data)
    if "schema" in data and (type(data["schema"]) is not int or data["schema"] != SCHEMA_VERSION):
        raise ValidationError("schema", f"unsupported scenario schema {data['schema']!r}; this version reads "
                              f"{SCHEMA_VERSION}")  # fmt: skip
    reject_unknown("", data, _TOP)
    if "duration" not in data:
        raise ValidationError("duration", "is required (length of the run [s])")
    duration = check_number("duration", data["duration"], Bounds(gt=0.0, le=1e4), "s")
    name = check_file_name("name", data.get("name", "arm-scenario"))
    description = check_text("description", data.get("description", ""), 1000)
    table = data["arm"]
    require_table("arm", table)
    reject_unknown("arm", table, _ARM)
    arm, label = _params(table.get("params", {}))
    q0, qdot0 = _initial(arm, table.get("initial", {}))
    if ("activation" in table) == ("controller" in table):
        raise ValidationError("arm.activation", "give exactly one of [arm.activation] (open loop) and "
                              "[arm.controller] (closed loop)")  # fmt: skip
    activations = controller = reach = matrix = None
    if "activation" in table:
        activations = _activations(table["activation"])
    else:
        controller, reach, matrix = _controller(arm, q0, table["controller"])
        for j, reference in enumerate(controller.stiffness):
            check_stiffness_stays_positive(reference, duration, f"arm.controller.stiffness[{j}]")
    field = _field(table["field"], controller) if "field" in table else None
    dt = _step(table.get("solver", {}), arm, controller)
    output = data.get("output", {})
    require_table("output", output)
    reject_unknown("output", output, ("sample_rate",))
    rate = 1.0 / dt if controller is None else controller.options.sample_rate
    sample_rate = check_number("output.sample_rate", output.get("sample_rate", min(rate, 1000.0)),
                               Bounds(gt=0.0, le=rate), "Hz")  # fmt: skip
    every = rate / sample_rate
    if abs(every - round(every)) > 1e-9 * every:
        what = "the RK4 step's rate" if controller is None else "the controller's sample rate"
        raise ValidationError("output.sample_rate", f"must divide {what} {rate:g} Hz, got {sample_rate:g}")
    return ArmScenario(name, description, arm, label, q0, qdot0, duration, activations, controller, reach, field,
                       sample_rate, dt, stiffness_matrix=matrix)  # fmt: skip


def _step(table, arm: ArmParams, controller) -> float:
    """``[arm.solver] dt`` [s]: the RK4 step (default :data:`ARM_DT`); it divides the controller's sample
    period, and with compliant tendons it must be stable for their fibre mode."""
    require_table("arm.solver", table)
    reject_unknown("arm.solver", table, ("dt",))
    dt = check_number("arm.solver.dt", table.get("dt", ARM_DT), Bounds(gt=0.0, le=1e-2), "s")
    if controller is not None:
        period = 1.0 / controller.options.sample_rate
        if dt > period or abs(round(period / dt) * dt - period) > 1e-9 * period:
            raise ValidationError("arm.solver.dt", f"must divide the controller's sample period {period:g} s, got "
                                  f"{dt:g}")  # fmt: skip
    check_rk4_step(arm, dt, "arm.solver.dt")
    return dt


def _params(table) -> tuple[ArmParams, str]:
    """``[arm.params]``: overrides of the default arm by key path; ``muscles.<name>.<field>`` for a muscle."""
    require_table("arm.params", table)
    try:
        changes = flatten_keys(table)
    except ValidationError as err:
        raise err.under("arm.params") from None
    arm = ArmParams()
    for key, value in changes.items():
        head, _, rest = key.partition(".")
        try:
            arm = _muscle_change(arm, key, rest, value) if head == "muscles" else replace_path(arm, key, value)
        except ValidationError as err:
            raise err.under("arm.params") from None
    return arm, "li-todorov" + (" + overrides" if changes else "")


def _muscle_change(arm: ArmParams, key: str, rest: str, value) -> ArmParams:
    name, _, field = rest.partition(".")
    if name not in MUSCLE_NAMES or not field:
        raise ValidationError(key if name in MUSCLE_NAMES else f"muscles.{name}" if name else key,
                              f"set one muscle's field as muscles.<name>.<field>, <name> one of: "
                              f"{', '.join(MUSCLE_NAMES)}")  # fmt: skip
    i = MUSCLE_NAMES.index(name)
    try:
        muscle = replace_path(arm.muscles[i], field, value)
    except ValidationError as err:
        raise err.under(f"muscles.{name}") from None
    return dataclasses.replace(arm, muscles=(*arm.muscles[:i], muscle, *arm.muscles[i + 1 :]))


def _pair(key: str, value, bounds: Bounds, unit: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ValidationError(key, f"must be a list of 2 numbers (shoulder, elbow) [{unit}], got {value!r}")
    return tuple(check_number(f"{key}[{i}]", v, bounds, unit) for i, v in enumerate(value))


def _initial(arm: ArmParams, table) -> tuple[tuple[float, float], tuple[float, float]]:
    """``[arm.initial]``: q [rad] within the joints' ranges (default the central posture), q̇ [rad/s]."""
    require_table("arm.initial", table)
    reject_unknown("arm.initial", table, ("q", "qdot"))
    lim = arm.limits
    ranges = ((lim.shoulder_min, lim.shoulder_max), (lim.elbow_min, lim.elbow_max))
    q = _pair("arm.initial.q", table.get("q", list(CENTRE)), _ANY, "rad")
    for i, (lo, hi) in enumerate(ranges):
        check_number(f"arm.initial.q[{i}]", q[i], Bounds(ge=lo, le=hi), "rad")
    return q, _pair("arm.initial.qdot", table.get("qdot", [0.0, 0.0]), _ANY, "rad/s")


def _activations(table) -> tuple[float, ...]:
    """``[arm.activation]``: a held activation in [0, 1] per muscle, by name (default 0)."""
    require_table("arm.activation", table)
    reject_unknown("arm.activation", table, MUSCLE_NAMES)
    return tuple(check_number(f"arm.activation.{m}", table.get(m, 0.0), Bounds(ge=0.0, le=1.0)) for m in MUSCLE_NAMES)


def _controller(arm: ArmParams, q0, table) -> tuple[ArmControllerSpec, ArmReach | None, tuple | None]:
    """``[arm.controller]``: the :class:`ArmControllerSpec`, the reach it follows and the wanted K_q (if any)."""
    path = "arm.controller"
    require_table(path, table)
    reject_unknown(path, table, _CONTROLLER)
    matrix = _stiffness_matrix(table) if "stiffness_matrix" in table else None
    if "stiffness" not in table and matrix is None:
        raise ValidationError(f"{path}.stiffness", "is required (K*_CNS [Nm/rad]: a number, or one per joint; or "
                              "give stiffness_matrix)")  # fmt: skip
    value = table.get("stiffness", [matrix[0][0], matrix[1][1]] if matrix is not None else None)
    values = value if isinstance(value, list) else [value, value]
    if len(values) != 2:
        raise ValidationError(f"{path}.stiffness", f"must be one reference or 2 (shoulder, elbow), got {len(values)}")
    stiffness = tuple(_reference(v, f"{path}.stiffness" + (f"[{i}]" if value is values else ""))
                      for i, v in enumerate(values))  # fmt: skip
    if matrix is not None:
        _check_matrix_agrees(table, matrix, stiffness)
    base = table.get("gains", "sample-sum")
    if not isinstance(base, str) or base not in GAIN_PRESETS:
        choose = ", ".join(GAIN_PRESETS)
        raise ValidationError(f"{path}.gains", f"unknown gain preset {base!r}; choose one of: {choose}")
    gains = arm_gains(arm, base=base)
    adaptation = table.get("adaptation", True)
    if not isinstance(adaptation, bool):
        raise ValidationError(f"{path}.adaptation", f"must be true or false, got {adaptation!r}")
    if not adaptation:
        gains = tuple(dataclasses.replace(g, c_s=0.0) for g in gains)
    options = construct(ControllerOptions, {"sample_rate": table.get("sample_rate", 1000.0)}, path)
    if "reach" in table and "reference" in table:
        raise ValidationError(f"{path}.reach", "give at most one of reach and reference")
    reach = _reach(table["reach"]) if "reach" in table else None
    if reach is not None:
        try:
            trajectory = minimum_jerk_reach(arm, q0, reach.target, reach.duration, onset=reach.start)
        except ValueError as err:
            raise ValidationError(f"{path}.reach.target", f"{err}".removeprefix("x: ")) from None
    else:
        trajectory = _trajectory(table.get("reference", list(q0)), f"{path}.reference")
    fields = {"trajectory": trajectory, "stiffness": stiffness, "gains": gains, "options": options}
    for key in ("biarticular", "mode", "load_offset", "feed_forward_origin"):
        if key in table:
            fields[key] = table[key]
    if "coactivation" in table:
        fields["coactivation"] = _schedule(table["coactivation"], f"{path}.coactivation")
    if matrix is not None:
        rule = fields.get("biarticular", "mean")
        try:
            fields["coactivation"] = stiffness_schedule(arm, trajectory, matrix, biarticular=rule != "none")
        except ValidationError as err:  # InfeasibleCoactivation: no activations give it along the reference
            raise ValidationError(f"{path}.stiffness_matrix", err.message) from None
        fields["mode"] = "matrix"
    return construct(ArmControllerSpec, fields, path), reach, matrix


def _stiffness_matrix(table) -> tuple[tuple[float, float], tuple[float, float]]:
    """``stiffness_matrix = [[K11, K12], [K21, K22]]`` [Nm/rad]: the wanted joint stiffness K_q of mode
    ``"matrix"``, symmetric (muscles at rest give a symmetric K_q) and positive definite."""
    key = "arm.controller.stiffness_matrix"
    what = "a symmetric 2 x 2 matrix [[K11, K12], [K12, K22]] [Nm/rad]"
    rows = _list(table["stiffness_matrix"], key, 2, what)
    k = tuple(tuple(check_number(f"{key}[{i}][{j}]", v, _K_MATRIX, "Nm/rad")
                    for j, v in enumerate(_list(row, f"{key}[{i}]", 2, "a row of 2 numbers [Nm/rad]")))
              for i, row in enumerate(rows))  # fmt: skip
    if abs(k[0][1] - k[1][0]) > 1e-12 * max(1.0, *(abs(v) for row in k for v in row)):
        raise ValidationError(key, f"must be symmetric (K12 = K21: muscles at rest give a symmetric K_q), got "
                              f"K12 = {k[0][1]:g}, K21 = {k[1][0]:g} [Nm/rad]")  # fmt: skip
    det = k[0][0] * k[1][1] - k[0][1] * k[1][0]
    if not (k[0][0] > 0.0 and det > 0.0):
        raise ValidationError(key, f"must be positive definite (K11 > 0 and K11 K22 - K12² > 0), got K11 = "
                              f"{k[0][0]:g} Nm/rad, determinant {det:g} (Nm/rad)²")  # fmt: skip
    return k


def _check_matrix_agrees(table, matrix, stiffness) -> None:
    """With ``stiffness_matrix`` the K*_CNS of the offset (12) is its diagonal; a ``stiffness`` or a ``mode``
    that says otherwise, or a ``coactivation`` schedule beside it, is refused."""
    path = "arm.controller"
    diag = (matrix[0][0], matrix[1][1])
    if "coactivation" in table:
        raise ValidationError(f"{path}.coactivation", "give at most one of coactivation and stiffness_matrix "
                              "(the schedule is solved from the matrix)")  # fmt: skip
    if table.get("mode", "matrix") != "matrix":
        raise ValidationError(f"{path}.mode", f"stiffness_matrix selects mode 'matrix', got {table['mode']!r}")
    if "stiffness" in table and any(r != Reference.constant(d) for r, d in zip(stiffness, diag, strict=True)):
        raise ValidationError(f"{path}.stiffness", f"conflicts with stiffness_matrix: in mode 'matrix' K*_CNS is "
                              f"its diagonal ({diag[0]:g}, {diag[1]:g}) Nm/rad; leave stiffness out or give "
                              f"that")  # fmt: skip


def _reach(table) -> ArmReach:
    path = "arm.controller.reach"
    require_table(path, table)
    reject_unknown(path, table, ("target", "start", "duration"))
    if "target" not in table:
        raise ValidationError(f"{path}.target", "is required (the hand's offset (dx, dy) [m])")
    given = _list(table["target"], f"{path}.target", 2, "a list of 2 numbers (dx, dy) [m]")
    target = tuple(check_number(f"{path}.target[{i}]", v, _ANY, "m") for i, v in enumerate(given))
    start = check_number(f"{path}.start", table.get("start", 0.0), Bounds(ge=0.0), "s")
    duration = check_number(f"{path}.duration", table.get("duration", 0.5), Bounds(ge=1e-3, le=100.0), "s")
    return ArmReach(target, start, duration)


def _list(value, key: str, n: int, what: str = "a list of 2 numbers") -> list:
    if not isinstance(value, list) or len(value) != n:
        raise ValidationError(key, f"must be {what}, got {value!r}")
    return value


def _trajectory(value, path: str) -> ArmTrajectory:
    """``reference = [q1, q2]`` (hold) or ``{ t = [...], q = [[q1, q2], ...], qdot = [[...], ...] }``."""
    if isinstance(value, list):
        return ArmTrajectory.hold(_pair(path, value, _ANY, "rad"))
    require_table(path, value)
    reject_unknown(path, value, ("t", "q", "qdot"))
    for key in ("t", "q"):
        if key not in value:
            raise ValidationError(f"{path}.{key}", "is required (sample times [s] and postures [rad])")
    qdot = value.get("qdot", np.zeros((len(value["q"]) if isinstance(value["q"], list) else 0, 2)).tolist())
    try:
        return ArmTrajectory(value["t"], value["q"], qdot)
    except ValidationError as err:
        raise ValidationError(f"{path}.{err.key.removeprefix('trajectory.')}", err.message) from None


def _schedule(value, path: str) -> CoactivationSchedule:
    require_table(path, value)
    reject_unknown(path, value, ("t", "a"))
    for key in ("t", "a"):
        if key not in value:
            raise ValidationError(f"{path}.{key}", "is required (times [s] and co-activations of the six muscles)")
    try:
        return CoactivationSchedule(value["t"], value["a"])
    except ValidationError as err:
        raise ValidationError(f"{path}.{err.key.removeprefix('coactivation.')}", err.message) from None


def _field(table, controller):
    """``[arm.field] matrix = [[B11, B12], [B21, B22]]`` [N s/m], or ``curl = b`` [N s/m] for the
    curl field B = [[0, b], [-b, 0]] (a sweep's one-number axis over the field); closed loop only."""
    require_table("arm.field", table)
    reject_unknown("arm.field", table, ("matrix", "curl"))
    if controller is None:
        raise ValidationError("arm.field", "a hand force field needs the closed loop ([arm.controller])")
    if ("matrix" in table) == ("curl" in table):
        raise ValidationError("arm.field.matrix", "give exactly one of matrix (B [N s/m] of the hand force "
                              "F = B v) and curl (b [N s/m] of B = [[0, b], [-b, 0]])")  # fmt: skip
    if "curl" in table:
        b = check_number("arm.field.curl", table["curl"], Bounds(ge=-1e4, le=1e4), "N s/m")
        return ((0.0, b), (-b, 0.0))
    rows = _list(table["matrix"], "arm.field.matrix", 2, "a 2 x 2 matrix [[B11, B12], [B21, B22]] [N s/m]")
    b = tuple(tuple(check_number(f"arm.field.matrix[{i}][{j}]", v, Bounds(ge=-1e4, le=1e4), "N s/m")
                    for j, v in enumerate(_list(row, f"arm.field.matrix[{i}]", 2, "a row of 2 numbers [N s/m]")))
              for i, row in enumerate(rows))  # fmt: skip
    return b
