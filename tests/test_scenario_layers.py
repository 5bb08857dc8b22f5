"""Scenario layers: reading validates only, resolving solves, one key-path language."""

import dataclasses

import pytest

import antagonist as ag
from antagonist.model import equilibrium
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.parameters import get_path
from antagonist.scenario import core
from antagonist.scenario.keypaths import format_path, parse_path, with_changes
from antagonist.scenario.model import EquilibriumActivation
from antagonist.scenario.resolve import resolve_scenario
from antagonist.scenario.toml import read_scenario, read_scenario_file, scenario_from_dict

OPEN = """
duration = 1.0
[params]
preset = "paper"
[initial]
alpha = -0.4
[activation]
a1 = 0.5
a2 = "equilibrium"
alpha_star = -0.4
[[loads]]
type = "tip_force"
force = -15.0
[[loads]]
type = "load_mass"
mass = 3.0
"""


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def error_of(fn, *args, **kwargs) -> str:
    with pytest.raises(ag.ValidationError) as err:
        fn(*args, **kwargs)
    return str(err.value)


# --------------------------------------------------------------- reading vs resolving


def _no_physics(*args, **kwargs):
    raise AssertionError("solve_equilibrium called while reading")


def test_reading_an_equilibrium_does_no_physics(monkeypatch):
    monkeypatch.setattr(equilibrium, "solve_equilibrium", _no_physics)
    sc = read_scenario("fig3-high")
    assert sc.activation == EquilibriumActivation(given="a1", value=1.0, alpha_star=-0.4)
    assert sc.activation.solve == "a2"
    assert sc.alpha_star == -0.4
    assert not sc.resolved
    data = read_scenario_file(ag.bundled_scenario("fig3-high"))
    assert scenario_from_dict(data) == sc
    with pytest.raises(AssertionError, match="called while reading"):
        resolve_scenario(sc)  # the physics happens here, and only here


@pytest.mark.parametrize("name", ["fig3-high", "fig3-medium", "fig3-low"])
@pytest.mark.parametrize("params", ["paper", "calibrated"])
def test_resolving_gives_load_scenario_bit_for_bit(name, params):
    unresolved = read_scenario(name, params=params)
    resolved = resolve_scenario(unresolved)
    loaded = ag.load_scenario(ag.bundled_scenario(name), params=params)
    assert resolved == loaded
    assert resolved.resolved
    assert resolved.alpha_star == unresolved.alpha_star
    act = unresolved.activation
    eq = ag.solve_equilibrium(
        unresolved.plant, act.alpha_star, **{act.given: act.value}, load_force=-15.0, load_mass=3.0
    )
    assert loaded.activation.a2[0] == eq.a2  # exact: the same call with the same arguments
    assert loaded.activation == ag.ActivationSchedule.constant(act.value, eq.a2)


def test_fig3_high_calibrated_a2():
    a2 = resolve_scenario(read_scenario("fig3-high")).activation.a2[0]
    assert a2 == pytest.approx(0.9791, abs=5e-5)
    assert ag.load_scenario("fig3-high").activation.a2[0] == a2  # names work as in the CLI


def test_resolving_a_concrete_scenario_returns_it():
    for name in ("fig7", "probe-sine"):
        sc = read_scenario(name)
        assert resolve_scenario(sc) is sc
    sc = ag.load_scenario(ag.bundled_scenario("fig3-low"))
    assert resolve_scenario(sc) is sc


def test_solving_for_a1(tmp_path):
    text = OPEN.replace('a1 = 0.5\na2 = "equilibrium"', 'a1 = "equilibrium"\na2 = 0.6')
    sc = read_scenario(write(tmp_path, text))
    assert (sc.activation.given, sc.activation.solve) == ("a2", "a1")
    eq = ag.solve_equilibrium(sc.plant, -0.4, a2=0.6, load_force=-15.0, load_mass=3.0)
    assert resolve_scenario(sc).activation == ag.ActivationSchedule.constant(eq.a1, 0.6)


def test_infeasible_equilibrium_is_refused_when_resolved(tmp_path):
    path = write(tmp_path, OPEN.replace("force = -15.0", "force = 300.0"))
    sc = read_scenario(path)  # reading is fine: nothing is solved yet
    message = "activation: no feasible equilibrium at alpha_star = -0.4"
    assert message in error_of(resolve_scenario, sc)
    assert message in error_of(ag.load_scenario, path)
    assert message in error_of(core.scenario_from_dict, read_scenario_file(path))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("a1 = 0.5", "a1 = 1.5", "activation.a1: must be in [0, 1], got 1.5"),
        ("alpha_star = -0.4", 'alpha_star = "x"', "activation.alpha_star: must be finite [rad], got 'x'"),
        ("alpha_star = -0.4", "", "activation.alpha_star: is required when an activation is 'equilibrium'"),
        ("a1 = 0.5\n", "", "activation.a1: is required"),
        ("a1 = 0.5", 'a1 = "equilibrium"', "activation: only one of a1 and a2 can be 'equilibrium'"),
        ("a1 = 0.5", "a1 = 0.5\ntimes = [0.0]", "activation.a2: 'equilibrium' needs constant activations"),
        ("a1 = 0.5", 'a1 = 0.5\ninterpolation = "cubic"', "activation.interpolation: must be one of 'step'"),
    ],
)
def test_equilibrium_errors_when_read(tmp_path, monkeypatch, old, new, message):
    monkeypatch.setattr(equilibrium, "solve_equilibrium", _no_physics)
    assert message in error_of(read_scenario, write(tmp_path, OPEN.replace(old, new)))


def test_equilibrium_scenario_in_python():
    plant = ag.preset("paper")
    act = EquilibriumActivation(given="a1", value=0.5, alpha_star=-0.4)
    sc = ag.Scenario(plant=plant, duration=1.0, activation=act)
    assert sc.alpha_star == -0.4  # taken from the equilibrium
    assert resolve_scenario(sc).activation.a2[0] == ag.solve_equilibrium(plant, -0.4, a1=0.5).a2
    assert "Scenario.alpha_star: must equal the equilibrium's alpha_star = -0.4" in error_of(
        ag.Scenario, plant=plant, duration=1.0, activation=act, alpha_star=0.1
    )
    assert "EquilibriumActivation.given: must be one of 'a1', 'a2'" in error_of(
        EquilibriumActivation, given="a3", value=0.5, alpha_star=0.0
    )
    assert "EquilibriumActivation.value: must be in [0, 1], got -0.1" in error_of(
        EquilibriumActivation, given="a1", value=-0.1, alpha_star=0.0
    )


def test_old_module_keeps_its_names_and_its_contract():
    assert (core.Scenario, core.SolverOptions) == (ag.Scenario, ag.SolverOptions)
    assert (core.load_scenario, core.with_changes) == (ag.load_scenario, with_changes)
    data = read_scenario_file(ag.bundled_scenario("fig3-high"))
    # core.scenario_from_dict resolves, as it always did: sweeps run and analyse its result.
    assert core.scenario_from_dict(data) == ag.load_scenario(ag.bundled_scenario("fig3-high"))


# ----------------------------------------------------------------------------- schema


@pytest.mark.parametrize("line", ["", "schema = 1\n"])
def test_schema_1_or_none(tmp_path, line):
    sc = read_scenario(write(tmp_path, line + OPEN))
    assert sc.duration == 1.0


@pytest.mark.parametrize(("value", "shown"), [("2", "2"), ("0", "0"), ('"1"', "'1'"), ("1.0", "1.0"), ("true", "True")])
def test_other_schemas_are_refused(tmp_path, value, shown):
    text = f"schema = {value}\nunknown_future_key = 3\n" + OPEN  # the version is reported first
    message = f"schema: unsupported scenario schema {shown}; this version reads 1"
    assert message in error_of(read_scenario, write(tmp_path, text))


# ---------------------------------------------------------------- activation dynamics


def test_activation_dynamics_by_overrides(tmp_path):
    text = OPEN.replace('preset = "paper"', 'preset = "paper"\noverrides.activation_dynamics.model = "first_order"')
    sc = read_scenario(write(tmp_path, text))
    assert sc.plant.activation_dynamics == ActivationDynamics(model="first_order")
    assert sc.params_label == "paper + overrides"


def test_activation_dynamics_table_is_the_same_as_overrides(tmp_path):
    keys = 'model = "degroote2016"\ntau_act = 0.01\ntau_deact = 0.04\nsmoothing = 5.0\n'
    short = read_scenario(write(tmp_path, OPEN + "[params.activation_dynamics]\n" + keys, "a.toml"))
    long = read_scenario(write(tmp_path, OPEN + "[params.overrides.activation_dynamics]\n" + keys, "b.toml"))
    assert short.plant == long.plant
    dyn = short.plant.activation_dynamics
    assert (dyn.model, dyn.tau_act, dyn.tau_deact, dyn.smoothing) == ("degroote2016", 0.01, 0.04, 5.0)
    assert short.plant.extensor == ag.preset("paper").extensor
    assert short.params_label == "paper + overrides"


def test_activation_dynamics_off_by_default():
    assert not read_scenario("fig3-high").plant.activation_dynamics.enabled


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            "[params.activation_dynamics]\ntau_act = 2",
            "params.activation_dynamics.tau_act: must be in (0, 1] [s], got 2",
        ),
        (
            "[params.overrides.activation_dynamics]\ntau_act = 2",
            "params.overrides.activation_dynamics.tau_act: must be in (0, 1] [s], got 2",
        ),
        (
            '[params.activation_dynamics]\nmodel = "fast"',
            "params.activation_dynamics.model: must be one of 'none', 'first_order', 'degroote2016', got 'fast'",
        ),
        (
            "[params.activation_dynamics]\ntau = 0.01",
            "params.activation_dynamics.tau: unknown key; expected one of: model, tau_act, tau_deact, smoothing",
        ),
        (
            "[params.activation_dynamics]\ntau_deact = 0",
            "params.activation_dynamics.tau_deact: must be in (0, 1] [s], got 0",
        ),
        (
            "[params.activation_dynamics]\ntau_act = 0.02\n[params.overrides.activation_dynamics]\ntau_act = 0.03",
            "params.activation_dynamics.tau_act: is also set as params.overrides.activation_dynamics.tau_act",
        ),
    ],
)
def test_activation_dynamics_errors(tmp_path, table, message):
    assert message in error_of(read_scenario, write(tmp_path, OPEN + table + "\n"))


def test_activation_dynamics_by_key_path():
    data = read_scenario_file(ag.bundled_scenario("fig3-high"))
    for path in ("params.activation_dynamics.model", "params.overrides.activation_dynamics.model"):
        sc = scenario_from_dict(with_changes(data, {path: "first_order", "initial.a2": 0.5}))
        assert sc.plant.activation_dynamics.model == "first_order"
        assert sc.initial.a2 == 0.5


# ---------------------------------------------------------------- initial activations

DYNAMIC = OPEN + '[params.activation_dynamics]\nmodel = "first_order"\n'


def test_initial_activations_with_dynamics(tmp_path):
    sc = read_scenario(write(tmp_path, DYNAMIC.replace("alpha = -0.4", "alpha = -0.4\na1 = 0.2\na2 = 1")))
    assert (sc.initial.a1, sc.initial.a2) == (0.2, 1.0)
    sc = read_scenario(write(tmp_path, DYNAMIC))
    assert (sc.initial.a1, sc.initial.a2) == (None, None)  # the first excitation u(0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (DYNAMIC.replace("alpha = -0.4", "alpha = -0.4\na1 = 1.5"), "initial.a1: must be in [0, 1], got 1.5"),
        (DYNAMIC.replace("alpha = -0.4", 'alpha = -0.4\na2 = "u"'), "initial.a2: must be in [0, 1], got 'u'"),
        (OPEN.replace("alpha = -0.4", "alpha = -0.4\na1 = 0.2"), "initial.a1: applies only with activation dynamics"),
        (OPEN.replace("alpha = -0.4", "alpha = -0.4\na2 = 0.2"), "initial.a2: applies only with activation dynamics"),
        (OPEN.replace("alpha = -0.4", "alpha = -0.4\na0 = 0.2"), "expected one of: alpha, omega, a1, a2"),
    ],
)
def test_initial_activation_errors(tmp_path, text, message):
    assert message in error_of(read_scenario, write(tmp_path, text))


def test_initial_activations_in_python():
    assert (ag.InitialState().a1, ag.InitialState().a2) == (None, None)
    assert "InitialState.a2: must be in [0, 1], got -1" in error_of(ag.InitialState, a2=-1)
    plant = ag.preset("paper")
    schedule = ag.ActivationSchedule.constant(0.2, 0.2)
    initial = ag.InitialState(a1=0.3)
    message = "Scenario.initial.a1: applies only with activation dynamics"
    assert message in error_of(ag.Scenario, plant=plant, duration=1.0, activation=schedule, initial=initial)
    dynamic = plant.replace({"activation_dynamics.model": "first_order"})
    assert ag.Scenario(plant=dynamic, duration=1.0, activation=schedule, initial=initial).initial.a1 == 0.3


# -------------------------------------------------------------------------- key paths


@pytest.mark.parametrize(
    ("path", "parts"),
    [
        ("duration", ["duration"]),
        ("loads[1].amplitude", ["loads", 1, "amplitude"]),
        ("controller.stiffness.values[0]", ["controller", "stiffness", "values", 0]),
        ("a[0][12].b", ["a", 0, 12, "b"]),
        ("params.overrides.joint.limits.enabled", ["params", "overrides", "joint", "limits", "enabled"]),
        ("sweep-key_2", ["sweep-key_2"]),
    ],
)
def test_parse_path(path, parts):
    assert parse_path(path) == parts
    assert format_path(parts) == path


BAD_PATHS = ["", "a..b", ".a", "a.", "[0]", "a.[0]", "a[-1]", "a[x]", "a[0]b", "a[0", "a b", "a]"]


@pytest.mark.parametrize("path", BAD_PATHS)
def test_bad_paths(path):
    assert "is not a key path like 'loads[1].amplitude'" in error_of(parse_path, path)
    assert "is not a key path" in error_of(with_changes, {}, {path: 1})


def _leaf_paths(obj, prefix=""):
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        path = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            yield from _leaf_paths(value, path + ".")
        else:
            yield path


def test_dict_and_dataclass_key_paths_agree():
    """Every plant parameter path means the same to both sides: set through a scenario's TOML
    dict (``with_changes``, then ``params.overrides``) or on the dataclass (``PlantParams.replace``)."""
    data = read_scenario_file(ag.bundled_scenario("fig3-low"))
    plant = scenario_from_dict(data).plant
    paths = list(_leaf_paths(plant))
    assert {"activation_dynamics.tau_act", "joint.limits.stiffness", "flexor.v_max"} <= set(paths)
    for path in paths:
        assert parse_path(path) == path.split(".")
        value = get_path(plant, path)
        if value is None:  # an optional value (e.g. a derived L0): set one
            new = 0.1
        else:
            new = (not value) if isinstance(value, bool) else "first_order" if isinstance(value, str) else value * 0.99
        try:
            expected = plant.replace({path: new})
        except ag.ValidationError as err:
            message = f"params.overrides.{err}"
            assert message in error_of(scenario_from_dict, with_changes(data, {f"params.overrides.{path}": new}))
            continue
        assert scenario_from_dict(with_changes(data, {f"params.overrides.{path}": new})).plant == expected, path


@pytest.mark.parametrize("path", ["a..b", ".a", "a."])
def test_paths_both_sides_refuse(path):
    assert "is not a key path" in error_of(ag.replace_path, ag.preset("paper"), path, 1.0)
    assert "is not a key path" in error_of(parse_path, path)
