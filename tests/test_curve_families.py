"""Muscle curve families (antagonist.model.curves) against independent implementations.

* Millard 2012 and De Groote 2016 as renormalised by OpenSim 4.6: OpenSim's own curves
  (``ActiveForceLengthCurve`` & co. ``calcValue``/``calcDerivative``; the
  ``DeGrooteFregly2016Muscle.calc...`` functions); where OpenSim has no derivative
  (De Groote's force-velocity curve, Thelen's Gaussian), a five-point finite difference
  of its values.
* De Groote 2016 with the paper's constants: ``sympy.physics.biomechanics``, derivatives
  and integrals by sympy.
* The Gaussian family: OpenSim's ``Thelen2003Muscle`` and sympy's derivative.

Tolerance everywhere (unless a comment says why not): 1e-9 absolute plus 1e-9 relative,
on dense grids over each curve's domain (and past its ends where the curve continues).
Then the families as the joint uses them: the paper's variables mapped onto the
normalised ones, stiffness (9) and viscosity against finite differences of the torque,
the potential energy against the conservative torque, and a run with each family.

Without ``opensim`` (it has wheels for CPython 3.11-3.13 on Linux x86_64 only) or
``sympy`` the tests needing them skip, except in CI (``CI=true``) where the test extra
installs them: there they fail.
"""

import math
import platform
import sys

import numpy as np
import pytest

import antagonist as ag
from antagonist.model.curves import FAMILIES, gaussian, optimal_fiber_length
from antagonist.model.curves import degroote2016 as dg
from antagonist.model.curves import millard2012 as millard
from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes
from conftest import optional_module

WHEELS = (3, 11) <= sys.version_info[:2] < (3, 14) and platform.system() == "Linux" and platform.machine() == "x86_64"
NORMALISED = [f for f in FAMILIES if f != "paper"]
H = 2e-4  # five-point stencil step: truncation ~h⁴ f⁽⁵⁾/30 < 1e-12 here, rounding ~1e-16/h < 1e-12


def assert_close(ours, reference, what):
    ours, reference = np.asarray(ours, dtype=float), np.asarray(reference, dtype=float)
    excess = np.abs(ours - reference) - (1e-9 + 1e-9 * np.abs(reference))
    i = int(np.argmax(excess))
    assert excess[i] <= 0.0, f"{what}: ours {ours.flat[i]!r}, reference {reference.flat[i]!r} at index {i}"


def five_point(f, x):
    return (f(x - 2 * H) - 8 * f(x - H) + 8 * f(x + H) - f(x + 2 * H)) / (12 * H)


@pytest.fixture(scope="module")
def osim():
    module = optional_module("opensim", in_ci=WHEELS)
    module.Logger.removeFileSink()
    module.Logger.setLevelString("error")
    return module


@pytest.fixture(scope="module")
def sp():
    return optional_module("sympy")


def sympy_curve(sp, name, derivative=0):
    """A sympy.physics.biomechanics curve with the 2016 constants, as a numpy function."""
    from sympy.physics import biomechanics as bm

    x = sp.Symbol("x")
    expr = getattr(bm, name).with_defaults(x).doit()
    return sp.lambdify(x, sp.diff(expr, x, derivative) if derivative else expr, "numpy")


# ------------------------------------------------------------------ Millard 2012 vs OpenSim

MILLARD = {  # curve, OpenSim class, grid over its domain and past both ends
    "active": (millard.active_force_length, millard.active_force_length_slope, "ActiveForceLengthCurve", (0.3, 2.0)),
    "velocity": (millard.force_velocity, millard.force_velocity_slope, "ForceVelocityCurve", (-1.3, 1.3)),
    "fiber": (millard.fiber_force_length, millard.fiber_force_length_slope, "FiberForceLengthCurve", (0.8, 1.9)),
    "tendon": (millard.tendon_force_length, millard.tendon_force_length_slope, "TendonForceLengthCurve", (0.98, 1.07)),
}


@pytest.mark.parametrize("curve", MILLARD)
def test_millard_curves_and_slopes_are_opensims(osim, curve):
    value, slope, cls, (lo, hi) = MILLARD[curve]
    theirs = getattr(osim, cls)()
    domain = theirs.getCurveDomain()
    x = np.unique(np.concatenate([np.linspace(lo, hi, 4001), [domain.get(0), domain.get(1)]]))
    assert_close(value(x), [theirs.calcValue(float(v)) for v in x], f"{curve} value")
    assert_close(slope(x), [theirs.calcDerivative(float(v), 1) for v in x], f"{curve} slope")


@pytest.mark.parametrize(
    ("curve", "integral", "cls", "grid"),
    [
        ("fiber", millard.fiber_force_length_integral, "FiberForceLengthCurve", (0.9, 1.9)),
        ("tendon", millard.tendon_force_length_integral, "TendonForceLengthCurve", (0.99, 1.06)),
    ],
)
def test_millard_integrals_are_exact(osim, curve, integral, cls, grid):
    """∫ y dx is a polynomial per segment here; checked against adaptive quadrature of OpenSim's
    own values (1e-9), and against OpenSim's calcIntegral, which integrates numerically and
    fits a spline to the result: that one is good to 1.8e-5 only (measured), so 5e-5 there."""
    from scipy.integrate import quad

    theirs = getattr(osim, cls)()
    x0 = theirs.getCurveDomain().get(0)
    x = np.linspace(*grid, 41)
    quadrature = [quad(theirs.calcValue, x0, v, epsabs=1e-13, epsrel=1e-13, limit=200)[0] for v in x]
    assert_close(integral(x), quadrature, f"{curve} integral")
    np.testing.assert_allclose(integral(x), [theirs.calcIntegral(float(v)) for v in x], rtol=0, atol=5e-5)


# ------------------------------------------------------------------ De Groote 2016 vs OpenSim

LENGTHS, SPEEDS = np.linspace(0.2, 1.8, 3201), np.linspace(-1.0, 1.0, 2001)  # OpenSim's domains


def test_degroote_opensim_variant_is_opensims(osim):
    m = osim.DeGrooteFregly2016Muscle()
    k = dg.OPENSIM
    pairs = [
        ("active_force_length", LENGTHS, m.calcActiveForceLengthMultiplier),
        ("active_force_length_slope", LENGTHS, m.calcActiveForceLengthMultiplierDerivative),
        ("fiber_force_length", LENGTHS, m.calcPassiveForceMultiplier),
        ("fiber_force_length_slope", LENGTHS, m.calcPassiveForceMultiplierDerivative),
        ("fiber_force_length_integral", LENGTHS, m.calcPassiveForceMultiplierIntegral),
        ("force_velocity", SPEEDS, m.calcForceVelocityMultiplier),
    ]
    # the tendon's domain: normalised tendon force 0 to 5 (getBoundsNormalizedTendonForce)
    tendon = np.linspace(m.calcTendonForceLengthInverseCurve(0.0), m.calcTendonForceLengthInverseCurve(5.0), 2001)
    pairs += [
        ("tendon_force_length", tendon, m.calcTendonForceMultiplier),
        ("tendon_force_length_slope", tendon, m.calcTendonForceMultiplierDerivative),
        ("tendon_force_length_integral", tendon, m.calcTendonForceMultiplierIntegral),
    ]
    for name, x, theirs in pairs:
        assert_close(dg.evaluate(name, x, k), [theirs(float(v)) for v in x], name)
    # OpenSim has no derivative of its force-velocity curve: a finite difference of its values
    fv = np.vectorize(m.calcForceVelocityMultiplier)
    assert_close(dg.evaluate("force_velocity_slope", SPEEDS, k), five_point(fv, SPEEDS), "force_velocity_slope")


def test_the_two_degroote_variants_differ_as_published(osim):
    """OpenSim 4.6 renormalised the 2016 constants: active force at the optimum 0.99414 vs 1,
    passive force at l̃ = 1.1 0.0177 vs 0.0356."""
    m = osim.DeGrooteFregly2016Muscle()
    assert dg.evaluate("active_force_length", 1.0, dg.PAPER) == pytest.approx(0.99414, abs=5e-6)
    assert dg.evaluate("active_force_length", 1.0, dg.OPENSIM) == pytest.approx(m.calcActiveForceLengthMultiplier(1.0))
    assert dg.evaluate("fiber_force_length", 1.1, dg.PAPER) == pytest.approx(0.0177, abs=5e-5)
    assert dg.evaluate("fiber_force_length", 1.1, dg.OPENSIM) == pytest.approx(0.0356, abs=5e-5)
    assert m.calcActiveForceLengthMultiplier(1.0) == pytest.approx(1.0, abs=1e-15)


# ------------------------------------------------------------------ De Groote 2016 vs sympy

SYMPY = [  # our curve, sympy's class, grid
    ("active_force_length", "FiberForceLengthActiveDeGroote2016", LENGTHS),
    ("fiber_force_length", "FiberForceLengthPassiveDeGroote2016", LENGTHS),
    ("force_velocity", "FiberForceVelocityDeGroote2016", SPEEDS),
    ("tendon_force_length", "TendonForceLengthDeGroote2016", np.linspace(0.99, 1.1, 2001)),
]


@pytest.mark.parametrize(("curve", "cls", "x"), SYMPY)
def test_degroote_paper_variant_is_sympys(sp, curve, cls, x):
    assert_close(dg.evaluate(curve, x, dg.PAPER), sympy_curve(sp, cls)(x), curve)
    assert_close(dg.evaluate(curve + "_slope", x, dg.PAPER), sympy_curve(sp, cls, 1)(x), curve + " slope")


def test_degroote_integrals_are_sympys(sp):
    """Passive from l̃ = 0.2 (OpenSim's lower end), tendon from where its force is 0 (sympy's nsolve finds it)."""
    from sympy.physics.biomechanics import FiberForceLengthPassiveDeGroote2016, TendonForceLengthDeGroote2016

    x, y = sp.Symbol("x"), sp.Symbol("y")
    expr = FiberForceLengthPassiveDeGroote2016.with_defaults(x).doit()
    integral = sp.lambdify(x, sp.integrate(expr, (x, sp.Float(dg.MIN_FIBER_LENGTH), x)), "numpy")
    assert_close(dg.evaluate("fiber_force_length_integral", LENGTHS, dg.PAPER), integral(LENGTHS), "passive integral")
    expr = TendonForceLengthDeGroote2016.with_defaults(y).doit()
    primitive = sp.integrate(expr, y)
    slack = sp.nsolve(expr, y, 1.0, prec=30)
    integral = sp.lambdify(x, primitive.subs(y, x) - primitive.subs(y, slack), "numpy")
    tendon = np.linspace(0.99, 1.1, 2001)
    assert_close(dg.evaluate("tendon_force_length_integral", tendon, dg.PAPER), integral(tendon), "tendon integral")


# ------------------------------------------------------------------ the Gaussian family


def test_gaussian_is_thelens_and_its_slope_sympys(osim, sp):
    """OpenSim's Thelen2003Muscle evaluated at fibre lengths set in its state; slope: sympy, and a
    finite difference of OpenSim's values."""
    model = osim.Model()
    body = osim.Body("slider", 1.0, osim.Vec3(0), osim.Inertia(1))
    model.addBody(body)
    joint = osim.SliderJoint("slide", model.getGround(), body)
    model.addJoint(joint)
    muscle = osim.Thelen2003Muscle("m", 1000.0, 0.1, 0.05, 0.0)  # F_max, L0, tendon slack length, pennation
    muscle.addNewPathPoint("origin", model.getGround(), osim.Vec3(0))
    muscle.addNewPathPoint("insertion", body, osim.Vec3(0))
    model.addForce(muscle)
    state = model.initSystem()
    joint.getCoordinate().setValue(state, 0.3)
    assert muscle.get_KshapeActive() == gaussian.GAMMA

    def theirs(l_norm):
        out = []
        for v in np.atleast_1d(l_norm):
            muscle.setFiberLength(state, float(v) * 0.1)
            model.realizeDynamics(state)
            out.append((muscle.getNormalizedFiberLength(state), muscle.getActiveForceLengthMultiplier(state)))
        return np.array(out).T

    grid = np.linspace(0.3, 1.7, 701)
    at, value = theirs(grid)
    assert_close(gaussian.active_force_length(at, gaussian.GAMMA), value, "Thelen active force-length")
    assert_close(
        gaussian.active_force_length_slope(grid, gaussian.GAMMA), five_point(lambda x: theirs(x)[1], grid), "slope"
    )
    x = sp.Symbol("x")
    slope = sp.lambdify(x, sp.diff(sp.exp(-((x - 1) ** 2) / sp.Float(gaussian.GAMMA)), x), "numpy")
    assert_close(gaussian.active_force_length_slope(grid, gaussian.GAMMA), slope(grid), "sympy slope")


# ------------------------------------------------------------------ the families in the joint


@pytest.mark.parametrize("family", NORMALISED)
def test_half_force_lengths(family, osim, sp):
    """The stored l̃ where each active curve is 0.5 (they set the default L0), against the
    independent curves."""
    lo, hi = FAMILIES[family].half_force_lengths
    if family == "millard2012":
        curve = np.vectorize(osim.ActiveForceLengthCurve().calcValue)
    elif family == "degroote2016_opensim":
        curve = np.vectorize(osim.DeGrooteFregly2016Muscle().calcActiveForceLengthMultiplier)
    elif family == "degroote2016":
        curve = sympy_curve(sp, "FiberForceLengthActiveDeGroote2016")
    else:
        curve = lambda x: np.exp(-((x - 1) ** 2) / 0.45)  # noqa: E731 - Thelen 2003, eq. (2)
    assert_close(curve(np.array([lo, hi])), [0.5, 0.5], family)
    paper = ag.preset("paper")
    for m in (paper.extensor, paper.flexor):
        assert optimal_fiber_length(family, m) * (hi - lo) == pytest.approx(math.sqrt(2) * m.w_l0, rel=1e-15)


def test_muscle_forces_map_onto_the_normalised_curves(osim, sp):
    """F = F_max (a f_a(1 + ΔL/L0) f_v(−V/V_max) + f_p(1 + ΔL/L0)), with the independent curves."""
    plant = ag.preset("calibrated")
    rng = np.random.default_rng(7)
    alpha, omega = rng.uniform(-1.0, 0.8, 60), rng.uniform(-30.0, 30.0, 60)
    a1, a2 = rng.uniform(0, 1, 60), rng.uniform(0, 1, 60)
    dgm = osim.DeGrooteFregly2016Muscle()
    references = {
        "millard2012": (osim.ActiveForceLengthCurve().calcValue, osim.ForceVelocityCurve().calcValue,
                        osim.FiberForceLengthCurve().calcValue),
        "degroote2016_opensim": (dgm.calcActiveForceLengthMultiplier, dgm.calcForceVelocityMultiplier,
                                 dgm.calcPassiveForceMultiplier),
        "degroote2016": tuple(sympy_curve(sp, c) for c in ("FiberForceLengthActiveDeGroote2016",
                              "FiberForceVelocityDeGroote2016", "FiberForceLengthPassiveDeGroote2016")),
    }  # fmt: skip
    r = plant.joint.radius
    for family, (active, velocity, passive) in references.items():
        q = plant.replace({"curves": family})
        forces = ag.muscle_forces(q, alpha, omega, a1, a2)
        for m, dl, v, a, ours in ((q.extensor, q.extensor.l_off + r * alpha, -r * omega, a1, forces[0]),
                                  (q.flexor, q.flexor.l_off - r * alpha, r * omega, a2, forces[1])):  # fmt: skip
            l0 = optimal_fiber_length(family, m)
            fa = np.array([active(float(x)) for x in 1 + dl / l0])
            fv = np.maximum([velocity(float(x)) for x in -v / m.v_max], 0.0)
            fp = np.array([passive(float(x)) for x in 1 + dl / l0])
            assert_close(ours, m.f_max * (a * fa * fv + fp), f"{family} force")


@pytest.mark.parametrize("family", list(FAMILIES))
def test_stiffness_and_viscosity_are_the_derivatives_of_the_torque(family):
    """K (9) = −∂τ/∂α and B = −∂τ/∂ω in closed form, against central differences (h = 1e-6:
    truncation and rounding both below 1e-7 here), away from ω = 0 where the paper's F_V kinks."""
    plant = ag.preset("calibrated").replace({"curves": family})
    rng = np.random.default_rng(11)
    n = 400
    alpha, omega = rng.uniform(-1.0, 0.75, n), rng.choice([-1, 1], n) * rng.uniform(0.05, 8.0, n)
    a1, a2 = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    h = 1e-6
    k_fd = -(ag.net_torque(plant, alpha + h, omega, a1, a2) - ag.net_torque(plant, alpha - h, omega, a1, a2)) / (2 * h)
    b_fd = -(ag.net_torque(plant, alpha, omega + h, a1, a2) - ag.net_torque(plant, alpha, omega - h, a1, a2)) / (2 * h)
    k, b = ag.joint_stiffness(plant, alpha, omega, a1, a2), ag.joint_viscosity(plant, alpha, omega, a1, a2)
    if family == "paper":  # the parabola (3) ends at |ΔL| = w_L0, where K jumps: leave those points out
        ends = [np.abs(m.l_off + s * plant.joint.radius * alpha) for m, s in ((plant.extensor, 1), (plant.flexor, -1))]
        keep = (np.abs(ends[0] - plant.extensor.w_l0) > 1e-4) & (np.abs(ends[1] - plant.flexor.w_l0) > 1e-4)
        k, k_fd = k[keep], k_fd[keep]
    np.testing.assert_allclose(k, k_fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b, b_fd, rtol=1e-6, atol=1e-6)
    assert np.ptp(k) > 1.0  # the families' stiffness does vary with the state


@pytest.mark.parametrize("family", list(FAMILIES))
def test_potential_energy_gives_the_conservative_torque(family):
    """−dU/dα = the passive muscle torque − τ_G (no activation, no stops)."""
    plant = ag.preset("paper").replace({"curves": family, "joint.limits.enabled": False})
    alpha, h = np.linspace(-1.0, 0.78, 89), 1e-6
    du = (ag.potential_energy(plant, alpha + h) - ag.potential_energy(plant, alpha - h)) / (2 * h)
    torque = ag.net_torque(plant, alpha, 0.0, 0.0, 0.0) - ag.gravity_torque(plant, alpha)
    np.testing.assert_allclose(-du, torque, rtol=1e-6, atol=1e-6)


#: The engine each family's run takes: the fixed-step engine for De Groote's (a family is a record type of
#: its own, so each compiles the engine again, about 30 s), the reference engine for the others.
FAMILY_ENGINES = dict.fromkeys(NORMALISED, "reference") | {"degroote2016": "fixed", "degroote2016_opensim": "fixed"}


@pytest.mark.parametrize("family", NORMALISED)
def test_a_run_with_each_family_rests_at_its_own_equilibrium(family):
    """Fig. 3b's activations (a1 = 0.5, a2 from (11) for the family's curves), started at rest at
    α* = −0.4 rad without the impulse: the engine's lever stays there (the engine sees the
    same curves as the equilibrium solver); the paper's a2 would not hold it."""
    changes = {"params.overrides.curves": family, "solver.engine": FAMILY_ENGINES[family]}
    data = with_changes(read_scenario_file("scenarios/fig3-medium.toml"), changes)
    data["initial"] = {"alpha": -0.4, "omega": 0.0}
    data["loads"] = [load for load in data["loads"] if load["type"] != "torque_pulses"]
    data["duration"] = 1.0
    scenario = scenario_from_dict(data)
    res = ag.simulate(scenario)
    assert res.scenario.plant.curves == family
    assert np.max(np.abs(res.alpha + 0.4)) < 1e-9
    paper_a2 = scenario_from_dict({**data, "params": {"preset": "calibrated"}}).activation.a2[0]
    assert abs(scenario.activation.a2[0] - paper_a2) > 1e-4
    data["activation"] = {"a1": 0.5, "a2": paper_a2}
    assert np.max(np.abs(ag.simulate(scenario_from_dict(data)).alpha + 0.4)) > 1e-3


def test_an_unknown_family_is_refused_with_the_choices():
    with pytest.raises(ag.ValidationError, match=r"curves: must be one of 'paper', 'gaussian'"):
        ag.preset("paper").replace({"curves": "hill1938"})
    with pytest.raises(ag.ValidationError, match=r"extensor.optimal_fiber_length: must be > 0 \[m\]"):
        ag.preset("paper").replace({"extensor.optimal_fiber_length": -0.1})


# ------------------------------------------------------------------ the figure and its command


def test_stiffness_against_coactivation_figure(tmp_path, osim):
    """The figure's numbers: the paper's K at α = 0 by hand, De Groote's (OpenSim 4.6) from OpenSim's curves."""
    from antagonist.experiments.curve_families import FIGURE_STEM, curve_families_figure

    result = curve_families_figure(tmp_path / "new" / "folder", "calibrated", 0.0)
    assert [p.name for p in result.files] == [f"{FIGURE_STEM}.png", f"{FIGURE_STEM}.csv"]
    assert all(p.stat().st_size > 1000 for p in result.files)
    header = result.files[1].read_text().splitlines()[0].split(",")
    assert header[:2] == ["coactivation", "alpha"]
    assert {f"k_{f}" for f in FAMILIES} | {f"k_full_{f}" for f in FAMILIES} <= set(header)
    plant = ag.preset("calibrated")
    r, m1, m2 = plant.joint.radius, plant.extensor, plant.flexor
    # at α = 0 M1 sits at its optimum (slopes 0) and M2 at ΔL = L_off,2: K = r² F_max,2 · 2|ΔL|/w_L0²
    paper = result.numbers["paper"]
    assert paper["k_relaxed"] == 0.0
    assert paper["k_full"] == pytest.approx(r * r * m2.f_max * 2 * abs(m2.l_off) / m2.w_l0**2, rel=1e-12)
    theirs = osim.DeGrooteFregly2016Muscle()
    k = {0.0: 0.0, 1.0: 0.0}
    for m in (m1, m2):
        l0 = optimal_fiber_length("degroote2016_opensim", m)
        x = 1 + m.l_off / l0
        for c in k:
            slope = c * theirs.calcActiveForceLengthMultiplierDerivative(
                x
            ) + theirs.calcPassiveForceMultiplierDerivative(x)
            k[c] += r * r * m.f_max * slope / l0
    ours = result.numbers["degroote2016_opensim"]
    assert (ours["k_relaxed"], ours["k_full"]) == (pytest.approx(k[0.0], rel=1e-9), pytest.approx(k[1.0], rel=1e-9))
    assert ours["k_per_coactivation"] == pytest.approx(k[1.0] - k[0.0], rel=1e-9)


def test_curves_command(tmp_path, capsys):
    import json

    from antagonist.cli import main

    assert main(["curves", "--out", str(tmp_path), "--json", "--alpha", "-0.4"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["alpha"] == -0.4
    assert set(record["families"]) == set(FAMILIES)
    assert (tmp_path / "curve-families-stiffness.csv").is_file()
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert main(["curves", "--out", str(blocker)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--out" in err[0]
    assert "a file" in err[0]
