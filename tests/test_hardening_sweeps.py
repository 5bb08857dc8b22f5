"""Hostile sweeps, checkpoints, scheduler addresses and killed runs.

Every refusal is one line on stderr naming the field or argument, exit 2, before anything
is computed or written; every checkpoint that does not verify is named on stderr and run
again, never merged; worker processes die with their parent.
"""

import contextlib
import dataclasses
import errno
import hashlib
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import xarray as xr

from antagonist.cli import main
from antagonist.cli import sweep as cli_sweep
from antagonist.errors import ValidationError
from antagonist.experiments.sweep import checkpoints as checkpoints_module
from antagonist.experiments.sweep import executors, load_sweep, run_sweep
from antagonist.experiments.sweep import spec as spec_module
from antagonist.scenario.bundled import bundled_sweep
from conftest import fail_if_blocked

# Four points of a metric that needs no simulation, one task each: fast, and enough tasks
# to interrupt, corrupt and resume.
STATIC = """
[sweep]
name = "static"
base = "fig3-high"
chunk_size = 1
metrics = ["k_min_reachable"]

[set]
"activation.a2" = 0.5

[[axes]]
name = "alpha_star"
path = "activation.alpha_star"
unit = "rad"
values = [-0.4, -0.2, 0.0, 0.2]
"""
QUIET = ["--quiet", "--no-figure", "--workers", "1"]


@pytest.fixture(autouse=True)
def no_hang():
    """Fail (instead of hanging the suite) if a test blocks for more than 120 s."""
    with fail_if_blocked(120):
        yield


def write(tmp_path, text, name="s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def snapshot(folder: Path) -> dict:
    """Every file under ``folder`` with its bytes (symlinks and special files by kind)."""
    if not os.path.lexists(folder):
        return {}
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in files + dirs:
            p = Path(root) / name
            out[str(p.relative_to(folder))] = p.read_bytes() if p.is_file() and not p.is_symlink() else "special"
    return out


def cli(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return code, captured.out, captured.err


def refused(capsys, argv, fragment, out, code=2):
    """Exit ``code``, one line on stderr holding ``fragment``, ``out`` unchanged."""
    before = snapshot(out)
    started = time.perf_counter()
    got, _, err = cli(capsys, [*argv, "--out", str(out)])
    assert got == code, err
    assert fragment in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert snapshot(out) == before
    assert time.perf_counter() - started < 20
    return err


@pytest.fixture(scope="module")
def static(tmp_path_factory):
    """The sweep file and the dataset of an uninterrupted run."""
    tmp = tmp_path_factory.mktemp("static")
    path = write(tmp, STATIC)
    dataset = run_sweep(load_sweep(path), tmp / "reference", workers=1, progress=False, figure=False).dataset
    return path, dataset


def interrupted(path: Path, out: Path, after: int = 2) -> Path:
    """Run the sweep in ``path`` until ``after`` tasks are checkpointed; the checkpoint folder."""
    count = []

    def stop(_index):
        count.append(1)
        if len(count) == after:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(load_sweep(path), out, workers=1, progress=False, on_task=stop)
    folder = out / "static.checkpoints"
    assert sorted(p.name for p in folder.iterdir()) == ["manifest.json", "task-000000.json", "task-000001.json"]
    return folder


def checksum(body: dict) -> str:
    """The checksum of a checkpoint, as docs/sweeps.md defines it."""
    text = json.dumps({k: v for k, v in body.items() if k != "sha256"}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def forged(**changes):
    """A mutation that edits a task file's record and recomputes its checksum."""

    def mutate(file: Path):
        body = json.loads(file.read_text())
        body.update(changes)
        body["sha256"] = checksum(body)
        file.write_text(json.dumps(body))

    return mutate


def edited_value(file: Path):
    body = json.loads(file.read_text())
    body["values"][0][0] = 1e9  # the right shape, a wrong value, the old checksum
    file.write_text(json.dumps(body))


def replaced_by_directory(file: Path):
    file.unlink()
    file.mkdir()


def replaced_by(kind):
    def mutate(file: Path):
        file.unlink()
        if kind == "fifo":
            os.mkfifo(file)
        else:
            file.symlink_to(kind)

    return mutate


# ---------------------------------------------------------------------------- checkpoints

BAD_CHECKPOINTS = [
    ("an empty list", lambda f: f.write_text("[]"), "is not a checkpoint of format 2"),
    (
        "format 1 (no checksum)",
        lambda f: f.write_text(json.dumps({"index": 1, "values": [[1.0]], "errors": [""]})),
        "is not a checkpoint of format 2",
    ),
    ("an edited value", edited_value, "checksum mismatch"),
    ("truncated", lambda f: f.write_bytes(f.read_bytes()[: len(f.read_bytes()) // 2]), "is not valid JSON"),
    ("garbage", lambda f: f.write_bytes(b"\x00\xff garbage \x80" * 20), "is not valid JSON"),
    ("empty", lambda f: f.write_bytes(b""), "is not valid JSON"),
    ("nested 60,000 deep", lambda f: f.write_text("[" * 60_000), "is not valid JSON"),
    ("another task's file", lambda f: f.write_bytes((f.parent / "task-000000.json").read_bytes()), "holds another"),
    ("a forged shape", forged(values=[[1.0, 2.0]]), "has the wrong shape"),
    ("a forged boolean", forged(values=[[True]]), "has the wrong shape"),
    ("a forged message", forged(errors=[3]), "has the wrong shape"),
    ("a forged fingerprint", forged(fingerprint="0" * 16), "belongs to another sweep"),
    ("forged points", forged(points="0" * 16), "holds another task than task 1"),
    ("over the size limit", lambda f: f.write_bytes(b" " * 1_000_000), "is larger than"),
    ("a directory", replaced_by_directory, "is a directory, not a regular file"),
    ("a symlink to /dev/zero", replaced_by("/dev/zero"), "is a character device, not a regular file"),
    ("a FIFO", replaced_by("fifo"), "is a FIFO, not a regular file"),
]


@pytest.mark.parametrize(("label", "mutate", "reason"), BAD_CHECKPOINTS, ids=[b[0] for b in BAD_CHECKPOINTS])
def test_bad_checkpoints_are_reported_and_rerun(tmp_path, capsys, static, label, mutate, reason):
    path, reference = static
    out = tmp_path / "out"
    folder = interrupted(path, out)
    mutate(folder / "task-000001.json")
    code, stdout, err = cli(capsys, ["sweep", str(path), "--out", str(out), "--resume", *QUIET])
    assert code == 0, err
    [line] = err.strip().splitlines()
    assert line.startswith(f"checkpoint static.checkpoints/task-000001.json: {reason}")
    assert line.endswith("; re-running it")
    assert "resumed: 1 task(s) from checkpoints, 3 run now" in stdout
    xr.testing.assert_identical(xr.load_dataset(out / "static.nc"), reference)


def test_a_file_that_is_no_task_is_removed(tmp_path, capsys, static):
    path, reference = static
    out = tmp_path / "out"
    folder = interrupted(path, out)
    (folder / "task-000099.json").write_text("{}")
    (folder / "task-000001.json.12345.part").write_text('{"half": ')  # a write torn by a kill
    code, stdout, err = cli(capsys, ["sweep", str(path), "--out", str(out), "--resume", *QUIET])
    assert code == 0
    assert err.strip() == (
        "checkpoint static.checkpoints/task-000099.json: is not a task of this sweep (it has 4); removing it"
    )
    assert "resumed: 2 task(s) from checkpoints, 2 run now" in stdout
    xr.testing.assert_identical(xr.load_dataset(out / "static.nc"), reference)


BAD_MANIFESTS = [
    ("an empty list", lambda f: f.write_text("[]"), "is not a JSON object"),
    ("garbage", lambda f: f.write_bytes(b"\xff\xfe{{{"), "is not valid JSON"),
    ("missing", lambda f: f.unlink(), "is missing"),
    (
        "format 1",
        lambda f: f.write_text(json.dumps({"sweep": "static", "fingerprint": "x", "tasks": 4})),
        "is of checkpoint format 1; this version reads format 2 only",
    ),
    ("a FIFO", replaced_by("fifo"), "is a FIFO"),
    ("nested deep", lambda f: f.write_text("{" * 50_000), "is not valid JSON"),
]


@pytest.mark.parametrize(("label", "mutate", "problem"), BAD_MANIFESTS, ids=[b[0] for b in BAD_MANIFESTS])
def test_bad_manifests_are_refused_with_advice(tmp_path, capsys, static, label, mutate, problem):
    path, reference = static
    out = tmp_path / "out"
    folder = interrupted(path, out)
    mutate(folder / "manifest.json")
    err = refused(capsys, ["sweep", str(path), "--resume", *QUIET], problem, out)
    assert "checkpoint manifest static.checkpoints/manifest.json: " in err
    assert err.strip().endswith("discard the checkpoints with --restart")
    assert cli(capsys, ["sweep", str(path), "--out", str(out), "--restart", *QUIET])[0] == 0
    xr.testing.assert_identical(xr.load_dataset(out / "static.nc"), reference)


def test_a_run_stopped_before_its_first_task_leaves_nothing_in_the_way(tmp_path, capsys, static):
    # Before, the manifest was written first: a run that failed to connect left it, and the
    # next plain run refused ("holds 0 finished task(s) ... --resume"). Now nothing is written
    # before a task finishes, and a folder with no finished task is simply replaced.
    path, _ = static
    out = tmp_path / "out"
    (out / "static.checkpoints").mkdir(parents=True)
    (out / "static.checkpoints" / "manifest.json").write_text('{"sweep": "static"}')
    assert cli(capsys, ["sweep", str(path), "--out", str(out), *QUIET])[0] == 0
    assert not (out / "static.checkpoints").exists()


def test_checkpoints_in_the_way(tmp_path, capsys, static):
    path, _ = static
    out = tmp_path / "out"
    out.mkdir()
    (out / "static.checkpoints").write_text("not a folder")
    refused(capsys, ["sweep", str(path), *QUIET], "is in the way of the sweep's checkpoints: not a directory", out)
    refused(capsys, ["sweep", str(path), "--restart", *QUIET], "is in the way", out)  # --restart deletes no file


def test_a_full_disk_while_checkpointing_leaves_no_partial_file(tmp_path, capsys, static, monkeypatch):
    path, reference = static
    out = tmp_path / "out"
    real_write = os.write

    def write_until_full(fd, data):
        if os.readlink(f"/proc/self/fd/{fd}").endswith(".part") and "task-000001.json" in os.readlink(
            f"/proc/self/fd/{fd}"
        ):
            real_write(fd, bytes(data)[: len(data) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, data)

    monkeypatch.setattr(checkpoints_module.os, "write", write_until_full)
    code, _, err = cli(capsys, ["sweep", str(path), "--out", str(out), *QUIET])
    monkeypatch.undo()
    assert code == 1
    assert err.strip() == (
        "antagonist sweep: error: checkpoint static.checkpoints/task-000001.json: cannot write it "
        "(No space left on device); the tasks checkpointed before are kept: continue with --resume"
    )
    assert sorted(p.name for p in (out / "static.checkpoints").iterdir()) == ["manifest.json", "task-000000.json"]
    code, stdout, err = cli(capsys, ["sweep", str(path), "--out", str(out), "--resume", *QUIET])
    assert code == 0
    assert err == ""
    assert "resumed: 1 task(s) from checkpoints, 3 run now" in stdout
    xr.testing.assert_identical(xr.load_dataset(out / "static.nc"), reference)


def test_resume_and_restart_together_write_nothing(tmp_path, capsys, static):
    refused(capsys, ["sweep", str(static[0]), "--resume", "--restart"], "--restart: cannot be combined", tmp_path / "o")


# ---------------------------------------------------------------------------- sweep files


def replace(old, new):
    assert old in STATIC, old
    return STATIC.replace(old, new)


TWO_AXES = STATIC + '\n[[axes]]\nname = "a1"\npath = "activation.a1"\nvalues = [0.5, 1.0]\n'
BAD_SWEEPS = [
    # the reported ones
    (
        "a metric given as a list",
        replace('["k_min_reachable"]', "[{metric = [1, 2]}]"),
        "sweep.metrics[0].metric: must be",
    ),
    (
        "range.num = 1e9",
        replace("values = [-0.4, -0.2, 0.0, 0.2]", "range = { start = -0.4, stop = 0.2, num = 1e9 }"),
        "axes[0].range.num: must be an integer >= 1",
    ),
    (
        "range.num = 10**9",
        replace("values = [-0.4, -0.2, 0.0, 0.2]", "range = { start = -0.4, stop = 0.2, num = 1000000000 }"),
        "axes[0].range.num: is 1,000,000,000: the sweep would have more than 1,000,000 points",
    ),
    (
        "a 31623 x 31623 grid",
        replace("values = [-0.4, -0.2, 0.0, 0.2]", "range = { start = -0.4, stop = 0.2, num = 31623 }")
        + '[[axes]]\nname = "a1"\npath = "activation.a1"\nrange = { start = 0.1, stop = 1.0, num = 31623 }\n',
        "axes[1].range.num: is 31,623: the sweep would have more than 1,000,000 points, the limit "
        "(raise it with --max-points)",
    ),
    ("a NUL in the name", replace('name = "static"', 'name = "a\\u0000b"'), "sweep.name: must be a file-name-like"),
    ("name = '..'", replace('name = "static"', 'name = ".."'), "sweep.name: must be a file-name-like word"),
    ("a name of 300 characters", replace('name = "static"', f'name = "{"n" * 300}"'), "at most 100 characters"),
    (
        "two axes with the same path",
        STATIC + '\n[[axes]]\nname = "again"\npath = "activation.alpha_star"\nvalues = [0.1]\n',
        "axes[1].path (again): sets 'activation.alpha_star', which axes[0].path (alpha_star) sets too",
    ),
    # more
    ("name = '.'", replace('name = "static"', 'name = "."'), "sweep.name: must be"),
    ("a hidden name", replace('name = "static"', 'name = ".static"'), "sweep.name: must be"),
    ("a name with a slash", replace('name = "static"', 'name = "a/b"'), "sweep.name: must be"),
    ("a name that is a number", replace('name = "static"', "name = 7"), "sweep.name: must be"),
    (
        "a path in [set] and on an axis",
        replace('"activation.a2" = 0.5', '"activation.a2" = 0.5\n"activation.alpha_star" = -0.4'),
        "axes[0].path (alpha_star): sets 'activation.alpha_star', which set.activation.alpha_star sets too",
    ),
    (
        "one axis with a path twice",
        replace('path = "activation.alpha_star"', 'paths = ["activation.alpha_star", "activation.alpha_star"]'),
        "axes[0].paths[1] (alpha_star): sets 'activation.alpha_star', which axes[0].paths[0] (alpha_star)",
    ),
    (
        "a table set after a key in it",
        replace('base = "fig3-high"', 'base = "fig7"')
        .replace('"activation.a2" = 0.5', '"controller.gains.c_s" = 100.0')
        .replace('path = "activation.alpha_star"', 'path = "controller.gains"')
        .replace("values = [-0.4, -0.2, 0.0, 0.2]", 'values = ["paper", "sample-sum"]')
        .replace('["k_min_reachable"]', '["max_abs_error"]'),
        "axes[0].path (alpha_star): sets 'controller.gains' as a whole, which would undo set.controller.gains.c_s "
        "setting 'controller.gains.c_s'",
    ),
    ("seed = -1", replace("chunk_size = 1", "chunk_size = 1\nseed = -1"), "sweep.seed: must be an integer >= 0"),
    (
        "chunk_size = 0",
        replace("chunk_size = 1", "chunk_size = 0"),
        "sweep.chunk_size: must be an integer in [1, 10000]",
    ),
    ("chunk_size = 10**6", replace("chunk_size = 1", "chunk_size = 1000000"), "sweep.chunk_size: must be"),
    ("chunk_size = true", replace("chunk_size = 1", "chunk_size = true"), "sweep.chunk_size: must be"),
    ("a window to inf", replace("chunk_size = 1", "chunk_size = 1\nwindow = [0.0, inf]"), "sweep.window: must be"),
    ("a window from nan", replace("chunk_size = 1", "chunk_size = 1\nwindow = [nan, 1.0]"), "sweep.window: must be"),
    ("a window of booleans", replace("chunk_size = 1", "chunk_size = 1\nwindow = [false, true]"), "sweep.window"),
    ("an axis named 'error'", replace('name = "alpha_star"', 'name = "error"'), "axes[0].name: 'error' is reserved"),
    ("an axis named 'point'", replace('name = "alpha_star"', 'name = "point"'), "axes[0].name: 'point' is reserved"),
    (
        "an axis named as a metric",
        replace('name = "alpha_star"', 'name = "k_min_reachable"'),
        "axes[0].name: 'k_min_reachable' is also a metric's name",
    ),
    ("a non-ASCII axis name", replace('name = "alpha_star"', 'name = "α"'), "axes[0].name: must be an identifier"),
    (
        "a metric name of 200 characters",
        replace('["k_min_reachable"]', f'[{{metric = "k_min_reachable", name = "{"m" * 200}"}}]'),
        "sweep.metrics[0].name: must be an identifier-like name of at most 100 characters",
    ),
    (
        "a description with a NUL",
        replace("chunk_size = 1", 'chunk_size = 1\ndescription = "a\\u0000"'),
        "sweep.description",
    ),
    ("a unit that is a table", replace('unit = "rad"', "unit = { a = 1 }"), "axes[0].unit: must be a string"),
    ("a unit with a newline", replace('unit = "rad"', 'unit = "r\\nad"'), "axes[0].unit: must be at most 100"),
    (
        "a string value with a newline",
        replace('path = "activation.alpha_star"', 'path = "params.preset"').replace(
            "values = [-0.4, -0.2, 0.0, 0.2]", 'values = ["paper", "cal\\nibrated"]'
        ),
        "axes[0].values[1]: must be",
    ),
    ("33 axes", STATIC + '\n[[axes]]\npath = "activation.a1"\nvalues = [0.5]\n' * 32, "axes: must list 1 to 32 axes"),
    (
        "65 metrics",
        replace(
            '["k_min_reachable"]',
            "[" + ", ".join(f'{{metric = "k_min_reachable", name = "m{i}"}}' for i in range(65)) + "]",
        ),
        "sweep.metrics: must list 1 to 64 metrics",
    ),
    (
        "33 paths on an axis",
        replace('path = "activation.alpha_star"', "paths = [" + ", ".join(['"duration"'] * 33) + "]"),
        "axes[0].paths: must be 1 to 32 key paths",
    ),
    (
        "a range whose step overflows",
        replace("values = [-0.4, -0.2, 0.0, 0.2]", "range = { start = -1.7e308, stop = 1.7e308, num = 3 }"),
        "axes[0].range: gives values that are not finite",
    ),
    (
        "random.n too large",
        replace("values = [-0.4, -0.2, 0.0, 0.2]", "random = { low = 0.0, high = 0.1, n = 2000000 }"),
        "axes[0].random.n: is 2,000,000",
    ),
    (
        "an axis path of 600 characters",
        replace('path = "activation.alpha_star"', f'path = "{"p" * 600}"'),
        "is longer than 500",
    ),
    (
        "an axis path of 40 parts",
        replace('path = "activation.alpha_star"', 'path = "' + ".".join(["p"] * 40) + '"'),
        "has 40 parts; a key path has at most 32",
    ),
    (
        "mode as a table",
        replace("chunk_size = 1", "chunk_size = 1\nmode = { a = 1 }"),
        "sweep.mode: must be 'grid' or 'zip'",
    ),
    ("figure as a list", replace("chunk_size = 1", "chunk_size = 1\nfigure = [1]"), "sweep.figure: unknown figure [1]"),
    ("a metric table without metric", replace('["k_min_reachable"]', '[{name = "x"}]'), "sweep.metrics[0]: must be"),
]


@pytest.mark.parametrize(("label", "text", "fragment"), BAD_SWEEPS, ids=[b[0] for b in BAD_SWEEPS])
def test_bad_sweep_files(tmp_path, capsys, label, text, fragment):
    refused(capsys, ["sweep", str(write(tmp_path, text)), *QUIET], fragment, tmp_path / "out")


def test_a_file_name_that_cannot_name_the_outputs(tmp_path, capsys):
    path = write(tmp_path, replace('name = "static"\n', ""), name="my sweep.toml")
    refused(
        capsys,
        ["sweep", str(path), *QUIET],
        "sweep.name: the file name 'my sweep' cannot name the outputs",
        tmp_path / "o",
    )


def test_max_points(tmp_path, capsys):
    path = write(tmp_path, STATIC)
    refused(capsys, ["sweep", str(path), "--max-points", "3", *QUIET], "axes[0].values: has 4 values", tmp_path / "o")
    assert cli(capsys, ["sweep", str(path), "--max-points", "4", "--out", str(tmp_path / "o"), *QUIET])[0] == 0
    spec = load_sweep(bundled_sweep("fig7-grid-10000"))  # the largest shipped sweep passes the default
    assert (spec.n_points, spec.n_tasks, len(spec.task(39))) == (10_000, 40, 250)
    assert spec.task(39)[-1] == {"loads[0].amplitude": 3.0, "controller.stiffness.values[0]": 12.0}
    assert spec.task(0)[1] == {"loads[0].amplitude": 0.5, "controller.stiffness.values[0]": spec.axes[1].values[1]}


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--max-points", "0"], "--max-points: must be an integer >= 1"),
        (["--max-points", "1e9"], "--max-points: must be an integer >= 1, got '1e9'"),
        (["--workers", "-1"], "--workers: must be an integer in [1, 256], got '-1'"),
        (["--workers", "abc"], "--workers: must be an integer in [1, 256], got 'abc'"),
        (["--workers", "257"], "--workers: must be an integer in [1, 256], got '257'"),
        (["--connect-timeout", "0"], "--connect-timeout: must be a number of seconds in (0, 600]"),
        (["--connect-timeout", "nan"], "--connect-timeout: must be a number of seconds in (0, 600]"),
        (["--connect-timeout", "-1"], "--connect-timeout: must be a number of seconds in (0, 600]"),
        (["--connect-timeout", "1e9"], "--connect-timeout: must be a number of seconds in (0, 600]"),
    ],
)
def test_bad_options(tmp_path, capsys, argv, fragment):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(write(tmp_path, STATIC)), "--out", str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert fragment in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_python_api_limits(tmp_path):
    spec = load_sweep(write(tmp_path, STATIC))
    for kwargs, fragment in [
        ({"workers": 0}, "--workers: must be an integer in [1, 256]"),
        ({"workers": True}, "--workers"),
        ({"scheduler": "nonsense"}, "--scheduler: must look like"),
        ({"scheduler": "tcp://h:1", "connect_timeout": 0}, "--connect-timeout"),
    ]:
        with pytest.raises(ValidationError, match=re.escape(fragment)):
            run_sweep(spec, tmp_path / "o", progress=False, **kwargs)
    with pytest.raises(ValidationError, match="max_points: must be an integer >= 1"):
        load_sweep(write(tmp_path, STATIC), max_points=0)
    with pytest.raises(ValidationError, match=r"sweep\.name: must be a file-name-like word"):
        run_sweep(dataclasses.replace(spec, name=".."), tmp_path / "o", progress=False)
    with pytest.raises(ValidationError, match="--out: must be a directory path without NUL"):
        run_sweep(spec, "o\0", progress=False)
    assert not (tmp_path / "o").exists()
    # the command line's copies of the limits (kept there so that --help does not load numba)
    assert cli_sweep.MAX_POINTS == spec_module.MAX_POINTS
    assert cli_sweep.MAX_WORKERS == executors.MAX_WORKERS
    assert cli_sweep.MAX_CONNECT_TIMEOUT == executors.MAX_CONNECT_TIMEOUT


# ---------------------------------------------------------------------------- the scheduler

GARBAGE = [
    "garbage!!",
    "http://host:8786",
    "tcp://host",
    "tcp://host:0",
    "tcp://host:70000",
    "tcp://:8786",
    "",
    "tcp://a b:1",
    "tcp://host:1/path",
    "inproc://",
    "x" * 400,
]


@pytest.mark.parametrize("address", GARBAGE)
def test_garbage_scheduler_addresses(tmp_path, capsys, static, address):
    refused(capsys, ["sweep", str(static[0]), "--scheduler", address, *QUIET], "--scheduler: ", tmp_path / "out")


@pytest.mark.parametrize(
    "address",
    [
        "tcp://127.0.0.1:8786",
        "tls://[::1]:8786",
        "sched.example.org:8786",
        "ws://h-1.local:1",
        "inproc://10.0.0.1/1234/1",
    ],
)
def test_good_scheduler_addresses(address):
    assert executors.check_scheduler(address) == address


def test_an_unreachable_scheduler(tmp_path, capsys, static):
    out = tmp_path / "out"
    out.mkdir()  # an existing output folder stays as it is: no manifest, no checkpoints
    err = refused(
        capsys,
        ["sweep", str(static[0]), "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1", *QUIET],
        "--scheduler: cannot connect to a Dask scheduler at tcp://127.0.0.1:1 within 1 s",
        out,
    )
    assert "Timed out" in err
    assert cli(capsys, ["sweep", str(static[0]), "--out", str(out), *QUIET])[0] == 0  # nothing in the way


def test_a_server_that_is_not_a_scheduler(tmp_path, capsys, static):
    # Something else listening on the port answers garbage; distributed read a frame length
    # of exabytes from it (a MemoryError). One line, exit 2.
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]

    def answer():
        with server:
            server.settimeout(10)
            try:
                while True:
                    conn, _ = server.accept()
                    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 50)
                    conn.close()
            except OSError:
                pass

    threading.Thread(target=answer, daemon=True).start()
    refused(
        capsys,
        ["sweep", str(static[0]), "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "2", *QUIET],
        f"--scheduler: cannot connect to a Dask scheduler at tcp://127.0.0.1:{port}",
        tmp_path / "out",
    )


# ---------------------------------------------------------------------------- killed processes

KILLABLE = """
[sweep]
name = "killable"
base = "fig7"
chunk_size = 1
metrics = ["max_abs_error"]

[[axes]]
name = "amplitude"
path = "loads[0].amplitude"
range = { start = 0.5, stop = 3.0, num = 2000 }
"""


def children(pid: int) -> set[int]:
    out = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with open(task / "children") as f:
            out |= {int(c) for c in f.read().split()}
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")  # a zombie has ended; only its exit status waits to be read


def wait_gone(pids: set[int], seconds: float) -> set[int]:
    deadline = time.monotonic() + seconds
    while (left := {p for p in pids if alive(p)}) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left


def kill_all(pids):
    for p in pids:
        with contextlib.suppress(ProcessLookupError):
            os.kill(p, signal.SIGKILL)


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc")
def test_workers_die_with_a_killed_parent(tmp_path):
    path = write(tmp_path, KILLABLE)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "antagonist", "sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers: set[int] = set()
    try:
        deadline = time.monotonic() + 90
        while not list(out.glob("killable.checkpoints/task-*.json")):  # the workers run tasks
            assert proc.poll() is None, "the sweep ended"
            assert time.monotonic() < deadline, "the sweep did not start"
            time.sleep(0.1)
        workers = children(proc.pid)
        assert len(workers) >= 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        assert wait_gone(workers, 5) == set()
    finally:
        kill_all(workers)
        if proc.poll() is None:
            proc.kill()


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc")
def test_the_watchdog_without_prctl(tmp_path):
    # Where PR_SET_PDEATHSIG does not exist, a thread in the worker watches its parent.
    worker = (
        "import os, sys, time\n"
        "sys.platform = 'other'\n"
        "from antagonist.experiments.sweep.executors import die_with_parent\n"
        "die_with_parent(os.getppid())\n"
        "print('ready', flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = (
        "import subprocess, sys, time\n"
        f"child = subprocess.Popen([sys.executable, '-c', {worker!r}], stdout=subprocess.PIPE, text=True)\n"
        "assert child.stdout.readline() == 'ready\\n'\n"
        "print(child.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", parent], stdout=subprocess.PIPE, text=True)
    child = None
    try:
        child = int(proc.stdout.readline())
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        assert wait_gone({child}, 5) == set()
    finally:
        if child is not None:
            kill_all({child})
        proc.kill()
        proc.wait()
        proc.stdout.close()


# ---------------------------------------------------------------------------- found by a hostile tester


def test_a_scheduler_that_accepts_and_never_answers(tmp_path, capsys, static):
    # A server that accepts the TCP connection and stays silent kept the Dask handshake
    # waiting for ever, whatever --connect-timeout said. Now: one line, exit 2, in about
    # the timeout, nothing written.
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    port = server.getsockname()[1]
    held = []

    def accept():
        with contextlib.suppress(OSError):
            while True:
                held.append(server.accept()[0])

    threading.Thread(target=accept, daemon=True).start()
    started = time.perf_counter()
    try:
        refused(
            capsys,
            ["sweep", str(static[0]), "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "1", *QUIET],
            f"--scheduler: cannot connect to a Dask scheduler at tcp://127.0.0.1:{port} within 1 s",
            tmp_path / "out",
        )
    finally:
        server.close()
        for conn in held:
            conn.close()
    assert time.perf_counter() - started < 8
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("out", ["", "  "])
def test_an_empty_out_is_refused(tmp_path, capsys, static, monkeypatch, out):
    # '' was taken as the current folder: exit 0 and the outputs written there.
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    code, _, err = cli(capsys, ["sweep", str(static[0]), "--out", out, *QUIET])
    assert code == 2, err
    assert f"--out: must name a folder, got {out!r}" in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert snapshot(tmp_path) == before


def stop_at_first_task(monkeypatch):
    def interrupt(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(executors, "run_task", interrupt)


def test_ctrl_c_before_the_first_task_leaves_no_folder(tmp_path, capsys, static, monkeypatch):
    # It left an empty output folder and said "finished tasks are kept" although none was.
    stop_at_first_task(monkeypatch)
    out = tmp_path / "made" / "out"
    code, _, err = cli(capsys, ["sweep", str(static[0]), "--out", str(out), *QUIET])
    assert code == cli_sweep.EXIT_INTERRUPTED
    assert "no task had finished" in err, err
    assert "--resume" not in err, err
    assert not (tmp_path / "made").exists()


def test_ctrl_c_before_the_first_task_keeps_a_folder_that_was_there(tmp_path, capsys, static, monkeypatch):
    stop_at_first_task(monkeypatch)
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    before = snapshot(out)
    code, _, err = cli(capsys, ["sweep", str(static[0]), "--out", str(out), *QUIET])
    assert code == cli_sweep.EXIT_INTERRUPTED
    assert "no task had finished" in err, err
    assert snapshot(out) == before


def test_ctrl_c_after_a_task_keeps_it_and_says_so(tmp_path, capsys, static, monkeypatch):
    real, calls = executors.run_task, []

    def second_interrupts(*args):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(executors, "run_task", second_interrupts)
    out = tmp_path / "out"
    code, _, err = cli(capsys, ["sweep", str(static[0]), "--out", str(out), *QUIET])
    assert code == cli_sweep.EXIT_INTERRUPTED
    assert "finished tasks are kept: continue with --resume" in err, err
    assert (out / "static.checkpoints" / "task-000000.json").is_file()


def shipped_base_with_duration(tmp_path, duration: str) -> Path:
    text = bundled_base_text()
    assert "duration = 5.0" in text
    return write(tmp_path, text.replace("duration = 5.0", f"duration = {duration}", 1), "base.toml")


def bundled_base_text() -> str:
    from antagonist.scenario.bundled import resolve_file

    return Path(resolve_file("fig3-high", "scenario")).read_text(encoding="utf-8")


AXIS = '\n[[axes]]\npath = "activation.a2"\nvalues = [0.5]\n'


@pytest.mark.parametrize(
    ("label", "head", "fragment"),
    [
        # was "set: duration: ..." although there is no [set] table
        ("invalid base", 'base = "base.toml"', "base (base.toml): duration: must be in (0, 100000] [s], got -1"),
        # was "set: sweep: unknown key"
        ("a sweep as its own base", 'base = "s.toml"', "sweep.base: 's.toml' is a sweep file, not a scenario file"),
    ],
)
def test_misleading_base_errors(tmp_path, capsys, label, head, fragment):
    shipped_base_with_duration(tmp_path, "-1.0")
    path = write(tmp_path, f'[sweep]\nname = "x"\n{head}\nmetrics = ["k_min_reachable"]\n{AXIS}')
    refused(capsys, ["sweep", str(path), *QUIET], fragment, tmp_path / "out")


def test_a_set_error_is_still_blamed_on_set(tmp_path, capsys):
    text = '[sweep]\nbase = "fig3-high"\nmetrics = ["k_min_reachable"]\n[set]\nduration = -1.0\n' + AXIS
    refused(capsys, ["sweep", str(write(tmp_path, text)), *QUIET], "set: duration: must be in", tmp_path / "out")


@pytest.mark.parametrize("bounds", ["low = 1.0, high = 0.0", "low = 0.5, high = 0.5"])
def test_a_random_axis_needs_low_below_high(tmp_path, capsys, bounds):
    text = (
        '[sweep]\nbase = "fig3-high"\nmetrics = ["k_min_reachable"]\n[[axes]]\npath = "activation.a2"\n'
        f"random = {{ {bounds}, n = 3 }}\n"
    )
    refused(
        capsys, ["sweep", str(write(tmp_path, text)), *QUIET], "axes[0].random.low: must be below high", tmp_path / "o"
    )


@pytest.mark.parametrize(
    ("metrics", "fragment"),
    [
        (
            'metrics = [{ metric = "alpha_ptp", window = [10.0, 20.0] }]',
            "sweep.metrics[0].window (alpha_ptp): must overlap",
        ),
        ('window = [6.0, 7.0]\nmetrics = ["alpha_ptp"]', "sweep.window (alpha_ptp): must overlap [0, 5] s"),
        (
            'metrics = [{ metric = "alpha_ptp", window = [-2.0, -1.0], name = "early" }]',
            "sweep.metrics[0].window (early)",
        ),
    ],
)
def test_a_window_outside_the_run_is_refused(tmp_path, capsys, metrics, fragment):
    # It gave NaN metrics at every point, silently.
    text = f'[sweep]\nbase = "fig3-high"\n{metrics}\n{AXIS}'
    refused(capsys, ["sweep", str(write(tmp_path, text)), *QUIET], fragment, tmp_path / "out")


def test_a_window_within_a_longer_duration_of_an_axis_is_accepted(tmp_path):
    text = '[sweep]\nbase = "fig3-high"\nmetrics = [{ metric = "alpha_ptp", window = [6.0, 8.0] }]\n'
    text += '[[axes]]\npath = "duration"\nvalues = [5.0, 10.0]\n'
    assert load_sweep(write(tmp_path, text)).metrics[0].window == (6.0, 8.0)
