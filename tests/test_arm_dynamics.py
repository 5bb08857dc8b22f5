"""The two-joint arm's dynamics against independent implementations (issue 15, item 2).

* sympy.physics.mechanics: Kane's method builds the same two links from bodies, points and
  loads; its mass matrix and forcing must equal ours to 1e-12 (both are exact formulas
  evaluated in double precision, so only rounding separates them).
* Energy: the unactivated arm with passive-elastic muscles only, no stops and no damping
  conserves kinetic + gravitational + elastic energy; with RK4 at 0.1 ms (error ~ dt⁴) and
  DOP853 at rtol 1e-12 the drift over 2 s must stay below 1e-6 (relative).
* MuJoCo: the same two links as an MJCF model, our muscle torques applied as generalised
  forces at every RK4 stage, both integrators classical RK4 at the same step: the joint
  trajectories must agree over 2 s (the issue asks for 1e-6 rad; they agree to rounding).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from antagonist.engine.arm import simulate_arm
from antagonist.errors import ValidationError
from antagonist.model.arm import api
from antagonist.model.arm.parameters import (
    LI_TODOROV_F_MAX,
    ArmLimits,
    ArmSegments,
    MomentArms,
    arm_muscle,
    li_todorov_arm,
)
from antagonist.model.parameters import LimitParams
from conftest import optional_module

NO_STOPS = ArmLimits(stops=LimitParams(enabled=False))
#: Angle-dependent arms (R = R0 + R1 cos q) of a few mm, to exercise the cosine terms.
VARYING_ARMS = MomentArms(
    shoulder_cos=(0.005, -0.004, 0.0, 0.0, 0.003, -0.004), elbow_cos=(0.0, 0.0, 0.006, -0.005, 0.004, -0.003)
)


def _stretched_muscles(l_off):
    """Muscles whose passive curves engage over the run (L_off > 0 at the reference posture)."""
    return tuple(arm_muscle(f, l_off=l_off) for f in LI_TODOROV_F_MAX)


def _kane_model():
    """Mass matrix and forcing of the two links by Kane's method, as numpy functions."""
    sm = pytest.importorskip("sympy")
    me = pytest.importorskip("sympy.physics.mechanics")
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    l1, s1, s2, m1, m2, i1, i2, g, t1, t2 = sm.symbols("l1 s1 s2 m1 m2 i1 i2 g t1 t2")
    n = me.ReferenceFrame("N")
    a = n.orientnew("A", "Axis", (q1, n.z))
    b = a.orientnew("B", "Axis", (q2, a.z))
    a.set_ang_vel(n, u1 * n.z)
    b.set_ang_vel(a, u2 * a.z)
    o = me.Point("O")
    o.set_vel(n, 0)
    elbow = o.locatenew("E", l1 * a.x)
    elbow.v2pt_theory(o, n, a)
    ga = o.locatenew("Ga", s1 * a.x)
    ga.v2pt_theory(o, n, a)
    gb = elbow.locatenew("Gb", s2 * b.x)
    gb.v2pt_theory(elbow, n, b)
    # Inertias about the centres of mass: the joint-axis inertias minus m s² (parallel axes).
    upper = me.RigidBody("upper", ga, a, m1, (me.inertia(a, 0, 0, i1 - m1 * s1**2), ga))
    fore = me.RigidBody("fore", gb, b, m2, (me.inertia(b, 0, 0, i2 - m2 * s2**2), gb))
    loads = [(ga, -m1 * g * n.y), (gb, -m2 * g * n.y), (a, (t1 - t2) * n.z), (b, t2 * n.z)]
    kane = me.KanesMethod(n, q_ind=[q1, q2], u_ind=[u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
    kane.kanes_equations([upper, fore], loads)
    args = [q1, q2, u1, u2, t1, t2, l1, s1, s2, m1, m2, i1, i2, g]
    return sm.lambdify(args, kane.mass_matrix, "numpy"), sm.lambdify(args, kane.forcing, "numpy")


def test_mass_matrix_and_forcing_equal_kanes_method():
    mass, forcing = _kane_model()
    segments = ArmSegments(gravity=True)
    arm = li_todorov_arm(segments=segments)
    s = segments
    params = (s.upper_length, s.upper_com, s.forearm_com, s.upper_mass, s.forearm_mass, s.upper_inertia,
              s.forearm_inertia, s.g)  # fmt: skip
    rng = np.random.default_rng(15)
    for _ in range(200):
        q = rng.uniform(-math.pi, math.pi, 2)
        w = rng.uniform(-10.0, 10.0, 2)
        tau = rng.uniform(-20.0, 20.0, 2)
        m_kane = np.asarray(mass(*q, *w, *tau, *params), dtype=float)
        f_kane = np.asarray(forcing(*q, *w, *tau, *params), dtype=float).ravel()
        m_ours = api.arm_mass_matrix(arm, q)
        f_ours = tau - api.arm_coriolis(arm, q, w) - api.arm_gravity(arm, q)
        assert np.abs(m_ours - m_kane).max() <= 1e-12 * max(1.0, np.abs(m_kane).max())
        assert np.abs(f_ours - f_kane).max() <= 1e-12 * max(1.0, np.abs(f_kane).max())


def _relative_drift(arm, run):
    energy = api.arm_energy(arm, run.q, run.qdot)
    total = energy.sum(axis=-1)
    # The passive muscles must take part, or the test would only check the links.
    assert energy[:, 2].max() > 0.2 * total[0]
    return np.abs(total - total[0]).max() / total[0]


def test_unactivated_arm_conserves_energy_rk4():
    arm = li_todorov_arm(limits=NO_STOPS, muscles=_stretched_muscles(0.01))
    run = simulate_arm(arm, [0.8, 1.5], [2.0, -3.0], 0.0, 2.0, dt=1e-4)
    assert _relative_drift(arm, run) < 1e-6


def test_unactivated_arm_conserves_energy_with_gravity_and_varying_arms_dop853():
    arm = li_todorov_arm(
        segments=ArmSegments(gravity=True), limits=NO_STOPS, moment_arms=VARYING_ARMS, muscles=_stretched_muscles(0.015)
    )
    run = simulate_arm(arm, [0.5, 1.2], [1.0, 2.0], 0.0, 2.0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert _relative_drift(arm, run) < 1e-6


def test_rk4_and_dop853_agree_with_activations_and_stops():
    # Active muscles (not conservative) and a stop contact: the two integrators still
    # agree, to the RK4 step's error around the contact's switch.
    arm = li_todorov_arm()
    act = [0.6, 0.1, 0.2, 0.5, 0.3, 0.05]
    a = simulate_arm(arm, [1.0, 1.0], [0.0, 0.0], act, 1.0, dt=1e-4, record_dt=1e-3)
    b = simulate_arm(arm, [1.0, 1.0], [0.0, 0.0], act, 1.0, method="DOP853", rtol=1e-11, atol=1e-11, record_dt=1e-3)
    assert a.q.shape == b.q.shape
    assert np.abs(a.q - b.q).max() < 1e-5


def test_mujoco_two_links_follow_the_same_trajectory():
    mujoco = optional_module("mujoco")
    arm = li_todorov_arm(limits=NO_STOPS)
    s = arm.segments
    # MJCF takes inertias about the centres of mass (x and y ones do not act in the plane).
    iu, if_ = s.upper_inertia - s.upper_mass * s.upper_com**2, s.forearm_inertia - s.forearm_mass * s.forearm_com**2
    xml = f"""
    <mujoco>
      <option timestep="0.001" integrator="RK4" gravity="0 0 0"/>
      <worldbody>
        <body name="upper">
          <joint name="shoulder" type="hinge" axis="0 0 1"/>
          <inertial pos="{s.upper_com} 0 0" mass="{s.upper_mass}"
                    diaginertia="{iu!r} {iu!r} {iu!r}"/>
          <body name="fore" pos="{s.upper_length} 0 0">
            <joint name="elbow" type="hinge" axis="0 0 1"/>
            <inertial pos="{s.forearm_com} 0 0" mass="{s.forearm_mass}"
                      diaginertia="{if_!r} {if_!r} {if_!r}"/>
          </body>
        </body>
      </worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    q0, w0, act = np.array([0.7, 1.4]), np.array([1.5, -2.0]), np.array([0.5, 0.3, 0.4, 0.6, 0.2, 0.35])
    data.qpos[:] = q0
    data.qvel[:] = w0

    def muscle_torques(m, d):  # called by MuJoCo at every RK4 stage, with that stage's state
        d.qfrc_applied[:] = api.arm_muscle_torques(arm, np.array(d.qpos), np.array(d.qvel), act)

    mujoco.set_mjcb_control(muscle_torques)
    try:
        steps = 2000
        qs = np.empty((steps + 1, 2))
        qs[0] = data.qpos
        for n in range(steps):
            mujoco.mj_step(model, data)
            qs[n + 1] = data.qpos
    finally:
        mujoco.set_mjcb_control(None)
    ours = simulate_arm(arm, q0, w0, act, 2.0, dt=1e-3)
    # Both are classical RK4 on the same equations: only rounding may differ (measured: none
    # at 1 ms, 1e-16 rad at 0.1 ms); the issue asks for 1e-6 rad.
    assert np.abs(qs - ours.q).max() < 1e-10
    # The arm moved: the comparison is not between two resting arms.
    assert np.abs(ours.q[-1] - q0).max() > 0.3


def test_parameters_name_the_field_and_range():
    with pytest.raises(ValidationError, match=r"ArmSegments.upper_inertia: must be >= upper_mass"):
        ArmSegments(upper_inertia=0.01)
    with pytest.raises(ValidationError, match=r"ArmSegments.forearm_length: must be > 0 \[m\], got -0.3"):
        ArmSegments(forearm_length=-0.3)
    with pytest.raises(ValidationError, match=r"MomentArms.elbow: must list 6"):
        MomentArms(elbow=(0.02, -0.02))
    with pytest.raises(ValidationError, match=r"MomentArms.shoulder\[0\]: must be in \(-0.2, 0.2\) \[m\], got 0.5"):
        MomentArms(shoulder=(0.5, -0.02, 0.0, 0.0, 0.015, -0.02))
    with pytest.raises(ValidationError, match=r"ArmLimits.elbow_max: must be > elbow_min"):
        ArmLimits(elbow_min=1.0, elbow_max=0.5)
    with pytest.raises(ValidationError, match=r"ArmParams.muscles: must list 6 muscles"):
        li_todorov_arm(muscles=_stretched_muscles(0.0)[:5])
    with pytest.raises(ValidationError, match=r"activations: must be in \[0, 1\]"):
        api.arm_muscle_torques(li_todorov_arm(), [0.5, 1.0], [0.0, 0.0], [1.5] * 6)


def test_cited_values_and_signs():
    arm = li_todorov_arm()
    assert tuple(m.f_max for m in arm.muscles) == (572.4, 445.2, 699.6, 381.6, 159.0, 318.0)
    q = np.array([0.9, 1.2])
    r = api.arm_moment_arms(arm, q)
    np.testing.assert_array_equal(r, [[0.02, -0.02, 0, 0, 0.015, -0.02], [0, 0, 0.02, -0.02, 0.02, -0.015]])
    # Flexing a joint shortens its flexors: ΔL_i changes by −R_ji per radian.
    dl = api.arm_muscle_lengths(arm, q + np.array([0.1, 0.0])) - api.arm_muscle_lengths(arm, q)
    np.testing.assert_allclose(dl, -0.1 * r[0], atol=1e-15)
    # Shortening velocity V = Rᵀ q̇, positive shortening.
    np.testing.assert_allclose(api.arm_shortening_velocities(arm, q, [1.0, -2.0]), r[0] - 2 * r[1], atol=1e-15)
    # A flexor alone flexes its joint: the shoulder flexor gives a positive shoulder torque only.
    tau = api.arm_muscle_torques(arm, q, [0.0, 0.0], [1.0, 0, 0, 0, 0, 0])
    assert tau[0] > 0
    assert tau[1] == 0.0
    # Hand position and Jacobian at a hand-checked posture (upper arm along x, elbow at 90°).
    np.testing.assert_allclose(api.arm_hand_position(arm, [0.0, math.pi / 2]), [0.30, 0.33], atol=1e-15)
    np.testing.assert_allclose(api.arm_jacobian(arm, [0.0, math.pi / 2]), [[-0.33, -0.33], [0.30, 0.0]], atol=1e-15)
