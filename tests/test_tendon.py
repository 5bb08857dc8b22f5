"""Compliant tendons in series with the muscles (model/tendon.py, analysis/tendon_stiffness.py)."""

import dataclasses
import math
import os
import platform
import sys

import numpy as np
import pytest

import antagonist as ag
from antagonist.analysis import tendon_stiffness
from antagonist.analysis.tendon_stiffness import (
    equilibrium_fibre_lengths,
    equilibrium_tendon_torque,
    series_joint_stiffness,
)
from antagonist.engine.fixed_step import STATE_OUT_OF_BOUNDS
from antagonist.engine.prepare import prepare
from antagonist.engine.simulate import run_fixed
from antagonist.errors import ValidationError
from antagonist.model.tendon import Tendon, fibre_velocity_kernel, tendon_force_multiplier_kernel

WHEELS = (3, 11) <= sys.version_info[:2] < (3, 14) and platform.system() == "Linux" and platform.machine() == "x86_64"
STIFF = {"engine": "reference", "method": "Radau", "rtol": 1e-10, "atol": 1e-12}


@pytest.fixture(scope="module")
def osim():
    try:
        from antagonist.interop.opensim import import_opensim

        module = import_opensim()
    except ImportError:
        if os.environ.get("CI") == "true" and WHEELS:
            pytest.fail("the test extra installs opensim here, yet it is missing: the tendon would go unchecked")
        pytest.skip("the optional dependency opensim is not installed")
    module.Logger.removeFileSink()
    return module


def _compliant(plant, **tendon):
    changes = {"tendon.model": "degroote2016"}
    changes.update({f"tendon.{k}": v for k, v in tendon.items()})
    return plant.replace(changes)


def _fig3_high(**tendon):
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    if tendon:
        sc = sc.replace(plant=_compliant(sc.plant, **tendon))
    return sc


def test_the_tendon_curve_is_zero_at_slack_and_one_at_its_strain():
    # Written from the definition: f_T(l) = 0.2 (exp(k_T (l - 1)) - 1), k_T = ln(6) / strain.
    for strain in (0.049, 0.02, 0.1):
        k_t = math.log(6.0) / strain
        assert Tendon(strain_at_one_norm_force=strain).shape == pytest.approx(k_t, rel=1e-15)
        assert tendon_force_multiplier_kernel(1.0, k_t) == 0.0
        assert tendon_force_multiplier_kernel(1.0 + strain, k_t) == pytest.approx(1.0, rel=1e-14)
        assert tendon_force_multiplier_kernel(1.0 + strain / 2, k_t) == pytest.approx(0.2 * (math.sqrt(6.0) - 1.0))


@pytest.mark.parametrize("strain", [0.049, 0.033, 0.1])
def test_tendon_force_and_stiffness_match_opensim(osim, strain):
    slack, f_max = 0.1, 800.0
    mu = osim.DeGrooteFregly2016Muscle()
    mu.set_tendon_slack_length(slack)
    mu.set_max_isometric_force(f_max)
    mu.set_tendon_strain_at_one_norm_force(strain)
    mu.finalizeFromProperties()
    tc = Tendon(model="degroote2016", slack_length=slack, strain_at_one_norm_force=strain).constants()
    from antagonist.model.tendon import tendon_force_kernel, tendon_stiffness_kernel

    for l_norm in np.linspace(0.95, 1.0 + 1.2 * strain, 13):
        stretch = (l_norm - 1.0) * slack
        assert tendon_force_kernel(stretch, tc) == pytest.approx(mu.calcTendonForceMultiplier(l_norm), abs=1e-12)
        theirs = mu.calcTendonStiffness(l_norm)  # N/m
        assert f_max * tendon_stiffness_kernel(stretch, tc) == pytest.approx(theirs, rel=1e-12)


def test_fibre_velocity_balances_the_tendon_force_everywhere(calibrated):
    # Including a = 0 and F_La = 0 (|dL| >= w_L0), where the explicit inverse of F_V is undefined.
    rng = np.random.default_rng(3)
    tc = Tendon(model="degroote2016").constants()
    for m_params in (calibrated.extensor, calibrated.flexor):
        m = m_params.constants()
        for _ in range(3000):
            delta = rng.uniform(-0.12, 0.12)
            a = 0.0 if rng.uniform() < 0.2 else rng.uniform()
            f_t = rng.uniform(-0.2, 2.5)
            v = fibre_velocity_kernel(delta, f_t, a, m, tc)
            fibre = a * ag.force_length_active(delta, m.w_l0) * ag.force_velocity(v, m.v_max, m.n_n, m.k_v)
            fibre += ag.force_length_passive(delta, m.k_p, m.p_l0) - tc.damping * v / m.v_max
            assert abs(fibre - f_t) <= 1e-11 * max(1.0, abs(f_t))


def test_fibres_at_equilibrium_balance_their_tendons(calibrated):
    plant = _compliant(calibrated)
    alpha = np.linspace(-1.0, 0.8, 37)
    f1, f2 = equilibrium_fibre_lengths(plant, alpha, 0.7, 0.3)
    r, slack, k_t = plant.joint.radius, 0.1, math.log(6.0) / 0.049
    for f, mt, m, a in ((f1, plant.extensor.l_off + r * alpha, plant.extensor, 0.7),
                        (f2, plant.flexor.l_off - r * alpha, plant.flexor, 0.3)):  # fmt: skip
        tendon = 0.2 * (np.exp(k_t * (mt - f) / slack) - 1.0)
        fibre = a * ag.force_length_active(f, m.w_l0) + ag.force_length_passive(f, m.k_p, m.p_l0)
        np.testing.assert_allclose(fibre, tendon, rtol=0, atol=1e-12)
        assert np.all(mt - f >= 0.0)  # muscles pull: the tendon is stretched


def test_series_stiffness_matches_a_finite_difference_of_the_equilibrium_torque(calibrated):
    plant = _compliant(calibrated)
    rng = np.random.default_rng(2016)
    n = 10_000
    alpha = rng.uniform(plant.joint.alpha_min, plant.joint.alpha_max, n)
    a1, a2 = rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n)
    k = series_joint_stiffness(plant, alpha, a1, a2)
    h = 1e-5
    fd = -(equilibrium_tendon_torque(plant, alpha + h, a1, a2) - equilibrium_tendon_torque(plant, alpha - h, a1, a2))
    fd /= 2.0 * h
    # The curves' kinks (F_La's ends, F_Lp's onset at 0) within reach of the difference are left out.
    f1, f2 = equilibrium_fibre_lengths(plant, alpha, a1, a2)
    reach = 3.0 * plant.joint.radius * h
    smooth = np.ones(n, dtype=bool)
    for f, m in ((f1, plant.extensor), (f2, plant.flexor)):
        smooth &= (np.abs(np.abs(f) - m.w_l0) > reach) & (np.abs(f) > reach)
    assert smooth.sum() > 9_900
    # Relative to the size of the two muscles' terms, r^2 (|k_s,1| + |k_s,2|) (K itself can be 0).
    *_, k1, k2 = tendon_stiffness._equilibria(plant, alpha, a1, a2)
    np.testing.assert_allclose(k, plant.joint.radius**2 * (k1 + k2), rtol=1e-15)
    rel = np.abs(fd - k) / (plant.joint.radius**2 * (np.abs(k1) + np.abs(k2)))
    assert np.max(rel[smooth]) < 1e-6
    # A stiff tendon gives back eq. (9): k_m k_t / (k_m + k_t) -> k_m.
    stiff = _compliant(calibrated, strain_at_one_norm_force=1e-6)
    rigid = ag.joint_stiffness(calibrated, alpha[:200], 0.0, a1[:200], a2[:200])
    np.testing.assert_allclose(
        series_joint_stiffness(stiff, alpha[:200], a1[:200], a2[:200]), rigid, rtol=2e-3, atol=1e-3
    )


def test_rigid_is_the_default_and_adds_no_states():
    sc = _fig3_high()
    assert sc.plant.tendon == Tendon()
    assert not Tendon().enabled
    plan = prepare(sc)
    assert plan.layout.names == ("alpha", "omega")
    assert plan.run.system.tendon_at == -1
    on = _fig3_high(slack_length=0.2)
    on = prepare(on.replace(solver=dataclasses.replace(on.solver, **STIFF)))
    assert on.layout.names == ("alpha", "omega", "fibre1", "fibre2")
    assert on.run.system.tendon_at == 2
    assert on.layout.units["fibre1"] == "m"


def test_tendon_keys_are_read_and_checked(tmp_path):
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high-tendon"))
    assert sc.plant.tendon == Tendon(model="degroote2016", slack_length=0.1, strain_at_one_norm_force=0.049)
    text = ag.bundled_scenario("fig3-high").read_text()
    bad = text.replace('preset = "calibrated"', 'preset = "calibrated"\n\n[params.tendon]\nmodel = "degroote2016"\n'
                       'slack_length = -0.1\n')  # fmt: skip
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    with pytest.raises(ValidationError, match=r"params\.tendon\.slack_length: must be in \(0, 10\] \[m\], got -0\.1"):
        ag.load_scenario(path)
    path.write_text(bad.replace("slack_length = -0.1", "stiffness = 3.0"))
    with pytest.raises(ValidationError, match=r"params\.tendon.*stiffness"):
        ag.load_scenario(path)
    with pytest.raises(ValidationError, match=r"Tendon\.model: must be one of .rigid., .degroote2016., got .elastic."):
        Tendon(model="elastic")


def test_the_fixed_engine_refuses_an_unstable_step_and_names_the_stable_one():
    sc = _fig3_high(strain_at_one_norm_force=0.049).replace(duration=0.02)
    with pytest.raises(ValidationError, match=r"solver\.dt: RK4 steps of 0\.001 s are unstable") as err:
        prepare(sc)
    stable = float(err.value.message.split("solver.dt <= ")[1].split(" s")[0])
    assert 1e-7 < stable < 1e-4
    fine = sc.replace(solver=dataclasses.replace(sc.solver, dt=stable))
    fixed = ag.simulate(fine)
    ref = ag.simulate(sc.replace(solver=dataclasses.replace(sc.solver, **STIFF)))
    assert np.max(np.abs(fixed.alpha - ref.alpha)) < 1e-8
    assert np.max(np.abs(fixed["fibre1"] - ref["fibre1"])) < 1e-9


def test_the_fibre_mode_is_really_that_stiff_where_only_the_damping_holds_it(calibrated):
    # a1 = a2 = 0: the check's worst case. At the named step RK4 runs; 20 times longer
    # steps (the check bypassed) blow up, so the check guards against a real instability.
    sc = ag.Scenario(
        plant=_compliant(calibrated),
        duration=0.05,
        activation=ag.ActivationSchedule(times=(0.0,), a1=(0.0,), a2=(0.0,)),
        initial=ag.InitialState(alpha=0.3, omega=2.0),
    )
    with pytest.raises(ValidationError, match=r"solver\.dt <= ") as err:
        prepare(sc)
    stable = float(err.value.message.split("solver.dt <= ")[1].split(" s")[0])
    plan = prepare(sc.replace(solver=dataclasses.replace(sc.solver, dt=stable)))
    codes = []
    for factor in (1, 20):
        run = plan.run._replace(substeps=np.maximum(1, plan.run.substeps // factor))
        *_, code, _ = run_fixed(dataclasses.replace(plan, run=run))
        codes.append(code)
    assert codes == [0, STATE_OUT_OF_BOUNDS]


def test_fibres_start_at_rest_and_a_resting_joint_stays_put(calibrated):
    # No gravity, no loads, equal activations at the joint's torque balance: nothing moves.
    plant = _compliant(calibrated).replace({"joint.gravity": False, "joint.limits.enabled": False})
    alpha0 = 0.1
    sc = ag.Scenario(
        plant=plant,
        duration=0.5,
        activation=ag.ActivationSchedule(times=(0.0,), a1=(0.6,), a2=(0.6,)),
        initial=ag.InitialState(alpha=alpha0),
        solver=ag.SolverOptions(**STIFF),
    )
    res = ag.simulate(sc)
    f1, f2 = equilibrium_fibre_lengths(plant, alpha0, 0.6, 0.6)
    assert res["fibre1"][0] == pytest.approx(float(f1), abs=1e-15)
    assert res["fibre2"][0] == pytest.approx(float(f2), abs=1e-15)
    tau0 = float(equilibrium_tendon_torque(plant, alpha0, 0.6, 0.6))
    assert res["muscle_torque"][0] == pytest.approx(tau0, abs=1e-9)
    assert res["stiffness"][0] == pytest.approx(float(series_joint_stiffness(plant, alpha0, 0.6, 0.6)), rel=1e-12)
    assert np.all(res["viscosity"] == 0.0)


def test_results_converge_to_the_rigid_model_as_the_tendon_stiffens():
    sc = _fig3_high().replace(duration=1.0)
    rigid = ag.simulate(sc.replace(solver=dataclasses.replace(sc.solver, **STIFF)))
    errors = []
    for strain in (0.049, 0.0049, 0.00049):
        compliant = _fig3_high(strain_at_one_norm_force=strain).replace(duration=1.0)
        res = ag.simulate(compliant.replace(solver=dataclasses.replace(sc.solver, **STIFF)))
        errors.append(np.max(np.abs(res.alpha - rigid.alpha)))
    # Each tenfold stiffer tendon brings alpha about tenfold closer to the rigid model's.
    assert errors[0] > 0.1
    assert errors[1] < errors[0] / 5
    assert errors[2] < errors[1] / 5
    assert errors[2] < 3e-3


def test_fig3c_comparison_writes_its_figure_and_data(tmp_path):
    from antagonist.experiments.tendon_comparison import fig3c_tendon_comparison

    out = fig3c_tendon_comparison(tmp_path)
    names = sorted(p.name for p in out["files"])
    assert names == ["fig3c-tendon.csv", "fig3c-tendon.png"]
    table = np.genfromtxt(tmp_path / "fig3c-tendon.csv", delimiter=",", names=True)
    assert table.size == 5001
    assert out["final_alpha"]["rigid"] == pytest.approx(-0.4, abs=1e-4)  # holds alpha_star = -0.4 (Table 3)
    assert out["final_alpha"]["tendon"] == pytest.approx(table["alpha_tendon"][-1], abs=1e-11)
    assert out["final_alpha"]["tendon"] < -0.41  # the tendons' stretch lets the loads pull the lever lower
    assert 0.0 < out["max_tendon_stretch"] < 0.1 * 0.049 * 2.5
    assert 0 < out["final_stiffness"]["tendon"] < 1.5 * out["final_stiffness"]["rigid"]
