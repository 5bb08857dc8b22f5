"""Sweeps over arm scenarios: the single runs' summaries bit for bit, refused files, resume."""

import matplotlib.image as mpimg
import numpy as np
import pytest
import xarray as xr

from antagonist.cli import main
from antagonist.engine.arm_results import ArmScenarioResult
from antagonist.errors import ValidationError
from antagonist.experiments.sweep import load_sweep, run_sweep
from antagonist.scenario.arm import arm_scenario_from_dict, read_arm_scenario
from antagonist.scenario.bundled import bundled_scenario, bundled_sweeps
from antagonist.scenario.core import read_scenario_file, with_changes

ARM = """
[sweep]
name = "arm-small"
base = "arm-reach"
chunk_size = 2
figure = "arm-coactivation"
metrics = ["max_deviation", "final_hand_error", "max_hand_speed", "mean_coactivation"{extra}]

[[axes]]
name = "stiffness"
path = "{path}"
unit = "Nm/rad"
values = [1.0, 2.5]

[[axes]]
name = "field"
path = "arm.field.curl"
unit = "N s/m"
values = [0.0, 13.0]
"""


def write(tmp_path, path="arm.controller.stiffness", extra=""):
    file = tmp_path / "arm-small.toml"
    file.write_text(ARM.replace("{path}", path).replace("{extra}", extra))
    return file


@pytest.fixture(scope="module")
def arm_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("arm-sweep")
    outcome = run_sweep(load_sweep(write(out)), out / "out", workers=1, progress=False)
    return outcome, out / "out"


def _single(tmp_path, name, stiffness):
    """The single run of the shipped scenario file ``name`` with its K*_CNS line edited."""
    text = bundled_scenario(name).read_text()
    assert text.count("stiffness = 1.0 ") == 1
    file = tmp_path / f"{name}-{stiffness}.toml"
    file.write_text(text.replace("stiffness = 1.0 ", f"stiffness = {stiffness!r} "))
    return ArmScenarioResult.of(read_arm_scenario(file))


def test_metrics_equal_the_single_runs_bit_for_bit(arm_dataset, tmp_path):
    outcome, out = arm_dataset
    ds = xr.load_dataset(out / "arm-small.nc")
    assert outcome.failed_points == 0
    assert outcome.ran_tasks == 2
    assert list(ds["error"].values.ravel()) == [""] * 4
    assert ds["max_deviation"].attrs["units"] == "m"
    assert ds["max_hand_speed"].attrs["units"] == "m/s"
    for k in (1.0, 2.5):
        for b, name in ((0.0, "arm-reach"), (13.0, "arm-reach-curl")):
            run = _single(tmp_path, name, k)
            summary, point = run.summary(), ds.sel(stiffness=k, field=b)
            for metric in ("max_deviation", "final_hand_error", "max_hand_speed"):
                assert float(point[metric]) == summary[metric], (k, b, metric)
            act = run.run.activations
            pairs = [np.minimum(act[:, 2 * i], act[:, 2 * i + 1]).mean() for i in range(3)]
            assert float(point["mean_coactivation"]) == float(np.mean(pairs))
    # The shipped pair: K*_CNS = 1 Nm/rad is arm-reach and arm-reach-curl themselves.
    free = ArmScenarioResult.of(read_arm_scenario("arm-reach")).summary()
    curl = ArmScenarioResult.of(read_arm_scenario("arm-reach-curl")).summary()
    assert float(ds["max_deviation"].sel(stiffness=1.0, field=0.0)) == free["max_deviation"]
    assert float(ds["max_deviation"].sel(stiffness=1.0, field=13.0)) == curl["max_deviation"]
    assert curl["max_deviation"] > 2 * free["max_deviation"]  # the field pushes the hand off the line
    img = mpimg.imread(out / "arm-small.png")
    assert np.mean(np.any(np.abs(img[..., :3] - img[0, 0, :3]) > 0.1, axis=-1)) > 0.02
    csv = (out / "arm-small.csv").read_text().splitlines()
    assert csv[0] == "stiffness,field,max_deviation,final_hand_error,max_hand_speed,mean_coactivation,error"
    assert len(csv) == 5


def test_resume_after_ctrl_c_gives_the_same_dataset(arm_dataset, tmp_path):
    reference = xr.load_dataset(arm_dataset[1] / "arm-small.nc")
    spec = load_sweep(write(tmp_path))

    def interrupt(_index):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path / "out", workers=1, progress=False, on_task=interrupt)
    assert len(list((tmp_path / "out" / "arm-small.checkpoints").glob("task-*.json"))) == 1
    outcome = run_sweep(spec, tmp_path / "out", workers=1, progress=False, resume=True, figure=False)
    assert (outcome.resumed_tasks, outcome.ran_tasks) == (1, 1)
    xr.testing.assert_identical(outcome.dataset, reference)


@pytest.mark.parametrize(
    ("path", "extra", "message"),
    [
        ("arm.controller.stiffnes", "", "axes[0] (stiffness): arm.controller.stiffnes: unknown key"),
        ("arm.controler.stiffness", "", "axes[0] (stiffness): arm.controler: unknown key"),
        ("arm.controller.stiffness", ', "settling_time"', "unknown metric 'settling_time'; known: final_hand_error"),
        ("arm.controller.stiffness", ', { metric = "max_deviation", window = [0.0, 1.0], name = "d" }',
         "sweep.metrics[4].window: arm metrics take the whole run"),
    ],
)  # fmt: skip
def test_bad_arm_sweeps_are_refused_naming_the_key(tmp_path, capsys, path, extra, message):
    file = write(tmp_path, path, extra)
    assert main(["sweep", str(file), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_a_bad_value_is_a_failed_point_and_the_sweep_goes_on(tmp_path):
    file = write(tmp_path)
    file.write_text(file.read_text().replace("values = [0.0, 13.0]", "values = [13.0, 20000.0]"))
    outcome = run_sweep(load_sweep(file), tmp_path / "out", workers=1, progress=False, figure=False)
    ds = outcome.dataset
    assert outcome.failed_points == 2
    assert str(ds["error"].sel(stiffness=1.0, field=20000.0).values) == (
        "invalid point: arm.field.curl: must be in [-10000, 10000] [N s/m], got 20000"
    )
    assert np.isnan(ds["max_deviation"].sel(field=20000.0)).all()
    assert np.isfinite(ds["max_deviation"].sel(field=13.0)).all()


def test_the_curl_field_shorthand():
    data = read_scenario_file(bundled_scenario("arm-reach"))
    sc = arm_scenario_from_dict(with_changes(data, {"arm.field.curl": 13.0}))
    assert sc.field == read_arm_scenario("arm-reach-curl").field == ((0.0, 13.0), (-13.0, 0.0))
    both = with_changes(data, {"arm.field.curl": 13.0, "arm.field.matrix": [[0.0, 1.0], [0.0, 0.0]]})
    with pytest.raises(ValidationError, match=r"arm\.field\.matrix: give exactly one of matrix"):
        arm_scenario_from_dict(both)
    with pytest.raises(
        ValidationError, match=r"arm.field.curl: must be in \[-10000, 10000\] \[N s/m\], got 'x' \(not a number\)"
    ):
        arm_scenario_from_dict(with_changes(data, {"arm.field.curl": "x"}))


def test_the_shipped_arm_sweep_reads():
    assert "arm-coactivation" in bundled_sweeps()
    spec = load_sweep(bundled_scenario("arm-reach").parents[1] / "sweeps" / "arm-coactivation.toml")
    assert spec.kind == "arm"
    assert spec.shape == (6, 2)
    assert spec.figure == "arm-coactivation"
    assert spec.axes[0].values == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert spec.axes[1].values == (0.0, 13.0)
