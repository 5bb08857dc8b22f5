"""Hostile run requests, tried through the command line: each is refused before it starts
(exit 2, one line naming the field and what is allowed) or stopped as implausible while it
runs (exit 1, the time, the last plausible state and the likely cause); never a traceback,
a hang, a run of absurd size, or a garbage result with exit 0; and the --out folder is
left as it was.
"""

import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main
from antagonist.engine.batch import run_variants, simulate_batch
from antagonist.engine.guards import rk4_stable_step, run_size

# The lever at rest at -0.3 rad under moderate co-activation: 1 s, nothing happening.
OPEN = """
name = "hostile"
duration = {duration}
[params]
preset = "calibrated"
{params}
[initial]
alpha = {alpha}
omega = {omega}
[activation]
a1 = {a1}
a2 = {a2}
[output]
{output}
[solver]
{solver}
{loads}
"""
DEFAULTS = {
    "duration": "1.0",
    "params": "",
    "alpha": "-0.3",
    "omega": "0.0",
    "a1": "0.3",
    "a2": "0.3",
    "output": "",
    "solver": "",
    "loads": "",
}
# A closed loop (Fig. 7's controller, 1 s).
CLOSED = """
name = "hostile-loop"
duration = 1.0
[params]
preset = "calibrated"
[initial]
alpha = -0.3
[controller]
gains = "sample-sum"
sample_rate = 1000.0
position = -0.3
stiffness = 5.0
{loads}
"""


def scenario_text(**fields) -> str:
    return OPEN.format(**{**DEFAULTS, **fields})


def pulses(n, spacing=1.5e-4):
    return "[[loads]]\ntype = 'torque_pulses'\namplitude = 1.0\nduration = 1e-4\nstarts = [{}]\n".format(
        ", ".join(repr(1e-4 + i * spacing) for i in range(n))
    )


def obstacle(stiffness, angle=-0.35, side="below", extra=""):
    return f"[[loads]]\ntype = 'obstacle'\nangle = {angle}\nstiffness = {stiffness}\nside = '{side}'\n{extra}"


def torque(amplitude, start=0.0):
    return f"[[loads]]\ntype = 'torque_step'\namplitude = {amplitude}\nstart = {start}\n"


def sines(n):
    return "".join(f"[[loads]]\ntype = 'sine_torque'\namplitude = 0.001\nfrequency = {1 + i}\n" for i in range(n))


def folder_state(path):
    if not path.exists():
        return None
    return sorted((p.name, p.read_bytes()) for p in path.iterdir())


def run_cli(tmp_path, capsys, text, *, existing):
    """Run `antagonist run` on ``text``; returns (status, stderr). Checks the --out folder is unchanged."""
    path = tmp_path / "case.toml"
    path.write_text(text)
    out = tmp_path / "out"
    if existing:
        out.mkdir()
        (out / "keep.txt").write_text("earlier results")
    before = folder_state(out)
    status = main(["run", str(path), "--out", str(out), "--no-figure"])
    err = capsys.readouterr().err
    assert folder_state(out) == before, "the --out folder changed"
    return status, err


def assert_one_line(err, *needles):
    assert "Traceback" not in err
    assert err.count("\n") == 1, err
    assert err.startswith("antagonist run: error: "), err
    for needle in needles:
        assert needle in err, f"{needle!r} not in {err!r}"


# --------------------------------------------------------------------- refused before running

# (class, what is asked, the TOML, what the one line must say)
REFUSED = [
    # the measured defects
    ("dt", "1e-300: int64 step count overflowed", {"solver": "dt = 1e-300"}, ["solver.dt", "[1e-07, 1] [s]", "1e-300"]),
    ("dt", "1e-9: hung", {"solver": "dt = 1e-9"}, ["solver.dt", "[1e-07, 1] [s]"]),
    ("size", "duration 1e5: GBs, then a numpy traceback", {"duration": "1e5"}, ["duration:", "MB", "limit 4000 MB"]),
    (
        "size",
        "duration 1e5 at 1 MHz: 745 GiB",
        {"duration": "1e5", "output": "sample_rate = 1e6"},
        ["output.sample_rate:", "MB", "output.max_memory"],
    ),
    ("alpha0", "initial.alpha = 1e300", {"alpha": "1e300"}, ["initial.alpha", "[-1.5472, 1.2854] [rad]", "1e+300"]),
    # more of the same kinds
    ("dt", "NaN", {"solver": "dt = nan"}, ["solver.dt", "[1e-07, 1]", "got nan"]),
    ("dt", "negative", {"solver": "dt = -1.0"}, ["solver.dt", "[1e-07, 1]", "got -1"]),
    ("dt", "a string", {"solver": "dt = '1e-3'"}, ["solver.dt", "not a number"]),
    ("dt", "infinite", {"solver": "dt = inf"}, ["solver.dt", "got inf"]),
    (
        "steps",
        "dt at its bound but a long run: 1e9 RK4 steps",
        {"duration": "100.0", "solver": "dt = 1e-7", "output": "sample_rate = 10.0"},
        ["solver.dt:", "1e+09 RK4 steps", "limit 1e+08", "solver.max_steps"],
    ),
    (
        "steps",
        "an explicit, lower step limit",
        {"solver": "max_steps = 100"},
        ["duration:", "1000 RK4 steps", "limit 100"],
    ),
    (
        "steps",
        "reference engine, tiny max_step",
        {"duration": "1000.0", "output": "sample_rate = 1.0", "solver": "engine = 'reference'\nmax_step = 1e-6"},
        ["solver.max_step:", "1e+09 steps", "solver.max_steps"],
    ),
    (
        "steps",
        "reference engine, max_step 1e-300",
        {"solver": "engine = 'reference'\nmax_step = 1e-300"},
        ["solver.max_step", ">= 1e-07"],
    ),
    ("limits", "max_steps 0", {"solver": "max_steps = 0"}, ["solver.max_steps", "[1, 1000000000000]"]),
    ("size", "an explicit memory limit of 1 MB", {"output": "max_memory = 0.1"}, ["duration:", "limit 0.1 MB"]),
    ("limits", "max_memory negative", {"output": "max_memory = -5.0"}, ["output.max_memory", "> 0 [MB]"]),
    ("limits", "max_penetration 10 rad", {"solver": "max_penetration = 10.0"}, ["solver.max_penetration", "3.14159"]),
    ("limits", "max_speed 0", {"solver": "max_speed = 0.0"}, ["solver.max_speed", "> 0 [rad/s]"]),
    ("omega0", "initial.omega = 1e9", {"omega": "1e9"}, ["initial.omega", "[-1000, 1000] [rad/s]", "1e+09"]),
    (
        "omega0",
        "above an explicit max_speed",
        {"omega": "20.0", "solver": "max_speed = 10.0"},
        ["initial.omega", "[-10, 10]"],
    ),
    ("alpha0", "initial.alpha = nan", {"alpha": "nan"}, ["initial.alpha", "got nan"]),
    ("alpha0", "initial.alpha just past the penetration bound", {"alpha": "1.3"}, ["initial.alpha", "1.2854"]),
    (
        "alpha0",
        "initial.alpha, stops off: a turn",
        {"alpha": "8.0", "params": "overrides = { joint = { limits = { enabled = false } } }"},
        ["initial.alpha", "a turn", "7.06858"],
    ),
    (
        "rate",
        "sample_rate 1e-300",
        {"output": "sample_rate = 1e-300"},
        ["output.sample_rate", ">= 1/duration = 1 [Hz]"],
    ),
    ("rate", "sample_rate 0", {"output": "sample_rate = 0.0"}, ["output.sample_rate", "(0, 1000000] [Hz]"]),
    ("rate", "sample_rate above 1 MHz", {"output": "sample_rate = 1e7"}, ["output.sample_rate", "(0, 1000000] [Hz]"]),
    ("duration", "1e-300", {"duration": "1e-300"}, ["duration", ">= 1e-06 [s]"]),
    ("duration", "negative", {"duration": "-1.0"}, ["duration", "(0, 100000]"]),
    ("loads", "obstacle stiffness inf", {"loads": obstacle("inf")}, ["loads[0].stiffness", "> 0 [N/m]", "inf"]),
    ("loads", "obstacle stiffness nan", {"loads": obstacle("nan")}, ["loads[0].stiffness", "got nan"]),
    (
        "loads",
        "pulse duration 1e-300",
        {"loads": pulses(1).replace("1e-4\n", "1e-300\n", 1)},
        ["loads[0].duration", ">= 1e-09 [s]"],
    ),
    (
        "loads",
        "obstacle window of 1e-15 s",
        {"loads": obstacle(1e4, extra="start = 0.5\nstop = 0.500000000000001\n")},
        ["loads[0].stop", ">= start + 1e-09"],
    ),
    ("loads", "1500 sine loads", {"loads": sines(1500)}, ["loads:", "1500 rows", "at most 1000"]),
    ("loads", "1001 pulses", {"loads": pulses(1001)}, ["loads[0].starts", "at most 1000", "got 1001"]),
    ("loads", "torque amplitude as a string", {"loads": torque("'big'")}, ["loads[0].amplitude", "not a number"]),
]


@pytest.mark.parametrize(
    ("fields", "needles"), [(c[2], c[3]) for c in REFUSED], ids=[f"{c[0]}: {c[1]}" for c in REFUSED]
)
@pytest.mark.parametrize("existing", [False, True], ids=["new out", "existing out"])
def test_refused_before_running(tmp_path, capsys, fields, needles, existing, monkeypatch):
    import antagonist.engine.simulate

    monkeypatch.setattr(antagonist.engine.simulate, "run_fixed", lambda *a, **k: pytest.fail("ran before refusing"))
    status, err = run_cli(tmp_path, capsys, scenario_text(**fields), existing=existing)
    assert status == 2
    assert_one_line(err, *needles)


# The two inputs that used to hang, in a process of their own with a deadline.
HUNG = [
    ("dt 1e-9", scenario_text(solver="dt = 1e-9"), "solver.dt"),
    ("10,000 pulse starts", scenario_text(loads=pulses(10_000)), "loads[0].starts: must list at most 1000"),
]


@pytest.mark.parametrize(("text", "needle"), [(c[1], c[2]) for c in HUNG], ids=[c[0] for c in HUNG])
def test_former_hangs_are_refused_at_once(tmp_path, text, needle):
    path = tmp_path / "case.toml"
    path.write_text(text)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.run(
        [sys.executable, "-m", "antagonist", "run", str(path), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert proc.returncode == 2
    assert_one_line(proc.stderr, needle)
    assert not out.exists()


# ---------------------------------------------------------------- stopped while running

# The lever falls (slack muscles); pressed by the flexor against an obstacle above it.
FALLING = {"a1": "0.0", "a2": "0.0", "duration": "0.5"}
PRESSING = {"a1": "0.0", "a2": "1.0", "duration": "0.3"}
LAST_STATE = re.compile(r"last plausible state at t = (\d+\.\d+) s: alpha = (\S+) rad, omega = (\S+) rad/s")


def last_state(err):
    m = LAST_STATE.search(err)
    assert m, err
    values = [float(v) for v in m.groups()]
    assert all(math.isfinite(v) for v in values), err
    return values


# (class, what, the TOML, what the line must say)
STOPPED = [
    (
        "stiff contact",
        "obstacle of 1e12 N/m (was: alpha = -766 rad, exit 0)",
        scenario_text(loads=obstacle(1e12, angle=-0.25, side="above"), **PRESSING),
        ["loads[0] of 1e+12 N/m", "1.22e+11 Nm/rad at the joint", "set solver.dt <= 2e-06", "2.8/omega_n"],
    ),
    (
        "stiff contact",
        "joint stops of 1e10 Nm/rad, starting in contact",
        scenario_text(
            alpha="-1.05", params="overrides = { joint = { limits = { stiffness = 1e10, damping = 0.0 } } }", **FALLING
        ),
        ["the joint stops' stiffness of 1e+10 Nm/rad", "needs RK4 steps below 7e-06 s", "set solver.dt <= "],
    ),
    (
        "stiff contact",
        "obstacle of 1e16 N/m: beyond the smallest dt",
        scenario_text(loads=obstacle(1e16, angle=-0.25, side="above"), **PRESSING),
        ["loads[0] of 1e+16 N/m", "lower the stiffness (solver.dt cannot go below 1e-07 s)"],
    ),
    (
        "overwhelming load",
        "1e6 Nm through the hard stops",
        scenario_text(loads=torque(1e6)),
        ["alpha = ", "left its plausible range [-1.547, 1.285] rad", "exceeds what the joint stops hold", "2.5e+03 Nm"],
    ),
    (
        "overwhelming load",
        "-1e6 Nm, from t = 0.5 s",
        scenario_text(loads=torque(-1e6, start=0.5)),
        ["exceeds what the joint stops hold", "raise solver.max_penetration"],
    ),
    (
        "not finite",
        "1e308 Nm: the state overflows to inf/nan",
        scenario_text(loads=torque(1e308)),
        ["alpha = nan is not finite", "Likely cause"],
    ),
    (
        "speed bound",
        "an explicit max_speed of 0.5 rad/s",
        scenario_text(solver="max_speed = 0.5", **FALLING),
        [
            "omega = ",
            "left its plausible range [-0.5, 0.5] rad/s (solver.max_speed = 0.5 rad/s)",
            "raise solver.max_speed",
        ],
    ),
    (
        "penetration bound",
        "an explicit max_penetration of 0.001 rad",
        scenario_text(alpha="-1.0", solver="max_penetration = 0.001", **FALLING),
        ["alpha = ", "(the working range extended by solver.max_penetration = 0.001 rad)"],
    ),
    (
        "stops off",
        "a free swing beyond a turn",
        scenario_text(
            params="overrides = { joint = { limits = { enabled = false } } }", loads=torque(-200.0), duration="2.0"
        ),
        ["alpha = ", "the stops being off", "the joint stops are off"],
    ),
    (
        "reference engine",
        "1e6 Nm, solve_ivp",
        scenario_text(loads=torque(1e6), solver="engine = 'reference'", duration="0.05"),
        ["left its plausible range", "exceeds what the joint stops hold"],
    ),
    (
        "closed loop",
        "the controller against an obstacle of 1e12 N/m",
        CLOSED.format(loads=obstacle(1e12, angle=-0.3, side="below", extra="start = 0.1\n")),
        ["loads[0] of 1e+12 N/m", "set solver.dt <="],
    ),
    (
        "closed loop",
        "the controller against 1e6 Nm",
        CLOSED.format(loads=torque(1e6, start=0.2)),
        ["exceeds what the joint stops hold"],
    ),
]


@pytest.mark.parametrize(("text", "needles"), [(c[2], c[3]) for c in STOPPED], ids=[f"{c[0]}: {c[1]}" for c in STOPPED])
@pytest.mark.parametrize("existing", [False, True], ids=["new out", "existing out"])
def test_stopped_as_implausible(tmp_path, capsys, text, needles, existing):
    status, err = run_cli(tmp_path, capsys, text, existing=existing)
    assert status == 1  # SimulationError: the run diverged
    assert_one_line(err, "the run diverged at t = ", *needles)
    t_last, alpha, _omega = last_state(err)
    t = float(re.search(r"diverged at t = (\d+\.\d+) s", err).group(1))
    assert t_last <= t
    assert -1.55 <= alpha <= 1.29 or "stops being off" in err


def test_nan_reports_the_last_finite_state(tmp_path, capsys):
    status, err = run_cli(tmp_path, capsys, scenario_text(loads=torque(1e308)), existing=True)
    assert status == 1
    assert "nan" not in err.split("last plausible state")[1]
    assert last_state(err) == [0.0, -0.3, 0.0]


def test_following_the_advice_makes_the_stiff_obstacle_run(tmp_path, capsys):
    text = scenario_text(loads=obstacle(1e12, angle=-0.25, side="above"), **PRESSING)
    status, err = run_cli(tmp_path, capsys, text, existing=False)
    assert status == 1
    dt = re.search(r"set solver.dt <= (\S+)$", err.strip()).group(1)
    sc = ag.load_scenario(tmp_path / "case.toml")
    res = ag.simulate(sc.replace(solver=ag.SolverOptions(dt=float(dt))))
    assert res.alpha.max() < -0.2499  # the obstacle at -0.25 rad holds
    assert np.abs(res.omega).max() < 10


# --------------------------------------------------------------------------- batches, units


def test_a_variant_that_trips_a_guard_fails_alone():
    base = ag.load_scenario(ag.bundled_scenario("fig7")).replace(duration=1.0)
    bad = base.replace(loads=(*base.loads, ag.TorqueStep(amplitude=1e6, start=0.5)))
    res = simulate_batch([base, bad, base])
    assert res.errors[0] == "" and res.errors[2] == ""  # noqa: PT018
    assert "exceeds what the joint stops hold" in res.errors[1]
    assert np.all(np.isnan(res.signals["alpha"][1]))
    np.testing.assert_array_equal(res.signals["alpha"][2], ag.simulate(base).alpha)
    # a sweep's runner also records a variant refused for its size, and runs the others
    slow = base.replace(solver=ag.SolverOptions(dt=1e-7, max_steps=1e5))
    out = run_variants([base, slow, bad], ["alpha"])
    assert out[0][2] == ""
    assert "solver.dt: the run would take at least 1e+07 RK4 steps" in out[1][2]
    assert "exceeds what the joint stops hold" in out[2][2]


def test_a_batch_beyond_its_memory_is_refused_before_running(monkeypatch):
    import antagonist.engine.batch

    base = ag.load_scenario(ag.bundled_scenario("fig7"))
    small = base.replace(output=ag.OutputOptions(max_memory=5.0))
    assert not any(simulate_batch([small]).errors)  # one variant fits
    monkeypatch.setattr(antagonist.engine.batch, "_run_chunk", lambda chunk: pytest.fail("ran before checking"))
    with pytest.raises(ag.ValidationError, match=r"^scenarios: the batch would hold about .* limit 5 MB"):
        simulate_batch([small] * 10)
    with pytest.raises(ag.ValidationError, match=r"^scenarios\[1\]\.solver\.dt: the run would take"):
        simulate_batch([base, base.replace(solver=ag.SolverOptions(dt=1e-7, max_steps=1e5))])


def test_bundled_scenarios_fit_the_default_limits():
    for name in ("fig3-high", "fig3-low", "fig7", "fig8", "fig8-activation", "probe-sine"):
        sc = ag.load_scenario(ag.bundled_scenario(name))
        size = run_size(sc)
        assert size.steps < sc.solver.max_steps / 1000
        assert size.bytes < sc.output.max_memory * 1e6 / 100


@pytest.mark.parametrize(("k", "c"), [(1e4, 0.0), (1e8, 0.0), (1e6, 50.0)])
def test_rk4_stability_limit(k, c):
    h = rk4_stable_step(k, c, 0.06125)
    w_n = math.sqrt(k / 0.06125)
    if c == 0:
        assert h * w_n == pytest.approx(2 * math.sqrt(2), rel=1e-6)
    else:
        assert 2.5 < h * w_n < 3.0


# ------------------------------------------------ the reference engine, the controller's memory

REFERENCE_REFUSED = [
    (
        "obstacle of 1e12 N/m for DOP853",
        scenario_text(loads=obstacle(1e12, angle=-0.25, side="above"), solver="engine = 'reference'", duration="2.0"),
        ["solver.method:", "solver.engine = 'reference'", "loads[0] of 1e+12 N/m", "'Radau'", "solver.dt <= 2e-06"],
    ),
    (
        "sine load at 1e6 rad/s",
        scenario_text(
            loads="[[loads]]\ntype = 'sine_torque'\namplitude = 1.0\nfrequency = 1e6\n",
            solver="engine = 'reference'",
            duration="2.0",
        ),
        ["solver.method:", "sine load loads[0] at 1e+06 rad/s", "solver.max_evaluations", "loads[0].frequency"],
    ),
    (
        "obstacle of 1e12 N/m for RK45, beyond max_steps",
        scenario_text(
            loads=obstacle(1e12, angle=-0.25, side="above"),
            solver="engine = 'reference'\nmethod = 'RK45'\nmax_steps = 1e5",
        ),
        ["solver.method:", "'RK45'", "h = 2.8/omega", "solver.max_steps", "'Radau'"],
    ),
    (
        "atol 1e-300 (was: an AttributeError)",
        scenario_text(solver="engine = 'reference'\natol = 1e-300"),
        ["solver.atol", ">= 1e-20"],
    ),
    (
        "rtol below scipy's floor",
        scenario_text(solver="engine = 'reference'\nrtol = 1e-15"),
        ["solver.rtol", "[1e-13, 1)"],
    ),
    (
        "max_evaluations 0",
        scenario_text(solver="max_evaluations = 0"),
        ["solver.max_evaluations", "[1000, 1000000000000]"],
    ),
    (
        "adaptation window of 1e9 s (was: 7.28 TiB asked of numpy)",
        CLOSED.format(loads="").replace('gains = "sample-sum"', 'gains = { preset = "paper", window = 1000000000 }'),
        ["controller.gains.window", "(0, 1000] [s]"],
    ),
    (
        "adaptation window within its bound, beyond the memory limit",
        CLOSED.format(loads="[output]\nmax_memory = 5.0\n").replace(
            'gains = "sample-sum"', 'gains = { preset = "paper", window = 900.0 }'
        ),
        ["controller.gains.window:", "9e+05 values of the drive's memory", "limit 5 MB"],
    ),
]


@pytest.mark.parametrize(("text", "needles"), [c[1:] for c in REFERENCE_REFUSED], ids=[c[0] for c in REFERENCE_REFUSED])
def test_reference_and_memory_refused_before_running(tmp_path, capsys, text, needles, monkeypatch):
    import antagonist.engine.simulate

    monkeypatch.setattr(antagonist.engine.simulate, "run_reference", lambda *a, **k: pytest.fail("ran before refusing"))
    monkeypatch.setattr(antagonist.engine.simulate, "run_fixed", lambda *a, **k: pytest.fail("ran before refusing"))
    status, err = run_cli(tmp_path, capsys, text, existing=True)
    assert status == 2
    assert_one_line(err, *needles)


def test_reference_run_stopped_by_its_evaluation_budget(tmp_path, capsys):
    # 1e8 N/m: within the up-front estimate, but the contact's kinks cost DOP853 far more (was: 50 s)
    text = scenario_text(
        loads=obstacle(1e8, angle=-0.25, side="above"),
        solver="engine = 'reference'\nmax_evaluations = 20000",
        **PRESSING,
    )
    status, err = run_cli(tmp_path, capsys, text, existing=False)
    assert status == 1
    assert_one_line(
        err, "stopped after 20000 right-hand-side evaluations", "solver.max_evaluations", "'Radau'", "last state alpha"
    )
    t = float(re.search(r"at t = (\S+) s of 0.3 s", err).group(1))
    assert 0.0 <= t < 0.3


def test_a_failed_reference_integration_is_one_clean_error(monkeypatch):
    # A solver that fails before reaching any t_eval leaves sol.t as a list (was: AttributeError).
    import scipy.integrate

    class Failed:
        t, y, status, message, nfev = [], [], -1, "Required step size is less than spacing between numbers.", 0

    monkeypatch.setattr(scipy.integrate, "solve_ivp", lambda *a, **k: Failed())
    sc = ag.load_scenario(ag.bundled_scenario("fig3-high")).replace(solver=ag.SolverOptions(engine="reference"))
    with pytest.raises(ag.SimulationError, match=r"failed at t = 0 s \(Required step size .*alpha = "):
        ag.simulate(sc)


def test_bundled_scenarios_fit_the_reference_engine_budget():
    from antagonist.engine.reference import explicit_step_estimate

    for name in ("fig3-high", "fig3-low", "fig7", "fig8", "fig8-activation", "probe-sine"):
        sc = ag.load_scenario(ag.bundled_scenario(name))
        sc = sc.replace(solver=ag.SolverOptions(engine="reference"))
        estimate = explicit_step_estimate(sc)
        assert estimate is None or estimate.evaluations < sc.solver.max_evaluations / 100
