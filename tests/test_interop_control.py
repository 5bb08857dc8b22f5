"""The plant exported to python-control, checked with python-control's own algorithms.

find_eqpt / find_operating_point against eq. (11), ``control.linearize`` (forward and
backward differences) against the package's exact linearisation, and
``input_output_response`` against :func:`antagonist.simulate`.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

import antagonist as ag
from antagonist.interop import linearize_control, to_control

if os.environ.get("CI") == "true":
    import control  # CI installs the test extra, which includes python-control: missing is a failure there
else:
    control = pytest.importorskip("control")

# Table 3, high co-activation: alpha* = -0.4 rad, a1 = 1.0, F_L = -15 N, M_L = 3 kg.
ALPHA_STAR, A1, FORCE, MASS = -0.4, 1.0, -15.0, 3.0
# python-control's solver options for the step responses: as tight as the reference engine's.
TIGHT = {"solve_ivp_method": "DOP853", "solve_ivp_kwargs": {"rtol": 1e-10, "atol": 1e-10}}


def _fig3(name="fig3-high", **changes):
    """A bundled Fig. 3 scenario without its torque pulse: constant activations, permanent loads."""
    sc = ag.load_scenario(ag.bundled_scenario(name))
    sc = sc.replace(loads=tuple(ld for ld in sc.loads if not isinstance(ld, ag.TorquePulses)))
    return sc.replace(**changes) if changes else sc


def _with_dynamics(sc, model="first_order"):
    return sc.replace(plant=sc.plant.replace({"activation_dynamics.model": model}))


def _relative(exact, approx):
    """|exact − approx| relative to the Frobenius norm of ``exact``; absolute where ``exact`` is 0."""
    scale = np.linalg.norm(exact)
    return float(np.linalg.norm(np.asarray(exact) - np.asarray(approx)) / (scale if scale > 0 else 1.0))


@pytest.fixture(scope="module")
def table3(calibrated):
    return ag.solve_equilibrium(calibrated, ALPHA_STAR, a1=A1, load_force=FORCE, load_mass=MASS)


# ---------------------------------------------------------------------- the exported system


def test_names_units_and_metadata():
    sys_ = to_control(_fig3())
    assert sys_.name == "fig3-high"
    assert sys_.state_labels == ["alpha", "omega"]
    assert sys_.input_labels == ["a1", "a2", "tau_L"]
    assert sys_.output_labels == ["alpha", "omega", "K"]
    units = sys_.params["units"]
    assert units == {"alpha": "rad", "omega": "rad/s", "a1": "", "a2": "", "tau_L": "Nm", "K": "Nm/rad"}
    dyn = to_control(_with_dynamics(_fig3()), name="arm")
    assert dyn.name == "arm"
    assert dyn.state_labels == ["alpha", "omega", "a1", "a2"]
    assert dyn.input_labels == ["u1", "u2", "tau_L"]
    assert dyn.params["units"]["u1"] == ""


def test_update_and_output_are_the_plants_equations(calibrated, rng):
    """f and h against the public angular_acceleration and joint_stiffness, tip force and tau_L summed."""
    sys_ = to_control(calibrated, load_force=FORCE, load_mass=MASS)
    length = calibrated.joint.length
    for _ in range(20):
        alpha, omega = rng.uniform(-1.2, 0.9), rng.uniform(-5.0, 5.0)  # past both stops too
        a1, a2, tau = rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(-5, 5)
        dx = sys_.dynamics(0.0, [alpha, omega], [a1, a2, tau])
        acc = ag.angular_acceleration(calibrated, alpha, omega, a1, a2, FORCE * length + tau, MASS)
        np.testing.assert_allclose(dx, [omega, acc], rtol=1e-14, atol=1e-12)
        y = sys_.output(0.0, [alpha, omega], [a1, a2, tau])
        np.testing.assert_allclose(y, [alpha, omega, ag.joint_stiffness(calibrated, alpha, omega, a1, a2)], rtol=1e-14)


def test_scenario_and_plant_give_the_same_system(calibrated):
    sc = _fig3()
    from_scenario, from_plant = to_control(sc), to_control(calibrated, load_force=FORCE, load_mass=MASS)
    for x, u in (([0.5, 5.0], [1.0, 0.9, 0.0]), ([-0.4, -1.0], [0.3, 0.7, 2.0])):
        np.testing.assert_array_equal(from_scenario.dynamics(0, x, u), from_plant.dynamics(0, x, u))


def test_wrong_arguments(calibrated):
    with pytest.raises(ag.ValidationError, match="load_force/load_mass"):
        to_control(_fig3(), load_force=1.0)
    with pytest.raises(ag.ValidationError, match="u:"):
        linearize_control(calibrated)
    with pytest.raises(TypeError, match="Scenario or a PlantParams"):
        to_control("fig3-high")


def test_import_antagonist_does_not_import_python_control():
    code = "import sys, antagonist, antagonist.interop; assert 'control' not in sys.modules, 'imported'"
    subprocess.run([sys.executable, "-c", code], check=True, env=os.environ.copy())


# ------------------------------------------------------------------------ operating points


@pytest.mark.parametrize("finder", ["find_eqpt", "find_operating_point"])
def test_find_eqpt_finds_the_equilibrium_of_eq_11(calibrated, table3, finder):
    """Inputs fixed at Table 3's activations: python-control finds alpha* = -0.4 at rest."""
    find = getattr(control, finder)
    sys_ = to_control(calibrated, load_force=FORCE, load_mass=MASS)
    op = find(sys_, [0.0, 0.0], [table3.a1, table3.a2, 0.0])
    assert abs(op.states[0] - ALPHA_STAR) < 1e-8
    assert abs(op.states[1]) < 1e-8
    np.testing.assert_array_equal(op.inputs, [table3.a1, table3.a2, 0.0])


def test_find_eqpt_solves_the_flexor_activation(calibrated, table3):
    """Output alpha fixed at alpha*, a1 and tau_L fixed: python-control's a2 is solve_equilibrium's."""
    sys_ = to_control(calibrated, load_force=FORCE, load_mass=MASS)
    # Levenberg-Marquardt: scipy's default (hybr) reaches the root to rounding from this guess
    # but then reports no progress (its difference Jacobian straddles the viscosity's jump at ω = 0).
    op = control.find_eqpt(
        sys_, [0.0, 0.0], [A1, 0.5, 0.0], y0=[ALPHA_STAR, 0.0, 0.0], iy=[0], iu=[0, 2], root_method="lm"
    )
    assert abs(op.inputs[1] - table3.a2) < 1e-8
    np.testing.assert_allclose(op.states, [ALPHA_STAR, 0.0], rtol=0, atol=1e-8)
    np.testing.assert_array_equal(op.inputs[[0, 2]], [A1, 0.0])


def test_find_eqpt_with_activation_dynamics(calibrated, table3):
    """With activation dynamics the equilibrium is the same, with the activations a = u as states."""
    plant = calibrated.replace({"activation_dynamics.model": "degroote2016"})
    sys_ = to_control(plant, load_force=FORCE, load_mass=MASS)
    u = [table3.a1, table3.a2, 0.0]
    op = control.find_eqpt(sys_, [0.0, 0.0, 0.5, 0.5], u)
    np.testing.assert_allclose(op.states, [ALPHA_STAR, 0.0, table3.a1, table3.a2], rtol=0, atol=1e-8)


# ---------------------------------------------------------------------------- linearisation


def _table3_scenarios():
    sc = _fig3()
    return {"none": sc, "first_order": _with_dynamics(sc), "degroote2016": _with_dynamics(sc, "degroote2016")}


@pytest.mark.parametrize("dynamics", ["none", "first_order", "degroote2016"])
@pytest.mark.parametrize(("eps", "side"), [(1e-6, "flexing"), (-1e-6, "extending")])
def test_control_linearize_agrees_with_the_exact_linearisation(dynamics, eps, side):
    """At rest python-control's forward differences see ω → 0⁺ (flexing), backward ones ω → 0⁻."""
    sc = _table3_scenarios()[dynamics]
    sys_ = to_control(sc)
    exact = linearize_control(sc, side=side)
    lin = ag.linearize_system(sc, side=side)
    xeq = lin.x
    ueq = [*lin.u, 0.0]
    numeric = control.linearize(sys_, xeq, ueq, eps=eps)
    np.testing.assert_array_equal(exact.A, lin.jacobian)
    for m in "ABCD":
        err = _relative(getattr(exact, m), getattr(numeric, m))
        assert err < 1e-6, (m, err)
    assert exact.state_labels == sys_.state_labels
    assert exact.input_labels == sys_.input_labels
    assert exact.output_labels == sys_.output_labels
    assert exact.name == f"{sc.name}$linearized"


@pytest.mark.parametrize("x", [[0.3, 2.0], [-0.7, -1.5]])
def test_linearize_away_from_rest(calibrated, x):
    """Where ω ≠ 0 the three sides coincide and python-control's linearisation matches every one."""
    u = (0.6, 0.8)
    sys_ = to_control(calibrated, load_force=FORCE, load_mass=MASS)
    numeric = control.linearize(sys_, x, [*u, 0.0])
    for side in ("mean", "flexing", "extending"):
        exact = linearize_control(calibrated, x, u, side=side, load_force=FORCE, load_mass=MASS)
        for m in "ABCD":
            assert _relative(getattr(exact, m), getattr(numeric, m)) < 1e-6, (side, m)


def test_mean_side_is_the_average_of_both(calibrated, table3):
    args = (calibrated, {"alpha": ALPHA_STAR}, (table3.a1, table3.a2))
    kw = {"load_force": FORCE, "load_mass": MASS}
    mean, up, down = (linearize_control(*args, side=s, **kw) for s in ("mean", "flexing", "extending"))
    for m in "ABCD":
        np.testing.assert_allclose(getattr(mean, m), 0.5 * (getattr(up, m) + getattr(down, m)), rtol=1e-12, atol=1e-12)
    assert up.A[1, 1] != down.A[1, 1]  # the viscosity jumps at rest
    np.testing.assert_allclose(mean.B[1, 2], -1.0 / calibrated.constants(MASS).inertia, rtol=1e-15)


# --------------------------------------------------------------------------- step responses


@pytest.mark.parametrize(
    ("name", "tau"),
    [
        ("fig3-high", 0.0),  # Fig. 3c without its pulse: from (0.5 rad, 5 rad/s) to alpha* = -0.4
        # an extra load torque through tau_L, the same as a TorqueStep from t = 0; this run
        # passes both ends of the working range: the hard stops are part of the exported plant
        ("fig3-low", 1.5),
        ("fig3-high-activation", 0.0),  # activation dynamics on, relaxed muscles at t = 0
    ],
)
def test_input_output_response_matches_simulate(name, tau):
    sc = _fig3(name)
    if tau:
        sc = sc.replace(loads=(*sc.loads, ag.TorqueStep(amplitude=tau)))
    sc = sc.replace(solver=ag.SolverOptions(engine="reference"))
    ours = ag.simulate(sc)
    sys_ = to_control(_fig3(name))  # the scenario without the torque step: tau comes as the input tau_L
    u = np.array([sc.activation.a1[0], sc.activation.a2[0], tau])
    x0 = [sc.initial.alpha, sc.initial.omega]
    if len(sys_.state_labels) == 4:
        x0 += [sc.initial.a1, sc.initial.a2]
    theirs = control.input_output_response(sys_, ours.time, np.tile(u, (ours.time.size, 1)).T, x0, **TIGHT)
    assert float(np.max(np.abs(theirs.outputs[0] - ours.alpha))) < 1e-6
    assert float(np.max(np.abs(theirs.outputs[1] - ours.omega))) < 1e-5
    np.testing.assert_allclose(theirs.outputs[2], ours.stiffness, rtol=0, atol=1e-4)
