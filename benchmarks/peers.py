"""Peer implementations of the "Fig. 3 high activation" workload, for benchmarking.

Each peer simulates the same hinge joint driven by two antagonistic Hill-type muscles the
way a user of another tool would write it, independently of ``antagonist``'s own kernels:

``naive_solve_ivp``
    SciPy ``solve_ivp`` with a pure-Python right-hand side (``math`` module scalars).
``python_control``
    The plant as a python-control nonlinear I/O system, run by ``input_output_response``.
``mujoco_lever``
    A comparable MuJoCo model: one hinge lever, two fixed tendons, two built-in muscle
    actuators whose curves are chosen to resemble ours (MuJoCo cannot express our curves
    exactly without Python callbacks; see :func:`mujoco_muscle_parameters`).
``mujoco_step_cost``
    The cost of one bare ``mj_step`` on that model [µs].

OpenSim 4.6 is a peer too, in its own module (``peer_opensim.py``: the project's .osim
export run by OpenSim's Manager), and ``floor.py`` is the floor: the same model as a bare
kernel with its constants baked in.

Every simulating peer returns ``{"time", "alpha", "steps", "note"}`` sampled on the grid
t = 0, 0.001, ..., 5.0 s (5001 samples). The optional dependencies (python-control,
MuJoCo) are imported inside the functions; a missing one raises :class:`ImportError`
with the pip command that installs it.

Run ``python benchmarks/peers.py`` to run every peer once and compare it with the
library's tight-tolerance reference (``antagonist.simulate`` of the bundled
``fig3-high`` scenario).

Conventions: angles in rad, α = 0 horizontal, positive = flexion (lever up); state
(α, ω). Muscle length deviations in m, shortening velocities in m/s (positive =
shortening). The load torque τ_L is positive when it pushes the lever down.
"""

from __future__ import annotations

import math
import statistics
import time as _time

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "lever_acceleration",
    "load_torque",
    "mujoco_lever",
    "mujoco_model_xml",
    "mujoco_muscle_parameters",
    "mujoco_step_cost",
    "naive_solve_ivp",
    "python_control",
]

# ---------------------------------------------------------------------------------------
# The model, written out in plain Python (Tables 1-2 and the workload).
# ---------------------------------------------------------------------------------------

# Joint (Table 1).
R = 0.03  # moment arm of both muscles [m]
J = 0.06125  # lever inertia about the hinge [kg m^2]
M = 1.5  # lever mass [kg]
LENGTH = 0.35  # lever length [m]
G = 9.81  # gravity [m/s^2]
ALPHA_MIN = -math.pi / 3  # lower end of the working range [rad]
ALPHA_MAX = math.pi / 4  # upper end of the working range [rad]
STOP_K = 5000.0  # joint-stop stiffness [Nm/rad]
STOP_B = 20.0  # joint-stop damping [Nms/rad]

# Muscles (Table 2), V_max of the 'calibrated' preset (both muscles).
V_MAX = 9.264345909447941  # maximal shortening velocity [m/s]
N_N = 1.8  # normalised force as V -> -inf (lengthening) [-]
K_V = 5.0  # force-velocity curvature constant [-]
LENGTHENING_FACTOR = 7.56  # constant of the lengthening branch of F_V [-]
# M1 extensor
L_OFF1, W1, FMAX1, KP1, PL01 = 0.0, 0.08, 800.0, 2.0, 0.14  # [m], [m], [N], [-], [m]
# M2 flexor
L_OFF2, W2, FMAX2, KP2, PL02 = -0.035, 0.06, 1200.0, 2.0, 0.08  # [m], [m], [N], [-], [m]

# Workload: "Fig. 3 high activation".
A1 = 1.0  # extensor activation [-]
A2 = 0.9791350036114751  # flexor activation [-] (holds alpha* = -0.4 rad, eq. 11)
M_LOAD = 3.0  # tip load mass [kg]
F_TIP = -15.0  # tip force [N] (tau_L = F_L * l; negative pulls the lever up)
PULSE_AMPLITUDE = 20.0  # load-torque pulse [Nm] (pushes the lever down)
PULSE_START = 2.0  # [s]
PULSE_DURATION = 0.02  # [s]
PULSE_END = PULSE_START + PULSE_DURATION  # [s]
ALPHA0, OMEGA0 = 0.5, 5.0  # initial state [rad], [rad/s]
DURATION = 5.0  # [s]
SAMPLE_DT = 1e-3  # output sample spacing [s]
N_SAMPLES = 5001

#: The output grid t = 0, 0.001, ..., 5.0 s (i / 1000 is exact at every pulse edge).
TIME = np.arange(N_SAMPLES) / 1000.0

INERTIA = J + M_LOAD * LENGTH**2  # total inertia about the hinge [kg m^2]
GRAVITY_MOMENT = (M * LENGTH / 2.0 + M_LOAD * LENGTH) * G  # tau_G / cos(alpha) [Nm]
TAU_TIP = F_TIP * LENGTH  # constant part of tau_L [Nm]


def _force_length_active(dl, w):
    """Active force-length curve F_La [-] of a length deviation ``dl`` [m], half width ``w`` [m]."""
    if abs(dl) < w:
        x = dl / w
        return 1.0 - x * x
    return 0.0


def _force_length_passive(dl, kp, pl0):
    """Passive force-length curve F_Lp [-] of a length deviation ``dl`` [m]."""
    if dl >= 0.0:
        x = dl / pl0
        return kp * x * x
    return 0.0


def _force_velocity(v):
    """Force-velocity curve F_V [-] of a shortening velocity ``v`` [m/s] (positive = shortening)."""
    if v > 0.0:
        if v >= V_MAX:
            return 0.0
        return (V_MAX - v) / (V_MAX + K_V * v)
    return N_N + (N_N - 1.0) * (V_MAX + v) / (LENGTHENING_FACTOR * K_V * v - V_MAX)


def lever_acceleration(alpha, omega, a1, a2, tau_load):
    """Angular acceleration of the lever, (τ + τ_stop − τ_G − τ_L) / (J + M_L l²).

    Parameters
    ----------
    alpha : float
        Joint angle α [rad] (0 horizontal, positive = flexion).
    omega : float
        Angular velocity ω [rad/s].
    a1, a2 : float
        Activations of the extensor M1 and the flexor M2 [-].
    tau_load : float
        External load torque τ_L [Nm] (positive pushes the lever down).

    Returns
    -------
    float
        dω/dt [rad/s²].
    """
    # Muscle length deviations [m] and shortening velocities [m/s].
    dl1 = L_OFF1 + R * alpha
    dl2 = L_OFF2 - R * alpha
    v1 = -R * omega
    v2 = R * omega
    f1 = (_force_length_active(dl1, W1) * _force_velocity(v1) * a1 + _force_length_passive(dl1, KP1, PL01)) * FMAX1
    f2 = (_force_length_active(dl2, W2) * _force_velocity(v2) * a2 + _force_length_passive(dl2, KP2, PL02)) * FMAX2
    tau = R * (f2 - f1)
    # Unilateral spring-damper joint stops: they push towards the range, never pull.
    if alpha > ALPHA_MAX:
        tau -= max(0.0, STOP_K * (alpha - ALPHA_MAX) + STOP_B * omega)
    elif alpha < ALPHA_MIN:
        tau += max(0.0, STOP_K * (ALPHA_MIN - alpha) - STOP_B * omega)
    tau_gravity = GRAVITY_MOMENT * math.cos(alpha)
    return (tau - tau_gravity - tau_load) / INERTIA


def load_torque(t):
    """External load torque τ_L(t) [Nm] of the workload: the tip force plus the pulse.

    Parameters
    ----------
    t : float
        Time [s].

    Returns
    -------
    float
        ``F_L l`` plus 20 Nm for 2.0 <= t < 2.02 s [Nm] (positive pushes the lever down).
    """
    if PULSE_START <= t < PULSE_END:
        return TAU_TIP + PULSE_AMPLITUDE
    return TAU_TIP


def _result(alpha, steps, note, time=None):
    """The peers' common result dict."""
    return {
        "time": TIME.copy() if time is None else time,
        "alpha": np.asarray(alpha, dtype=float),
        "steps": steps,
        "note": note,
    }


# ---------------------------------------------------------------------------------------
# 1. SciPy solve_ivp with a pure-Python right-hand side.
# ---------------------------------------------------------------------------------------


def naive_solve_ivp(rtol, atol, method="RK45", split_at_pulse=False):
    """The workload as a user would write it with ``scipy.integrate.solve_ivp``.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerances of ``solve_ivp`` (atol in rad and rad/s).
    method : str, optional
        ``solve_ivp`` method (``"RK45"``, ``"DOP853"``, ``"LSODA"``, ...).
    split_at_pulse : bool, optional
        False (default): one call over [0, 5] s with ``t_eval`` on the output grid and
        ``max_step = 0.01 s`` (half the pulse), so that no step can jump over the 20 ms
        pulse; the error control then has to find the two discontinuities itself.
        True: three calls, [0, 2], [2, 2.02] and [2.02, 5] s, each with a constant load
        and no ``max_step`` (the integrator restarts at each pulse edge). This is what
        the library's reference engine does, so with DOP853 at its tolerances
        (rtol = atol = 1e-10) it takes the same steps.

    Returns
    -------
    dict
        ``time`` [s] and ``alpha`` [rad] on the 5001-point grid, ``steps`` = number of
        right-hand-side evaluations (sum of ``sol.nfev``), and ``note``.
    """

    def rhs(t, y):
        # y = (alpha [rad], omega [rad/s]); pure Python on the scalars.
        alpha, omega = y
        return [omega, lever_acceleration(alpha, omega, A1, A2, load_torque(t))]

    y0 = [ALPHA0, OMEGA0]
    if not split_at_pulse:
        sol = solve_ivp(
            rhs, (0.0, DURATION), y0, method=method, t_eval=TIME, rtol=rtol, atol=atol, max_step=PULSE_DURATION / 2
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        note = (
            f"scipy solve_ivp {method}, one call over [0, 5] s, t_eval on the grid, max_step = 0.01 s "
            f"so the 20 ms pulse is not stepped over; rtol={rtol:g}, atol={atol:g}"
        )
        return _result(sol.y[0], int(sol.nfev), note)

    # Split at the pulse edges: each segment has a constant load torque.
    alpha = np.empty(N_SAMPLES)
    nfev = 0
    segments = [(0.0, PULSE_START), (PULSE_START, PULSE_END), (PULSE_END, DURATION)]
    for t0, t1 in segments:
        tau_l = load_torque(0.5 * (t0 + t1))

        def rhs_segment(t, y, tau_l=tau_l):
            a, w = y
            return [w, lever_acceleration(a, w, A1, A2, tau_l)]

        grid = TIME
        mask = (grid >= t0) & (grid <= t1)
        t_eval = np.union1d(grid[mask], [t1])  # t1 included, for the next segment's initial state
        sol = solve_ivp(rhs_segment, (t0, t1), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        alpha[mask] = np.interp(TIME[mask], sol.t, sol.y[0])  # exact: TIME[mask] is a subset of sol.t
        nfev += int(sol.nfev)
        y0 = sol.y[:, -1]
    note = (
        f"scipy solve_ivp {method}, three calls split at the pulse edges (2.0 s, 2.02 s), "
        f"t_eval on the grid, no max_step; rtol={rtol:g}, atol={atol:g}"
    )
    return _result(alpha, nfev, note)


# ---------------------------------------------------------------------------------------
# 2. python-control nonlinear I/O system.
# ---------------------------------------------------------------------------------------


def python_control(rtol, atol, method="RK45", pulse_input="grid", max_step=PULSE_DURATION / 2):
    """The plant as a python-control ``nlsys`` run by ``input_output_response``.

    The system has inputs (a1, a2, tau_L), states (alpha, omega) and output alpha. The
    inputs are arrays on a time grid; python-control interpolates them *linearly* between
    samples, so a rectangular pulse given on the 1 ms grid becomes a trapezoid.

    Parameters
    ----------
    rtol, atol : float
        Tolerances passed to ``solve_ivp`` through ``solve_ivp_kwargs``.
    method : str, optional
        ``solve_ivp`` method, passed as ``solve_ivp_method``.
    pulse_input : {"grid", "midpoint", "exact"}, optional
        How the 20 ms pulse is given as an input array:

        ``"grid"`` (default, what a user would write): tau_L sampled on the 5001-point
        grid, +20 Nm at the samples 2.000 ... 2.019 s. Linear interpolation ramps it up
        over 1.999-2.000 s and down over 2.019-2.020 s: the same impulse (0.4 Nms) but
        0.5 ms early, an error of about 4e-4 rad after the pulse.
        ``"midpoint"``: as "grid" but the two edge samples (2.000 and 2.020 s) carry half
        the pulse, so each edge becomes a 2 ms ramp centred on the true edge (same
        impulse and timing; error O(dt²) near the pulse).
        ``"exact"``: the input time grid gets two extra points 1 ns before each edge, so
        the interpolated pulse is rectangular to 1 ns; the output is still evaluated on
        the 5001-point grid (``evaluation_times``). This input grid is not evenly spaced,
        which python-control's docstring asks for, but its continuous-time path accepts it.
    max_step : float, optional
        ``solve_ivp`` max_step [s]; python-control makes one ``solve_ivp`` call over [0, 5] s,
        so the default 0.01 s (half the pulse) keeps the solver from stepping over it.

    Returns
    -------
    dict
        ``time`` [s] and ``alpha`` [rad] on the grid, ``steps`` = number of calls of the
        system's update function counted by a wrapper (python-control does not return
        ``nfev``; the count equals solve_ivp's nfev), and ``note``.
    """
    try:
        import control as ct
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("python-control is not installed: pip install control") from exc

    calls = [0]

    def updfcn(t, x, u, params):
        # x = (alpha, omega); u = (a1, a2, tau_L) interpolated by python-control.
        calls[0] += 1
        alpha, omega = x[0], x[1]
        return np.array([omega, lever_acceleration(alpha, omega, u[0], u[1], u[2])])

    def outfcn(t, x, u, params):
        # y = alpha [rad]
        return x[:1]

    sys = ct.nlsys(
        updfcn,
        outfcn,
        inputs=["a1", "a2", "tau_L"],
        outputs=["alpha"],
        states=["alpha", "omega"],
        name="antagonistic_lever",
    )

    pulse_on = (TIME >= PULSE_START) & (TIME < PULSE_END)
    if pulse_input == "grid":
        t_in = TIME
        tau_in = np.where(pulse_on, TAU_TIP + PULSE_AMPLITUDE, TAU_TIP)
        how = (
            "tau_L on the 1 ms grid; linear input interpolation turns the pulse into a trapezoid 0.5 ms early "
            "(same impulse)"
        )
    elif pulse_input == "midpoint":
        t_in = TIME
        tau_in = np.where(pulse_on, TAU_TIP + PULSE_AMPLITUDE, TAU_TIP)
        edges = np.isin(TIME, [PULSE_START, PULSE_END])
        tau_in[edges] = TAU_TIP + 0.5 * PULSE_AMPLITUDE
        how = "tau_L on the 1 ms grid with half-value edge samples (2 ms ramps centred on the edges)"
    elif pulse_input == "exact":
        eps = 1e-9
        t_in = np.union1d(TIME, [PULSE_START - eps, PULSE_END - eps])
        tau_in = np.where((t_in >= PULSE_START) & (t_in < PULSE_END), TAU_TIP + PULSE_AMPLITUDE, TAU_TIP)
        how = "tau_L on the 1 ms grid plus points 1 ns before each edge (rectangular pulse to 1 ns)"
    else:
        raise ValueError(f"pulse_input must be 'grid', 'midpoint' or 'exact', not {pulse_input!r}")
    u = np.vstack([np.full(t_in.size, A1), np.full(t_in.size, A2), tau_in])

    resp = ct.input_output_response(
        sys,
        t_in,
        u,
        [ALPHA0, OMEGA0],
        evaluation_times=TIME,
        solve_ivp_method=method,
        solve_ivp_kwargs={"rtol": rtol, "atol": atol, "max_step": max_step},
    )
    alpha = np.asarray(resp.outputs).reshape(-1)
    note = (
        f"python-control {ct.__version__} nlsys + input_output_response ({method}, rtol={rtol:g}, "
        f"atol={atol:g}, max_step={max_step:g} s, one solve_ivp call); {how}; steps = updfcn calls"
    )
    return _result(alpha, calls[0], note, time=np.asarray(resp.time, dtype=float))


# ---------------------------------------------------------------------------------------
# 3-4. MuJoCo.
# ---------------------------------------------------------------------------------------

#: Tendon coefficients [m]: tendon length = coef * alpha; actuator torque = coef * force.
#: MuJoCo muscle forces are negative (pulling), so the extensor (coef +r) gives -r F1 and
#: the flexor (coef -r) gives +r F2, as tau = r (F2 - F1).
_TENDON_COEF = {"extensor": +R, "flexor": -R}

#: MuJoCo's lmin; its optimal length L0 is a free scale, chosen so that lmin = 0.5.
_MJ_LMIN = 0.5


def mujoco_muscle_parameters():
    """MuJoCo muscle parameters chosen to resemble our muscles, and how they were chosen.

    MuJoCo's muscle force is ``-F0 (FL(L) FV(V) act + FP(L))`` with L = 1 + (tendon
    length - optimal length) / L0 and V = lengthening velocity / (L0 vmax). Its curves are
    fixed piecewise quadratics; the mapping below makes them agree with ours where they can:

    * F0 = Fmax; optimal tendon length = -L_off (so L - 1 = ΔL / L0); L0 is a free scale,
      set to 2√2 w so that lmin = 0.5.
    * FL: MuJoCo's curve is 1 - 2((L-1)/(1-lmin))² near the optimum, which equals ours,
      1 - (ΔL/w)², with 1 - lmin = √2 w / L0 and lmax = 2 - lmin (symmetric). It is the
      same for |ΔL| <= w/√2; beyond, MuJoCo's tail bends up and reaches 0 at |ΔL| = √2 w
      instead of w (the flexor enters that tail for α > 0.247 rad).
    * FP: MuJoCo's passive force is fpmax/2 ((L-1)/(b-1))², b = (1+lmax)/2, up to L = b,
      then linear. fpmax = Kp (w/pL0)² makes it equal ours, Kp (ΔL/pL0)², for
      0 <= ΔL <= w/√2 (the extensor stays below 0.021 m < w/√2 = 0.057 m here).
    * FV: MuJoCo's curve is (1+V)² when shortening (0 at V = -1) and
      fvmax - (fvmax-1-V)²/(fvmax-1) when lengthening, with the same slope 2 on both sides
      of V = 0. Ours is a hyperbola with one-sided slopes (1+Kv)/Vmax = 0.65 s/m
      (shortening) and (Nn-1)(1+7.56 Kv)/Vmax = 3.35 s/m (lengthening). L0 vmax is set so
      that MuJoCo's slope is their mean; the joint's viscosity, averaged over the two
      directions of motion, is then the same as ours at every angle. fvmax = Nn = 1.8. At
      larger speeds the curves differ: MuJoCo's muscle stops pulling at a shortening speed
      of 1.0 m/s (ours at Vmax = 9.26 m/s) and saturates at 1.8 at 0.8 m/s lengthening.

    Returns
    -------
    dict
        Per muscle ("extensor", "flexor"): ``coef`` [m], ``L0`` [m], ``prm`` (the nine
        MuJoCo muscle parameters range0, range1, force [N], scale, lmin, lmax, vmax [L0/s],
        fpmax, fvmax) and ``lengthrange`` [m] (set explicitly; the compiler's automatic
        length-range computation is off).
    """
    slope_short = (1.0 + K_V) / V_MAX  # dF_V/dV at V = 0+, shortening [s/m]
    slope_long = (N_N - 1.0) * (1.0 + LENGTHENING_FACTOR * K_V) / V_MAX  # at V = 0-, lengthening [s/m]
    speed_scale = 2.0 / (0.5 * (slope_short + slope_long))  # MuJoCo's L0 * vmax [m/s]
    out = {}
    for name, (l_off, w, fmax, kp, pl0) in {
        "extensor": (L_OFF1, W1, FMAX1, KP1, PL01),
        "flexor": (L_OFF2, W2, FMAX2, KP2, PL02),
    }.items():
        l0 = math.sqrt(2.0) * w / (1.0 - _MJ_LMIN)  # optimal length scale [m]
        lmin, lmax = _MJ_LMIN, 2.0 - _MJ_LMIN
        fpmax = kp * (w / pl0) ** 2
        vmax = speed_scale / l0  # [L0/s]
        range0, range1 = 0.75, 1.05  # MuJoCo's default operating range (only fixes the normalisation)
        l_opt = -l_off  # tendon length at the optimum [m]
        lengthrange = (l_opt + (range0 - 1.0) * l0, l_opt + (range1 - 1.0) * l0)
        prm = (range0, range1, fmax, 1.0, lmin, lmax, vmax, fpmax, N_N)
        out[name] = {"coef": _TENDON_COEF[name], "L0": l0, "prm": prm, "lengthrange": lengthrange}
    return out


def mujoco_model_xml(dt=1e-3, integrator="RK4"):
    """MJCF text of the MuJoCo lever.

    One hinge (axis -y, so positive angle lifts the tip against gravity along -z), a
    lever body with mass 1.5 kg, centre of mass at l/2 and inertia m l²/3 about the hinge
    (J of Table 1; the capsule geom is for looks only, no contacts), a welded child body of
    3 kg with negligible inertia at the tip, a limited joint range [-π/3, π/4], two fixed
    tendons (coef ±0.03 m) and two ``<general>`` actuators with MuJoCo's muscle gain and
    bias but no activation dynamics (``dyntype="none"``: ctrl is the activation).

    The joint stops use MuJoCo's soft limit constraint in the "direct" solref format
    (stiffness 5000/I, damping 20/I in acceleration units, I = J + M_L l²) with a constant
    minimal impedance d = 1e-4; the constraint force is then -(5000 p + 20 dp/dt)
    - d I a0, clamped to push only: ours up to the tiny d I a0 term (a0 the
    unconstrained acceleration). The stops are not reached in this workload.

    Parameters
    ----------
    dt : float, optional
        Time step [s].
    integrator : str, optional
        MuJoCo integrator: "RK4", "Euler" (semi-implicit), "implicit" or "implicitfast".

    Returns
    -------
    str
        The MJCF model.
    """
    names = {"rk4": "RK4", "euler": "Euler", "implicit": "implicit", "implicitfast": "implicitfast"}
    try:
        integrator_name = names[integrator.lower()]
    except KeyError:
        raise ValueError(f"integrator must be one of {sorted(names.values())}, not {integrator!r}") from None
    mp = mujoco_muscle_parameters()
    i_lever_com = M * LENGTH**2 / 12.0  # inertia of the rod about its centre [kg m^2]; + m (l/2)^2 = J
    stop_k, stop_b = STOP_K / INERTIA, STOP_B / INERTIA  # [1/s^2], [1/s]

    def actuator(name):
        p = mp[name]
        prm = " ".join(f"{x:.17g}" for x in p["prm"])
        lr = " ".join(f"{x:.17g}" for x in p["lengthrange"])
        return (
            f'<general name="{name}" tendon="{name}" dyntype="none" gaintype="muscle" biastype="muscle" '
            f'gainprm="{prm}" biasprm="{prm}" lengthrange="{lr}" ctrllimited="true" ctrlrange="0 1"/>'
        )

    return f"""
<mujoco model="antagonistic_lever">
  <compiler angle="radian" autolimits="true">
    <lengthrange mode="none"/>
  </compiler>
  <option timestep="{dt:.17g}" integrator="{integrator_name}" gravity="0 0 {-G:.17g}"/>
  <worldbody>
    <body name="lever" pos="0 0 0">
      <joint name="hinge" type="hinge" axis="0 -1 0" limited="true"
             range="{ALPHA_MIN:.17g} {ALPHA_MAX:.17g}"
             solreflimit="{-stop_k:.17g} {-stop_b:.17g}" solimplimit="0.0001 0.0001 0.001 0.5 2"/>
      <inertial pos="{LENGTH / 2:.17g} 0 0" mass="{M:.17g}"
                diaginertia="{1e-6:.17g} {i_lever_com:.17g} {i_lever_com:.17g}"/>
      <geom type="capsule" fromto="0 0 0 {LENGTH:.17g} 0 0" size="0.01" contype="0" conaffinity="0" mass="0"/>
      <body name="tip_load" pos="{LENGTH:.17g} 0 0">
        <inertial pos="0 0 0" mass="{M_LOAD:.17g}" diaginertia="1e-12 1e-12 1e-12"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="extensor"><joint joint="hinge" coef="{mp["extensor"]["coef"]:.17g}"/></fixed>
    <fixed name="flexor"><joint joint="hinge" coef="{mp["flexor"]["coef"]:.17g}"/></fixed>
  </tendon>
  <actuator>
    {actuator("extensor")}
    {actuator("flexor")}
  </actuator>
</mujoco>
"""


def _mujoco_import():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("MuJoCo is not installed: pip install mujoco") from exc
    return mujoco


def _mujoco_build(mujoco, dt, integrator):
    """Compiled model and data at the initial state, with constant ctrl = (a1, a2)."""
    model = mujoco.MjModel.from_xml_string(mujoco_model_xml(dt, integrator))
    data = mujoco.MjData(model)
    data.qpos[0] = ALPHA0
    data.qvel[0] = OMEGA0
    data.ctrl[:] = (A1, A2)
    return model, data


_MUJOCO_NOTE = (
    "MuJoCo {version} {integrator}, dt={dt:g} s; same rigid body, gravity, tendons (+/-0.03 m), activations and "
    "load torque (qfrc_applied, held constant over each step; pulse on steps {k_on}..{k_off_1}). NOT the same "
    "muscles: MuJoCo's built-in piecewise-quadratic FL/FP/FV curves (no activation dynamics), fitted to ours: "
    "FL and FP identical for |dL| <= w/sqrt(2) (flexor leaves that zone for alpha > 0.247 rad), FV matches only "
    "the mean of our two one-sided slopes at V = 0 (same average joint viscosity) and fvmax = Nn; "
    "joint stops as a soft limit constraint (direct solref, impedance 1e-4), not reached here. {sampling}"
)


def mujoco_lever(dt=1e-3, integrator="RK4"):
    """The workload on the MuJoCo lever (:func:`mujoco_model_xml`).

    The inner loop is one ``mujoco.mj_step(model, data)`` per step with constant ctrl;
    before each step ``data.qfrc_applied`` is set to -τ_L (the tip-force torque, plus the
    pulse on the steps that start in [2.0, 2.02) s).

    Parameters
    ----------
    dt : float, optional
        Time step [s]. If 1 ms is a whole number of steps, alpha is recorded every
        1 ms / dt steps; otherwise it is linearly interpolated onto the grid (see "note").
    integrator : {"RK4", "Euler"}, optional
        MuJoCo integrator ("implicit" and "implicitfast" are accepted too).

    Returns
    -------
    dict
        ``time`` [s], ``alpha`` [rad] (qpos), ``steps`` = number of mj_step calls, ``note``.
    """
    mujoco = _mujoco_import()
    model, data = _mujoco_build(mujoco, dt, integrator)

    n_steps = round(DURATION / dt)
    # Generalised applied force per step [Nm]: -tau_L, the pulse on the steps starting in the pulse.
    k_on, k_off = round(PULSE_START / dt), round(PULSE_END / dt)
    qfrc = np.full(n_steps, -TAU_TIP)
    qfrc[k_on:k_off] -= PULSE_AMPLITUDE
    qfrc = qfrc.tolist()  # Python floats: cheaper to assign than numpy scalars

    stride = SAMPLE_DT / dt
    exact_grid = abs(stride - round(stride)) < 1e-9 and round(stride) >= 1
    alpha_steps = np.empty(n_steps + 1)
    alpha_steps[0] = data.qpos[0]
    qfrc_applied, qpos = data.qfrc_applied, data.qpos
    step = mujoco.mj_step
    for k in range(n_steps):
        qfrc_applied[0] = qfrc[k]
        step(model, data)
        alpha_steps[k + 1] = qpos[0]

    if exact_grid:
        alpha = alpha_steps[:: round(stride)][:N_SAMPLES]
        sampling = "alpha recorded on the 1 ms grid."
    else:
        alpha = np.interp(TIME, np.arange(n_steps + 1) * dt, alpha_steps)
        sampling = f"alpha linearly interpolated onto the 1 ms grid (1 ms is not a whole number of dt={dt:g} s steps)."
    note = _MUJOCO_NOTE.format(
        version=mujoco.__version__, integrator=integrator, dt=dt, k_on=k_on, k_off_1=k_off - 1, sampling=sampling
    )
    return _result(alpha, n_steps, note)


def mujoco_step_cost(dt=1e-3, integrator="RK4", n=100000, repeats=5, batched=False):
    """Wall time of one bare ``mj_step`` on the MuJoCo lever [µs].

    The model is built (:func:`mujoco_model_xml`) at the initial state with constant
    ctrl = (a1, a2) and the constant tip-force torque in ``qfrc_applied``; nothing else
    is done in the timed loop.

    Parameters
    ----------
    dt : float, optional
        Time step [s].
    integrator : {"RK4", "Euler"}, optional
        MuJoCo integrator.
    n : int, optional
        Steps per timed repetition.
    repeats : int, optional
        Timed repetitions; the median is returned.
    batched : bool, optional
        False (default): a Python loop of ``n`` ``mujoco.mj_step(model, data)`` calls
        (includes the binding's per-call overhead). True: one ``mj_step(model, data, n)``
        call, the cost of the C step alone.

    Returns
    -------
    float
        Median wall time per step [µs], after 1000 warm-up steps, constant ctrl and
        constant applied torque (the state settles at the equilibrium).
    """
    mujoco = _mujoco_import()
    model, data = _mujoco_build(mujoco, dt, integrator)
    data.qfrc_applied[0] = -TAU_TIP
    step = mujoco.mj_step
    for _ in range(1000):  # warm-up
        step(model, data)
    times = []
    for _ in range(repeats):
        t0 = _time.perf_counter()
        if batched:
            step(model, data, n)
        else:
            for _ in range(n):
                step(model, data)
        times.append(_time.perf_counter() - t0)
    return statistics.median(times) / n * 1e6


# ---------------------------------------------------------------------------------------
# Command line: run every peer once against the library's reference.
# ---------------------------------------------------------------------------------------


def _main():
    import antagonist as ag

    t0 = _time.perf_counter()
    scenario = ag.load_scenario(ag.bundled_scenario("fig3-high"))
    ref = ag.simulate(scenario.replace(solver=ag.SolverOptions(engine="reference")))
    t_ref = _time.perf_counter() - t0
    ref_t, ref_alpha = np.asarray(ref.time, dtype=float), np.asarray(ref.alpha, dtype=float)
    if ref_t.shape != TIME.shape or np.max(np.abs(ref_t - TIME)) > 1e-12:
        raise RuntimeError("the reference is not sampled on the 5001-point grid")
    print(f"reference: antagonist.simulate(fig3-high), {t_ref:.3f} s wall (incl. compilation), {ref.info}")

    # Import the optional dependencies first, so that their import time is not charged to a peer.
    for module, pip_name in (("control", "control"), ("mujoco", "mujoco")):
        t0 = _time.perf_counter()
        try:
            __import__(module)
            print(f"import {module}: {_time.perf_counter() - t0:.3f} s")
        except ImportError:
            print(f"import {module}: not installed (pip install {pip_name}); its peers are skipped")

    runs = [
        ("naive_solve_ivp RK45 rtol=1e-3 atol=1e-6", lambda: naive_solve_ivp(1e-3, 1e-6)),
        ("naive_solve_ivp RK45 rtol=atol=1e-8", lambda: naive_solve_ivp(1e-8, 1e-8)),
        ("naive_solve_ivp DOP853 rtol=atol=1e-10", lambda: naive_solve_ivp(1e-10, 1e-10, "DOP853")),
        ("naive_solve_ivp DOP853 rtol=atol=1e-10 split", lambda: naive_solve_ivp(1e-10, 1e-10, "DOP853", True)),
        ("python_control RK45 rtol=1e-3 atol=1e-6 grid", lambda: python_control(1e-3, 1e-6)),
        ("python_control DOP853 rtol=atol=1e-10 grid", lambda: python_control(1e-10, 1e-10, "DOP853")),
        (
            "python_control DOP853 rtol=atol=1e-10 midpoint",
            lambda: python_control(1e-10, 1e-10, "DOP853", pulse_input="midpoint"),
        ),
        (
            "python_control DOP853 rtol=atol=1e-10 exact",
            lambda: python_control(1e-10, 1e-10, "DOP853", pulse_input="exact"),
        ),
        ("mujoco_lever RK4 dt=1e-3", lambda: mujoco_lever(1e-3, "RK4")),
        ("mujoco_lever Euler dt=1e-3", lambda: mujoco_lever(1e-3, "Euler")),
        ("mujoco_lever RK4 dt=1e-4", lambda: mujoco_lever(1e-4, "RK4")),
    ]
    print(f"{'peer':50s} {'wall [s]':>9s} {'steps':>9s} {'max|err| [rad]':>15s}")
    for label, run in runs:
        try:
            t0 = _time.perf_counter()
            res = run()
            wall = _time.perf_counter() - t0
        except ImportError as exc:
            print(f"{label:50s} skipped: {exc}")
            continue
        err = np.max(np.abs(res["alpha"] - ref_alpha))
        steps = "-" if res["steps"] is None else str(res["steps"])
        print(f"{label:50s} {wall:9.3f} {steps:>9s} {err:15.3e}")
        print(f"    note: {res['note']}")
    for integrator in ("RK4", "Euler"):
        try:
            us = mujoco_step_cost(1e-3, integrator)
            us_c = mujoco_step_cost(1e-3, integrator, batched=True)
        except ImportError as exc:
            print(f"mujoco_step_cost {integrator}: skipped: {exc}")
            continue
        print(
            f"mujoco_step_cost {integrator} dt=1e-3: {us:.3f} us/step (Python loop), "
            f"{us_c:.3f} us/step (mj_step(m, d, nstep))"
        )


if __name__ == "__main__":
    _main()
