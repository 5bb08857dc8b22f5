"""Equilibrium (11), the inverse stiffness solve and the reachable stiffness range."""

import numpy as np
import pytest

import antagonist as ag
from antagonist.model.paper import TABLE_3

LOAD = {"load_force": TABLE_3["load_force"], "load_mass": TABLE_3["load_mass"]}


@pytest.mark.parametrize(("a1", "a2_expected"), [(0.0, 0.215), (0.5, 0.597), (1.0, 0.979)])
def test_table3_a2_from_a1(paper, a1, a2_expected):
    # MODEL.md 5.1 recomputation (paper prints 0.21, 0.6, 0.98), with the load mass's
    # weight in tau_G and tau_L = F_L l.
    eq = ag.solve_equilibrium(paper, TABLE_3["alpha_star"], a1=a1, **LOAD)
    assert eq.a2 == pytest.approx(a2_expected, abs=0.002)
    assert eq.feasible
    assert eq.reason == ""


def test_table3_low_case_needs_the_load_mass_weight(paper):
    # Without the 3 kg weight there is no solution for a1 = 0: a2 < 0, reported, not clipped.
    eq = ag.solve_equilibrium(paper, -0.4, a1=0.0, load_force=-15.0, load_mass=0.0)
    assert eq.a2 < 0
    assert not eq.feasible
    assert "push" in eq.reason


def test_solution_balances_the_torques(paper):
    eq = ag.solve_equilibrium(paper, 0.2, a1=0.3, load_force=12.0, load_mass=1.0)
    acc = ag.angular_acceleration(paper, 0.2, 0.0, eq.a1, eq.a2, load_torque=12.0 * 0.35, load_mass=1.0)
    assert acc == pytest.approx(0.0, abs=1e-12)


def test_a1_from_a2_inverts_a2_from_a1(paper):
    forward = ag.solve_equilibrium(paper, -0.1, a1=0.4, **LOAD)
    back = ag.solve_equilibrium(paper, -0.1, a2=forward.a2, **LOAD)
    assert back.a1 == pytest.approx(0.4, abs=1e-12)


def test_overloaded_flexor_is_infeasible(paper):
    eq = ag.solve_equilibrium(paper, 0.0, a1=1.0, load_force=200.0)
    assert eq.a2 > 1
    assert not eq.feasible
    assert "cannot supply" in eq.reason


def test_flexor_without_active_force_is_undetermined(paper):
    # Beyond alpha = 0.833 rad M2 has no active force: a2 cannot balance anything.
    eq = ag.solve_equilibrium(paper, 0.84, a1=0.5, load_force=0.0)
    assert not eq.feasible
    assert np.isnan(eq.a2)
    assert "no active force" in eq.reason


@pytest.mark.parametrize(
    ("alpha", "k_target", "force", "mass"), [(-0.4, 15.0, -15.0, 3.0), (0.3, 20.0, 0.0, 0.0), (-0.8, 8.0, 5.0, 1.0)]
)
def test_coactivation_solve_verified_by_forward_functions(paper, alpha, k_target, force, mass):
    eq = ag.solve_coactivation(paper, alpha, k_target, load_force=force, load_mass=mass)
    assert eq.feasible
    assert ag.joint_stiffness(paper, alpha, 0.0, eq.a1, eq.a2) == pytest.approx(k_target, rel=1e-10)
    acc = ag.angular_acceleration(paper, alpha, 0.0, eq.a1, eq.a2, load_torque=force * 0.35, load_mass=mass)
    assert acc == pytest.approx(0.0, abs=1e-10)


def test_unreachable_stiffness_is_reported_infeasible(paper):
    rng = ag.stiffness_range(paper, -0.4, **LOAD)
    too_high = ag.solve_coactivation(paper, -0.4, float(rng.k_max) + 1.0, **LOAD)
    assert not too_high.feasible
    assert too_high.reason
    too_low = ag.solve_coactivation(paper, -0.4, float(rng.k_min) - 1.0, **LOAD)
    assert not too_low.feasible
    # The ends of the range are reached by the pairs stiffness_range reports (on the edge
    # of the unit square, so up to rounding).
    for k, pair in ((rng.k_min, rng.a_min), (rng.k_max, rng.a_max)):
        eq = ag.solve_coactivation(paper, -0.4, float(k), **LOAD)
        assert (eq.a1, eq.a2) == pytest.approx(tuple(pair), abs=1e-9)


def test_stiffness_range_bounds_every_balancing_pair(paper, rng):
    alpha = np.linspace(-1.0, 0.7, 35)
    sr = ag.stiffness_range(paper, alpha, **LOAD)
    assert sr.k_min.shape == alpha.shape
    assert sr.feasible.any()
    for i in np.flatnonzero(sr.feasible):
        # Endpoints are balancing pairs in [0, 1]^2 whose stiffness is k_min / k_max.
        for a, k in ((sr.a_min[i], sr.k_min[i]), (sr.a_max[i], sr.k_max[i])):
            assert np.all((a >= 0) & (a <= 1))
            assert ag.joint_stiffness(paper, alpha[i], 0.0, *a) == pytest.approx(k, rel=1e-9, abs=1e-9)
        # Random balancing pairs stay inside [k_min, k_max].
        for a1 in rng.uniform(0, 1, 20):
            eq = ag.solve_equilibrium(paper, alpha[i], a1=a1, **LOAD)
            if eq.feasible:
                assert sr.k_min[i] - 1e-9 <= eq.stiffness <= sr.k_max[i] + 1e-9
    # Infeasible angles: no a1 in [0, 1] gives a feasible a2.
    for i in np.flatnonzero(~sr.feasible):
        assert not any(ag.solve_equilibrium(paper, alpha[i], a1=a1, **LOAD).feasible for a1 in np.linspace(0, 1, 101))
        assert np.isnan(sr.k_min[i])
