"""Names an earlier version documented keep working (README of ae69321, docs/sweeps.md)."""

import numpy as np

import antagonist as ag


def test_readme_batch_example_of_the_earlier_version():
    from antagonist.batch import simulate_batch
    from antagonist.scenario import read_scenario_file, scenario_from_dict, with_changes

    base = read_scenario_file("scenarios/fig7.toml")
    scenarios = [scenario_from_dict(with_changes(base, {"loads[0].amplitude": a})) for a in (1, 2)]
    batch = simulate_batch(scenarios)
    assert simulate_batch is ag.simulate_batch
    assert np.array_equal(batch.signals["alpha"][1], ag.simulate(scenarios[1]).alpha[::1])


def test_earlier_sweep_module_and_load_mass_spelling(calibrated):
    import antagonist.sweep
    from antagonist.experiments import sweep

    assert antagonist.sweep.run_sweep is sweep.run_sweep
    assert antagonist.sweep.load_sweep is sweep.load_sweep
    assert ag.gravity_torque(calibrated, 0.2, load_mass=3.0) == ag.gravity_torque(
        calibrated.replace({"tip_mass": 3.0}), 0.2
    )
