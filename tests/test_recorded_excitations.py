"""Excitations from a recorded time series: `[activation] file = "u.csv"`."""

import shutil
from pathlib import Path

import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main
from antagonist.inputs.recorded import read_recorded_excitations
from antagonist.inputs.schedule import ActivationSchedule, activation_kernel
from antagonist.scenario.core import scenario_from_dict

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"

BASE = {
    "name": "recorded",
    "duration": 1.0,
    "params": {
        "preset": "calibrated",
        "activation_dynamics": {"model": "first_order", "tau_act": 0.015, "tau_deact": 0.05},
    },
    "initial": {"alpha": 0.0, "omega": 0.0},
    "output": {"sample_rate": 1000.0},
}


def write_csv(path: Path, header: str, rows) -> Path:
    path.write_text(header + "\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    return path


def recording(rng, n=101, duration=1.0):
    t = np.linspace(0.0, duration, n)
    return t, rng.uniform(0.05, 0.95, n), rng.uniform(0.05, 0.95, n)


def test_a_recorded_file_runs_as_the_same_knots_written_inline(tmp_path, rng):
    t, u1, u2 = recording(rng)
    csv = write_csv(tmp_path / "u.csv", "time,u1,u2", zip(t.tolist(), u1.tolist(), u2.tolist(), strict=True))
    from_file = scenario_from_dict({**BASE, "activation": {"file": str(csv)}})
    inline = scenario_from_dict(
        {**BASE, "activation": {"times": t.tolist(), "a1": u1.tolist(), "a2": u2.tolist(), "interpolation": "linear"}}
    )
    assert from_file.activation == inline.activation  # the file's default interpolation is linear
    a, b = ag.simulate(from_file), ag.simulate(inline)
    assert np.array_equal(a.alpha, b.alpha)
    assert np.array_equal(a.omega, b.omega)
    # the recorded excitations are the samples, interpolated linearly in between
    assert np.allclose(a["u1"], np.interp(a.time, t, u1), rtol=0, atol=1e-12)
    assert np.allclose(a["u2"], np.interp(a.time, t, u2), rtol=0, atol=1e-12)


def test_step_interpolation_holds_each_sample(tmp_path):
    csv = write_csv(tmp_path / "u.csv", "time,a1,a2", [(0.0, 0.2, 0.3), (0.5, 0.6, 0.1)])
    sc = scenario_from_dict({**BASE, "activation": {"file": str(csv), "interpolation": "step"}})
    res = ag.simulate(sc)
    before, after = res.time < 0.5, res.time >= 0.5
    assert np.all(res["u1"][before] == 0.2)
    assert np.all(res["u1"][after] == 0.6)
    assert np.all(res["u2"][before] == 0.3)
    assert np.all(res["u2"][after] == 0.1)


def test_the_file_is_found_beside_the_scenario_file(tmp_path, monkeypatch):
    folder = tmp_path / "study"
    folder.mkdir()
    shutil.copy(EXAMPLES / "recorded-excitation.toml", folder)
    shutil.copy(EXAMPLES / "recorded-excitation.csv", folder)
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    sc = ag.load_scenario(folder / "recorded-excitation.toml")
    table = np.genfromtxt(folder / "recorded-excitation.csv", delimiter=",", names=True)
    assert sc.activation.times == tuple(table["time"])
    assert sc.activation.a2 == tuple(table["u2"])
    res = ag.simulate(sc)
    # the co-contraction (2.0-2.8 s) stiffens the joint above the background's stiffness
    assert res.stiffness[res.time > 2.3].max() > 2 * res.stiffness[(res.time > 1.8) & (res.time < 2.0)].max()


def test_other_column_names_are_mapped(tmp_path):
    csv = write_csv(tmp_path / "emg.csv", "t,biceps,triceps", [(0.0, 0.4, 0.7), (1.0, 0.5, 0.8)])
    schedule = read_recorded_excitations(csv, columns={"time": "t", "a1": "triceps", "a2": "biceps"})
    assert schedule == ActivationSchedule(times=(0.0, 1.0), a1=(0.7, 0.8), a2=(0.4, 0.5), interpolation="linear")


@pytest.mark.parametrize(
    ("header", "rows", "message"),
    [
        ("time,a1,a2", [(0.0, 0.2, 0.3), (0.1, 1.5, 0.3)], "u.csv: row 2, column a1: must be in [0, 1], got 1.5"),
        ("time,a1,a2", [(0.0, 0.2, 0.3), (0.1, 0.2, -0.1)], "u.csv: row 2, column a2: must be in [0, 1], got -0.1"),
        ("time,a1,a2", [(0.0, 0.2, 0.3), (0.0, 0.2, 0.3)], "row 2, column time: times must increase, got 0 after 0"),
        ("time,a1,a2", [(-0.1, 0.2, 0.3)], "row 1, column time: must be >= 0 [s], got -0.1"),
        ("time,a1,a2", [(0.0, "nan", 0.3)], "row 1, column a1: must be finite, got nan"),
        ("time,a1,a2", [(0.0, "high", 0.3)], "row 1, column a1: not a number: 'high'"),
        ("time,a1,a2", [(0.0, 0.2)], "row 1, column a2: not a number: 'nothing'"),
        ("time,a1", [(0.0, 0.2)], "u.csv: no column 'a2' or 'u2' in the header ['time', 'a1']"),
        ("time,a1,a2", [], "u.csv: needs a header line and at least one row of samples"),
    ],
)
def test_bad_recordings_are_refused_naming_file_row_and_column(tmp_path, header, rows, message):
    csv = write_csv(tmp_path / "u.csv", header, rows)
    with pytest.raises(ag.ValidationError) as err:
        scenario_from_dict({**BASE, "activation": {"file": str(csv)}})
    assert err.value.key == "activation.file"
    assert message in err.value.message


@pytest.mark.parametrize(
    ("activation", "key", "message"),
    [
        ({"file": "missing.csv"}, "activation.file", "no such file"),
        ({"file": 3}, "activation.file", "must be the path of a CSV file, got 3"),
        ({"file": "u.csv", "a1": 0.3}, "activation", "a1"),
        ({"file": "u.csv", "interpolation": "cubic"}, "activation.interpolation", "got 'cubic'"),
        ({"file": "u.csv", "columns": {"emg": "x"}}, "activation.columns.emg", "unknown role"),
        ({"file": "u.csv", "columns": "t"}, "activation.columns", "must be a table"),
    ],
)
def test_bad_recorded_keys_are_refused(tmp_path, monkeypatch, activation, key, message):
    monkeypatch.chdir(tmp_path)
    write_csv(tmp_path / "u.csv", "time,a1,a2", [(0.0, 0.2, 0.3)])
    with pytest.raises(ag.ValidationError) as err:
        scenario_from_dict({**BASE, "activation": activation})
    assert err.value.key.startswith(key)
    assert message in str(err.value)


def test_the_command_line_refuses_a_bad_recording_in_one_line(tmp_path, capsys):
    write_csv(tmp_path / "u.csv", "time,a1,a2", [(0.0, 0.2, 0.3), (0.1, 1.2, 0.3)])
    scenario = tmp_path / "s.toml"
    scenario.write_text('duration = 1.0\n[activation]\nfile = "u.csv"\n')
    code = main(["run", str(scenario), "--no-figure", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code != 0
    message = "activation.file: u.csv: row 2, column a1: must be in [0, 1], got 1.2"
    assert err.splitlines() == [f"antagonist run: error: {message}"]
    assert not (tmp_path / "out").exists()


def test_the_knot_lookup_finds_the_interval_of_any_time(rng):
    """The bisection of the schedule kernel against numpy's searchsorted, at knots and between them."""
    times = np.cumsum(rng.uniform(0.001, 0.01, 2000))
    table = np.column_stack([times, rng.uniform(0, 1, times.size), rng.uniform(0, 1, times.size)])
    probes = np.concatenate([times, rng.uniform(-0.01, times[-1] + 0.01, 2000), [0.0, times[0], times[-1]]])
    for t in probes:
        u1, u2 = activation_kernel(t, t, table, True)
        assert u1 == pytest.approx(np.interp(t, times, table[:, 1]), abs=1e-12)
        assert u2 == pytest.approx(np.interp(t, times, table[:, 2]), abs=1e-12)
        i = max(np.searchsorted(times, t, side="right") - 1, 0)
        assert activation_kernel(t, t, table, False) == (table[i, 1], table[i, 2])
