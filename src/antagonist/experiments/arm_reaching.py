"""Centre-out reaching with the two-joint arm, in free space and in a curl field (beyond the paper).

Eight targets 10 cm from the hand's start at the central posture (shoulder 45°, elbow 90°),
each reached along a straight minimum-jerk path of 0.5 s after a 0.3 s hold (the
co-activation settles first), mapped to the joints by inverse kinematics; the run lasts
0.6 s more. The curl field F = B ẋ, B = [[0, 13], [−13, 0]] N s/m, acts on the hand. The
controller (:mod:`antagonist.control.arm_controller`) runs with gains :func:`arm_gains`, the
compliant offset (12) off (docs/controller.md: fed by a velocity-dependent load it is
positive feedback), and one stiffness reference K*_CNS for both joints:

* ``low`` (1 Nm/rad) and ``high`` (6 Nm/rad), without adaptation (c_S = 0);
* ``adaptive``: K*_CNS = 1 Nm/rad with the adaptation (17) at :func:`arm_gains`'s c_S;
* ``matrix``: the stiffness-matrix mode with K_q = [[6, 2], [2, 6]] Nm/rad.

Per reach: the end error (hand to target at the end) [mm], the maximum perpendicular
deviation from the straight path [mm], and in the field the maximum distance
perpendicular to the path from the free-space run of the same condition [mm] (the field's
own effect, free of the condition's steady offset). :func:`write_arm_reaching` writes the
figures, a CSV of the numbers and a GIF of one reach.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from antagonist.analysis.arm_control import matrix_controller
from antagonist.control.arm_controller import ArmControllerSpec, arm_gains, minimum_jerk_reach
from antagonist.control.spec import Reference
from antagonist.engine.arm import simulate_arm
from antagonist.engine.results import write_columns
from antagonist.model.arm import api
from antagonist.model.arm.parameters import li_todorov_arm
from antagonist.viz.arm_reach_figures import animate_reach, draw_deviation, draw_hand_paths, draw_path_ellipses
from antagonist.viz.canvas import save_figure

__all__ = ["CENTRE", "CURL_FIELD", "Reach", "centre_out", "reach_condition", "write_arm_reaching"]

#: The central posture [rad]: shoulder 45°, elbow 90°.
CENTRE = (math.pi / 4, math.pi / 2)
#: The curl field B [N s/m] (F = B ẋ on the hand).
CURL_FIELD = ((0.0, 13.0), (-13.0, 0.0))
#: Conditions: K*_CNS [Nm/rad], adaptation on, wanted K_q [Nm/rad] (matrix mode) or None.
CONDITIONS = {
    "low": (1.0, False, None),
    "high": (6.0, False, None),
    "adaptive": (1.0, True, None),
    "matrix": (6.0, False, ((6.0, 2.0), (2.0, 6.0))),
}
ONSET, MOVE, AFTER = 0.3, 0.5, 0.6  # [s]


@dataclass(frozen=True)
class Reach:
    """One reach: ``direction`` [rad], ``hand`` (n, 2) [m] from the start, ``run`` the closed-loop run."""

    condition: str
    field: bool
    direction: float
    target: np.ndarray
    hand: np.ndarray
    run: object

    @property
    def end_error(self) -> float:
        """|hand − target| at the end [m]."""
        return float(np.linalg.norm(self.hand[-1] - self.target))

    @property
    def perpendicular(self) -> np.ndarray:
        """Signed distance from the straight path [m], positive to the left of the movement."""
        u = self.target / np.linalg.norm(self.target)
        return self.hand @ np.array([-u[1], u[0]])

    @property
    def max_deviation(self) -> float:
        """max |perpendicular| [m] up to the end of the movement plus 0.1 s."""
        n = round((ONSET + MOVE + 0.1) / (self.run.t[1] - self.run.t[0]))
        return float(np.abs(self.perpendicular[:n]).max())


def _spec(arm, traj, condition, k_cns, biarticular):
    k, adaptive, matrix = CONDITIONS.get(condition, (k_cns, False, None))
    k = k if k_cns is None else k_cns
    gains = arm_gains(arm)
    if not adaptive:
        gains = tuple(dataclasses.replace(g, c_s=0.0) for g in gains)
    if matrix is not None:
        return matrix_controller(arm, traj, matrix, gains, biarticular=biarticular, load_offset=False)
    return ArmControllerSpec(traj, (Reference.constant(k),) * 2, gains, biarticular=biarticular, load_offset=False)


def reach_condition(arm, condition: str, direction: float, field: bool, *, k_cns: float | None = None,
                    biarticular: str = "mean", distance: float = 0.1) -> Reach:  # fmt: skip
    """One reach of ``condition`` towards ``direction`` [rad].

    ``condition``: a key of :data:`CONDITIONS`, or any name with ``k_cns`` [Nm/rad].
    """
    offset = distance * np.array([math.cos(direction), math.sin(direction)])
    traj = minimum_jerk_reach(arm, CENTRE, offset, MOVE, onset=ONSET)
    spec = _spec(arm, traj, condition, k_cns, biarticular)
    run = simulate_arm(arm, CENTRE, duration=ONSET + MOVE + AFTER, controller=spec,
                       hand_field=CURL_FIELD if field else None)  # fmt: skip
    hand = api.arm_hand_position(arm, run.q) - api.arm_hand_position(arm, np.array(CENTRE))
    return Reach(condition, field, direction, offset, hand, run)


def centre_out(arm=None, condition: str = "low", field: bool = False, *, targets: int = 8, **kwargs) -> list[Reach]:
    """The ``targets`` reaches of a condition, directions k 2π/targets."""
    arm = li_todorov_arm() if arm is None else arm
    return [reach_condition(arm, condition, 2 * math.pi * k / targets, field, **kwargs) for k in range(targets)]


def _field_effect(free: list[Reach], curl: list[Reach]) -> np.ndarray:
    """Per target: max distance perpendicular to the path between the field and the free run [m]."""
    n = round((ONSET + MOVE + 0.1) / (free[0].run.t[1] - free[0].run.t[0]))
    return np.array([np.abs(c.perpendicular[:n] - f.perpendicular[:n]).max() for f, c in zip(free, curl, strict=True)])


def _coactivation(reaches: list[Reach]) -> float:
    """Mean activation of the six muscles over the hold before the movement (the co-activation level)."""
    k = round(ONSET / (reaches[0].run.t[1] - reaches[0].run.t[0]))
    return float(np.mean([r.run.activations[k // 2 : k].mean() for r in reaches]))


def _ellipses(arm, reaches: list[Reach], step: float = 0.1):
    """(hand (m, 2), K_x (m, 2, 2)) every ``step`` [s] of each movement: the closed form at rest at the
    instantaneous posture and activations."""
    dt = reaches[0].run.t[1] - reaches[0].run.t[0]
    idx = np.round(np.arange(ONSET, ONSET + MOVE + 1e-9, step) / dt).astype(int)
    return [(r.hand[idx], api.arm_endpoint_stiffness(arm, r.run.q[idx], r.run.activations[idx])) for r in reaches]


def write_arm_reaching(out, *, levels=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), gif: bool = True) -> dict:
    """Run the experiment; write the figures, ``arm-reaching.csv`` and the GIF into ``out``; return the numbers.

    Returns a dict: per condition (and ``K*=<level>`` of the sweep) the mean and max over the
    eight targets of the end error and maximum deviation in free space and in the field,
    the field's own effect, and the co-activation; and ``files``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    arm = li_todorov_arm()
    runs = {c: (centre_out(arm, c, False), centre_out(arm, c, True)) for c in CONDITIONS}
    for level in levels:
        name = f"K*={level:g}"
        runs[name] = tuple(centre_out(arm, name, f, k_cns=level) for f in (False, True))
    numbers, rows = {}, {k: [] for k in ("row", "k_star_cns", "adaptive", "matrix", "coactivation",
                                         "free_end_mean_mm", "free_end_max_mm", "free_dev_mean_mm",
                                         "field_end_mean_mm", "field_dev_mean_mm", "field_dev_max_mm",
                                         "field_effect_mean_mm", "field_effect_max_mm")}  # fmt: skip
    for i, (name, (free, curl)) in enumerate(runs.items()):
        effect = _field_effect(free, curl) * 1e3
        n = {
            "coactivation": _coactivation(free),
            "free_end_mean_mm": np.mean([r.end_error for r in free]) * 1e3,
            "free_end_max_mm": np.max([r.end_error for r in free]) * 1e3,
            "free_dev_mean_mm": np.mean([r.max_deviation for r in free]) * 1e3,
            "field_end_mean_mm": np.mean([r.end_error for r in curl]) * 1e3,
            "field_dev_mean_mm": np.mean([r.max_deviation for r in curl]) * 1e3,
            "field_dev_max_mm": np.max([r.max_deviation for r in curl]) * 1e3,
            "field_effect_mean_mm": effect.mean(),
            "field_effect_max_mm": effect.max(),
        }
        numbers[name] = {k: float(v) for k, v in n.items()}
        k_cns, adaptive, matrix = CONDITIONS[name] if name in CONDITIONS else (float(name[3:]), False, None)
        for key, value in (("row", i), ("k_star_cns", k_cns), ("adaptive", adaptive), ("matrix", matrix is not None),
                           *n.items()):  # fmt: skip
            rows[key].append(float(value))
    files = [write_columns(out / "arm-reaching.csv", rows)]
    main = {c: runs[c] for c in ("low", "high", "adaptive", "matrix")}
    for fig, name in ((draw_hand_paths(main), "arm-reach-paths"),
                      (draw_deviation(numbers, levels), "arm-reach-deviation"),
                      (draw_path_ellipses({c: _ellipses(arm, runs[c][1]) for c in ("low", "high", "matrix")}),
                       "arm-reach-ellipses")):  # fmt: skip
        files += save_figure(fig, out / f"{name}.png")
    if gif:
        r = runs["low"][1][1]
        q1 = r.run.q[:, 0]
        elbow = arm.segments.upper_length * np.column_stack([np.cos(q1), np.sin(q1)])
        start = api.arm_hand_position(arm, np.array(CENTRE))
        files.append(animate_reach(elbow, r.hand + start, r.target + start, out / "arm-reach.gif",
                                   dt=float(r.run.t[1] - r.run.t[0]),
                                   title="curl field 13 N s/m, K*_CNS = 1 Nm/rad"))  # fmt: skip
    numbers["files"] = [str(f) for f in files]
    return numbers
