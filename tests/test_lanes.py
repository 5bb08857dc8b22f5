"""The lane kernel (engine/lanes.py, lane_block.py, lane_batch.py) against the scalar engine.

Each test runs a group of variants on the lane kernel and every one of them alone on the
fixed-step engine (``run_fixed``: run_fixed_step_kernel). The requirement is every
lane within 1e-10 rad of the scalar engine; the lane kernel does the scalar engine's
arithmetic operation for operation, so the states, excitations and controller signals
are in fact equal bit for bit, which the tests check as well. Groups are 33 to 40
variants: a full block of LANES = 32 and a partial one, whose padding lanes must not
disturb anything.

Each drive type, state layout and load-table size is a compilation of the lane kernel of its
own (20-60 s with a cold cache). The closed loop is tested on Fig. 7 only (one compilation):
simulate_batch runs closed loops on the prange kernel, not here, and the layouts (activation
states) and contacts (stops, an obstacle) are tested on the open loop.
"""

import dataclasses

import numpy as np
import pytest

import antagonist as ag
from antagonist.engine.batch import simulate_batch
from antagonist.engine.lane_batch import MAX_LANE_LOAD_ROWS, MIN_LANE_GROUP, lane_groups, run_lane_group
from antagonist.engine.lane_block import drive_numbers, lane_drive
from antagonist.engine.lane_views import LANES, flat_record, lane_record
from antagonist.engine.lanes import lane_system, workspace_layout
from antagonist.engine.prepare import prepare
from antagonist.engine.simulate import run_fixed
from antagonist.scenario.core import read_scenario_file, scenario_from_dict, with_changes

#: The requirement: a lane's angle within this of the scalar engine's [rad].
TOLERANCE = 1e-10


def variants(name, changes, loads=()):
    base = read_scenario_file(ag.bundled_scenario(name))
    base["loads"] = base.get("loads", []) + list(loads)
    return [scenario_from_dict(with_changes(base, c)) for c in changes]


def lanes_and_scalar(scenarios):
    """(plans, lane outputs, scalar outputs) for scenarios that form one lane group."""
    plans = [prepare(sc) for sc in scenarios]
    groups, rest = lane_groups(plans)
    assert groups == [list(range(len(plans)))]
    assert rest == []
    return plans, run_lane_group(plans), [run_fixed(p) for p in plans]


def assert_lanes_match(plans, lanes, scalar, until=None):
    """Every lane within TOLERANCE of the scalar engine (up to time ``until``), and bit for bit."""
    states, excitations, control, codes, fails = lanes
    for v, (plan, (s, e, c, code, fail)) in enumerate(zip(plans, scalar, strict=True)):
        assert codes[v] == code, v
        keep = plan.samples < (np.inf if until is None else until)
        if code == 0:
            assert np.max(np.abs(states[v][keep, 0] - s[keep, 0])) <= TOLERANCE
            np.testing.assert_array_equal(states[v], s)
            np.testing.assert_array_equal(excitations[v], e)
            np.testing.assert_array_equal(control[v], c)
        else:
            done = plan.samples < fail[0] - 1e-12  # the samples recorded before it stopped
            np.testing.assert_array_equal(states[v][done], s[done])
            np.testing.assert_array_equal(fails[v], fail)


def test_closed_loop_fig7_lanes_equal_the_scalar_engine(rng):
    amplitude, k_cns = rng.uniform(1.0, 3.0, 40), rng.uniform(3.0, 8.0, 40)
    scenarios = variants(
        "fig7",
        [{"loads[0].amplitude": a, "controller.stiffness.values[0]": k} for a, k in zip(amplitude, k_cns, strict=True)],
    )
    plans, lanes, scalar = lanes_and_scalar(scenarios)
    assert_lanes_match(plans, lanes, scalar)
    assert len({float(s[-1, 0]) for s, *_ in scalar}) == 40  # the variants do differ


def test_open_loop_fig3_lanes_with_stops_and_an_obstacle(rng):
    # Fast starts throw the lever against the upper stop (0.785 rad) and the obstacle just
    # past it, or against the lower stop: contacts switch on and off within RK4 steps, which
    # the lanes hand to step_through_events_kernel, as the scalar engine does.
    obstacle = {"type": "obstacle", "angle": 0.8, "stiffness": 2e4, "damping": 5.0, "side": "above"}
    omega = np.linspace(-30.0, 40.0, 36)
    scenarios = variants("fig3-high", [{"initial.omega": w} for w in omega], loads=[obstacle])
    plans, lanes, scalar = lanes_and_scalar(scenarios)
    assert_lanes_match(plans, lanes, scalar)
    alpha_max = scenarios[0].plant.joint.alpha_max
    assert sum(s[:, 0].max() > 0.8 for s, *_ in scalar) >= 5  # into the obstacle
    assert sum(s[:, 0].min() < scenarios[0].plant.joint.alpha_min for s, *_ in scalar) >= 5  # the lower stop
    assert sum(alpha_max < s[:, 0].max() < 0.8 for s, *_ in scalar) >= 1  # the upper stop only


def test_open_loop_with_activation_dynamics_lanes(rng):
    # Four states (a1, a2 after alpha, omega), the activations starting at u(0).
    scenarios = variants("fig3-high-activation", [{"initial.omega": w} for w in rng.uniform(-20.0, 20.0, 33)])
    plans, lanes, scalar = lanes_and_scalar(scenarios)
    assert plans[0].run.x0.size == 4
    assert_lanes_match(plans, lanes, scalar)


def test_a_failing_lane_stops_alone_with_the_scalar_engines_code_and_message():
    base = read_scenario_file(ag.bundled_scenario("fig7"))
    scenarios, bad = [], {3: "gain", 17: "speed", 34: "speed"}
    for v in range(36):
        changes = {"loads[0].amplitude": 1.0 + 0.05 * v}
        if bad.get(v) == "speed":  # omega leaves [-2, 2] rad/s once the load is on
            changes.update({"loads[0].amplitude": 20.0, "solver.max_speed": 2.0})
        sc = scenario_from_dict(with_changes(base, changes))
        if bad.get(v) == "gain":  # the controller diverges at once (a drive code)
            spec = sc.activation
            sc = sc.replace(activation=dataclasses.replace(spec, gains=dataclasses.replace(spec.gains, c_p=1e6)))
        scenarios.append(sc)
    plans, lanes, scalar = lanes_and_scalar(scenarios)
    assert_lanes_match(plans, lanes, scalar)
    codes = lanes[3]
    assert codes[3] > 0 and codes[17] == codes[34] == -1  # noqa: PT018
    assert np.count_nonzero(codes) == 3
    batch = simulate_batch(scenarios)
    for v in range(36):
        alone = simulate_batch([scenarios[v]])  # one variant: the prange kernel
        assert batch.errors[v] == alone.errors[0]
        np.testing.assert_array_equal(batch.signals["alpha"][v], alone.signals["alpha"][0])
    assert "omega = -2.1" in batch.errors[17]
    assert "a_alpha1" in batch.errors[3]


def test_variants_the_lane_kernel_cannot_take_run_on_the_prange_kernel():
    # Twelve pulses make more load-table rows than the lane kernel takes; a small group
    # stays on the prange kernel too. Both still give the scalar engine's numbers.
    pulses = {"type": "torque_pulses", "amplitude": 5.0, "duration": 0.01, "starts": [0.5 + 0.3 * i for i in range(12)]}
    many_rows = variants("fig7", [{"loads[0].amplitude": 1.0 + 0.02 * v} for v in range(33)], loads=[pulses])
    few = variants("fig7", [{"loads[0].amplitude": 2.0 + 0.1 * v} for v in range(MIN_LANE_GROUP - 1)])
    plans = [prepare(sc) for sc in many_rows + few]
    assert plans[0].run.loads.shape[0] > MAX_LANE_LOAD_ROWS
    groups, rest = lane_groups(plans)
    assert groups == []
    assert rest == list(range(len(plans)))
    batch = simulate_batch(many_rows + few)
    assert not any(batch.errors)
    for v in (0, 32, 33, len(plans) - 1):
        np.testing.assert_array_equal(batch.signals["alpha"][v], run_fixed(plans[v])[0][:, 0])


def test_a_batch_mixes_lane_groups_and_the_rest(rng):
    # Two lane groups (open and closed loop) and a variant of its own, in one call.
    closed = variants("fig7", [{"loads[0].amplitude": a} for a in rng.uniform(1.0, 3.0, 33)])
    opened = variants("fig3-high", [{"initial.omega": w} for w in rng.uniform(-10.0, 10.0, 33)])
    other = variants("fig7", [{"solver.dt": 5e-4}])  # two RK4 steps per interval: a grid of its own
    plans = [prepare(sc) for sc in closed + other + opened]
    groups, rest = lane_groups(plans)
    assert groups == [list(range(33)), list(range(34, 67))]
    assert rest == [33]
    res = ag.simulate_batch(closed + other, signals=("alpha", "k_star", "stiffness"))
    for v in (0, 17, 33):
        single = ag.simulate(res.scenarios[v])
        for name in ("alpha", "k_star", "stiffness"):
            np.testing.assert_array_equal(res.signals[name][v], getattr(single, name))


@pytest.mark.parametrize("name", ["fig7", "fig3-high-activation"])
def test_a_lane_rebuilds_its_records_from_the_packed_rows(name):
    # The packing (Python) and the per-lane rebuild (compiled) agree field by field.
    import numba

    plan = prepare(variants(name, [{}])[0])
    run = plan.run
    ns, nr = run.x0.size, run.loads.shape[0]
    lay = workspace_layout.py_func(ns, nr)
    ws = np.zeros((lay[10], LANES))
    ws[: lay[0], 5] = flat_record(run.system.plant) + flat_record(run.system.activation)
    numbers = np.array(drive_numbers(run.drive))

    @numba.njit
    def rebuild(ws, numbers, token, likes):
        return lane_system(ws, 5, token, likes[0]), lane_drive(likes[1], numbers)

    sc, drive = rebuild(ws, numbers, (0,) * (run.system.activation_at + 1), (run.system, run.drive))
    assert sc == run.system
    for got, want in zip(drive, run.drive, strict=True):
        np.testing.assert_array_equal(got, want)

    @numba.njit
    def record(values, like):
        return lane_record(values, 1, 2, like)

    values = np.arange(60.0)  # the k-th number of a record from values[1 + 2 k]
    n = len(flat_record(run.system.plant))
    assert flat_record(record(values, run.system.plant)) == list(values[1 : 1 + 2 * n : 2])


def test_batches_group_variants_by_their_numba_type_without_numba():
    """record_type_key (the batch's grouping, instead of numba.typeof at ~1 ms per variant):
    runs with equal keys have equal numba types; those of different drives or layouts differ."""
    import numba

    from antagonist.engine.lane_batch import record_type_key

    names = ["fig3-high", "fig3-low", "fig7", "fig8", "fig3-high-activation", "fig8-activation"]
    plans = [prepare(ag.load_scenario(ag.bundled_scenario(n))) for n in names]
    keys = [record_type_key(p.run) for p in plans]
    types = [numba.typeof(p.run) for p in plans]
    for i in range(len(plans)):
        for j in range(len(plans)):
            if keys[i] == keys[j]:
                assert types[i] == types[j], (names[i], names[j])
    assert keys[0] == keys[1]  # two schedules of one shape
    assert keys[0] != keys[2]  # a schedule and a controller: two kernels
    other = prepare(variants("fig7", [{"loads[0].amplitude": 2.5, "controller.stiffness.values[0]": 6.0}])[0])
    assert record_type_key(other.run) == keys[2]  # a variant of Fig. 7: the same kernel
