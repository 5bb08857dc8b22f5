"""Muscle curves (3)-(5): hand-computed values and their slopes."""

import numpy as np
import pytest

import antagonist as ag
from antagonist.model.paper import TABLE_2

M1 = TABLE_2["M1"]
VM, NN, KV = M1["v_max"], M1["n_n"], M1["k_v"]


def test_active_force_length_by_hand():
    # 1 - (0.04/0.08)^2 = 0.75; zero at and beyond the half width.
    assert ag.force_length_active(0.04, 0.08) == pytest.approx(0.75)
    assert ag.force_length_active(-0.04, 0.08) == pytest.approx(0.75)
    assert ag.force_length_active(0.08, 0.08) == 0.0
    assert ag.force_length_active(0.1, 0.08) == 0.0
    np.testing.assert_allclose(ag.force_length_active(np.array([0.0, 0.02]), 0.08), [1.0, 0.9375])


def test_passive_force_length_by_hand():
    # K_p (dL/p_L0)^2 = 2 * (0.07/0.14)^2 = 0.5 when stretched, 0 when slack.
    assert ag.force_length_passive(0.07, 2.0, 0.14) == pytest.approx(0.5)
    assert ag.force_length_passive(-0.07, 2.0, 0.14) == 0.0


def test_force_velocity_landmarks():
    assert ag.force_velocity(0.0, VM, NN, KV) == 1.0
    assert ag.force_velocity(VM, VM, NN, KV) == 0.0
    # N_n is the value reached at V = -V_max (Table 2 description).
    assert ag.force_velocity(-VM, VM, NN, KV) == pytest.approx(NN)
    # (Vm - V)/(Vm + Kv V) at V = Vm/2: 0.5/3.5
    assert ag.force_velocity(VM / 2, VM, NN, KV) == pytest.approx(0.5 / 3.5)
    # Clamped at 0 beyond V_max: the printed formula would give a pushing muscle.
    assert ag.force_velocity(2 * VM, VM, NN, KV) == 0.0


def test_force_velocity_is_continuous_at_zero_but_its_slope_jumps():
    eps = 1e-9
    left = ag.force_velocity(-eps, VM, NN, KV)
    right = ag.force_velocity(eps, VM, NN, KV)
    assert left == pytest.approx(1.0, abs=1e-9)
    assert right == pytest.approx(1.0, abs=1e-9)
    shortening = ag.force_velocity_slope(0.0, VM, NN, KV, 1.0)
    lengthening = ag.force_velocity_slope(0.0, VM, NN, KV, -1.0)
    # Analytic one-sided slopes: -(1 + Kv)/Vm and -(Nn - 1)(1 + 7.56 Kv)/Vm.
    assert shortening == pytest.approx(-(1 + KV) / VM)
    assert lengthening == pytest.approx(-(NN - 1) * (1 + 7.56 * KV) / VM)


@pytest.mark.parametrize("v", [-200.0, -30.0, -1.0, 0.5, 20.0, 100.0, 149.0])
def test_force_velocity_slope_matches_finite_difference(v):
    h = 1e-4  # truncation ~h^2 F_V''' ~ 1e-12, rounding ~eps/h ~ 1e-12
    fd = (ag.force_velocity(v + h, VM, NN, KV) - ag.force_velocity(v - h, VM, NN, KV)) / (2 * h)
    assert ag.force_velocity_slope(v, VM, NN, KV, 1.0) == pytest.approx(fd, rel=1e-6)


@pytest.mark.parametrize("dl", [-0.07, -0.01, 0.0314, 0.079])
def test_length_slopes_match_finite_difference(dl):
    h = 1e-7
    fd = (ag.force_length_active(dl + h, 0.08) - ag.force_length_active(dl - h, 0.08)) / (2 * h)
    assert ag.force_length_active_slope(dl, 0.08) == pytest.approx(fd, rel=1e-6)
    if dl > 0:
        fd = (ag.force_length_passive(dl + h, 2.0, 0.14) - ag.force_length_passive(dl - h, 2.0, 0.14)) / (2 * h)
        assert ag.force_length_passive_slope(dl, 2.0, 0.14) == pytest.approx(fd, rel=1e-6)


def test_curves_broadcast_over_parameters():
    out = ag.force_length_active(0.03, np.array([0.06, 0.08]))
    np.testing.assert_allclose(out, [1 - 0.25, 1 - (0.03 / 0.08) ** 2])
