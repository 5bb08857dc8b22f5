"""The OpenSim export (antagonist.interop.opensim): the written model, loaded back with OpenSim.

Static comparison at zero velocity, activations set directly in the state. Where the two
models agree by construction (moment arms, fibre lengths, the active force at ΔL = 0, the
stops, gravity and inertia) the tolerances are tight; where the curves differ (the
force-length shapes away from the optimum, DeGroote's passive curve) the measured
differences are printed and held to the bounds the module docstring states.

Without the ``opensim`` package these tests skip, except in CI (``CI=true``) on the
platforms where the ``test`` extra installs it: there a skip would hide a broken export,
so they fail.
"""

import dataclasses
import json
import math
import os
import platform
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main
from antagonist.errors import ValidationError
from antagonist.interop import degroote as dg
from antagonist.interop.opensim import import_opensim, osim_mapping, to_osim

#: Where the ``opensim`` extra installs (pyproject.toml's marker: the platforms with wheels).
WHEELS = (3, 11) <= sys.version_info[:2] < (3, 14) and platform.system() == "Linux" and platform.machine() == "x86_64"
ANGLES = np.linspace(-math.pi / 3, math.pi / 4, 15)  # the working range
LEVELS = (0.0, 0.5, 1.0)


@pytest.fixture(scope="module")
def osim():
    try:
        module = import_opensim()
    except ImportError:
        if os.environ.get("CI") == "true" and WHEELS:
            pytest.fail("the test extra installs opensim here, yet it is missing: the export would go untested")
        pytest.skip("the optional dependency opensim is not installed")
    module.Logger.removeFileSink()  # else loading a model writes opensim.log into the working folder
    level = module.Logger.getLevelString()
    module.Logger.setLevelString("warn")
    yield module
    module.Logger.setLevelString(level)


class Loaded:
    """A written .osim loaded back: evaluate each muscle at (α, a1, a2), ω = 0."""

    def __init__(self, osim, path):
        self.osim = osim
        self.model = osim.Model(str(path))
        self.state = self.model.initSystem()
        self.coordinate = self.model.getCoordinateSet().get("alpha")
        self.muscles = [self.model.getMuscles().get(name) for name in ("extensor", "flexor")]

    def at(self, alpha, a1, a2, stage="dynamics"):
        s, c = self.state, self.coordinate
        c.setValue(s, float(alpha))
        c.setSpeedValue(s, 0.0)
        self.model.realizeVelocity(s)
        for m, a in zip(self.muscles, (a1, a2), strict=True):
            m.setActivation(s, float(a))  # with a = u (no activation dynamics) this sets the control
        # A rigid tendon has no fibre state: equilibrateMuscles would have nothing to solve.
        (self.model.realizeAcceleration if stage == "acceleration" else self.model.realizeDynamics)(s)
        return s

    def torque(self, alpha, a1, a2):
        s = self.at(alpha, a1, a2)
        return sum(m.computeMomentArm(s, self.coordinate) * m.getTendonForce(s) for m in self.muscles)


@pytest.fixture(scope="module")
def paper_model(osim, tmp_path_factory):
    plant = ag.preset("paper")
    path = to_osim(plant, tmp_path_factory.mktemp("osim") / "paper.osim")
    return plant, osim_mapping(plant), Loaded(osim, path)


def test_degroote_curves_are_opensims(osim):
    m = osim.DeGrooteFregly2016Muscle()
    m.set_passive_fiber_strain_at_one_norm_force(0.45)
    lengths = np.linspace(0.3, 1.7, 57)
    speeds = np.linspace(-1.0, 1.0, 41)
    ours = dg.active_force_length(lengths)
    theirs = [m.calcActiveForceLengthMultiplier(x) for x in lengths]
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-14)
    theirs = [m.calcPassiveForceMultiplier(x) for x in lengths]
    np.testing.assert_allclose(dg.passive_force_length(lengths, 0.45), theirs, rtol=1e-12, atol=1e-14)
    theirs = [m.calcForceVelocityMultiplier(v) for v in speeds]
    np.testing.assert_allclose(dg.force_velocity(speeds), theirs, rtol=1e-12, atol=1e-14)
    h = 1e-4
    fd = (m.calcActiveForceLengthMultiplierDerivative(1 + h) - m.calcActiveForceLengthMultiplierDerivative(1 - h)) / (
        2 * h
    )
    assert fd == pytest.approx(dg.ACTIVE_CURVATURE, rel=1e-6)


def test_moment_arms_and_fibre_lengths_are_the_pulleys(paper_model):
    """By construction: the moment arm is exactly ∓r and the fibre length L0 + ΔL, over the working range and beyond."""
    plant, mapping, loaded = paper_model
    r = plant.joint.radius
    lo, hi = mapping.exact_range
    angles = np.concatenate([ANGLES, np.linspace(lo + 1e-3, hi - 1e-3, 15)])
    arm_error = fibre_error = 0.0
    for alpha in angles:
        s = loaded.at(alpha, 0.5, 0.5)
        for m, spec in zip(loaded.muscles, mapping.muscles, strict=True):
            arm_error = max(arm_error, abs(m.computeMomentArm(s, loaded.coordinate) - (-spec.sign * r)))
            wanted = spec.optimal_fiber_length + spec.delta_l(alpha, r)
            fibre_error = max(fibre_error, abs(m.getFiberLength(s) - wanted))
    print(f"\nmoment arms: max |arm - r| = {arm_error:.2e} m; fibre lengths: max error {fibre_error:.2e} m")
    assert arm_error < 1e-12
    assert fibre_error < 1e-12


@pytest.mark.parametrize("which", ["extensor", "flexor"])
@pytest.mark.parametrize("a", [0.5, 1.0])
def test_force_and_torque_at_the_optimum(paper_model, which, a):
    """At ΔL = 0 and rest the active force is a F_max exactly, plus DeGroote's passive 0.0183 F_max (ours 0).

    So at a = 1 force and torque agree within 2 % (1.8 %); at lower activations the same
    passive force is a larger fraction.
    """
    plant, mapping, loaded = paper_model
    index = 0 if which == "extensor" else 1
    spec, muscle = mapping.muscles[index], loaded.muscles[index]
    alpha = -spec.sign * spec.params.l_off / plant.joint.radius  # ΔL = 0; the flexor's is below α_min
    a1, a2 = (a, 0.0) if which == "extensor" else (0.0, a)
    s = loaded.at(alpha, a1, a2)
    f_max = spec.params.f_max
    assert muscle.getActiveFiberForce(s) == pytest.approx(a * f_max, rel=1e-12)
    passive = f_max * float(dg.passive_force_length(1.0, spec.passive_strain))
    assert muscle.getPassiveFiberForce(s) == pytest.approx(passive, rel=1e-12)
    assert passive / f_max == pytest.approx(0.0183, abs=5e-5)
    ours = ag.muscle_forces(plant, alpha, 0.0, a1, a2)[index]
    theirs = muscle.getTendonForce(s)
    assert theirs == pytest.approx(ours + passive, rel=1e-12)
    tau_ours, tau_theirs = ag.net_torque(plant, alpha, 0.0, a1, a2), loaded.torque(alpha, a1, a2)
    print(f"\n{which} at dL = 0, a = {a}: force {theirs:.2f} vs {ours:.2f} N ({theirs / ours - 1:+.2%}); "
          f"torque {tau_theirs:.3f} vs {tau_ours:.3f} Nm ({tau_theirs / tau_ours - 1:+.2%})")  # fmt: skip
    if a == 1.0:
        assert theirs == pytest.approx(ours, rel=0.02)
        assert tau_theirs == pytest.approx(tau_ours, rel=0.02)


def test_torque_over_the_working_range(paper_model):
    """Elsewhere the force-length curves differ: at most 2.5 Nm (module docstring); printed for the record."""
    plant, mapping, loaded = paper_model
    rows, worst = [], 0.0
    for a1 in LEVELS:
        for a2 in LEVELS:
            theirs = np.array([loaded.torque(x, a1, a2) for x in ANGLES])
            # the mapping's own account of OpenSim's curves (its notes' numbers) is OpenSim's
            np.testing.assert_allclose(mapping.torque(ANGLES, a1, a2), theirs, rtol=1e-10, atol=1e-10)
            ours = ag.net_torque(plant, ANGLES, 0.0, a1, a2)
            err = np.abs(theirs - ours)
            worst = max(worst, float(err.max()))
            rows.append(
                f"a1 = {a1:3} a2 = {a2:3}: max |dtau| = {err.max():.3f} Nm at alpha = {ANGLES[err.argmax()]:+.3f}"
            )
    print(
        "\n" + "\n".join(rows) + f"\nworst {worst:.3f} Nm (r F_max,2 = {plant.joint.radius * plant.flexor.f_max:g} Nm)"
    )
    assert worst < 2.5
    # The mapping's own account of the active F-L differences bounds the a = 1 cases.
    for m in mapping.muscles:
        assert m.fl_max < 0.06


def test_mass_inertia_gravity_and_tip_mass(osim, tmp_path):
    """Angular acceleration at rest: J_tot α'' = τ_muscles − τ_G, with the scenario's 3 kg tip mass."""
    scenario = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    plant, load_mass = scenario.plant, scenario.load_mass
    assert load_mass == 3.0
    loaded = Loaded(osim, to_osim(scenario, tmp_path / "fig3-high.osim"))
    inertia = plant.constants(load_mass).inertia
    for alpha in ANGLES[1:-1]:  # inside the stops
        s = loaded.at(alpha, 0.7, 0.3, stage="acceleration")
        tau = sum(m.computeMomentArm(s, loaded.coordinate) * m.getTendonForce(s) for m in loaded.muscles)
        wanted = (tau - ag.gravity_torque(plant, alpha, load_mass=load_mass)) / inertia
        assert loaded.coordinate.getAccelerationValue(s) == pytest.approx(wanted, rel=1e-9, abs=1e-9)


def test_stops_are_ours_beyond_the_transition(paper_model):
    plant, _, loaded = paper_model
    stops = loaded.osim.CoordinateLimitForce.safeDownCast(loaded.model.getForceSet().get("stops"))
    for alpha in (plant.joint.alpha_min - 0.05, plant.joint.alpha_max + 0.05):
        s = loaded.at(alpha, 0.0, 0.0)
        assert stops.calcLimitForce(s) == pytest.approx(ag.limit_torque(plant, alpha, 0.0), rel=1e-9)


def test_activation_dynamics_degroote2016_is_the_same_law(osim, tmp_path):
    # OpenSim 4.6 caches the time constants of the first DeGroote muscle whose activation
    # derivative it evaluates in a process; this is the only test that evaluates any.
    dynamics = ag.ActivationDynamics(model="degroote2016")
    plant = ag.preset("paper").replace({"activation_dynamics": dynamics})
    loaded = Loaded(osim, to_osim(plant, tmp_path / "act.osim"))
    model, s = loaded.model, loaded.state
    from antagonist.model.activation_dynamics import activation_rate_kernel

    for u, a in [(1.0, 0.1), (0.2, 0.9), (0.5, 0.5), (0.6, 0.55)]:
        loaded.coordinate.setValue(s, 0.0)
        model.realizeVelocity(s)
        controls = model.updControls(s)
        for m in loaded.muscles:
            m.setControls(osim.Vector(1, u), controls)
            m.setActivation(s, a)
        model.setControls(s, controls)
        model.realizeAcceleration(s)
        for m in loaded.muscles:
            wanted = activation_rate_kernel(u, a, dynamics.constants())
            assert m.getStateVariableDerivativeValue(s, "activation") == pytest.approx(wanted, rel=1e-12)


def test_forward_simulation_settles_where_the_mapping_says(osim, tmp_path):
    """The file runs in OpenSim: constant excitations (Fig. 3c's, no tip force) settle at the static balance."""
    scenario = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    mapping = osim_mapping(scenario)
    model = osim.Model(str(to_osim(mapping, tmp_path / "fig3-high.osim")))
    controller = osim.PrescribedController()
    for name, u in (("extensor", 1.0), ("flexor", 0.979)):
        controller.addActuator(model.getMuscles().get(name))
        controller.prescribeControlForActuator(name, osim.Constant(u))
    model.addController(controller)
    state = model.initSystem()
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-8)
    manager.initialize(state)
    alpha = model.getCoordinateSet().get("alpha").getValue(manager.integrate(20.0))
    grid = np.linspace(-1.0, 0.0, 100001)
    balance = mapping.torque(grid, 1.0, 0.979) - ag.gravity_torque(scenario.plant, grid, load_mass=scenario.load_mass)
    (crossing,) = np.nonzero(np.diff(np.sign(balance)))
    print(f"\nsettled at {alpha:.4f} rad; static balance of the OpenSim curves {grid[crossing[0]]:.4f}")
    assert alpha == pytest.approx(grid[crossing[0]], abs=2e-3)


def test_file_is_xml_with_the_differences_on_top(osim, tmp_path):
    path = tmp_path / "paper.osim"
    path.write_text("old")
    assert to_osim(ag.preset("calibrated"), path, fit="curvature") == path
    text = path.read_text(encoding="utf-8")
    assert text.startswith('<?xml version="1.0" encoding="UTF-8" ?>\n<!--\nWritten by antagonist')
    comment = text[text.index("<!--") : text.index("-->")]
    for note in osim_mapping(ag.preset("calibrated"), fit="curvature").notes():
        assert note.replace("--", "- -") in comment
    assert ET.parse(path).getroot().tag == "OpenSimDocument"
    assert [p.name for p in tmp_path.iterdir()] == ["paper.osim"]  # the temporary file is gone


def test_mapping_numbers_without_opensim():
    mapping = osim_mapping(ag.preset("paper"))
    ext, flex = mapping.muscles
    assert (ext.sign, flex.sign) == (1, -1)
    assert min(ext.tendon_slack_length, flex.tendon_slack_length) == pytest.approx(0.10)
    assert ext.max_contraction_velocity * ext.optimal_fiber_length == pytest.approx(150.0)
    # passive force F_max where ours reaches it: ΔL = p_L0 / √K_p
    for m in mapping.muscles:
        l_one = 1 + m.params.p_l0 / math.sqrt(m.params.k_p) / m.optimal_fiber_length
        assert dg.passive_force_length(l_one, m.passive_strain) == pytest.approx(1.0)
    lo, hi = mapping.exact_range
    assert lo < ag.preset("paper").joint.alpha_min
    assert hi > ag.preset("paper").joint.alpha_max
    curvature = osim_mapping(ag.preset("paper"), fit="curvature")
    assert curvature.extensor.optimal_fiber_length == pytest.approx(0.08 * math.sqrt(-dg.ACTIVE_CURVATURE / 2))
    with pytest.raises(ValidationError, match="fit"):
        osim_mapping(ag.preset("paper"), fit="best")


def test_cli_export(osim, tmp_path, capsys):
    path = tmp_path / "out" / "fig3.osim"
    assert main(["export", "fig3-high", "--osim", str(path), "--params", "paper"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"wrote {path}")
    assert "DeGrooteFregly2016Muscle" in out
    loaded = Loaded(osim, path)
    assert loaded.model.getBodySet().getSize() == 2  # the lever and the tip load
    assert main(["export", "fig3-low", "--osim", str(path), "--fit", "curvature", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["file"] == str(path)
    assert out["muscles"]["flexor"]["optimal_fiber_length"] == pytest.approx(0.06 * math.sqrt(-dg.ACTIVE_CURVATURE / 2))
    assert out["muscles"]["extensor"]["ignore_tendon_compliance"] is True


def test_cli_export_without_opensim_is_a_one_line_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "opensim", None)  # `import opensim` raises ImportError
    path = tmp_path / "x.osim"
    assert main(["export", "fig3-high", "--osim", str(path)]) == 2
    err = capsys.readouterr().err
    assert (
        err
        == 'antagonist export: error: export --osim needs the optional dependency: pip install "antagonist[opensim]"\n'
    )
    assert not path.exists()


def _refused(capsys, argv, key):
    """``argv`` exits 2 with one line on stderr naming ``key``, nothing on stdout, no traceback."""
    try:
        status = main(argv)
    except SystemExit as stop:  # argparse's own refusals
        status = stop.code
    assert status == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"antagonist export: error: {key}"), lines[0]
    assert "Traceback" not in captured.err
    return lines[0]


@pytest.mark.parametrize("target", ["", " ", "new/", ".", "..", "new/.."])
def test_cli_export_osim_must_name_a_file(tmp_path, monkeypatch, capsys, target):
    monkeypatch.chdir(tmp_path)
    line = _refused(capsys, ["export", "fig8", "--osim", target], "--osim: must name a file")
    assert repr(target) in line
    assert list(tmp_path.iterdir()) == []


def test_cli_export_osim_refuses_a_folder_a_file_in_the_way_and_a_device(tmp_path, capsys):
    _refused(capsys, ["export", "fig8", "--osim", str(tmp_path)], "--osim: must name a file")
    (tmp_path / "afile").write_text("keep")
    line = _refused(capsys, ["export", "fig8", "--osim", str(tmp_path / "afile" / "x.osim")], "--osim")
    assert "is a file" in line
    _refused(capsys, ["export", "fig8", "--osim", str(tmp_path / "afile" / "sub" / "x.osim")], "--osim")
    assert (tmp_path / "afile").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    if os.path.exists("/dev/null"):
        _refused(capsys, ["export", "fig8", "--osim", "/dev/null"], "--osim: must name a regular file")


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root writes in read-only folders")
def test_cli_export_osim_in_a_read_only_folder(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        for target in (ro / "x.osim", ro / "sub" / "x.osim"):
            _refused(capsys, ["export", "fig8", "--osim", str(target)], "--osim: cannot")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux's /proc, where no one can write")
def test_cli_export_osim_where_nothing_can_be_written(capsys):
    _refused(capsys, ["export", "fig8", "--osim", "/proc/x.osim"], "--osim: cannot write in")
    _refused(capsys, ["export", "fig8", "--osim", "/proc/antagonist-x/x.osim"], "--osim: cannot create")


def _massless(tmp_path, loads=""):
    path = tmp_path / "m0.toml"
    path.write_text(
        'name = "m0"\nduration = 1.0\n[params]\npreset = "calibrated"\noverrides = { joint = { mass = 0.0 } }\n'
        f"[activation]\na1 = 0.1\na2 = 0.1\n{loads}"
    )
    return path


def test_cli_export_massless_lever_is_refused_up_front(tmp_path, monkeypatch, capsys):
    import antagonist.interop.opensim as mod

    def no_opensim():
        raise AssertionError("OpenSim was loaded for a scenario that cannot be exported")

    monkeypatch.setattr(mod, "import_opensim", no_opensim)
    target = tmp_path / "new" / "m0.osim"
    line = _refused(capsys, ["export", str(_massless(tmp_path)), "--osim", str(target)], "joint.mass: must be > 0")
    assert "OpenSim" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m0.toml"]  # the folder it made is gone


def test_massless_lever_with_a_tip_mass_is_exact(osim, tmp_path):
    """A massless lever welded to a tip mass is a model OpenSim accepts: exported as it is."""
    base = ag.preset("calibrated")
    plant = dataclasses.replace(base, joint=dataclasses.replace(base.joint, mass=0.0), tip_mass=1.0)
    loaded = Loaded(osim, to_osim(plant, tmp_path / "m0.osim"))
    assert loaded.model.getBodySet().get("lever").getMass() == 0.0
    with pytest.raises(ValidationError, match=r"joint\.mass"):
        osim_mapping(dataclasses.replace(plant, tip_mass=0.0))


@pytest.mark.parametrize(
    ("argv", "key"),
    [
        (["nope"], "scenario: no shipped scenario named 'nope'"),
        (["fig88"], "scenario: no shipped scenario named 'fig88'"),
        ([""], "scenario: must be"),
        (["missing.toml"], "missing.toml: scenario file not found"),
        (["fig8", "--fit", "nope"], "--fit: invalid choice"),
        (["fig8", "--params", "nope"], "--params: invalid choice"),
    ],
)
def test_cli_export_bad_input_is_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys, argv, key):
    monkeypatch.chdir(tmp_path)
    _refused(capsys, ["export", *argv, "--osim", "new/x.osim"], key)
    assert list(tmp_path.iterdir()) == []


def test_to_osim_path_must_name_a_file(osim):
    with pytest.raises(ValidationError, match="path: must name a file"):
        to_osim(ag.preset("paper"), "")


@pytest.mark.parametrize(
    ("scenario", "fragment"),
    [
        (
            "fig3-high-tendon",
            "tendon.model: the OpenSim export maps the paper's muscle only (tendon.model = 'rigid'), "
            "got 'degroote2016'",
        ),
        (None, "curves: the OpenSim export maps the paper's muscle only (curves = 'paper'), got 'millard2012'"),
    ],
)
def test_export_refuses_what_it_would_not_carry_over(scenario, fragment):
    """A compliant tendon or another curve family is refused, not exported as the paper's muscle."""
    from antagonist.interop.opensim import osim_mapping

    source = (
        ag.load_scenario(ag.bundled_scenario(scenario))
        if scenario
        else ag.preset("paper").replace({"curves": "millard2012"})
    )
    with pytest.raises(ag.ValidationError) as err:
        osim_mapping(source)
    assert str(err.value) == fragment
