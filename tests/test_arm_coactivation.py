"""Activations for a wanted joint stiffness, and the reachable ellipses (issue 15, item 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from antagonist.analysis import arm_coactivation as ac
from antagonist.analysis.arm_coactivation import (
    InfeasibleCoactivation,
    arm_statics,
    reachable_ellipses,
    solve_stiffness_coactivation,
)
from antagonist.analysis.arm_workspace import workspace_stiffness
from antagonist.errors import ValidationError
from antagonist.model.arm import api
from antagonist.model.arm.parameters import ArmSegments, MomentArms, li_todorov_arm
from antagonist.model.arm.stiffness import stiffness_ellipse
from antagonist.viz.arm_figures import draw_reachable_ellipses, draw_workspace_ellipses
from antagonist.viz.canvas import save_figure

REFERENCE = [math.pi / 4, math.pi / 2]
VERTICAL = li_todorov_arm(
    segments=ArmSegments(gravity=True),
    moment_arms=MomentArms(
        shoulder_cos=(0.004, -0.003, 0, 0, 0.002, -0.003), elbow_cos=(0, 0, 0.004, -0.004, 0.003, -0.002)
    ),
)
CASES = [
    (li_todorov_arm(), REFERENCE, [[8.0, 2.0], [2.0, 8.0]], [0.0, 0.0]),
    (li_todorov_arm(), [0.6, 1.9], [[6.0, 1.0], [1.0, 5.0]], [1.5, -1.0]),
    (VERTICAL, [0.9, 1.3], [[7.0, 2.0], [2.0, 7.0]], [0.0, 0.0]),
]


@pytest.mark.parametrize(("arm", "q", "k", "load"), CASES)
def test_solved_activations_reproduce_stiffness_and_torques(arm, q, k, load):
    sol = solve_stiffness_coactivation(arm, q, k, load)
    a = sol.activations
    assert ((a >= 0.0) & (a <= 1.0)).all()
    # Checked with the closed forms directly, not with the linear maps the solver used.
    np.testing.assert_allclose(api.arm_joint_stiffness(arm, q, a), k, rtol=0, atol=1e-9)
    holding = api.arm_muscle_torques(arm, q, [0.0, 0.0], a) + np.asarray(load) - api.arm_gravity(arm, q)
    np.testing.assert_allclose(holding, 0.0, atol=1e-9)
    assert np.allclose(api.arm_acceleration(arm, q, [0.0, 0.0], a, load), 0.0, atol=1e-7)


@pytest.mark.parametrize(("arm", "q", "k", "load"), CASES)
def test_solution_has_least_effort(arm, q, k, load):
    from scipy.optimize import minimize

    sol = solve_stiffness_coactivation(arm, q, k, load)
    st = arm_statics(arm, q, load)
    target = np.array([k[0][0], k[0][1], k[1][1]])

    def equations(a):
        kk = st.joint0 + np.tensordot(a, st.joint, axes=1)
        return np.concatenate([st.torque0 + st.torque @ a - st.needed, [kk[0, 0], kk[0, 1], kk[1, 1]] - target])

    ref = minimize(lambda a: a @ a, np.full(6, 0.5), jac=lambda a: 2 * a, method="SLSQP", bounds=[(0, 1)] * 6,
                   constraints={"type": "eq", "fun": equations}, options={"ftol": 1e-14, "maxiter": 500})  # fmt: skip
    assert ref.success
    assert np.abs(equations(ref.x)).max() < 1e-7
    assert sol.effort <= ref.fun + 1e-9
    np.testing.assert_allclose(sol.activations, ref.x, atol=1e-5)


def test_infeasible_requests_are_refused_with_the_residual():
    arm = li_todorov_arm()
    with pytest.raises(InfeasibleCoactivation, match=r"closest miss the 5 equations by 1\d\.\d") as err:
        solve_stiffness_coactivation(arm, REFERENCE, [[30.0, 2.0], [2.0, 8.0]])  # K11 beyond full activation
    assert err.value.residual > 1.0
    assert isinstance(err.value, ValidationError)
    # Without the biarticular pair, constant arms give K12 = 0: a coupled K_q cannot be had.
    with pytest.raises(InfeasibleCoactivation, match="without the biarticular pair") as err:
        solve_stiffness_coactivation(arm, REFERENCE, [[6.0, 2.0], [2.0, 5.0]], biarticular=False)
    # The K12 row is zero for the mono-articular muscles, the other four equations can be met.
    assert err.value.residual == pytest.approx(2.0, abs=1e-9)
    # ...while an uncoupled one can.
    sol = solve_stiffness_coactivation(arm, REFERENCE, [[6.0, 0.0], [0.0, 5.0]], biarticular=False)
    assert sol.activations[4] == sol.activations[5] == 0.0
    with pytest.raises(ValidationError, match="stiffness: must be symmetric"):
        solve_stiffness_coactivation(arm, REFERENCE, [[8.0, 2.0], [1.0, 8.0]])


def test_reachable_shapes_agree_with_the_solver():
    arm = li_todorov_arm()
    grid = {"orientations": np.deg2rad([-60.0, 20.0, 45.0, 70.0]), "aspects": [1.2, 2.0, 4.0, 30.0]}
    joint = reachable_ellipses(arm, REFERENCE, space="joint", samples=500, **grid)
    assert 0 < joint.reachable.sum() < joint.reachable.size
    # With both biarticulars adding R1 R2 k > 0, K12 >= 0: major axes in [0°, 90°] only.
    assert not joint.reachable[0].any()
    assert ((joint.sample_orientation >= 0.0) & (joint.sample_orientation <= math.pi / 2)).all()
    for i, j in zip(*np.nonzero(joint.reachable), strict=True):
        t, r, lam = joint.orientations[i], joint.aspects[j], joint.largest[i, j]
        c, s = math.cos(t), math.sin(t)
        shape = np.array([[c * c + s * s / r, c * s * (1 - 1 / r)], [c * s * (1 - 1 / r), s * s + c * c / r]])
        sol = solve_stiffness_coactivation(arm, REFERENCE, lam * shape * (1 - 1e-6), tol=1e-7)
        e = stiffness_ellipse(sol.stiffness)
        assert e.aspect == pytest.approx(r, rel=1e-6)
        with pytest.raises(InfeasibleCoactivation):
            solve_stiffness_coactivation(arm, REFERENCE, lam * shape * 1.01)


def test_the_biarticular_pair_adds_the_shapes():
    arm = li_todorov_arm()
    grid = {"orientations": np.deg2rad(np.arange(-85.0, 90.0, 10.0)), "aspects": np.geomspace(1.1, 20.0, 12)}
    with_pair = reachable_ellipses(arm, REFERENCE, samples=1000, **grid)
    without = reachable_ellipses(arm, REFERENCE, biarticular=False, samples=1000, **grid)
    # Without the pair K_q is diagonal: the endpoint shapes form a one-parameter curve, which
    # no grid point hits; with it they fill a region.
    assert with_pair.fraction > 0.1
    assert without.fraction == 0.0
    joint_without = reachable_ellipses(arm, REFERENCE, space="joint", biarticular=False, samples=1000, **grid)
    assert joint_without.fraction == 0.0
    assert np.isin(np.abs(joint_without.sample_orientation), [0.0, math.pi / 2]).all()

    fig = draw_reachable_ellipses(with_pair, without)
    labels = [ax.get_xlabel() + ax.get_ylabel() for ax in fig.axes]
    assert all("[" in label for label in labels)


def test_figure_is_written(tmp_path):
    arm = li_todorov_arm()
    grid = {"orientations": np.deg2rad(np.arange(-85.0, 90.0, 10.0)), "aspects": np.geomspace(1.0, 20.0, 8)}
    a = reachable_ellipses(arm, REFERENCE, samples=300, **grid)
    b = reachable_ellipses(arm, REFERENCE, biarticular=False, samples=300, **grid)
    (path,) = save_figure(draw_reachable_ellipses(a, b), tmp_path / "reachable")
    assert path.suffix == ".png"
    assert path.stat().st_size > 10_000


def test_newton_and_the_faces_of_the_box_give_the_same_optimum():
    # Two independent solutions of the same bounded least-distance problems: Newton's method
    # on the optimality conditions, and the best of the 729 faces' candidates.
    arm = VERTICAL
    rng = np.random.default_rng(3)
    agree = 0
    for _ in range(40):
        q = [rng.uniform(0.2, 2.2), rng.uniform(0.4, 2.6)]
        st = arm_statics(arm, q, rng.uniform(-3.0, 3.0, 2))
        k = np.array([rng.uniform(1.0, 10.0), rng.uniform(0.0, 2.0), rng.uniform(1.0, 10.0)])
        a_mat = np.vstack([st.torque, ac._entries(st.joint).T])
        b = np.concatenate([st.needed - st.torque0, k - ac._entries(st.joint0)])
        center = np.full(6, rng.uniform(0.0, 1.0))
        for args in ((a_mat, b, 1e-9, np.zeros(6)), (st.torque, st.needed - st.torque0, 1e-9, center)):
            newton, faces = ac._newton(*args), ac._faces(*args)
            if newton is not None:
                assert faces is not None
                np.testing.assert_allclose(newton, faces, atol=1e-12)
                agree += 1
    assert agree > 40


def test_holding_activations_across_the_workspace(tmp_path):
    from scipy.optimize import minimize

    arm = li_todorov_arm()
    postures = np.deg2rad([[20.0, 60.0], [45.0, 90.0], [70.0, 120.0]])
    ws = workspace_stiffness(arm, postures, (0.2, 1.0))
    assert ws.activations.shape == (2, 3, 6)
    for m, level in enumerate(ws.levels):
        for n, q in enumerate(postures):
            a = ws.activations[m, n]
            np.testing.assert_allclose(api.arm_muscle_torques(arm, q, [0.0, 0.0], a), 0.0, atol=1e-9)
            st = arm_statics(arm, q)
            hold = {"type": "eq", "fun": lambda x, st=st: st.torque0 + st.torque @ x - st.needed}
            ref = minimize(lambda x, c=level: (x - c) @ (x - c), np.full(6, 0.5), method="SLSQP",
                           bounds=[(0, 1)] * 6, options={"ftol": 1e-14}, constraints=hold)  # fmt: skip
            assert (a - level) @ (a - level) <= ref.fun + 1e-9
    np.testing.assert_allclose(ws.joint, api.arm_joint_stiffness(arm, postures[None], ws.activations), rtol=1e-14)
    # More co-activation, stiffer joints.
    assert (ws.joint[1, :, 0, 0] > 3 * ws.joint[0, :, 0, 0]).all()
    np.testing.assert_allclose(ws.hand, api.arm_hand_position(arm, postures), atol=1e-15)
    (path,) = save_figure(draw_workspace_ellipses(ws), tmp_path / "workspace")
    assert path.stat().st_size > 10_000
