"""Activation dynamics in the two-joint arm: the one-joint model's law on each of the six muscles.

Layers: a step of the excitation gives the law's closed form (first order) or the one-joint
kernel integrated on its own (De Groote 2016); a time constant going to 0 approaches the
rigid arm linearly; RK4 agrees with DOP853; off, runs are the 4-state ones and equal to those of
commit ef325ea (tests/fixtures/arm-ef325ea) to the last bit; a scenario file
switches it on with [arm.params.activation_dynamics] and writes u beside a."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import antagonist as ag
from antagonist.engine.arm import simulate_arm
from antagonist.engine.arm_results import ARM_SIGNAL_UNITS, ArmScenarioResult, simulate_arm_scenario
from antagonist.keypaths import with_changes
from antagonist.model.activation_dynamics import ActivationDynamics, activation_rate_kernel
from antagonist.model.arm.parameters import MUSCLE_NAMES, li_todorov_arm
from antagonist.scenario.arm import arm_scenario_from_dict, read_arm_scenario
from antagonist.scenario.toml import read_scenario_file

ARM = li_todorov_arm()
CENTRE = (math.pi / 4, math.pi / 2)
U = np.array([0.6, 0.1, 0.3, 0.5, 0.2, 0.0])
FIRST = ActivationDynamics(model="first_order", tau_act=0.015, tau_deact=0.050)


def test_a_step_of_the_excitation_gives_the_first_order_closed_form():
    # u = 1 on muscles starting at 0 (a = 1 - exp(-t/tau_a)), u = 0 on muscles starting at 1 (a = exp(-t/tau_d))
    u, a0 = (1.0, 0.0, 1.0, 0.0, 1.0, 0.0), (0.0, 1.0, 0.0, 1.0, 0.0, 1.0)
    run = simulate_arm(ARM, CENTRE, (0.0, 0.0), u, 0.2, activation_dynamics=FIRST, a0=a0, record_dt=1e-3)
    rise, fall = 1.0 - np.exp(-run.t / 0.015), np.exp(-run.t / 0.050)
    # RK4 at dt = 0.1 ms on a linear decay of 15 ms: relative error per step (h/tau)^5/120 ~ 1e-13
    np.testing.assert_allclose(run.a[:, 0::2], np.column_stack([rise] * 3), rtol=0, atol=1e-11)
    np.testing.assert_allclose(run.a[:, 1::2], np.column_stack([fall] * 3), rtol=0, atol=1e-11)
    assert run.a.shape == (201, 6)


def test_the_de_groote_law_is_the_one_joint_kernel():
    law = ActivationDynamics(model="degroote2016")
    a0 = (0.0, 1.0, 0.2, 0.9, 0.5, 0.5)
    run = simulate_arm(ARM, CENTRE, (0.0, 0.0), U, 0.2, activation_dynamics=law, a0=a0, record_dt=1e-3)
    c = law.constants()
    for i in range(6):
        alone = solve_ivp(lambda _t, a, i=i: [activation_rate_kernel(U[i], a[0], c)], (0.0, 0.2), [a0[i]],
                          method="DOP853", t_eval=run.t, rtol=1e-12, atol=1e-14)  # fmt: skip
        np.testing.assert_allclose(run.a[:, i], alone.y[0], rtol=0, atol=1e-9)  # RK4 at 0.1 ms vs DOP853


def test_a_vanishing_time_constant_approaches_the_rigid_arm():
    # open loop from a = 0 towards held u: the lag moves the arm by O(tau); measured max |q - q_rigid|
    # 0.0403, 0.00409, 0.00041 rad at tau = 10, 1, 0.1 ms (dt = 10 us)
    rigid = simulate_arm(ARM, CENTRE, (0.0, 0.0), U, 0.3, dt=1e-5, record_dt=1e-3)
    gaps = []
    for tau in (1e-2, 1e-3, 1e-4):
        law = ActivationDynamics(model="first_order", tau_act=tau, tau_deact=tau)
        run = simulate_arm(ARM, CENTRE, (0.0, 0.0), U, 0.3, dt=1e-5, record_dt=1e-3, activation_dynamics=law, a0=0.0)
        gaps.append(np.abs(run.q - rigid.q).max())
    assert gaps[2] < 5e-4
    assert 9.0 < gaps[0] / gaps[1] < 11.0
    assert 9.0 < gaps[1] / gaps[2] < 11.0
    # closed loop (the reach of arm-reach): the commands are the excitations; measured 1.1e-3, 1.07e-4,
    # 4.3e-5 rad (the held commands change every 1 ms, so the lag behind each step is what is left)
    spec = read_arm_scenario("arm-reach").controller
    rigid = simulate_arm(ARM, CENTRE, duration=1.4, controller=spec)
    gaps = []
    for tau in (1e-2, 1e-3, 1e-4):
        law = ActivationDynamics(model="first_order", tau_act=tau, tau_deact=tau)
        run = simulate_arm(ARM, CENTRE, duration=1.4, controller=spec, activation_dynamics=law)
        assert np.array_equal(run.a[0], run.activations[0])  # started at the first command
        gaps.append(np.abs(run.q - rigid.q).max())
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-4


@pytest.mark.parametrize("model", ["first_order", "degroote2016"])
def test_rk4_agrees_with_dop853(model):
    law = ActivationDynamics(model=model)
    a0 = (0.0, 1.0, 0.0, 1.0, 0.5, 0.5)
    kw = {"activation_dynamics": law, "a0": a0, "load_torque": (0.2, -0.1)}
    rk4 = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.3, record_dt=1e-3, **kw)
    ref = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.3, method="DOP853", **kw)
    assert np.array_equal(rk4.t, ref.t)
    # measured 4.3e-9 / 2.4e-9 rad, 2.4e-7 rad/s, 4e-11 / 4e-10: RK4's O(dt^4) at dt = 0.1 ms
    np.testing.assert_allclose(rk4.q, ref.q, rtol=0, atol=1e-7)
    np.testing.assert_allclose(rk4.qdot, ref.qdot, rtol=0, atol=5e-6)
    np.testing.assert_allclose(rk4.a, ref.a, rtol=0, atol=1e-8)


def test_off_is_the_rigid_arm_and_refusals():
    plain = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.05)
    off = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.05, activation_dynamics=ActivationDynamics())
    assert plain.a is None
    assert off.a is None
    assert np.array_equal(plain.q, off.q)
    assert np.array_equal(plain.qdot, off.qdot)
    # on, but starting at the held excitations: a stays u exactly, so the run is the rigid one
    held = simulate_arm(ARM, CENTRE, (0.3, -0.2), U, 0.05, activation_dynamics=FIRST)
    assert np.all(held.a == U)
    assert np.array_equal(held.q, plain.q)
    with pytest.raises(ag.ValidationError, match="a0: initial activations need activation dynamics"):
        simulate_arm(ARM, CENTRE, activations=U, duration=0.01, a0=0.0)
    with pytest.raises(ag.ValidationError, match=r"a0: must be in \[0, 1\]"):
        simulate_arm(ARM, CENTRE, activations=U, duration=0.01, activation_dynamics=FIRST, a0=1.5)
    fast = ActivationDynamics(model="first_order", tau_act=1e-5, tau_deact=1e-3)
    with pytest.raises(ag.ValidationError) as info:
        simulate_arm(ARM, CENTRE, activations=U, duration=0.01, activation_dynamics=fast, a0=0.0)
    assert str(info.value) == (
        "dt: RK4 steps of 0.0001 s are unstable for the activation dynamics (rate up to 1e+05 1/s with tau_act = "
        "1e-05 s, tau_deact = 0.001 s): choose dt <= 2.7e-05 s or longer time constants"
    )
    run = simulate_arm(ARM, CENTRE, activations=U, duration=0.01, activation_dynamics=fast, a0=0.0, dt=2.5e-5)
    np.testing.assert_allclose(run.a[-1], U, atol=1e-12)  # 400 time constants later: there
    with pytest.raises(TypeError, match="activation_dynamics must be an ActivationDynamics"):
        simulate_arm(ARM, CENTRE, activations=U, duration=0.01, activation_dynamics="first_order")


@pytest.fixture(scope="module")
def reach_data():
    return read_scenario_file(ag.bundled_scenario("arm-reach"))


def test_a_scenario_switches_it_on_and_writes_u_beside_a(reach_data, tmp_path):
    data = with_changes(copy.deepcopy(reach_data), {"arm.params.activation_dynamics.model": "first_order",
                                                    "arm.params.activation_dynamics.tau_act": 0.02})  # fmt: skip
    sc = arm_scenario_from_dict(data)
    assert sc.arm.activation_dynamics == ActivationDynamics(model="first_order", tau_act=0.02)
    run = simulate_arm_scenario(sc)
    direct = simulate_arm(ARM, CENTRE, duration=1.4, controller=read_arm_scenario("arm-reach").controller,
                          activation_dynamics=ActivationDynamics(model="first_order", tau_act=0.02))  # fmt: skip
    for key in ("q", "qdot", "activations", "a"):
        assert np.array_equal(getattr(run, key), getattr(direct, key)), key
    res = ArmScenarioResult(sc, run)
    signals = res.signals()
    names = list(signals)
    assert names == list(res.signal_units())
    last_a = names.index("a_biarticular_extensor")
    assert names[last_a + 1 : last_a + 7] == [f"u_{m}" for m in MUSCLE_NAMES]
    assert set(names) - set(ARM_SIGNAL_UNITS) == {f"u_{m}" for m in MUSCLE_NAMES}
    assert np.array_equal(signals["a_elbow_flexor"], run.a[:, 2])
    assert np.array_equal(signals["u_elbow_flexor"], run.activations[:, 2])
    assert res.metadata()["signal_units"]["u_shoulder_flexor"] == ""
    # without it, the columns are the rigid arm's
    plain = ArmScenarioResult.of(arm_scenario_from_dict(with_changes(copy.deepcopy(reach_data), {"duration": 0.01})))
    assert list(plain.signals()) == list(ARM_SIGNAL_UNITS)
    with pytest.raises(ag.ValidationError) as info:
        arm_scenario_from_dict(with_changes(copy.deepcopy(reach_data), {"arm.params.activation_dynamics.tau_act": 0}))
    assert str(info.value) == "arm.params.activation_dynamics.tau_act: must be in (0, 1] [s], got 0"


FIXTURE = Path(__file__).resolve().parent / "fixtures" / "arm-ef325ea"
OPEN_U = (0.2, 0.1, 0.3, 0.0, 0.05, 0.4)


def _fixture_runs():
    """The fixture's runs (its README): the same calls, on the current code."""
    return {
        "open-rk4": lambda: simulate_arm(ARM, CENTRE, (0.5, -0.2), OPEN_U, 0.3, load_torque=(0.3, -0.2)),
        "arm-reach": lambda: simulate_arm_scenario(read_arm_scenario("arm-reach")),
        "arm-reach-curl": lambda: simulate_arm_scenario(read_arm_scenario("arm-reach-curl")),
    }


# The fixture was written on one machine; the closed-loop runs' inputs come partly from numpy's
# array functions, whose SIMD paths numpy picks by the CPU (np.show_runtime()): on an AMD EPYC
# with AVX-512 (X86_V4, AVX512_ICL) arm-reach-curl moved by 1.6e-15 rad, and by 7e-15 with
# NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL". Same machine, same bits (tests/test_arm_batch.py
# and the scenario tests compare runs exactly); across machines the last bits, hence 1e-12.
# Activation dynamics with tau = 0.1 ms move the runs by 4e-5 rad or more (the tests above).
CROSS_MACHINE_TOL = 1e-12  # rad, rad/s, s


@pytest.mark.parametrize("name", ["open-rk4", "arm-reach", "arm-reach-curl"])
def test_the_default_arm_is_the_one_before_these_parts(name):
    table = np.loadtxt(FIXTURE / f"{name}.csv", delimiter=",", skiprows=1)
    run = _fixture_runs()[name]()
    rows = table[:, 0].astype(int)
    assert rows[-1] == run.t.size - 1
    got = np.column_stack([run.t, run.q, run.qdot])[rows]
    assert np.array_equal(got[:, 0], table[:, 1])  # the sample times: exact everywhere
    np.testing.assert_allclose(got, table[:, 1:], rtol=0, atol=CROSS_MACHINE_TOL)
