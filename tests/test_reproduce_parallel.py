"""`antagonist reproduce --jobs N`: the steps spread over worker processes change no file.

The session's reproduction (``reproduction_dir`` in conftest.py) runs with the default
jobs, the cores available; one more run here with another number of jobs must write the
same bytes: every CSV, PNG and SVG, and the reports but for the line with the run's time.
The failure tests run single steps, so they take seconds.
"""

import os
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from antagonist.cli import main
from antagonist.cli import reproduce as cli_reproduce
from antagonist.errors import ValidationError
from antagonist.experiments import step_pool
from antagonist.experiments.reproduction import reproduce
from antagonist.experiments.reproduction_steps import COSTS, Step, reproduction_steps, step_cost
from antagonist.experiments.runs import Runs

TIME_LINE = re.compile(rb"\d+\.\d s on this machine")


#: Where the section beyond the paper starts in each report, and where the next one does.
SECTION_MARKS = {"REPORT.md": (b"## Beyond", b"## Run"), "report.html": (b'<h2 id="beyond', b'<h2 id="run"')}


def without_beyond(report: bytes, start: bytes, end: bytes) -> bytes:
    """The report without its section beyond the paper (and that section's entry in the HTML contents)."""
    i = report.index(start)
    report = report[:i] + report[report.index(end, i) :]
    return re.sub(rb'<li><a href="#beyond-the-paper">.*?</ul></li>', b"", report, flags=re.S)


def files(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def without_time(data: bytes) -> bytes:
    """The report with its run's wall time (the one number that differs between runs) blanked."""
    masked, n = TIME_LINE.subn(b"T s on this machine", data)
    assert n == 1, "the report states its run's time once"
    return masked


def complete(path: Path) -> bool:
    data = path.read_bytes()
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82")
    if path.suffix == ".svg":
        return ET.fromstring(data).tag.endswith("svg")
    lines = data.decode().splitlines()
    return len(lines) > 1 and len({line.count(",") for line in lines}) == 1


def test_the_files_do_not_depend_on_the_number_of_jobs(reproduction_dir, tmp_path, capsys):
    """The paper's part (``--paper-only``) with the other number of jobs; the section beyond the
    paper is more steps of the same pool (its files and progress lines: test_reproduce)."""
    shared_jobs = cli_reproduce.available_cores()  # what the session's run used
    jobs = 1 if shared_jobs > 1 else 2  # the other way: one run serial, one parallel
    assert main(["reproduce", "--paper-only", "--out", str(tmp_path), "--jobs", str(jobs)]) == 0
    err = capsys.readouterr().err.splitlines()
    here, shared = files(tmp_path), files(reproduction_dir)
    assert set(here) < set(shared)
    assert len(here) == 83
    for name in here:
        if name in SECTION_MARKS:
            paper_part = without_beyond(without_time(shared[name]), *SECTION_MARKS[name])
            assert without_time(here[name]) == paper_part, name
        else:
            assert here[name] == shared[name], name
    # One progress line per step, in the report's order, whichever process ran it.
    steps = reproduction_steps(("paper", "calibrated"), beyond=False)
    assert len(err) == len(steps) + 1
    for i, (line, step) in enumerate(zip(err, steps, strict=False), 1):
        assert line.startswith(f"[{i:2d}/{len(steps)}] {step.label} "), line
    assert err[-1].startswith(f"wrote 83 files to {tmp_path} in ")


def test_a_failed_step_in_a_worker_stops_the_run_and_keeps_the_steps_before_it(tmp_path):
    # The reference check is the costliest kind, so the worker takes it first; its label
    # is wrong, so it fails there. This process runs Fig. 2a and Fig. 2b meanwhile.
    steps = [
        Step("Fig. 2a (paper)", "fig2a", ("paper",)),
        Step("a step that fails", "reference", ("Fig. 99",)),
        Step("Fig. 2b (paper)", "fig2b", ("paper",)),
    ]
    assert max(steps, key=step_cost) is steps[1]
    (tmp_path / "figures").mkdir()
    lines = []
    with pytest.raises(ValueError, match=re.escape("label must be one of Fig. 3c, Fig. 7, got 'Fig. 99'")):
        step_pool.run_steps(steps, tmp_path, Runs(("paper",)), 2, lines.append)
    # Fig. 2a was done before the failed step: moved into place. Fig. 2b, after it: not.
    assert sorted(files(tmp_path)) == ["figures/fig2a-paper.csv", "figures/fig2a-paper.png", "figures/fig2a-paper.svg"]
    assert all(complete(p) for p in (tmp_path / "figures").iterdir())
    assert os.listdir(tmp_path) == ["figures"]  # the staging folder is gone
    assert len(lines) == 1
    assert lines[0].startswith("[ 1/3] Fig. 2a (paper) ")


def started_processes():
    """The processes of the pool start_workers started last (spawned by its first tasks)."""
    pool = step_pool._started[-1][0]
    deadline = time.monotonic() + 60
    while len(pool._processes) < step_pool._started[-1][1] and time.monotonic() < deadline:
        time.sleep(0.05)
    return list(pool._processes.values())


def test_workers_started_early_are_the_ones_the_run_takes(tmp_path):
    step_pool.start_workers(1)
    processes = started_processes()
    assert len(processes) == 1
    assert processes[0].is_alive()
    steps = [Step("Fig. 2a (paper)", "fig2a", ("paper",)), Step("Fig. 2b (paper)", "fig2b", ("paper",))]
    (tmp_path / "figures").mkdir()
    lines = []
    step_pool.run_steps(steps, tmp_path, Runs(("paper",)), 2, lines.append)
    assert step_pool._started == []
    processes[0].join(timeout=30)
    # The run's pool was this one: the run ended it as it ends its own, the worker exiting
    # of itself (a pool the run had not taken would have been terminated: SIGTERM).
    assert processes[0].exitcode == 0
    assert [line.split("  ")[0] for line in lines] == ["[ 1/2] Fig. 2a (paper)", "[ 2/2] Fig. 2b (paper)"]
    assert len(files(tmp_path)) == 6


def test_too_few_workers_started_early_are_replaced(tmp_path):
    step_pool.start_workers(1)
    early = started_processes()
    steps = [Step(f"Fig. 2{x} ({p})", f"fig2{x}", (p,)) for p in ("paper", "calibrated") for x in "ab"][:3]
    (tmp_path / "figures").mkdir()
    lines = []
    step_pool.run_steps(steps, tmp_path, Runs(("paper", "calibrated")), 3, lines.append)  # needs 2 workers
    early[0].join(timeout=30)
    assert early[0].exitcode == -signal.SIGTERM  # ended, not used
    assert step_pool._started == []
    assert len(lines) == 3
    assert len(files(tmp_path)) == 9


def test_workers_started_early_end_when_started_again_or_discarded():
    step_pool.start_workers(1)
    first = started_processes()
    step_pool.start_workers(2)  # a second start ends the first workers
    second = started_processes()
    assert len(second) == 2
    step_pool.discard_workers()
    assert step_pool._started == []
    for process in first + second:
        process.join(timeout=30)
        assert process.exitcode == -signal.SIGTERM


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="sends Ctrl-C to a process group")
def test_ctrl_c_stops_the_workers_and_leaves_complete_files_only(tmp_path):
    out = tmp_path / "out"
    command = ["reproduce", "--params", "paper", "--paper-only", "--jobs", "2", "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "antagonist", *command],
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own group: Ctrl-C goes to it and its workers, as in a terminal
    )
    try:
        first = proc.stderr.readline()  # the first step is done: the worker is running or starting
        assert first.startswith("[ 1/"), first
        group = set(subprocess.run(["pgrep", "-g", str(proc.pid)], capture_output=True, text=True).stdout.split())
        assert len(group) >= 2  # this process and its worker (and multiprocessing's resource tracker)
        os.killpg(proc.pid, signal.SIGINT)
        rest = proc.stderr.read()
        assert proc.wait(timeout=60) == 130
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    lines = rest.splitlines()
    assert lines[-1] == "interrupted"  # one line; no worker printed a traceback
    assert all(line.startswith("[") for line in lines[:-1]), rest
    names = sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))
    assert not [n for n in names if ".staging-" in n or n.endswith(".part")], names
    assert all(complete(out / n) for n in names if "." in n)
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{pid}").exists() and not _zombie(pid) for pid in group) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in group if Path(f"/proc/{pid}").exists() and not _zombie(pid)], "a worker outlived the run"


def _zombie(pid: str) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except OSError:
        return True


@pytest.mark.parametrize("value", ["0", "65", "two", "1.5", "-1"])
def test_bad_jobs_are_refused_in_one_line(tmp_path, capsys, value):
    with pytest.raises(SystemExit) as stop:
        main(["reproduce", "--jobs", value, "--out", str(tmp_path / "out")])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"--jobs: must be an integer in [1, 64], got '{value}'" in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", [0, 65, 2.0, True, "2"])
def test_bad_jobs_are_refused_before_any_work(tmp_path, value):
    with pytest.raises(ValidationError, match=r"--jobs: must be an integer in \[1, 64\]"):
        reproduce(tmp_path / "out", jobs=value)
    assert not (tmp_path / "out").exists()


def test_the_command_line_knows_the_limit_of_jobs():
    assert cli_reproduce.MAX_JOBS == step_pool.MAX_JOBS


def test_every_step_has_a_cost_and_the_costly_ones_go_first():
    steps = reproduction_steps(("paper", "calibrated"))
    assert len(steps) == 37
    assert {s.kind for s in steps} <= set(COSTS)
    assert all(step_cost(s) > 0 for s in steps)
    # The delay stability map (294 linearisations and simulated pulse tests) is the longest step.
    assert max(steps, key=step_cost).label == "beyond: delay stability map"
    steps = reproduction_steps(("paper", "calibrated"), beyond=False)
    assert len(steps) == 30
    by_cost = sorted(steps, key=step_cost, reverse=True)
    # Fig. 7 on the reference engine (solve_ivp between controller samples), then the four
    # Fig. 8 (20 s at 2 kHz, the densest figures).
    assert by_cost[0].label == "reference engine check (Fig. 7)"
    assert {s.kind for s in by_cost[1:5]} == {"fig8"}
