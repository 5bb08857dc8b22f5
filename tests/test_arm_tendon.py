"""Compliant tendons in the two-joint arm: the one-joint model's tendon kernels on each of the six muscles.

Layers: the fibres start at rest in balance with their tendons (the one-joint kernels' own
equation); RK4 at a stable step agrees with Radau; a stiff tendon with little fibre
damping approaches the rigid arm linearly; the unstable RK4 step is refused naming the
key; a scenario file switches tendons on and runs as the direct call, bit for bit; the
batch covers them."""

import copy
import math

import numpy as np
import pytest

import antagonist as ag
from antagonist.engine.arm import simulate_arm
from antagonist.engine.arm_batch import simulate_arm_batch
from antagonist.engine.arm_results import ArmScenarioResult, simulate_arm_scenario
from antagonist.keypaths import with_changes
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.arm import api
from antagonist.model.arm.parameters import MUSCLE_NAMES, MomentArms, li_todorov_arm
from antagonist.model.arm.tendon import arm_tendon_stiffness
from antagonist.model.joint import muscle_force_kernel
from antagonist.model.tendon import Tendon, fibre_equilibrium_kernel, tendon_force_kernel
from antagonist.scenario.arm import arm_scenario_from_dict, read_arm_scenario
from antagonist.scenario.toml import read_scenario_file

CENTRE = (math.pi / 4, math.pi / 2)
U = np.array([0.6, 0.1, 0.3, 0.5, 0.2, 0.0])
TENDON = Tendon(model="degroote2016")  # slack 0.1 m, 4.9 % strain at F_max, fibre damping 0.01
ARM = li_todorov_arm(tendon=TENDON)
DT = 2e-5  # below the stable 3.1e-5 s of the fibre mode (refused above)


def _balance(arm, q, fibres, act):
    """Each muscle's tendon force minus its fibre's force at rest, per F_max (the fibre equilibrium)."""
    mt = api.arm_muscle_lengths(arm, np.asarray(q))
    ac, tc = arm.constants(), arm.tendon.constants()
    out = []
    for i in range(6):
        m = ac.muscles[i]
        fibre = muscle_force_kernel(fibres[i], 0.0, act[i], m) / m.f_max  # a F_La + F_Lp at rest (eq. 2)
        out.append(tendon_force_kernel(mt[i] - fibres[i], tc) - fibre)
    return np.array(out)


def test_fibres_start_at_rest_in_balance_with_their_tendons():
    run = simulate_arm(ARM, CENTRE, (0.0, 0.0), U, 0.01, dt=DT)
    assert run.fibres.shape == (501, 6)
    np.testing.assert_allclose(_balance(ARM, CENTRE, run.fibres[0], U), 0.0, atol=1e-12)
    mt = api.arm_muscle_lengths(ARM, np.array(CENTRE))
    assert np.all(run.fibres[0, :5] < mt[:5])  # the active muscles' tendons stretched
    assert run.fibres[0, 5] == mt[5]  # the inactive one, its fibre slack too (no passive force), at slack
    # rigid: no fibre states
    assert simulate_arm(li_todorov_arm(), CENTRE, (0.0, 0.0), U, 0.01).fibres is None


def test_rk4_at_a_stable_step_agrees_with_radau():
    kw = {"load_torque": (0.2, -0.1)}
    rk4 = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.3, dt=DT, record_dt=1e-3, **kw)
    ref = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.3, method="Radau", rtol=1e-9, atol=1e-11, **kw)
    # measured 4.8e-11 rad and 3.0e-12 m without the load torque: RK4's error at 20 us and Radau's tolerance
    np.testing.assert_allclose(rk4.q, ref.q, rtol=0, atol=1e-8)
    np.testing.assert_allclose(rk4.fibres, ref.fibres, rtol=0, atol=1e-9)


def test_a_stiff_tendon_with_little_fibre_damping_approaches_the_rigid_arm():
    # measured max |q - q_rigid| over 0.3 s: 0.0352, 0.00316, 0.000336 rad at 4.9, 0.49, 0.049 % strain
    # (fibre damping 1e-4; the damping itself, absent from the rigid muscle, keeps 0.0006 rad at 0.01)
    rigid = simulate_arm(li_todorov_arm(), CENTRE, (0.3, -0.2), U, 0.3, method="Radau", rtol=1e-10, atol=1e-12)
    gaps = []
    for strain in (0.049, 0.0049, 0.00049):
        arm = li_todorov_arm(tendon=Tendon(model="degroote2016", strain_at_one_norm_force=strain, fibre_damping=1e-4))
        run = simulate_arm(arm, CENTRE, (0.3, -0.2), U, 0.3, method="Radau", rtol=1e-10, atol=1e-12)
        gaps.append(np.abs(run.q - rigid.q).max())
    assert gaps[2] < 5e-4
    assert 8.0 < gaps[0] / gaps[1] < 12.0
    assert 8.0 < gaps[1] / gaps[2] < 12.0


def test_an_unstable_rk4_step_is_refused_naming_the_key():
    message = (
        "dt: RK4 steps of 0.0001 s are unstable for the compliant tendons' fibre mode (rate up to 8.76e+04 1/s "
        "where only the fibre damping holds it): choose dt <= 3.1e-05 s, or (open loop, in Python) a stiff method "
        "such as 'Radau'"
    )
    with pytest.raises(ag.ValidationError) as info:
        simulate_arm(ARM, CENTRE, (0.0, 0.0), U, 0.01)
    assert str(info.value) == message
    spec = read_arm_scenario("arm-reach").controller
    with pytest.raises(ag.ValidationError, match=r"dt: RK4 steps of 0\.0001 s are unstable"):
        simulate_arm(ARM, CENTRE, duration=0.01, controller=spec)


def test_closed_loop_with_tendons_and_activation_dynamics():
    spec = read_arm_scenario("arm-reach").controller
    arm = li_todorov_arm(tendon=TENDON, activation_dynamics=ActivationDynamics(model="first_order"))
    run = simulate_arm(arm, CENTRE, duration=0.05, controller=spec, dt=DT)
    assert np.array_equal(run.q[0], CENTRE)  # the first row is the initial state
    assert np.array_equal(run.a[0], run.activations[0])  # activations start at the first command
    np.testing.assert_allclose(_balance(arm, CENTRE, run.fibres[0], run.a[0]), 0.0, atol=1e-12)
    # the batch runs the same kernel
    batch = simulate_arm_batch(arm, CENTRE, np.zeros((2, 2)), duration=0.05, controller=spec, dt=DT)
    assert np.array_equal(batch.fibres[0], run.fibres)
    assert np.array_equal(batch.q[1], run.q)


def test_open_loop_batch_with_tendons_is_bit_for_bit():
    q0 = np.array([[0.6, 1.2], [0.9, 1.8]])
    batch = simulate_arm_batch(ARM, q0, (0.1, 0.0), U, 0.02, dt=DT)
    for i in range(2):
        run = simulate_arm(ARM, q0[i], (0.1, 0.0), U, 0.02, dt=DT)
        assert np.array_equal(run.q, batch.q[i])
        assert np.array_equal(run.fibres, batch.fibres[i])


@pytest.fixture(scope="module")
def reach_data():
    return read_scenario_file(ag.bundled_scenario("arm-reach"))


def test_a_scenario_switches_tendons_on(reach_data):
    changes = {"arm.params.tendon.model": "degroote2016", "arm.solver.dt": DT, "duration": 0.1}
    sc = arm_scenario_from_dict(with_changes(copy.deepcopy(reach_data), changes))
    assert sc.arm.tendon == TENDON
    assert sc.dt == DT
    run = simulate_arm_scenario(sc)
    direct = simulate_arm(ARM, CENTRE, duration=0.1, dt=DT, controller=read_arm_scenario("arm-reach").controller)
    for key in ("q", "qdot", "activations", "fibres"):
        assert np.array_equal(getattr(run, key), getattr(direct, key)), key
    res = ArmScenarioResult(sc, run)
    signals = res.signals()
    assert list(signals) == list(res.signal_units())
    assert res.signal_units()["fibre_elbow_flexor"] == "m"
    assert np.array_equal(signals["fibre_elbow_flexor"], run.fibres[:, 2])
    k, _ = arm_tendon_stiffness(sc.arm, run.q, run.activations, run.fibres)  # the series stiffness, not the rigid
    assert np.array_equal(signals["k12"], k[:, 0, 1])
    assert not np.allclose(signals["k11"], api.arm_joint_stiffness(sc.arm, run.q, run.activations)[:, 0, 0])
    assert [n for n in signals if n.startswith("fibre_")] == [f"fibre_{m}" for m in MUSCLE_NAMES]
    assert res.metadata()["solver"] == {"method": "rk4", "dt": DT}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"arm.params.tendon.model": "degroote2016"},
         "arm.solver.dt: RK4 steps of 0.0001 s are unstable for the compliant tendons' fibre mode"),
        ({"arm.solver.dt": 3e-4}, "arm.solver.dt: must divide the controller's sample period 0.001 s, got 0.0003"),
        ({"arm.solver.dt": 0.0}, r"arm.solver.dt: must be in \(0, 0.01\] \[s\], got 0"),
        ({"arm.solver.method": "Radau"}, "arm.solver.method: unknown key; expected one of: dt"),
        ({"arm.params.tendon.slack_length": -1.0}, r"arm.params.tendon.slack_length: must be in \(0, 10\] \[m\]"),
    ],
)  # fmt: skip
def test_scenario_refusals(reach_data, changes, message):
    with pytest.raises(ag.ValidationError, match=message):
        arm_scenario_from_dict(with_changes(copy.deepcopy(reach_data), changes))


def _equilibrium_torque(arm, q, act):
    """τ [Nm] with every fibre at rest in balance with its tendon at posture q (the quasi-static arm)."""
    ac, tc = arm.constants(), arm.tendon.constants()
    mt = api.arm_muscle_lengths(arm, np.asarray(q))
    r = api.arm_moment_arms(arm, np.asarray(q))
    force = np.array([ac.muscles[i].f_max * tendon_force_kernel(mt[i] - fibre_equilibrium_kernel(
        mt[i], act[i], ac.muscles[i], tc), tc) for i in range(6)])  # fmt: skip
    return r @ force, np.array([fibre_equilibrium_kernel(mt[i], act[i], ac.muscles[i], tc) for i in range(6)])


def test_the_tendon_stiffness_is_minus_the_slope_of_the_quasi_static_torque():
    # angle-dependent arms too, so that the R' F_T term counts
    arms = (ARM, li_todorov_arm(tendon=TENDON, moment_arms=MomentArms(shoulder_cos=(0.005,) * 6,
                                                                      elbow_cos=(-0.004,) * 6)))  # fmt: skip
    rng = np.random.default_rng(4)
    worst = 0.0
    for arm in arms:
        for _ in range(20):
            q = np.array([rng.uniform(0.3, 2.0), rng.uniform(0.3, 2.5)])
            act = rng.uniform(0.05, 1.0, 6)
            _, fibres = _equilibrium_torque(arm, q, act)
            k, _ = arm_tendon_stiffness(arm, q[None], act[None], fibres[None])
            h = 1e-6
            fd = np.column_stack(
                [
                    -(_equilibrium_torque(arm, q + h * e, act)[0] - _equilibrium_torque(arm, q - h * e, act)[0])
                    / (2 * h)
                    for e in np.eye(2)
                ]
            )
            worst = max(worst, np.abs(k[0] - fd).max() / np.abs(fd).max())
    assert worst < 1e-6  # central differences at h = 1e-6 rad; measured 3.6e-8
