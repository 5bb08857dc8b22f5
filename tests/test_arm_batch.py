"""simulate_arm_batch: many arm variants in one parallel compiled call, each bit for bit its simulate_arm run."""

import math

import numpy as np
import pytest

import antagonist as ag
from antagonist.engine.arm import simulate_arm
from antagonist.engine.arm_batch import ArmBatchRun, simulate_arm_batch
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.arm.parameters import li_todorov_arm
from antagonist.scenario.arm import read_arm_scenario

ARM = li_todorov_arm()
CENTRE = (math.pi / 4, math.pi / 2)
RNG = np.random.default_rng(15)
N = 6
Q0 = np.column_stack([RNG.uniform(0.3, 1.2, N), RNG.uniform(0.5, 2.0, N)])
W0 = RNG.uniform(-1.0, 1.0, (N, 2))
ACT = RNG.uniform(0.0, 1.0, (N, 6))
TAU = RNG.uniform(-1.0, 1.0, (N, 2))


def test_exported_like_simulate_batch():
    assert ag.simulate_arm_batch is simulate_arm_batch
    assert ag.ArmBatchRun is ArmBatchRun


def test_open_loop_variants_are_their_simulate_arm_runs_bit_for_bit():
    batch = simulate_arm_batch(ARM, Q0, W0, ACT, 0.2, load_torque=TAU, record_dt=1e-3)
    assert batch.q.shape == (N, 201, 2)
    assert batch.a is None
    assert batch.activations is None
    assert batch.errors == ("",) * N
    assert batch.info["variants"] == N
    for i in range(N):
        run = simulate_arm(ARM, Q0[i], W0[i], ACT[i], 0.2, load_torque=TAU[i], record_dt=1e-3)
        assert np.array_equal(run.t, batch.t)
        assert np.array_equal(run.q, batch.q[i]), i
        assert np.array_equal(run.qdot, batch.qdot[i]), i
    # one value for all variants broadcasts: the same posture, per-variant activations
    same = simulate_arm_batch(ARM, CENTRE, (0.0, 0.0), ACT, 0.05)
    for i in (0, N - 1):
        assert np.array_equal(simulate_arm(ARM, CENTRE, (0.0, 0.0), ACT[i], 0.05).q, same.q[i])
    assert not np.array_equal(same.q[0], same.q[1])  # the activations differ, and so do the runs


def test_open_loop_variants_with_activation_dynamics():
    law = ActivationDynamics(model="first_order", tau_act=0.01, tau_deact=0.04)
    a0 = RNG.uniform(0.0, 1.0, (N, 6))
    batch = simulate_arm_batch(ARM, Q0, W0, ACT, 0.1, load_torque=TAU, activation_dynamics=law, a0=a0)
    assert batch.a.shape == (N, 1001, 6)
    for i in range(N):
        run = simulate_arm(ARM, Q0[i], W0[i], ACT[i], 0.1, load_torque=TAU[i], activation_dynamics=law, a0=a0[i])
        assert np.array_equal(run.q, batch.q[i]), i
        assert np.array_equal(run.a, batch.a[i]), i


def test_closed_loop_variants_are_their_simulate_arm_runs_bit_for_bit():
    spec = read_arm_scenario("arm-reach").controller
    fields = np.array([[[0.0, b], [-b, 0.0]] for b in np.linspace(0.0, 20.0, N)])
    w0, tau = 0.1 * W0, 0.1 * TAU
    batch = simulate_arm_batch(ARM, CENTRE, w0, duration=1.0, controller=spec, hand_field=fields, load_torque=tau)
    assert batch.controller.shape == (N, 1000, 2, 10)
    assert batch.ok.all()
    for i in range(N):
        run = simulate_arm(ARM, CENTRE, w0[i], duration=1.0, controller=spec, hand_field=fields[i], load_torque=tau[i])
        assert np.array_equal(run.t, batch.t)
        for key in ("q", "qdot", "activations", "controller"):
            assert np.array_equal(getattr(run, key), getattr(batch, key)[i]), (i, key)
    # with activation dynamics, starting at the first command as simulate_arm does
    law = ActivationDynamics(model="first_order")
    batch = simulate_arm_batch(ARM, CENTRE, w0[:2], duration=0.3, controller=spec, activation_dynamics=law)
    for i in range(2):
        run = simulate_arm(ARM, CENTRE, w0[i], duration=0.3, controller=spec, activation_dynamics=law)
        assert np.array_equal(run.a, batch.a[i])
        assert np.array_equal(run.q, batch.q[i])


def test_a_diverging_variant_keeps_its_message_and_leaves_the_others_alone():
    spec = read_arm_scenario("arm-reach").controller
    # B = 1e5 I N s/m pushes the hand along its velocity: the energy grows until the run diverges
    fields = np.array([np.zeros((2, 2)), 1e5 * np.eye(2), np.zeros((2, 2))])
    w0 = np.array([[0.0, 0.0], [0.5, 0.5], [0.1, 0.0]])
    batch = simulate_arm_batch(ARM, CENTRE, w0, duration=0.5, controller=spec, hand_field=fields)
    assert batch.ok.tolist() == [True, False, True]
    with pytest.raises(ag.SimulationError) as info:
        simulate_arm(ARM, CENTRE, w0[1], duration=0.5, controller=spec, hand_field=fields[1])
    assert batch.errors[1] == str(info.value)
    stop = int(np.argmax(np.isnan(batch.q[1, :, 0])))
    assert 0 < stop < 500
    assert np.all(np.isnan(batch.q[1, stop:]))
    for i in (0, 2):
        run = simulate_arm(ARM, CENTRE, w0[i], duration=0.5, controller=spec, hand_field=fields[i])
        assert np.array_equal(run.q, batch.q[i])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"q0": np.zeros((3, 2)), "qdot0": np.zeros((4, 2))},
         r"q0: the arguments given per variant disagree on their number: \[3, 4\]"),
        ({"q0": CENTRE, "activations": np.zeros((2, 5))},
         r"activations: must have shape \(2, 6\) \(one row per variant\) or \(6,\), got \(2, 5\)"),
        ({"q0": CENTRE, "activations": 1.5}, r"activations: must be in \[0, 1\]"),
        ({"q0": CENTRE, "hand_field": np.zeros((2, 2))},
         "hand_field: a hand force field needs the closed loop"),
        ({"q0": np.zeros((1000, 2)), "duration": 1.0, "max_memory": 10.0},
         "max_memory: the batch would record about 320 MB, more than 10 MB"),  # 1000 x 10001 rows x 4 x 8 B
        ({"q0": CENTRE, "a0": 0.0}, "a0: initial activations need activation dynamics"),
    ],
)  # fmt: skip
def test_refusals_name_the_argument(kwargs, message):
    with pytest.raises(ag.ValidationError, match=message):
        simulate_arm_batch(ARM, **kwargs)
