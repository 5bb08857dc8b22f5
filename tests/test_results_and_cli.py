"""Results in the stack's forms (xarray, NetCDF, scipy-like fields) and the command line's JSON."""

import json
import subprocess
import sys

import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main
from antagonist.engine.batch import simulate_batch, varied_fields
from antagonist.scenario.bundled import bundled_sweeps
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


# --- the command line -------------------------------------------------------------------

CLI_ENV_CODE = "import sys; from antagonist.cli import main; sys.exit(main(sys.argv[1:]))"


def cli(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_run_json_is_one_document_with_units(capsys, tmp_path):
    code, out, _ = cli(capsys, "run", "fig3-low", "--out", str(tmp_path), "--no-figure", "--json")
    assert code == 0
    record = json.loads(out)
    assert record["name"] == "fig3-low"
    assert record["units"]["final_alpha"] == "rad"
    assert record["units"]["stiffness_max"] == "Nm/rad"
    assert record["units"]["settled_at"] == "s"  # a phase's field
    assert record["signal_units"]["alpha"] == "rad"
    assert record["signal_units"]["time"] == "s"
    assert set(record["files"]) == {str(tmp_path / "fig3-low.csv"), str(tmp_path / "fig3-low.json")}


def test_list_names_the_shipped_scenarios_and_sweeps(capsys):
    code, out, _ = cli(capsys, "list")
    assert code == 0
    assert "fig8" in out
    assert "fig7-grid-10000" in out
    assert "Fig. 7 over 100 load amplitudes x 100 stiffness levels" in out
    code, out, _ = cli(capsys, "list", "--json")
    assert code == 0
    record = json.loads(out)
    scenarios = {row["name"]: row["description"] for row in record["scenarios"]}
    sweeps = {row["name"]: row["description"] for row in record["sweeps"]}
    assert list(scenarios) == ag.bundled_scenarios()
    assert list(sweeps) == bundled_sweeps()
    assert scenarios["fig8"].startswith("Fig. 8: sinusoidal reference")
    assert "fig7-grid-10000" in sweeps


def test_python_dash_m_antagonist_lists_as_json():
    proc = subprocess.run([sys.executable, "-m", "antagonist", "list", "--json"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "fig8" in {row["name"] for row in json.loads(proc.stdout)["scenarios"]}


@pytest.mark.parametrize(
    "argv",
    [
        ["--alpha", "1.2", "--a1", "1", "--load-force", "200"],  # the flexor has no active force there
        ["--alpha", "-0.4", "--a1", "0", "--load-force", "-15"],  # a2 < 0
        ["--alpha", "0", "--stiffness", "1000"],  # a1, a2 > 1
    ],
)
def test_an_infeasible_equilibrium_exits_3(capsys, argv):
    code, out, _ = cli(capsys, "equilibrium", *argv, "--json")
    assert code == 3
    record = json.loads(out)
    assert record["feasible"] is False
    assert record["reason"]
    code, out, _ = cli(capsys, "equilibrium", *argv)
    assert code == 3
    assert "feasible" in out


def test_a_feasible_equilibrium_exits_0_and_the_help_names_status_3(capsys):
    code, out, _ = cli(capsys, "equilibrium", "--alpha", "-0.4", "--a1", "0.5", "--load-force", "-15", "--json")
    assert code == 0
    assert json.loads(out)["feasible"] is True
    with pytest.raises(SystemExit):
        main(["equilibrium", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "3 if it is not" in text


@pytest.mark.parametrize("command", [["stiffness", "--a2", "0.5"], ["equilibrium"]])
def test_state_commands_default_to_the_scenarios_preset(capsys, command):
    code, out, _ = cli(capsys, command[0], "--alpha", "0", "--a1", "0.5", *command[1:], "--json")
    assert code == 0
    assert json.loads(out)["params"] == "calibrated"
    assert ag.load_scenario("fig3-high").params_label == "calibrated"
    with pytest.raises(SystemExit):
        main([command[0], "--help"])
    assert "default: calibrated" in " ".join(capsys.readouterr().out.split())


FAILING_SWEEP = """
[sweep]
name = "failing"
base = "fig7"
chunk_size = 2
metrics = ["max_abs_error"]

[set]
duration = 0.5

[[axes]]
name = "c_p"
path = "controller.gains.c_p"
values = [0.05, -1.0]
"""


def test_sweep_json_is_one_document_with_the_failures(capsys, tmp_path):
    path = tmp_path / "failing.toml"
    path.write_text(FAILING_SWEEP)
    out_dir = tmp_path / "out"
    code, out, err = cli(capsys, "sweep", str(path), "--out", str(out_dir), "--workers", "1", "--no-figure", "--json")
    assert code == 0
    record = json.loads(out)
    assert record["sweep"] == "failing"
    assert record["points"] == 2
    assert record["failed_points"] == 1
    assert record["files"] == [str(out_dir / "failing.nc"), str(out_dir / "failing.csv")]
    (failure,) = record["failures"]
    assert failure["point"] == 1
    assert failure["at"] == {"c_p": -1.0}
    assert "controller.gains.c_p: must be >= 0" in failure["error"]
    assert record["units"]["wall_time"] == "s"
    assert "sweep 'failing': 2 points" in err  # the log line and the progress bar go to stderr
    assert "run/s" in err


def test_output_of_the_work_goes_to_stderr_at_the_descriptor():
    code = (
        "import os, sys\n"
        "from antagonist.cli.common import stdout_to_stderr\n"
        "with stdout_to_stderr():\n"
        "    print('from python')\n"
        "    os.write(1, b'from C\\n')\n"
        "print('after')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout == "after\n"
    assert proc.stderr == "from python\nfrom C\n"


def test_reproduce_json_stdout_is_one_document(tmp_path):
    out_dir = tmp_path / "out"
    argv = ["reproduce", "--json", "--no-reference-check", "--params", "paper", "--paper-only", "--out", str(out_dir)]
    proc = subprocess.run([sys.executable, "-c", CLI_ENV_CODE, *argv], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    record = json.loads(proc.stdout)
    assert record["out"] == str(out_dir)
    assert (out_dir / "REPORT.md").is_file()
    assert "Fig. 2a" in proc.stderr  # the progress lines
