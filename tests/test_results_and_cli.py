"""Results in the stack's forms (xarray, NetCDF, scipy-like fields) and the command line's JSON."""

import json

import numpy as np
import pytest

import antagonist as ag
from antagonist.engine.batch import simulate_batch, varied_fields
from antagonist.scenario.toml import read_scenario_file, scenario_from_dict, with_changes


@pytest.fixture(scope="module")
def fig3():
    return ag.simulate(ag.load_scenario("fig3-high").replace(duration=0.5))


def test_load_scenario_takes_a_shipped_name():
    sc = ag.load_scenario("fig3-high")
    assert sc.name == "fig3-high"
    assert sc.params_label == "calibrated"
    assert sc == ag.load_scenario(ag.bundled_scenario("fig3-high"))


def test_to_xarray_holds_every_signal_with_units_and_long_names(fig3):
    ds = fig3.to_xarray()
    np.testing.assert_array_equal(ds["alpha"].values, fig3.alpha)
    np.testing.assert_array_equal(ds["time"].values, fig3.time)
    assert ds["time"].attrs["units"] == "s"
    assert ds["alpha"].attrs == {"units": "rad", "long_name": "joint angle"}
    assert ds["stiffness"].attrs == {"units": "Nm/rad", "long_name": "joint stiffness K (9)"}
    assert ds["tau_torque_pulses"].attrs["units"] == "Nm"
    assert set(ds.data_vars) == set(fig3.signals)
    assert ds.attrs["scenario"] == "fig3-high"
    assert ds.attrs["params_label"] == "calibrated"
    assert ds.attrs["description"] == fig3.scenario.description
    fields = json.loads(ds.attrs["scenario_fields"])
    assert fields["duration"] == 0.5
    assert fields["loads[2].amplitude"] == 20.0
    assert all(isinstance(v, str | int | float) for v in ds.attrs.values())


def test_state_long_names_come_from_the_state_declarations():
    sc = ag.load_scenario("fig3-high-activation").replace(duration=0.2)
    res = ag.simulate(sc)
    assert "a1" in res.info["states"]
    ds = res.to_xarray()
    assert ds["a1"].attrs["long_name"] == "extensor (M1) activation"
    assert ds["omega"].attrs["long_name"] == "joint angular velocity"


def test_to_netcdf_round_trips(fig3, tmp_path):
    import xarray as xr

    path = fig3.to_netcdf(tmp_path / "run.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]  # no temporary file left
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["alpha"].values, fig3.alpha)
        assert ds["alpha"].attrs["units"] == "rad"
        assert ds.attrs["scenario"] == "fig3-high"


def test_ode_result_like_fields(fig3):
    assert fig3.t is fig3.time
    assert fig3.y.shape == (len(fig3.info["states"]), fig3.time.size)
    assert fig3.info["states"][:2] == ["alpha", "omega"]
    np.testing.assert_array_equal(fig3.y[0], fig3.alpha)
    np.testing.assert_array_equal(fig3.y[1], fig3.omega)
    assert fig3.success is True
    assert fig3.message == "the run finished"


def test_metadata_beside_the_csv_has_the_units(fig3, tmp_path):
    fig3.to_csv(tmp_path / "run.csv")
    fig3.write_metadata(tmp_path / "run.json")
    header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["time", "alpha"]  # bare names
    units = json.loads((tmp_path / "run.json").read_text())["units"]
    assert set(units) == set(header)
    assert units["alpha"] == "rad"
    assert units["time"] == "s"


@pytest.fixture(scope="module")
def amplitude_batch():
    base = read_scenario_file(ag.bundled_scenario("fig7"))
    base["duration"] = 1.0
    amplitudes = [1.0, 2.0, 3.0]
    variants = [scenario_from_dict(with_changes(base, {"loads[0].amplitude": a})) for a in amplitudes]
    return amplitudes, simulate_batch(variants, signals=("alpha", "k_star"), every=10)


def test_batch_coordinates_are_the_varied_fields(amplitude_batch):
    amplitudes, batch = amplitude_batch
    assert list(varied_fields(batch.scenarios)) == ["loads[0].amplitude"]
    ds = batch.to_xarray()
    assert ds["loads[0].amplitude"].dims == ("variant",)
    np.testing.assert_array_equal(ds["loads[0].amplitude"].values, amplitudes)
    np.testing.assert_array_equal(ds["variant"].values, [0, 1, 2])
    np.testing.assert_array_equal(ds["alpha"].values, batch.signals["alpha"])
    assert ds["alpha"].attrs["units"] == "rad"
    assert ds.sel(variant=1)["loads[0].amplitude"].item() == 2.0


def test_batch_coordinates_given_replace_the_derived_ones(amplitude_batch):
    _, batch = amplitude_batch
    ds = batch.to_xarray(coords={"amplitude": [10, 20, 30]})
    np.testing.assert_array_equal(ds["amplitude"].values, [10, 20, 30])
    assert "loads[0].amplitude" not in ds.coords
    assert set(batch.to_xarray(coords={}).coords) == {"time", "variant"}


def test_batch_of_identical_variants_has_no_derived_coordinates():
    sc = ag.load_scenario("fig3-high").replace(duration=0.1)
    assert varied_fields([sc, sc]) == {}
    assert varied_fields([sc]) == {}
