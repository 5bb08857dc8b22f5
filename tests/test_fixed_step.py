"""The compiled fixed-step engine against the reference, batches, and the disk cache."""

import dataclasses
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import antagonist as ag
from antagonist.engine.batch import simulate_batch
from antagonist.scenario.core import read_scenario_file, scenario_from_dict, with_changes

REFERENCE = ag.SolverOptions(engine="reference")
FIXED = ag.SolverOptions(engine="fixed")


def both(name, params="calibrated", **kwargs):
    sc = ag.load_scenario(ag.bundled_scenario(name), params=params, **kwargs)
    return ag.simulate(sc.replace(solver=REFERENCE)), ag.simulate(sc.replace(solver=FIXED))


# The bar is 1e-4 rad at the default step (1 ms); with steps aligned to every switch
# time and contacts located, the engines agree far better (measured: 4e-9 to 6e-6 on Fig. 3,
# 6e-9 on Fig. 7, 3e-7 on Fig. 8), so a regression shows long before the bar is reached.
@pytest.mark.parametrize("case", ["fig3-low", "fig3-medium", "fig3-high"])
@pytest.mark.parametrize("params", ["calibrated", "paper"])
def test_agrees_with_reference_on_fig3(case, params):
    ref, fixed = both(case, params)
    assert np.max(np.abs(fixed.alpha - ref.alpha)) < 2e-5


@pytest.mark.parametrize("params", ["calibrated", "paper"])
def test_agrees_with_reference_on_fig7(params):
    ref, fixed = both("fig7", params)
    assert np.max(np.abs(fixed.alpha - ref.alpha)) < 1e-6
    np.testing.assert_allclose(fixed.k_star, ref.k_star, atol=1e-5)


def test_agrees_with_reference_on_fig8():
    ref, fixed = both("fig8")
    assert np.max(np.abs(fixed.alpha - ref.alpha)) < 1e-5
    # The controller makes the same decisions at every sample.
    np.testing.assert_array_equal(fixed.a_alpha1 > 0, ref.a_alpha1 > 0)


def test_fourth_order_convergence_through_contacts(paper):
    # With every contact switch located, RK4 keeps its order through impacts: halving the
    # step divides the error by about 16 (steps are at most the 1 ms sample interval).
    low = ag.load_scenario(ag.bundled_scenario("fig3-low"))  # bounces off both stops
    thrown = ag.Scenario(
        plant=paper,
        duration=0.5,
        activation=ag.ActivationSchedule.constant(0.0, 0.0),
        initial=ag.InitialState(0.7, 6.0),
        loads=(ag.LoadMass(1.0),),
    )
    for sc in (low, thrown):
        ref = ag.simulate(sc.replace(solver=ag.SolverOptions(engine="reference", rtol=1e-12, atol=1e-12)))
        assert ref.limit_torque.min() < -50  # it does hit a stop
        errors = [
            np.max(np.abs(ag.simulate(sc.replace(solver=ag.SolverOptions(dt=dt))).alpha - ref.alpha))
            for dt in (1e-3, 5e-4, 2.5e-4)
        ]
        assert errors[0] < 2e-5
        assert errors[0] / errors[1] > 8
        assert errors[1] / errors[2] > 8


@pytest.fixture(scope="module")
def fig7_variants():
    base = read_scenario_file(ag.bundled_scenario("fig7"))
    return [
        scenario_from_dict(with_changes(base, {"loads[0].amplitude": a, "controller.stiffness.values[0]": k}))
        for a in (1.0, 2.0, 3.0)
        for k in (4.0, 6.0)
    ]


def test_batch_equals_single_runs(fig7_variants):
    res = simulate_batch(fig7_variants, signals=("alpha", "k_star", "stiffness"))
    assert res.signals["alpha"].shape == (6, 6001)
    assert not any(res.errors)
    for v in (0, 3, 5):
        single = ag.simulate(fig7_variants[v])
        np.testing.assert_array_equal(res.signals["alpha"][v], single.alpha)
        np.testing.assert_array_equal(res.signals["k_star"][v], single.k_star)
        np.testing.assert_array_equal(res.signals["stiffness"][v], single.stiffness)
    thinned = simulate_batch(fig7_variants[:2], every=10, threads=1)
    np.testing.assert_array_equal(thinned.signals["alpha"], res.signals["alpha"][:2, ::10])
    ds = res.to_xarray(coords={"amplitude": [1, 1, 2, 2, 3, 3]})
    assert ds["alpha"].dims == ("variant", "time")
    assert ds["k_star"].attrs["units"] == "Nm/rad"


def test_batch_records_a_failed_variant_and_goes_on(fig7_variants):
    bad = fig7_variants[1]
    spec = dataclasses.replace(bad.activation, gains=dataclasses.replace(bad.activation.gains, c_p=1e6))
    res = simulate_batch([fig7_variants[0], bad.replace(activation=spec), fig7_variants[2]])
    assert res.errors[0] == "" and res.errors[2] == ""  # noqa: PT018
    assert "diverged at t = " in res.errors[1]
    assert np.all(np.isnan(res.signals["alpha"][1]))
    np.testing.assert_array_equal(res.signals["alpha"][2], ag.simulate(fig7_variants[2]).alpha)


def test_batch_needs_one_time_axis(fig7_variants):
    with pytest.raises(ag.ValidationError, match=r"scenarios\[1\]: records a different time axis"):
        simulate_batch([fig7_variants[0], fig7_variants[1].replace(duration=3.0)])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"signals": ["alpha", "angle"]}, r"signals: unknown signal 'angle' for scenarios\[0\]; known: a1, "),
        ({"signals": "alpha"}, "signals: must be a non-empty list"),
        ({"every": 2.5}, "every: must be an integer >= 1, got 2.5"),
        ({"every": 0}, "every: must be an integer >= 1, got 0"),
    ],
)
def test_batch_rejects_bad_arguments_before_running(fig7_variants, kwargs, message, monkeypatch):
    import antagonist.engine.batch

    monkeypatch.setattr(antagonist.engine.batch, "_run_chunk", lambda chunk: pytest.fail("ran before checking"))
    with pytest.raises(ag.ValidationError, match=message):
        simulate_batch(fig7_variants[:1], **kwargs)


def test_batch_keeps_per_load_torques(fig7_variants):
    res = simulate_batch(fig7_variants[:1], signals=["tau_sine_torque"], every=10)
    np.testing.assert_array_equal(
        res.signals["tau_sine_torque"][0], ag.simulate(fig7_variants[0]).signals["tau_sine_torque"][::10]
    )


def test_compiled_code_is_cached_on_disk():
    # A second process loads the fixed-step kernel from the cache instead of compiling it.
    code = textwrap.dedent("""
        import antagonist as ag
        from antagonist.engine.fixed_step import run_fixed_step_kernel
        ag.simulate(ag.load_scenario(ag.bundled_scenario("fig3-high")))
        stats = run_fixed_step_kernel.stats
        print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
    """)
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    hits, misses = map(int, out.split())
    assert hits >= 1
    assert misses == 0


def _plain_event_step(t, h, t_window, x, command, sc, loads, word):
    """The event step as it was before the regula falsi guide: a trial at all 40 midpoints."""
    from antagonist.engine.fixed_step import rk4_called_kernel
    from antagonist.engine.system import MOTION, events_kernel

    y = (x[0], x[1], 0.0, 0.0, 0.0, 0.0)
    remaining = h
    for _ in range(8):
        held = word & ~MOTION
        z = rk4_called_kernel(t, remaining, t_window, *y, command, sc, loads, held)
        if events_kernel(t_window, z[0], z[1], sc, loads) == word:
            return z[:2], word
        lo, hi = 0.0, remaining
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            z = rk4_called_kernel(t, mid, t_window, *y, command, sc, loads, held)
            if events_kernel(t_window, z[0], z[1], sc, loads) == word:
                lo = mid
            else:
                hi = mid
        y = rk4_called_kernel(t, hi, t_window, *y, command, sc, loads, held)
        word = events_kernel(t_window, y[0], y[1], sc, loads)
        t, remaining = t + hi, remaining - hi
        if remaining <= 0.0:
            return y[:2], word
    raise AssertionError("more than 8 events in one step")


def test_a_reversal_is_located_at_the_plain_bisections_instant_bit_for_bit():
    """step_through_events_kernel brackets a reversal with regula falsi and then bisects,
    trialling only inside the bracket: the same halvings as a trial at every midpoint, so
    the same state after the step, to the bit (60 random steps over which the lever turns)."""
    from antagonist.engine.fixed_step import step_through_events_kernel
    from antagonist.engine.prepare import prepare
    from antagonist.engine.system import MOTION, events_kernel

    plan = prepare(ag.load_scenario(ag.bundled_scenario("fig3-high")))
    sc, loads = plan.run.system, np.empty((0, plan.run.loads.shape[1]))
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 60:
        alpha, omega, a1, a2 = rng.uniform(-0.6, 0.6), rng.uniform(-0.3, 0.3), rng.uniform(0, 1), rng.uniform(0, 1)
        command, h, t = (a1, 0.0, a2, 0.0, 0.0, 0.0), 1e-3, 0.0
        word = events_kernel(t + h / 2, alpha, omega, sc, loads)
        x = np.array([alpha, omega])
        expected, expected_word = _plain_event_step(t, h, t + h / 2, x, command, sc, loads, word)
        got_word = step_through_events_kernel(t, h, t + h / 2, x, command, sc, loads, word)
        if (expected_word & MOTION) == (word & MOTION):
            continue  # no reversal over this step
        assert got_word == expected_word
        np.testing.assert_array_equal(x, np.array(expected), err_msg=f"alpha={alpha}, omega={omega}")
        checked += 1
