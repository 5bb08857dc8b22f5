"""Sweeps: files, local and Dask runs giving one dataset, checkpoints and resume, the analyses."""

import signal
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest
import xarray as xr

import antagonist as ag
from antagonist.cli import main
from antagonist.experiments.sweep import load_sweep, run_sweep

SMALL = """
[sweep]
name = "small"
base = "fig7"
chunk_size = 2
metrics = ["max_abs_error", { metric = "peak_k_star", window = [1.0, 3.0] }, "effort"]

[set]
duration = 2.0

[[axes]]
name = "amplitude"
path = "loads[0].amplitude"
unit = "Nm"
values = [0.5, 1.5, 2.5]

[[axes]]
name = "k_star_cns"
path = "controller.stiffness.values[0]"
unit = "Nm/rad"
values = {stiffness}
"""


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def reference_dataset(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep-ref")
    spec = load_sweep(write(tmp, SMALL.replace("{stiffness}", "[4.0, 6.0]")))
    return run_sweep(spec, tmp / "out", workers=1, progress=False, figure=False).dataset


def test_dataset_layout(reference_dataset):
    ds = reference_dataset
    assert ds["max_abs_error"].dims == ("amplitude", "k_star_cns")
    assert ds["max_abs_error"].shape == (3, 2)
    np.testing.assert_array_equal(ds["amplitude"].values, [0.5, 1.5, 2.5])
    assert ds["amplitude"].attrs["units"] == "Nm"
    assert ds["peak_k_star"].attrs["units"] == "Nm/rad"
    assert ds["peak_k_star"].attrs["window"] == "[1, 3] s"
    assert all(e == "" for e in ds["error"].values.ravel())
    # A point's metric equals the same run done directly.
    sc = ag.load_scenario(ag.bundled_scenario("fig7"))
    from antagonist.scenario.core import read_scenario_file, scenario_from_dict, with_changes

    base = read_scenario_file(ag.bundled_scenario("fig7"))
    sc = scenario_from_dict(
        with_changes(base, {"duration": 2.0, "loads[0].amplitude": 1.5, "controller.stiffness.values[0]": 6.0})
    )
    res = ag.simulate(sc)
    assert ds["max_abs_error"].sel(amplitude=1.5, k_star_cns=6.0) == np.abs(res.error).max()
    window = (res.time >= 1.0) & (res.time <= 3.0)
    assert ds["peak_k_star"].sel(amplitude=1.5, k_star_cns=6.0) == res.k_star[window].max()


def test_local_processes_and_dask_give_the_same_dataset(tmp_path, reference_dataset):
    distributed = pytest.importorskip("distributed")
    spec = load_sweep(write(tmp_path, SMALL.replace("{stiffness}", "[4.0, 6.0]")))
    local = run_sweep(spec, tmp_path / "local", workers=2, progress=False, figure=False).dataset
    xr.testing.assert_identical(local, reference_dataset)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        on_dask = run_sweep(
            spec, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False, figure=False
        ).dataset
    xr.testing.assert_identical(on_dask, reference_dataset)
    # And what was written to disk reads back the same.
    xr.testing.assert_identical(
        xr.load_dataset(tmp_path / "dask" / "small.nc"), xr.load_dataset(tmp_path / "local" / "small.nc")
    )


def test_resume_after_a_killed_process_gives_the_same_dataset(tmp_path, reference_dataset, capsys):
    # The process kills itself (SIGKILL: no clean-up at all) right after its first task is
    # checkpointed; --resume must run only the rest and end with the uninterrupted dataset.
    path = write(tmp_path, SMALL.replace("{stiffness}", "[4.0, 6.0]"))
    out = tmp_path / "out"
    code = (
        "import os, signal, sys\n"
        "from antagonist.experiments.sweep import load_sweep, run_sweep\n"
        "spec = load_sweep(sys.argv[1])\n"
        "run_sweep(spec, sys.argv[2], workers=1, progress=False,\n"
        "          on_task=lambda k: os.kill(os.getpid(), signal.SIGKILL))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(path), str(out)], capture_output=True, text=True)
    assert proc.returncode == -signal.SIGKILL
    assert len(list((out / "small.checkpoints").glob("task-*.json"))) == 1
    assert not (out / "small.nc").exists()
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--resume", "--quiet"]) == 0
    assert "resumed: 1 task(s) from checkpoints, 2 run now" in capsys.readouterr().out
    xr.testing.assert_identical(xr.load_dataset(out / "small.nc"), reference_dataset)


def test_resume_after_ctrl_c_gives_the_same_dataset(tmp_path, reference_dataset):
    spec = load_sweep(write(tmp_path, SMALL.replace("{stiffness}", "[4.0, 6.0]")))

    def interrupt(_index):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path / "out", workers=2, progress=False, on_task=interrupt)
    assert len(list((tmp_path / "out" / "small.checkpoints").glob("task-*.json"))) >= 1
    outcome = run_sweep(spec, tmp_path / "out", workers=2, progress=False, resume=True, figure=False)
    assert outcome.resumed_tasks >= 1
    xr.testing.assert_identical(outcome.dataset, reference_dataset)


def test_ctrl_c_on_the_command_line(tmp_path, capsys, monkeypatch):
    import antagonist.experiments.sweep

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(antagonist.experiments.sweep, "run_sweep", interrupted)
    assert main(["sweep", str(write(tmp_path, SMALL.replace("{stiffness}", "[4.0]"))), "--out", str(tmp_path)]) == 130
    # Interrupted before any task finished: nothing to resume, and the message says so
    # (tests/test_hardening_sweeps.py checks the --resume advice after a finished task).
    assert "no task had finished" in capsys.readouterr().err


def _interrupted_run(spec, out):
    def interrupt(_index):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, workers=1, progress=False, on_task=interrupt)


def test_resume_refuses_another_sweeps_checkpoints(tmp_path, capsys):
    out = tmp_path / "out"
    _interrupted_run(load_sweep(write(tmp_path, SMALL.replace("{stiffness}", "[4.0, 6.0]"))), out)
    other = write(tmp_path, SMALL.replace("{stiffness}", "[5.0]"))
    assert main(["sweep", str(other), "--out", str(out), "--resume", "--quiet"]) == 2
    assert "belong to another sweep" in capsys.readouterr().err


def test_checkpoints_are_never_discarded_silently(tmp_path, capsys):
    path = write(tmp_path, SMALL.replace("{stiffness}", "[4.0, 6.0]"))
    out = tmp_path / "out"
    _interrupted_run(load_sweep(path), out)
    finished = len(list((out / "small.checkpoints").glob("task-*.json")))
    assert finished >= 1
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--no-figure"]) == 2
    err = capsys.readouterr().err
    assert f"holds {finished} finished task(s) of an interrupted run" in err
    assert "--resume" in err
    assert "--restart" in err
    assert len(list((out / "small.checkpoints").glob("task-*.json"))) == finished  # untouched
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--no-figure", "--restart"]) == 0
    assert "resumed" not in capsys.readouterr().out  # started over
    assert (out / "small.nc").exists()
    assert not (out / "small.checkpoints").exists()  # the dataset holds every point now
    # a second complete run needs no flag
    assert main(["sweep", str(path), "--out", str(out), "--quiet", "--no-figure"]) == 0
    assert main(["sweep", str(path), "--out", str(out), "--resume", "--restart"]) == 2
    assert "--restart: cannot be combined with --resume" in capsys.readouterr().err


def test_failed_points_are_recorded_and_the_sweep_goes_on(tmp_path):
    text = SMALL.replace("{stiffness}", "[4.0]").replace(
        'name = "amplitude"\npath = "loads[0].amplitude"\nunit = "Nm"\nvalues = [0.5, 1.5, 2.5]',
        'name = "c_p"\npath = "controller.gains.c_p"\nvalues = [0.05, 1e6, -1.0]',
    )
    spec = load_sweep(write(tmp_path, text))
    ds = run_sweep(spec, tmp_path / "out", workers=1, progress=False, figure=False).dataset
    errors = ds["error"].values[:, 0]
    assert errors[0] == ""
    assert "diverged at t = " in errors[1]
    assert "invalid point" in errors[2]
    assert "controller.gains.c_p: must be >= 0" in errors[2]
    assert np.isfinite(ds["max_abs_error"].values[0, 0])
    assert np.isnan(ds["max_abs_error"].values[1:, 0]).all()


BAD = [
    (
        "unknown key path",
        SMALL.replace('path = "loads[0].amplitude"', 'path = "loads[3].amplitude"'),
        "axes[0] (amplitude): loads[3]: no such entry (the list has 1)",
    ),
    (
        "misspelt field",
        SMALL.replace('path = "loads[0].amplitude"', 'path = "loads[0].amplitud"'),
        "loads[0].amplitud: unknown key",
    ),
    (
        "empty axis",
        SMALL.replace("values = [0.5, 1.5, 2.5]", "values = []"),
        "axes[0].values: must hold at least one value",
    ),
    (
        "empty range",
        SMALL.replace("values = [0.5, 1.5, 2.5]", "range = { start = 1, stop = 2, num = 0 }"),
        "axes[0].range.num: must be an integer >= 1",
    ),
    ("bad metric", SMALL.replace('"effort"', '"efort"'), "sweep.metrics[2]: unknown metric 'efort'"),
    ("unknown sweep key", SMALL.replace("chunk_size = 2", "chunksize = 2"), "sweep.chunksize: unknown key"),
    (
        "closed-loop metric on an open loop",
        SMALL.replace('base = "fig7"', 'base = "fig3-high"').replace('"max_abs_error", ', ""),
        "sweep.metrics[0]: peak_k_star needs a closed-loop base scenario",
    ),
    (
        "bad window",
        SMALL.replace("window = [1.0, 3.0]", "window = [3.0, 1.0]"),
        "sweep.metrics[1].window: must be [start, stop]",
    ),
    (
        "zip mismatch",
        SMALL.replace("chunk_size = 2", 'chunk_size = 2\nmode = "zip"'),
        "axes: in mode 'zip' every axis must have the same number of values",
    ),
    (
        "linearisation metric on a closed loop",
        SMALL.replace('"effort"', '"damping_ratio_linear"'),
        "sweep.metrics[2]: damping_ratio_linear needs an open-loop base scenario with constant activations",
    ),
    (
        "figure without its axes",
        SMALL.replace("chunk_size = 2", 'chunk_size = 2\nfigure = "adaptive-frequency"'),
        "sweep.figure: figure 'adaptive-frequency' needs a grid over exactly the axes frequency, amplitude; "
        "this sweep has mode 'grid' and axes amplitude, k_star_cns",
    ),
    (
        "figure without its metrics",
        SMALL.replace("chunk_size = 2", 'chunk_size = 2\nfigure = "adaptive-frequency"')
        .replace('name = "k_star_cns"', 'name = "frequency"')
        .replace('path = "controller.stiffness.values[0]"', 'path = "loads[0].frequency"'),
        "sweep.figure: figure 'adaptive-frequency' needs the metrics mean_k_star, rms_error_under_load",
    ),
    ("unknown base", SMALL.replace('base = "fig7"', 'base = "fig9"'), "scenario: no shipped scenario named 'fig9'"),
    ("invalid TOML", "[sweep\nname = 1", "invalid TOML"),
]


@pytest.mark.parametrize(("label", "text", "message"), BAD, ids=[b[0] for b in BAD])
def test_malformed_sweep_files(tmp_path, capsys, label, text, message):
    path = write(tmp_path, text.replace("{stiffness}", "[4.0]"))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_bad_sweep_options(tmp_path, capsys):
    path = write(tmp_path, SMALL.replace("{stiffness}", "[4.0]"))
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(path), "--workers", "0"])
    assert exc.value.code == 2
    assert "--workers: must be an integer in [1, 256], got '0'" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert "sweep file not found" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["adaptive-frequency", "damping-coactivation", "stiffness-range"])
def test_shipped_analyses_run_and_draw(tmp_path, capsys, name):
    assert main(["sweep", name, "--out", str(tmp_path), "--quiet"]) == 0
    ds = xr.load_dataset(tmp_path / f"{name}.nc")
    img = mpimg.imread(tmp_path / f"{name}.png")
    assert np.mean(np.any(np.abs(img[..., :3] - img[0, 0, :3]) > 0.1, axis=-1)) > 0.02
    assert (tmp_path / f"{name}.csv").read_text().count("\n") == ds["error"].size + 1
    if name == "adaptive-frequency":
        # Compliant at low frequency, stiffer at high (Fig. 8's claim, generalised).
        peak = ds["peak_k_star"].sel(amplitude=2.0)
        assert float(peak.sel(frequency=100.0, method="nearest")) > 2 * float(peak.sel(frequency=0.5, method="nearest"))
    elif name == "damping-coactivation":
        zeta = ds["damping_ratio_linear"].sel(params="calibrated")
        assert np.all(np.diff(zeta.values) > 0)  # damping grows with co-activation
        sim = ds["damping_ratio_simulated"].sel(params="calibrated", a1=1.0)
        assert float(sim) == pytest.approx(float(zeta.sel(a1=1.0)), abs=0.1)
    else:
        assert np.all(ds["k_max_reachable"] >= ds["k_min_reachable"]) or np.isnan(ds["k_max_reachable"]).any()
        assert np.isfinite(ds["k_max_reachable"].sel(load_force=0.0, alpha_star=-0.4, method="nearest"))
