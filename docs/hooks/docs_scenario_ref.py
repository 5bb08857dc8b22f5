"""The scenario file reference: every key of every section, from the records' field tables."""

from __future__ import annotations

import textwrap
import tomllib
from collections.abc import Callable

from docs_arm_ref import arm_reference
from docs_tables import (
    GENERATED_NOTE,
    UNKNOWN,
    accepted_keys,
    check_documented,
    code,
    field_rows,
    fmt_value,
    hand_row,
    md,
    names,
    table,
)

__all__ = ["scenario_reference", "shipped"]


def probe(data: dict) -> Callable[[], object]:
    """Reading ``data`` as a scenario file, for :func:`accepted_keys`."""
    from antagonist.scenario.toml import scenario_from_dict

    return lambda: scenario_from_dict(data)


def _preset_default(path: str) -> Callable[[str], str]:
    """Defaults of plant parameters: the ``paper`` preset's value, and the ``calibrated``
    one where it differs."""
    from antagonist.model.parameters import get_path
    from antagonist.model.presets import preset

    paper, calibrated = preset("paper"), preset("calibrated")

    def default(name: str) -> str:
        key = f"{path}.{name}" if path else name
        a, b = get_path(paper, key), get_path(calibrated, key)
        text = fmt_value(a)
        return text if a == b else f"{text} (calibrated: {fmt_value(b)})"

    return default


def _gain_default(name: str) -> str:
    from antagonist.control.controller import GAIN_PRESETS

    paper, other = GAIN_PRESETS["paper"], GAIN_PRESETS["sample-sum"]
    a, b = getattr(paper, name), getattr(other, name)
    text = fmt_value(a)
    return text if a == b else f"{text} (sample-sum: {fmt_value(b)})"


def shipped(kind: str) -> str:
    from antagonist.scenario import bundled

    names = bundled.bundled_scenarios() if kind == "scenario" else bundled.bundled_sweeps()
    lines = []
    for name in names:
        path = bundled.bundled_scenario(name) if kind == "scenario" else bundled.bundled_sweep(name)
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        head = data if kind == "scenario" else data.get("sweep", {})
        lines.append(f"| `{name}` | `{kind}s/{name}.toml` | {md(head.get('description', ''))} |")
    return "| name | file | description |\n|---|---|---|\n" + "\n".join(lines) + "\n"


def scenario_reference() -> str:
    """The scenario file reference: every key of every section, from the records' field tables."""
    from antagonist.control.controller import GAIN_PRESETS, ControllerGains, ControllerOptions, ReferencePiece
    from antagonist.inputs.loads import LOAD_TYPES
    from antagonist.inputs.schedule import ActivationSchedule
    from antagonist.model.activation_dynamics import ActivationDynamics
    from antagonist.model.parameters import JointParams, LimitParams, MuscleParams, PlantParams
    from antagonist.model.presets import PRESETS
    from antagonist.model.tendon import Tendon
    from antagonist.scenario.model import EquilibriumActivation, InitialState, OutputOptions, Scenario, SolverOptions
    from antagonist.scenario.toml import SCHEMA_VERSION

    minimal = {"duration": 1.0, "activation": {"a1": 0.0, "a2": 0.0}}
    controller = {"position": 0.0, "stiffness": 5.0}
    out = [
        "# Scenario file reference\n",
        GENERATED_NOTE.format(what="the field tables of the records each section maps to") + "\n",
        "Every key a scenario file accepts, section by section, with its type, unit, default, "
        "allowed range, choices, source and meaning. The guide with examples is "
        "[Scenario files](../scenarios.md); the model behind the parameters is "
        "[The model](../model.md). A key not listed here is refused when the file is read, "
        "and every error names the key path and the allowed range, e.g. "
        "`solver.dt: must be in (0, 1] [s], got 2`. *Allowed* is the range checked when the "
        "file is read; *source* is where a value comes from (a table of the paper, the "
        "literature, or our choice).\n",
        "Key paths (`solver.dt`, `loads[0].amplitude`, `params.overrides.extensor.v_max`) are "
        "the ones sweeps, `[set]` tables and `antagonist.scenario.with_changes` use; `loads[i]` "
        "is the i-th `[[loads]]` table, from 0.\n",
    ]

    # Top level.
    scenario_fields = field_rows(
        Scenario, "", skip=("plant", "activation", "initial", "loads", "params_label", "output", "solver")
    )
    sections = [
        hand_row("params", "table", "the plant: a preset and overrides ([params](#params))", default="paper preset"),
        hand_row("initial", "table", "state at t = 0 ([initial](#initial))", default="at rest at 0"),
        hand_row(
            "activation",
            "table",
            "open-loop activations ([activation](#activation)); exactly one of `activation` and `controller`",
        ),
        hand_row("controller", "table", "the closed-loop controller instead ([controller](#controller))"),
        hand_row("loads", "array of tables", "external loads, `[[loads]]` ([loads](#loads))", default="none"),
        hand_row("output", "table", "what the run records ([output](#output))"),
        hand_row("solver", "table", "how the plant is integrated ([solver](#solver))"),
    ]
    schema = hand_row(
        "schema",
        "integer",
        f"version of the file format; this version reads {SCHEMA_VERSION} and refuses any other",
        default=code(SCHEMA_VERSION),
        choices=(str(SCHEMA_VERSION),),
    )
    top = [schema, *scenario_fields, *sections]
    for row in top:  # a file's name defaults to its file name; `alpha_star` may also sit in [activation]
        if row["key"] == "`name`":
            row["default"] = "the file's name"
    check_documented("the top level", names(top), accepted_keys(probe({**minimal, UNKNOWN: 1}), UNKNOWN))
    out += ["## Top level\n", table(top)]

    # [params]
    params = [
        hand_row(
            "params.preset",
            "string",
            "the named parameter set the overrides start from ([The model](../model.md))",
            default=code('"paper"'),
            allowed_="one of the choices",
            choices=tuple(f'"{p}"' for p in PRESETS),
        ),
        hand_row(
            "params.overrides",
            "table",
            "any plant parameter by key path, e.g. `extensor.v_max = 9.0`, `joint.limits.enabled = false` "
            "([params.overrides](#paramsoverrides))",
            default="none",
        ),
        hand_row(
            "params.activation_dynamics",
            "table",
            "short for `params.overrides.activation_dynamics` ([params.activation_dynamics]"
            "(#paramsactivation_dynamics)); setting a key in both is an error",
            default="off",
        ),
        hand_row(
            "params.tendon",
            "table",
            "short for `params.overrides.tendon` ([params.tendon](#paramstendon)); setting a key in both is an error",
            default="rigid",
        ),
    ]
    check_documented(
        "[params]", names(params), accepted_keys(probe({**minimal, "params": {UNKNOWN: 1}}), f"params.{UNKNOWN}")
    )
    dynamics = field_rows(ActivationDynamics, "params.activation_dynamics.")
    check_documented(
        "[params.activation_dynamics]",
        names(dynamics),
        accepted_keys(
            probe({**minimal, "params": {"activation_dynamics": {UNKNOWN: 1}}}), f"params.activation_dynamics.{UNKNOWN}"
        ),
    )
    tendon = field_rows(Tendon, "params.tendon.")
    check_documented(
        "[params.tendon]",
        names(tendon),
        accepted_keys(probe({**minimal, "params": {"tendon": {UNKNOWN: 1}}}), f"params.tendon.{UNKNOWN}"),
    )
    out += [
        "## [params]\n",
        table(params),
        "### [params.activation_dynamics]\n",
        "The muscles' activation dynamics (`ActivationDynamics`; off by default, as in the paper). "
        "The equations and their sources are in "
        "[The model](../model.md#beyond-the-paper-muscle-activation-dynamics).\n",
        table(dynamics),
        "### [params.tendon]\n",
        "The tendons in series with both muscles (`Tendon`; rigid by default, as in the paper). "
        "The equations and their sources are in [The model](../model.md#beyond-the-paper-a-compliant-tendon).\n",
        table(tendon),
        "### [params.overrides]\n",
        "Plant parameters (`PlantParams` and the records it holds), by key path below "
        "`params.overrides`; the same paths work in `PlantParams.replace` and "
        "`ag.replace_path` without the prefix. Defaults are the `paper` preset's values; "
        "where the `calibrated` preset differs it is noted.\n",
    ]
    groups = [
        ("The plant (`PlantParams`)", PlantParams, ""),
        ("The joint (`JointParams`, Table 1)", JointParams, "joint"),
        ("The joint stops (`LimitParams`)", LimitParams, "joint.limits"),
        ("The extensor M1 (`MuscleParams`, Table 2)", MuscleParams, "extensor"),
        ("The flexor M2 (`MuscleParams`, Table 2)", MuscleParams, "flexor"),
        ("Activation dynamics (`ActivationDynamics`)", ActivationDynamics, "activation_dynamics"),
        ("Tendons (`Tendon`)", Tendon, "tendon"),
    ]
    for title, cls, path in groups:
        prefix = "params.overrides." + (f"{path}." if path else "")
        out += [f"#### {title}\n", table(field_rows(cls, prefix, defaults=_preset_default(path)))]

    # [initial]
    initial = field_rows(InitialState, "initial.")
    check_documented(
        "[initial]", names(initial), accepted_keys(probe({**minimal, "initial": {UNKNOWN: 1}}), f"initial.{UNKNOWN}")
    )
    out += [
        "## [initial]\n",
        "The state at t = 0 (`InitialState`). `a1` and `a2` apply only with activation dynamics on; "
        "giving them for a plant without is an error.\n",
        table(initial),
    ]

    # [activation]
    activation = field_rows(ActivationSchedule, "activation.")
    star = field_rows(EquilibriumActivation, "activation.", skip=("given", "value"))
    for row in activation:
        if row["key"] in ("`activation.a1`", "`activation.a2`"):
            row["type"] = 'number, list of numbers, or `"equilibrium"`'
            row["description"] += '; a number for a constant; one of a1, a2 may be `"equilibrium"` (below)'
        if row["key"] == "`activation.times`":
            row["default"] = "`[0]` (constant activations)"
    star[0]["description"] += '; required with an `"equilibrium"` activation (may also be given at the top level)'
    star[0]["default"] = "omitted"
    recorded = [
        hand_row(
            "activation.file",
            "string",
            "instead of `a1`, `a2` and `times`: a recorded excitation, a CSV file (header line; columns "
            "`time`, `a1`/`u1`, `a2`/`u2`), relative to the scenario file; each row a knot, interpolated "
            'linearly unless `interpolation = "step"` ([Recorded excitations](../scenarios.md#recorded-excitations))',
            default="omitted",
        ),
        hand_row(
            "activation.columns",
            "table",
            'with `file`: other column names for `time`, `a1`, `a2`, e.g. `{ time = "t", a1 = "triceps" }`',
            default="omitted",
        ),
    ]
    rows = activation + star + recorded
    check_documented(
        "[activation]",
        names(rows),
        accepted_keys(probe({"duration": 1.0, "activation": {UNKNOWN: 1}}), f"activation.{UNKNOWN}"),
    )
    out += [
        "## [activation]\n",
        "Open-loop activations (`ActivationSchedule`): constants (`a1 = 0.5`), or values at knot "
        'times (`times = [0, 1]`, `a1 = [0, 0.5]`). With `a2 = "equilibrium"` (or `a1`), the '
        "missing activation is solved from eq. (11) to hold `alpha_star` under the file's "
        "constant tip force and tip mass when the scenario is run (`EquilibriumActivation`).\n",
        table(rows),
    ]

    # [controller]
    options = field_rows(ControllerOptions, "controller.")
    head = [
        hand_row(
            "controller.gains",
            "string or table",
            "a gain preset name, or a table `{ preset = ..., c_s = ... }` overriding any gain "
            "([controller.gains](#controllergains))",
            default=code('"paper"'),
            choices=tuple(f'"{g}"' for g in GAIN_PRESETS),
        ),
        hand_row(
            "controller.position",
            "number or table",
            "the position reference α\\*(t) ([references](#controllerposition-controllerstiffness))",
            unit="rad",
            default="required",
        ),
        hand_row(
            "controller.stiffness",
            "number or table",
            "the stiffness reference K\\*_CNS(t), > 0 over the run "
            "([references](#controllerposition-controllerstiffness))",
            unit="Nm/rad",
            default="required",
        ),
    ]
    rows = head + options
    check_documented(
        "[controller]",
        names(rows),
        accepted_keys(probe({"duration": 1.0, "controller": {**controller, UNKNOWN: 1}}), f"controller.{UNKNOWN}"),
    )
    gains = field_rows(ControllerGains, "controller.gains.", defaults=_gain_default)
    _check_gains(gains, controller)
    pieces = field_rows(ReferencePiece, "controller.position.pieces[i].")
    check_documented(
        "a reference piece",
        names(pieces),
        accepted_keys(
            probe({"duration": 1.0, "controller": {**controller, "position": {"pieces": [{UNKNOWN: 1}]}}}),
            f"controller.position.pieces[0].{UNKNOWN}",
        ),
    )
    out += [
        "## [controller]\n",
        "The closed-loop controller of section 5 (`ControllerSpec`: `ControllerGains`, "
        "`ControllerOptions` and two references), instead of `[activation]`. "
        "[The controller](../controller.md) explains every block and the effect of every option.\n",
        table(rows),
        "### controller.gains\n",
        "Table 4's gains (`ControllerGains`). Defaults are the `paper` preset's; the "
        "`sample-sum` preset differs where noted (c_S × 1000: the adaptation integral read as a "
        "sum of 1 ms samples).\n",
        table(gains),
        "### controller.position, controller.stiffness\n",
        "A reference is a number (a constant), steps `{ times = [...], values = [...] }` (the "
        "first time 0), one piece's table `{ value, slope, amplitude, frequency, phase }`, or "
        "`{ pieces = [{ start, value, ... }, ...] }`, by increasing `start`, the first at 0. Each "
        "piece (`ReferencePiece`) holds from its `start` until the next one: r(t) = value + "
        "slope (t − start) + amplitude sin(frequency (t − start) + phase), in the reference's "
        "unit (rad for `position`, Nm/rad for `stiffness`).\n",
        table(pieces),
    ]

    # [[loads]]
    out += [
        "## [[loads]]\n",
        "Any number of `[[loads]]` tables, each with a `type`. A load torque τ_L > 0 pushes the "
        "lever down (eq. 7). Every load but `load_mass` acts on the window `start <= t < stop`; "
        "its edges are switch times the integrators stop at, so a pulse of any length is "
        "resolved exactly.\n",
    ]
    for name, cls in LOAD_TYPES.items():
        rows = field_rows(cls, "loads[i].")
        # The reader takes `type` out before it checks the rest, so its list lacks it.
        reader = probe({**minimal, "loads": [{"type": name, UNKNOWN: 1}]})
        check_documented(f"[[loads]] type {name!r}", names(rows), accepted_keys(reader, f"loads[0].{UNKNOWN}"))
        doc = textwrap.dedent(cls.__doc__ or "").strip().split("\n\n")[0]
        out += [f'### type = "{name}"\n', f"`{cls.__name__}`: {md(doc)}\n", table(rows)]

    # [output], [solver]
    for section, cls, what in (
        ("output", OutputOptions, "What a run records"),
        ("solver", SolverOptions, "How the plant is integrated"),
    ):
        rows = field_rows(cls, f"{section}.")
        check_documented(
            f"[{section}]",
            names(rows),
            accepted_keys(probe({**minimal, section: {UNKNOWN: 1}}), f"{section}.{UNKNOWN}"),
        )
        out += [f"## [{section}]\n", f"{what} (`{cls.__name__}`).\n", table(rows)]

    out += arm_reference()
    out += [
        "## Shipped scenarios\n",
        'The files in `scenarios/`, each runnable by name (`antagonist run fig7`, `ag.load_scenario("fig7")`; '
        "the `arm-*` files are [arm scenarios](#arm-scenarios), read by `read_arm_scenario`).\n",
        shipped("scenario"),
    ]
    return "\n".join(out)


def _check_gains(gains: list[dict], controller: dict):
    """``controller.gains`` as a table: the gain fields, and ``preset``, which the reader
    takes out before it checks the rest (so its message lists only the gains)."""
    from antagonist.control.controller import GAIN_PRESETS

    accepted = accepted_keys(
        probe({"duration": 1.0, "controller": {**controller, "gains": {UNKNOWN: 1}}}), f"controller.gains.{UNKNOWN}"
    )
    check_documented("controller.gains", names(gains), accepted)
    preset = hand_row(
        "controller.gains.preset",
        "string",
        "the gain set the other keys override",
        default=code('"paper"'),
        allowed_="one of the choices",
        choices=tuple(f'"{g}"' for g in GAIN_PRESETS),
    )
    gains.insert(0, preset)
