"""``antagonist run`` draws its figure in a second process (antagonist.viz.figure_worker): the same file.

A fresh process of the command line on a machine with two cores leaves the PNG to a worker
and never imports matplotlib itself; a process that has loaded matplotlib draws in place.
The two must write the same bytes. A worker that cannot draw hands the figure back.
"""

import subprocess
import sys

import pytest

from antagonist.viz import figure_worker
from antagonist.viz.figure_worker import FigureWorker

RUN = """
import contextlib, io, json, sys
if sys.argv[2] == "in-process":
    import matplotlib  # loaded here: the figure is drawn in this process
from antagonist.cli.app import main
with contextlib.redirect_stdout(io.StringIO()):
    assert main(["run", sys.argv[3], "--out", sys.argv[1]]) == 0
print(json.dumps({"matplotlib": "matplotlib" in sys.modules}))
"""


def run(out, how, scenario):
    proc = subprocess.run(
        [sys.executable, "-c", RUN, str(out), how, scenario], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    return proc.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("scenario", ["fig3-low", "fig8-activation"])
def test_the_worker_writes_the_png_this_process_would_write(tmp_path, scenario):
    worker, here = tmp_path / "worker", tmp_path / "here"
    loaded = run(worker, "worker", scenario)
    assert run(here, "in-process", scenario) == '{"matplotlib": true}'
    if figure_worker.available_cores() >= 2:
        assert loaded == '{"matplotlib": false}'  # the worker drew it
    for suffix in (".png", ".csv", ".json"):
        assert (worker / f"{scenario}{suffix}").read_bytes() == (here / f"{scenario}{suffix}").read_bytes(), suffix
    assert sorted(p.name for p in worker.iterdir()) == sorted(p.name for p in here.iterdir())


def series(n=50):
    time = [i / n for i in range(n)]
    return {"time": time, "series": {"alpha": time, "stiffness": time}, "limits": (-1.0, 1.0)}


def test_a_worker_that_cannot_write_hands_the_figure_back(tmp_path):
    with FigureWorker() as worker:
        worker.submit("time_series", series(), tmp_path / "no such folder" / "fig.png")
        assert worker.draw_or_none() is None
    assert worker.process.returncode is not None
    assert list(tmp_path.iterdir()) == []


def test_a_worker_that_cannot_draw_hands_the_figure_back(tmp_path):
    with FigureWorker() as worker:
        worker.submit("time_series", {"time": [0.0, 1.0]}, tmp_path / "fig.png")  # no series, no limits
        assert worker.draw_or_none() is None
    assert list(tmp_path.iterdir()) == []


def test_a_worker_draws_and_ends(tmp_path):
    with FigureWorker() as worker:
        worker.submit("time_series", series(), tmp_path / "fig.png")
        assert worker.draw_or_none() == [tmp_path / "fig.png"]
        assert worker.process.returncode == 0
    assert (tmp_path / "fig.png").read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert [p.name for p in tmp_path.iterdir()] == ["fig.png"]  # no temporary file left


def test_a_worker_given_nothing_is_stopped_on_close():
    worker = FigureWorker()
    assert worker.draw_or_none() is None  # nothing submitted
    worker.close()
    assert worker.process.returncode is not None
    worker.close()  # again: nothing happens


def test_no_worker_where_matplotlib_is_loaded_or_one_core_is_free(monkeypatch):
    import matplotlib  # noqa: F401 - loaded in this process

    assert FigureWorker.start() is None
    monkeypatch.delitem(sys.modules, "matplotlib")
    monkeypatch.setattr(figure_worker, "available_cores", lambda: 1)
    assert FigureWorker.start() is None
    monkeypatch.setattr(figure_worker, "available_cores", lambda: 2)
    worker = FigureWorker.start()
    assert worker is not None
    worker.close()
