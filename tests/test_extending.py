"""The extension point: a drive defined outside the package runs in every engine."""

import sys
from pathlib import Path

import numpy as np
import pytest

import antagonist as ag
from antagonist.engine.batch import simulate_batch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "examples"))
import pd_drive


@pytest.fixture(scope="module")
def pd_scenario():
    plant = ag.preset("calibrated")
    spec = pd_drive.PDCoactivation(alpha_star=0.2, k_p=2.0, k_d=0.1, coactivation=0.3)
    return ag.Scenario(plant=plant, duration=3.0, activation=spec, initial=ag.InitialState(alpha=-0.3))


def test_user_drive_holds_its_reference_in_both_engines(pd_scenario):
    fixed = ag.simulate(pd_scenario)
    ref = ag.simulate(pd_scenario.replace(solver=ag.SolverOptions(engine="reference")))
    # The loop settles near the reference (a P controller on a gravity-loaded joint keeps
    # a small offset) and the two engines agree.
    assert abs(fixed.alpha[-1] - 0.2) < 0.05
    assert np.max(np.abs(fixed.alpha - ref.alpha)) < 1e-5
    # The drive's own signal is recorded, and the held excitations follow its law exactly.
    v = fixed.pd_command
    assert np.array_equal(fixed.a1, np.clip(0.3 - v, 0.0, 1.0))
    assert np.array_equal(fixed.a2, np.clip(0.3 + v, 0.0, 1.0))
    assert v[0] == pytest.approx(2.0 * 0.5)


def test_user_drive_in_a_batch_and_with_activation_dynamics(pd_scenario):
    variants = [pd_scenario.replace(activation=pd_drive.PDCoactivation(alpha_star=a)) for a in (0.0, 0.3)]
    batch = simulate_batch(variants, signals=("alpha", "pd_command"))
    for i, sc in enumerate(variants):
        assert np.array_equal(batch.signals["alpha"][i], ag.simulate(sc).alpha)
    slow = pd_scenario.replace(plant=pd_scenario.plant.replace({"activation_dynamics.model": "first_order"}))
    res = ag.simulate(slow)
    assert res.info["states"] == ["alpha", "omega", "a1", "a2"]
    assert np.max(np.abs(res.u1 - res.a1)) > 0.01


def test_user_spec_is_validated():
    with pytest.raises(ag.ValidationError, match=r"PDCoactivation\.coactivation: must be in \[0, 1\], got 1.5"):
        pd_drive.PDCoactivation(alpha_star=0.0, coactivation=1.5)
