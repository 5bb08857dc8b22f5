"""The arm scenario part of the scenario file reference: every key of the ``[arm]`` tables.

Each table's keys are checked against what :func:`antagonist.scenario.arm.arm_scenario_from_dict`
accepts (the unknown-key message lists them), so a key the reader takes but the page lacks
stops the build, as for the one-joint sections.
"""

from __future__ import annotations

from collections.abc import Callable

from docs_tables import UNKNOWN, accepted_keys, check_documented, code, field_rows, fmt_value, hand_row, names, table

__all__ = ["arm_reference"]

_BASE = {"duration": 1.0, "arm": {"controller": {"stiffness": 1.0}}}


def _probe(data: dict) -> Callable[[], object]:
    from antagonist.scenario.arm import arm_scenario_from_dict

    return lambda: arm_scenario_from_dict(data)


def _check(place: str, rows: list[dict], data: dict, key: str):
    check_documented(place, names(rows), accepted_keys(_probe(data), key))


def _muscle_default(name: str) -> str:
    from antagonist.model.arm.parameters import li_todorov_arm

    values = [getattr(m, name) for m in li_todorov_arm().muscles]
    return fmt_value(values[0]) if len(set(values)) == 1 else ", ".join(fmt_value(v) for v in values) + " (per muscle)"


def arm_reference() -> list[str]:
    """Markdown blocks of the arm scenario section."""
    from antagonist.control.arm_controller import ArmControllerSpec
    from antagonist.control.controller import GAIN_PRESETS
    from antagonist.model.activation_dynamics import ActivationDynamics
    from antagonist.model.arm.parameters import MUSCLE_NAMES, ArmLimits, ArmParams, ArmSegments, MomentArms
    from antagonist.model.parameters import LimitParams, MuscleParams
    from antagonist.model.tendon import Tendon

    top = ["schema", "name", "description", "duration", "arm", "output"]
    check_documented("an arm scenario's top level", top, accepted_keys(_probe({**_BASE, UNKNOWN: 1}), UNKNOWN))
    arm = [
        hand_row("arm.params", "table", "overrides of the default arm (Li & Todorov 2004) by key path, below"),
        hand_row("arm.initial", "table", "the state at t = 0", default="at rest at the central posture"),
        hand_row("arm.activation", "table", "held activations (open loop); exactly one of activation and controller"),
        hand_row("arm.controller", "table", "the arm's controller (closed loop) instead"),
        hand_row("arm.field", "table", "a velocity-dependent hand force F = B v (closed loop only)", default="none"),
        hand_row("arm.solver", "table", "the RK4 step, below", default="dt = 1e-4 s"),
    ]
    _check("[arm]", arm, {**_BASE, "arm": {**_BASE["arm"], UNKNOWN: 1}}, f"arm.{UNKNOWN}")
    params = field_rows(ArmParams, "arm.params.", skip=("muscles",))
    params += field_rows(ArmSegments, "arm.params.segments.") + field_rows(ArmLimits, "arm.params.limits.")
    params += field_rows(LimitParams, "arm.params.limits.stops.") + field_rows(MomentArms, "arm.params.moment_arms.")
    params += field_rows(ActivationDynamics, "arm.params.activation_dynamics.")
    params += field_rows(Tendon, "arm.params.tendon.")
    muscles = field_rows(MuscleParams, "arm.params.muscles.NAME.", defaults=_muscle_default)
    initial = [
        hand_row("arm.initial.q", "list of 2 numbers", "shoulder and elbow angles, within the joints' ranges",
                 unit="rad", default=code("[0.785398, 1.5708]"), allowed_="in [limits.*_min, limits.*_max]"),
        hand_row("arm.initial.qdot", "list of 2 numbers", "shoulder and elbow angular velocities", unit="rad/s",
                 default=code("[0, 0]")),
    ]  # fmt: skip
    _check("[arm.initial]", initial, {**_BASE, "arm": {**_BASE["arm"], "initial": {UNKNOWN: 1}}},
           f"arm.initial.{UNKNOWN}")  # fmt: skip
    activation = [hand_row(f"arm.activation.{m}", "number", f"held activation of the {m.replace('_', ' ')}",
                           default=code(0), allowed_="in [0, 1]") for m in MUSCLE_NAMES]  # fmt: skip
    _check("[arm.activation]", activation, {"duration": 1.0, "arm": {"activation": {UNKNOWN: 1}}},
           f"arm.activation.{UNKNOWN}")  # fmt: skip
    spec = {r["key"].strip("`").rsplit(".", 1)[-1]: r for r in field_rows(ArmControllerSpec, "arm.controller.")}
    controller = [
        spec["mode"],
        spec["biarticular"],
        hand_row("arm.controller.stiffness", "number, reference or list of 2", "K*_CNS of the shoulder and the "
                 "elbow: one for both, or one per joint; each a number or a reference table as "
                 "controller.stiffness of a one-joint file; with stiffness_matrix its diagonal, which it "
                 "defaults to", unit="Nm/rad"),
        hand_row("arm.controller.stiffness_matrix", "2 x 2 matrix", "the wanted joint stiffness K_q [[K11, K12], "
                 "[K12, K22]] of mode 'matrix' (selects it): the co-activation schedule is solved from it along "
                 "the reference every 10 ms (least effort, torques balanced at rest); not with coactivation",
                 unit="Nm/rad", default="none", allowed_="symmetric, positive definite, entries in [-10000, 10000]"),
        hand_row("arm.controller.gains", "string", "the gain preset arm_gains scales to each joint (at the central "
                 "posture)", default=code('"sample-sum"'), allowed_="one of the choices",
                 choices=tuple(f'"{g}"' for g in GAIN_PRESETS)),
        hand_row("arm.controller.adaptation", "boolean", "the adaptation (17) at arm_gains' c_S; false: c_S = 0",
                 default=code("true")),
        spec["load_offset"],
        hand_row("arm.controller.sample_rate", "number", "controller sampling rate", unit="Hz", default=code(1000),
                 allowed_="in (0, 100000]"),
        hand_row("arm.controller.reach", "table", "a straight minimum-jerk hand movement from the initial posture: "
                 "target = [dx, dy] in m (required), start in s (default 0, >= 0), duration in s (default 0.5, in "
                 "[0.001, 100])", default="none"),
        hand_row("arm.controller.reference", "list of 2 numbers or table", "joint reference instead of a reach: "
                 "a posture to hold [rad], or { t = [...], q = [[q1, q2], ...], qdot = [[...], ...] } (s, rad, "
                 "rad/s; qdot default 0)", default="hold the initial posture"),
        hand_row("arm.controller.coactivation", "table", "mode 'matrix': { t = [...], a = [[6 values], ...] }, "
                 "the co-activations of the six muscles over time (t from 0, increasing; a in [0, 1])",
                 default="none"),
        spec["feed_forward_origin"],
    ]  # fmt: skip
    _check("[arm.controller]", controller, {**_BASE, "arm": {"controller": {"stiffness": 1.0, UNKNOWN: 1}}},
           f"arm.controller.{UNKNOWN}")  # fmt: skip
    reach = {"stiffness": 1.0, "reach": {"target": [0.1, 0.0], UNKNOWN: 1}}
    check_documented("arm.controller.reach", ["target", "start", "duration"],
                     accepted_keys(_probe({"duration": 1.0, "arm": {"controller": reach}}),
                                   f"arm.controller.reach.{UNKNOWN}"))  # fmt: skip
    field = [hand_row("arm.field.matrix", "2 x 2 matrix", "B of the hand force F = B v, e.g. the curl field "
                      "[[0, 13], [-13, 0]]; or curl", unit="N s/m", allowed_="entries in [-10000, 10000]"),
             hand_row("arm.field.curl", "number", "b of the curl field B = [[0, b], [-b, 0]] (instead of matrix; "
                      "one number, for a sweep's axis)", unit="N s/m", allowed_="[-10000, 10000]")]  # fmt: skip
    _check("[arm.field]", field, {**_BASE, "arm": {**_BASE["arm"], "field": {UNKNOWN: 1}}}, f"arm.field.{UNKNOWN}")
    solver = [hand_row("arm.solver.dt", "number", "the RK4 step; it divides the controller's sample period (closed "
                       "loop); with compliant tendons ([arm.params.tendon]) it must be stable for their fibre mode "
                       "(the refusal names the largest)", unit="s", default=code(1e-4), allowed_="in (0, 0.01]")]
    _check("[arm.solver]", solver, {**_BASE, "arm": {**_BASE["arm"], "solver": {UNKNOWN: 1}}},
           f"arm.solver.{UNKNOWN}")  # fmt: skip
    check_documented("an arm scenario's [output]", ["sample_rate"],
                     accepted_keys(_probe({**_BASE, "output": {UNKNOWN: 1}}), f"output.{UNKNOWN}"))  # fmt: skip
    return [
        "## Arm scenarios\n",
        "A file with a top-level `[arm]` table is a two-joint arm scenario ([Scenario files]"
        "(../scenarios.md#arm-scenarios)). Its top level takes `schema`, `name`, `description`, "
        "`duration` (required, in (0, 10000] s), the `[arm]` tables below and `[output]` with one "
        "key, `sample_rate` [Hz]: the rate of the written rows, dividing the controller's sample "
        "rate (closed loop) or the RK4 step's 10 kHz (open loop); default the controller's rate, "
        "1000 Hz in open loop.\n",
        table(arm),
        "### arm.params\n",
        "Key paths into `ArmParams` (a muscle's field as `muscles.NAME.field`, NAME one of "
        + ", ".join(f"`{m}`" for m in MUSCLE_NAMES)
        + "); the defaults are the arm of Li & Todorov 2004 (docs/model.md, the two-joint arm). The "
        "muscles' rows show the fields, ranges and sources of the one-joint muscle record; their "
        "defaults are the arm's (`arm_muscle`: Li & Todorov's maximal forces, the rest our choices). "
        "`activation_dynamics.*` switches on the one-joint model's activation law for all six muscles "
        "(the held activations or the controller's commands become the excitations u; the CSV adds "
        "`u_<muscle>` beside the activation states `a_<muscle>`); `tendon.*` puts the one-joint model's "
        "compliant tendon in series with each muscle (six fibre states; the CSV adds `fibre_<muscle>` [m]; "
        "RK4 needs a small `arm.solver.dt`).\n",
        table(params),
        table(muscles),
        "### arm.initial\n",
        table(initial),
        "### arm.activation\n",
        table(activation),
        "### arm.controller\n",
        "The arm's controller (`ArmControllerSpec`, [The controller](../controller.md)); the "
        "per-joint gains are `arm_gains` of the chosen preset.\n",
        table(controller),
        "### arm.field\n",
        table(field),
        "### arm.solver\n",
        table(solver),
    ]
