"""Hostile use of the outputs and the command line.

Files are written atomically (a complete file or none, no temporary file left; two
writers of one name do not collide), a command refuses a bad ``--out`` before any work,
a failed or interrupted command leaves its folder with complete files only (and removes
a folder it made and wrote nothing into), Ctrl-C exits 130 with one line, and bad
arguments and scenario values are refused with one line naming the argument or key path.

Nothing here runs ``reproduce`` in full: its failures are provoked in its first steps.
"""

import errno
import os
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest

import antagonist.outputs as outputs
from antagonist.cli import main
from antagonist.errors import SimulationError, ValidationError
from antagonist.outputs import atomic_open, atomic_path, check_folder, output_folder, write_bytes, write_text

SCENARIOS = Path(__file__).resolve().parents[1] / "src" / "antagonist" / "scenarios"


# ------------------------------------------------------------------------------ helpers


def tree(folder: Path):
    """Every file and folder under ``folder`` (hidden ones too) with its bytes; None if absent."""
    if not folder.exists():
        return None
    return {str(p.relative_to(folder)): p.read_bytes() if p.is_file() else "dir" for p in sorted(folder.rglob("*"))}


def no_part_files(folder: Path) -> bool:
    return not [p for p in folder.rglob("*") if p.name.endswith(".part")] if folder.exists() else True


def call(capsys, argv) -> tuple[int, str, str]:
    """Run the command line; its exit status, stdout and stderr."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(err: str, fragment: str):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert fragment in lines[0], err
    assert "Traceback" not in err


def old_folder(tmp_path: Path) -> Path:
    """An output folder holding an earlier run's files."""
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    for name in ("fig3-low.csv", "fig3-low.json", "fig3-low.png", "REPORT.md", "figures/fig2a-paper.png"):
        (out / name).write_bytes(b"an earlier run's " + name.encode())
    return out


def full_disk(*_args, **_kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def patch_saves(monkeypatch, save):
    """``save(figure, fname, **savefig_kwargs)`` in place of every way save_figure writes a figure
    file: ``Figure.savefig``, and the PNG of a figure on a bare Agg canvas, which it writes with
    Agg's print method itself (``canvas._print_png``), so that each file is one call of ``save``."""
    import antagonist.viz.canvas as canvas

    def png(fig, target, dpi, metadata, pil_kwargs):
        save(fig, target, format="png", dpi=dpi, metadata=metadata, pil_kwargs=pil_kwargs)
        return True

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", save)
    monkeypatch.setattr(canvas, "_print_png", png)


def complete(path: Path) -> bool:
    """A PNG with its end chunk, an SVG that parses, a CSV with equal rows."""
    data = path.read_bytes()
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82")
    if path.suffix == ".svg":
        return ET.fromstring(data).tag.endswith("svg")
    lines = data.decode().splitlines()
    return len(lines) > 1 and len({line.count(",") for line in lines}) == 1 and data.endswith(b"\n")


@pytest.fixture(scope="module")
def low_result():
    """fig3-low simulated once; the `run` tests hand it out instead of simulating again."""
    from antagonist.engine.simulate import simulate
    from antagonist.scenario.bundled import resolve_file
    from antagonist.scenario.core import load_scenario

    return simulate(load_scenario(resolve_file("fig3-low", "scenario")))


@pytest.fixture
def simulated(monkeypatch, low_result):
    """`simulate` returns the shared fig3-low result; counts its calls."""
    calls = []

    def fake(scenario, *args, **kwargs):
        calls.append(scenario.name)
        return low_result

    monkeypatch.setattr("antagonist.engine.simulate.simulate", fake)
    return calls


def forbidden(*_args, **_kwargs):
    raise AssertionError("the work started although the command should have refused its arguments first")


@pytest.fixture
def never_simulated(monkeypatch):
    monkeypatch.setattr("antagonist.engine.simulate.simulate", forbidden)
    monkeypatch.setattr("antagonist.experiments.runs.Runs.__init__", forbidden)


# ---------------------------------------------------------------- atomic writes (outputs)


def test_a_write_replaces_the_file_whole_with_the_permissions_of_open(tmp_path):
    target = tmp_path / "a.csv"
    target.write_text("old\n")
    write_text(target, "new\r\nline é\n")
    assert target.read_bytes() == "new\r\nline é\n".encode()  # UTF-8, no newline translation
    assert os.listdir(tmp_path) == ["a.csv"]
    plain = tmp_path / "plain"
    plain.write_bytes(b"")
    write_bytes(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").stat().st_mode == plain.stat().st_mode  # umask respected, not 0600


@pytest.mark.parametrize(
    "failure",
    [OSError(errno.ENOSPC, "No space left on device"), KeyboardInterrupt(), ValueError("a bug in the writer")],
    ids=["full-disk", "ctrl-c", "error"],
)
@pytest.mark.parametrize("existed", [True, False], ids=["replacing", "new"])
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, failure, existed):
    target = tmp_path / "fig8.csv"
    if existed:
        target.write_bytes(b"complete old content\n")
    before = tree(tmp_path)

    def write():
        with atomic_open(target) as fh:
            fh.write("time,alpha\n" + "0,1\n" * 10000)  # some bytes reach the temporary file
            fh.flush()
            raise failure

    with pytest.raises(type(failure)):
        write()
    assert tree(tmp_path) == before


def test_a_failed_save_through_atomic_path_leaves_nothing(tmp_path):
    def save():
        with atomic_path(tmp_path / "fig.svg") as tmp:
            tmp.write_bytes(b"<svg")
            full_disk()

    with pytest.raises(OSError, match="No space"):
        save()
    assert os.listdir(tmp_path) == []


def test_concurrent_writers_of_one_name_do_not_collide(tmp_path):
    """Two `reproduce` into one folder write the same names at once: each writer has a
    temporary file of its own, all succeed, and the file is one writer's, complete."""
    target = tmp_path / "fig8.csv"
    n = 8
    barrier = threading.Barrier(n)
    errors = []
    payloads = [(f"writer {i}\n" * 5000).encode() for i in range(n)]

    def writer(i):
        try:
            with atomic_open(target, "wb") as fh:
                fh.write(payloads[i][:100])
                barrier.wait(timeout=10)  # every writer has its temporary file open now
                fh.write(payloads[i][100:])
        except BaseException as err:
            errors.append(err)

    threads = [threading.Thread(target=writer, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert target.read_bytes() in payloads
    assert os.listdir(tmp_path) == ["fig8.csv"]


def test_two_reproductions_write_the_same_csv_at_once(tmp_path, monkeypatch):
    """reproduce's own CSV writer, from two threads at once (the old fixed `.part` name
    made the second rename fail)."""
    from antagonist.experiments.reproduction import write_columns

    savetxt = np.savetxt
    barrier = threading.Barrier(2)

    def slow_savetxt(*args, **kwargs):
        barrier.wait(timeout=10)
        return savetxt(*args, **kwargs)

    monkeypatch.setattr(np, "savetxt", slow_savetxt)
    errors = []

    def writer():
        try:
            write_columns(tmp_path / "fig8-paper.csv", {"time": np.arange(3.0), "alpha": np.ones(3)})
        except BaseException as err:
            errors.append(err)

    threads = [threading.Thread(target=writer) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert (tmp_path / "fig8-paper.csv").read_text() == "time,alpha\n0,1\n1,1\n2,1\n"
    assert os.listdir(tmp_path) == ["fig8-paper.csv"]


def test_atomic_open_writes_new_files_only():
    with pytest.raises(ValueError, match="mode"), atomic_open("x", "a"):
        pass


def test_simulation_result_writers_are_atomic(tmp_path, monkeypatch, low_result):
    csv, meta = tmp_path / "r.csv", tmp_path / "r.json"
    low_result.to_csv(csv)
    low_result.write_metadata(meta)
    good = tree(tmp_path)

    def half_then_full_disk(fh, *_args, **_kwargs):
        fh.write("0,1,2\n")
        full_disk()

    monkeypatch.setattr("antagonist.engine.results.write_csv_rows", half_then_full_disk)
    with pytest.raises(OSError, match="No space"):
        low_result.to_csv(csv)
    monkeypatch.setattr(outputs.os, "replace", full_disk)  # the rename itself fails
    with pytest.raises(OSError, match="No space"):
        low_result.write_metadata(meta)
    assert tree(tmp_path) == good


def test_sweep_outputs_are_written_atomically(tmp_path, monkeypatch):
    """The sweep's NetCDF and CSV go through antagonist.outputs: a failed NetCDF leaves none."""
    from antagonist.experiments.sweep import dataset

    class Spec:
        name = "s"

    class Dataset:
        def to_netcdf(self, path, engine):
            Path(path).write_bytes(b"\x89HDF partial")
            full_disk()

    with pytest.raises(OSError, match="No space"):
        dataset.write_outputs(Spec(), Dataset(), tmp_path, figure=False)
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------------------ output folders


def test_output_folder_made_and_removed_again_when_nothing_was_written(tmp_path):
    out = tmp_path / "a" / "b" / "out"

    def work():
        with output_folder(out) as folder:
            (folder / "figures").mkdir()
            raise SimulationError("diverged")

    with pytest.raises(SimulationError):
        work()
    assert os.listdir(tmp_path) == []  # out, figures and the parents made for it


def test_output_folder_keeps_complete_files_after_a_failure(tmp_path):
    out = tmp_path / "out"

    def work():
        with output_folder(out) as folder:
            write_text(folder / "done.csv", "a\n")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        work()
    assert tree(out) == {"done.csv": b"a\n"}


def test_output_folder_that_existed_is_left_as_it_was(tmp_path):
    out = old_folder(tmp_path)
    before = tree(out)
    with pytest.raises(SimulationError), output_folder(out):
        raise SimulationError("diverged")
    assert tree(out) == before


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("", "--out: must name a folder, got ''"),
        ("  ", "--out: must name a folder, got '  '"),
        ("file", "which is a file"),
        ("file/sub", "is a file"),
    ],
)
def test_output_folder_refuses_what_cannot_be_one(tmp_path, monkeypatch, name, fragment):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValidationError, match=r"^--out: ") as err, output_folder(name):
        pytest.fail("entered")
    assert fragment in str(err.value)
    assert os.listdir(tmp_path) == ["file"]


def test_output_folder_refuses_a_folder_it_cannot_write_in(tmp_path, monkeypatch):
    def refused(target):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(outputs, "_temporary", refused)
    with (
        pytest.raises(ValidationError, match=r"cannot write in the output directory .*Permission denied"),
        output_folder(tmp_path / "new" / "out"),
    ):
        pytest.fail("entered")
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root writes in read-only folders")
def test_output_folder_refuses_a_read_only_folder(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(ValidationError, match="--out: cannot"), output_folder(locked / "out"):
            pytest.fail("entered")
        with pytest.raises(ValidationError, match="--out: cannot write in"), output_folder(locked):
            pytest.fail("entered")
    finally:
        locked.chmod(0o700)


def test_check_folder_creates_nothing(tmp_path):
    assert check_folder(tmp_path / "x" / "y") == tmp_path / "x" / "y"
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------------ commands with --out


@pytest.mark.parametrize("command", [["run", "fig3-low", "--no-figure"], ["reproduce", "--params", "paper"]])
@pytest.mark.parametrize(
    ("out", "fragment"),
    [
        ("", "--out: must name a folder, got ''"),
        ("file", "--out: must name a folder, got 'file', which is a file"),
        ("file/sub", "--out: cannot create the output directory 'file/sub': 'file' is a file"),
    ],
)
def test_a_bad_out_is_refused_before_any_work(tmp_path, monkeypatch, capsys, never_simulated, command, out, fragment):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("keep me")
    code, stdout, err = call(capsys, [*command, "--out", out])
    assert code == 2
    assert_one_line(err, fragment)
    assert stdout == ""
    assert tree(tmp_path) == {"file": b"keep me"}


def test_an_unwritable_out_is_refused_with_2_before_simulating(tmp_path, monkeypatch, capsys, never_simulated):
    def refused(target):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(outputs, "_temporary", refused)
    code, _, err = call(capsys, ["run", "fig3-low", "--out", tmp_path / "out"])
    assert code == 2
    assert_one_line(err, "--out: cannot write in the output directory")
    assert os.listdir(tmp_path) == []


def test_run_writes_its_files_and_nothing_else(tmp_path, capsys, simulated):
    out = tmp_path / "new" / "out"
    code, _, _ = call(capsys, ["run", "fig3-low", "--out", out])
    assert code == 0
    assert simulated == ["fig3-low"]
    assert sorted(os.listdir(out)) == ["fig3-low.csv", "fig3-low.json", "fig3-low.png"]
    assert all(complete(out / n) for n in ("fig3-low.csv", "fig3-low.png"))


@pytest.mark.parametrize("existing", [True, False], ids=["existing-out", "new-out"])
def test_a_failed_simulation_leaves_the_out_folder_as_it_was(tmp_path, monkeypatch, capsys, existing):
    out = old_folder(tmp_path) if existing else tmp_path / "out"
    before = tree(out)

    def diverge(*_args, **_kwargs):
        raise SimulationError("the integration diverged at t = 1.2 s")

    monkeypatch.setattr("antagonist.engine.simulate.simulate", diverge)
    code, _, err = call(capsys, ["run", "fig3-low", "--out", out])
    assert code == 1
    assert_one_line(err, "antagonist run: error: the integration diverged")
    assert tree(out) == before  # None: the folder it made is gone


@pytest.mark.parametrize("existing", [True, False], ids=["existing-out", "new-out"])
def test_ctrl_c_in_run_exits_130_with_one_line_and_no_files(tmp_path, monkeypatch, capsys, existing):
    out = old_folder(tmp_path) if existing else tmp_path / "out"
    before = tree(out)

    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("antagonist.engine.simulate.simulate", interrupted)
    code, stdout, err = call(capsys, ["run", "fig3-low", "--out", out])
    assert code == 130
    assert err == "interrupted\n"
    assert stdout == ""
    assert tree(out) == before


@pytest.mark.parametrize(
    ("argv", "where"),
    [
        (["stiffness", "--alpha", "0", "--a1", "1", "--a2", "1"], "antagonist.model.joint.net_torque"),
        (["equilibrium", "--alpha", "0", "--a1", "0.5"], "antagonist.model.equilibrium.solve_equilibrium"),
        (["reproduce", "--params", "paper", "--out", "{out}"], "antagonist.experiments.paper_figures.figure_2a"),
    ],
)
def test_ctrl_c_in_every_command_exits_130(tmp_path, monkeypatch, capsys, argv, where):
    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(where, interrupted)
    code, stdout, err = call(capsys, [a.replace("{out}", str(tmp_path / "out")) for a in argv])
    assert code == 130
    assert err == "interrupted\n"
    assert "Traceback" not in stdout
    assert os.listdir(tmp_path) == []


def test_full_disk_while_writing_the_csv(tmp_path, monkeypatch, capsys, simulated):
    out = old_folder(tmp_path)
    before = tree(out)

    def half_then_full_disk(fh, *_args, **_kwargs):
        fh.write("0,0.1,0.2\n" * 100)
        full_disk()

    monkeypatch.setattr("antagonist.engine.results.write_csv_rows", half_then_full_disk)
    code, _, err = call(capsys, ["run", "fig3-low", "--out", out])
    assert code == 1
    assert_one_line(err, "antagonist run: error: cannot write the output ([Errno 28] No space left on device)")
    assert tree(out) == before


def test_full_disk_while_saving_the_figure_keeps_complete_files_only(tmp_path, monkeypatch, capsys, simulated):
    out = old_folder(tmp_path)
    old_png = (out / "fig3-low.png").read_bytes()
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}

    def half_then_full_disk(self, fname, **_kwargs):
        Path(fname).write_bytes(b"\x89PNG\r\n\x1a\n partial")
        full_disk()

    patch_saves(monkeypatch, half_then_full_disk)
    code, _, err = call(capsys, ["run", "fig3-low", "--out", out])
    assert code == 1
    assert_one_line(err, "No space left on device")
    assert (out / "fig3-low.png").read_bytes() == old_png  # the old figure, whole
    # The run's files are moved into place together: the CSV and JSON it had finished are
    # not left beside the earlier figure. The folder is exactly as it was.
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    assert sorted(p.name for p in out.iterdir()) == [
        "REPORT.md",
        "fig3-low.csv",
        "fig3-low.json",
        "fig3-low.png",
        "figures",
    ]
    assert no_part_files(out)


def test_reproduce_full_disk_midway_leaves_complete_files_only(tmp_path, monkeypatch, capsys):
    """Fig. 2a is saved (PNG, SVG, CSV); the disk is full while saving Fig. 2b's PNG."""
    out = old_folder(tmp_path)
    old_report = (out / "REPORT.md").read_bytes()
    savefig = matplotlib.figure.Figure.savefig
    saves = []

    def third_save_fails(self, fname, **kwargs):
        saves.append(fname)
        if len(saves) < 3:
            return savefig(self, fname, **kwargs)
        Path(fname).write_bytes(b"\x89PNG\r\n\x1a\n partial")
        full_disk()

    patch_saves(monkeypatch, third_save_fails)
    code, stdout, err = call(capsys, ["reproduce", "--params", "paper", "--no-reference-check", "--out", out])
    assert code == 1
    *progress, error = err.strip().splitlines()  # the progress lines go to stderr, before the error
    assert_one_line(error, "antagonist reproduce: error: cannot write the output ([Errno 28]")
    assert progress
    assert all(line.startswith("[") for line in progress), err
    assert "[ 1/" in progress[0]
    assert stdout == ""
    figures = sorted(os.listdir(out / "figures"))
    assert figures == ["fig2a-paper.csv", "fig2a-paper.png", "fig2a-paper.svg"]  # the old fig2a-paper.png replaced
    assert all(complete(out / "figures" / name) for name in figures)
    assert (out / "REPORT.md").read_bytes() == old_report  # written last: still the finished run's
    assert no_part_files(out)


def test_reproduce_that_fails_before_writing_removes_the_folder_it_made(tmp_path, monkeypatch, capsys):
    patch_saves(monkeypatch, full_disk)
    code, _, err = call(capsys, ["reproduce", "--params", "calibrated", "--quiet", "--out", tmp_path / "a" / "out"])
    assert code == 1
    assert_one_line(err, "No space left on device")
    assert os.listdir(tmp_path) == []


def test_reproduce_interrupted_midway_keeps_the_finished_figures(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"

    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("antagonist.experiments.paper_figures.figure_2b", interrupted)
    code, _, err = call(capsys, ["reproduce", "--params", "paper", "--quiet", "--out", out])
    assert code == 130
    assert err == "interrupted\n"
    assert sorted(tree(out)) == [
        "figures",
        "figures/fig2a-paper.csv",
        "figures/fig2a-paper.png",
        "figures/fig2a-paper.svg",
    ]
    assert all(complete(p) for p in (out / "figures").iterdir())


def test_reproduce_help_says_what_a_failed_run_leaves(capsys):
    code, stdout, _ = call(capsys, ["reproduce", "--help"])
    assert code == 0
    text = " ".join(stdout.split())
    assert "written atomically" in text
    assert "complete files only" in text


# ------------------------------------------------------------------ deterministic SVG

CAPTIONED_FIGURE = """
import hashlib, sys
import numpy as np
from antagonist.viz.plotting import add_caption, pyplot, save_figure
plt = pyplot()
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7), constrained_layout=True)
t = np.linspace(0, 1, 50)
for i, ax in enumerate(axes):
    ax.plot(t, np.sin((i + 1) * t), label=f"s{i}")
    ax.set_ylabel(f"quantity {i} [unit]")
    ax.legend()
    ax.grid(alpha=0.3)
axes[0].set_title("title")
add_caption(fig, "a caption " * 30)
for path in save_figure(fig, sys.argv[1], formats=("svg", "png")):
    print(hashlib.sha256(path.read_bytes()).hexdigest())
"""


def test_svg_and_png_are_byte_identical_across_processes(tmp_path):
    """The constrained layout varies in its last bits with PYTHONHASHSEED, which reached the
    SVG's clip-path ids; with the layout rounded and the hash salt fixed, it does not."""
    digests = []
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        proc = subprocess.run(
            [sys.executable, "-c", CAPTIONED_FIGURE, str(tmp_path / f"fig{seed}")],
            capture_output=True,
            text=True,
            env=env,
            check=True,
        )
        digests.append(proc.stdout.split())
    assert digests[0] == digests[1]


@pytest.mark.parametrize("with_pyplot", [True, False])
def test_the_png_is_what_matplotlib_saves_with_its_own_layout(tmp_path, with_pyplot):
    """Rounding the layout is for the vector formats only: the PNG (saved first) is the
    plain savefig's, byte for byte (at the package's zlib level), whether savefig writes it
    (a pyplot figure) or Agg's print method in one draw (a figure on a bare Agg canvas)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from antagonist.viz.canvas import PNG_COMPRESS_LEVEL, _print_png
    from antagonist.viz.plotting import pyplot, save_figure

    plt = pyplot()

    def figure():
        if with_pyplot:
            fig, axes = plt.subplots(2, 1, sharex=True, constrained_layout=True)
        else:
            fig = Figure(constrained_layout=True)
            FigureCanvasAgg(fig)
            axes = fig.subplots(2, 1, sharex=True)
        t = np.linspace(0, 1, 2000)
        for ax in axes:
            ax.plot(t, np.sin(40 * t), lw=0.7)
            ax.set_ylabel("y [unit]")
            ax.set_title("$\\alpha$ over time")
        return fig

    plain = figure()
    plain.savefig(
        tmp_path / "plain.png", dpi=150, metadata={"Software": None}, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL}
    )
    plt.close(plain)
    probe = figure()  # which way save_figure takes
    assert _print_png(probe, tmp_path / "probe.png", 150, {"Software": None}, {}) is not with_pyplot
    plt.close(probe)
    ours = save_figure(figure(), tmp_path / "ours", formats=("svg", "png"))
    assert [p.suffix for p in ours] == [".svg", ".png"]  # in the order asked
    assert (tmp_path / "ours.png").read_bytes() == (tmp_path / "plain.png").read_bytes()
    assert (tmp_path / "ours.svg").read_bytes().startswith(b"<?xml")


def test_one_figure_saved_twice_gives_identical_svgs_and_leaves_rcparams_alone(tmp_path):
    import matplotlib

    from antagonist.viz.plotting import pyplot, save_figure

    salt = matplotlib.rcParams["svg.hashsalt"]
    plt = pyplot()
    files = []
    for name in ("a", "b"):
        fig, ax = plt.subplots(constrained_layout=True)
        ax.plot([0, 1], [0, 1])
        ax.set_title("clipped lines")
        files += save_figure(fig, tmp_path / name, formats=("svg",))
    assert files[0].read_bytes() == files[1].read_bytes()
    assert b'clip-path="url(#p' in files[0].read_bytes()
    assert matplotlib.rcParams["svg.hashsalt"] == salt


# ------------------------------------------------------------ scenario values


def scenario_with(tmp_path: Path, old: str, new: str) -> Path:
    text = (SCENARIOS / "fig7.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(new if line.startswith(old) else line for line in text.splitlines()) + "\n")
    return path


@pytest.mark.parametrize(
    ("old", "new", "fragment"),
    [
        ("stiffness = ", "stiffness = nan", "controller.stiffness: must be finite, got nan"),
        ("stiffness = ", "stiffness = inf", "controller.stiffness: must be finite, got inf"),
        ("stiffness = ", "stiffness = -inf", "controller.stiffness: must be finite, got -inf"),
        ("stiffness = ", 'stiffness = "stiff"', "controller.stiffness: must be a number, a table of steps"),
        ("stiffness = ", "stiffness = true", "controller.stiffness: must be a number"),
        ("stiffness = ", "stiffness = { value = nan }", "controller.stiffness.value: must be finite, got nan"),
        ("stiffness = ", 'stiffness = { value = "5" }', "controller.stiffness.value: must be finite, got '5'"),
        (
            "stiffness = ",
            "stiffness = { times = [0.0, 3.0], values = [5.0, nan] }",
            "controller.stiffness.values[1]: must be finite, got nan",
        ),
        ("stiffness = ", "stiffness = -5.0", "controller.stiffness: must stay > 0 [Nm/rad]"),
        ("stiffness = ", "stiffness = 0", "controller.stiffness: must stay > 0 [Nm/rad]"),
        ("position = ", "position = inf", "controller.position: must be finite, got inf"),
        ("position = ", "position = nan", "controller.position: must be finite, got nan"),
        ("position = ", "position = [1.0]", "controller.position: must be a number"),
    ],
)
def test_bad_controller_references_name_the_key_path(tmp_path, capsys, never_simulated, old, new, fragment):
    path = scenario_with(tmp_path, old, new)
    code, stdout, err = call(capsys, ["run", path, "--out", tmp_path / "out"])
    assert code == 2
    assert_one_line(err, f"antagonist run: error: {fragment}")
    assert "ReferencePiece" not in err
    assert stdout == ""
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ bad arguments

STATE = ["--alpha", "0", "--a1", "0.5", "--a2", "0.5"]


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        # equilibrium --stiffness: a set-point must be a positive stiffness, as in scenarios
        (["equilibrium", "--alpha", "0", "--stiffness", "-5"], "--stiffness: must be > 0 [Nm/rad], got -5"),
        (["equilibrium", "--alpha", "0", "--stiffness", "0"], "--stiffness: must be > 0 [Nm/rad], got 0"),
        (["equilibrium", "--alpha", "0", "--stiffness", "-0.0"], "--stiffness: must be > 0 [Nm/rad], got 0"),
        (["equilibrium", "--alpha", "0", "--stiffness", "nan"], "--stiffness: must be > 0 [Nm/rad], got nan"),
        (["equilibrium", "--alpha", "0", "--stiffness", "inf"], "--stiffness: must be > 0 [Nm/rad], got inf"),
        (["equilibrium", "--alpha", "0", "--stiffness", "1e400"], "--stiffness: must be > 0 [Nm/rad], got inf"),
        (["equilibrium", "--alpha", "0", "--stiffness", "stiff"], "--stiffness: must be a number, got 'stiff'"),
        # non-finite and out-of-range numbers
        (["stiffness", "--alpha", "0", "--a1", "nan", "--a2", "0"], "--a1: must be in [0, 1], got nan"),
        (["stiffness", "--alpha", "inf", "--a1", "1", "--a2", "0"], "--alpha: must be finite [rad], got inf"),
        (["stiffness", "--alpha", "-1e999", "--a1", "1", "--a2", "0"], "--alpha: must be finite [rad], got -inf"),
        (["stiffness", *STATE, "--omega", "-inf"], "--omega: must be finite [rad/s], got -inf"),
        (["stiffness", "--alpha", "0", "--a1", "1", "--a2", "-1e-9"], "--a2: must be in [0, 1], got -1e-09"),
        (["stiffness", "--alpha", "0", "--a1", "1e308", "--a2", "0"], "--a1: must be in [0, 1], got 1e+308"),
        (["equilibrium", "--alpha", "0", "--a1", "1", "--load-mass", "inf"], "--load-mass: must be >= 0 [kg], got inf"),
        (
            ["equilibrium", "--alpha", "0", "--a2", "1", "--load-force", "nan"],
            "--load-force: must be finite [N], got nan",
        ),
        # not numbers at all
        (["stiffness", "--alpha", "0", "--a1", "", "--a2", "0"], "--a1: must be a number, got ''"),
        (["stiffness", "--alpha", "0", "--a1", "0,5", "--a2", "0"], "--a1: must be a number, got '0,5'"),
        (["stiffness", "--alpha", "0", "--a1", "0x1", "--a2", "0"], "--a1: must be a number, got '0x1'"),
        (["stiffness", "--alpha", "0", "--a1", "1/2", "--a2", "0"], "--a1: must be a number, got '1/2'"),
        # missing, repeated exclusive, unknown
        (["stiffness", "--alpha", "0", "--a1", "1"], "the following arguments are required: --a2"),
        (["stiffness", "--a1", "1", "--a2", "1", "--alpha"], "--alpha: expected one argument"),
        (["stiffness", *STATE, "--json", "--bogus"], "unrecognized arguments: --bogus"),
        (["stiffness", *STATE, "--out", "x"], "unrecognized arguments: --out x"),
        (["equilibrium", "--alpha", "0", "--a1", "1", "--a2", "1", "--json"], "not allowed with argument"),
        (["equilibrium", "--alpha", "0", "--a1", "1", "--stiffness", "5", "--json"], "not allowed with argument"),
        (["equilibrium", "--alpha", "0", "--json"], "one of the arguments --a1 --a2 --stiffness is required"),
        # presets and names
        (["stiffness", *STATE, "--params", "nope"], "--params: invalid choice: 'nope'"),
        (["stiffness", *STATE, "--params", "Paper"], "--params: invalid choice: 'Paper'"),
        (["reproduce", "--params", "nope"], "--params: invalid choice: 'nope'"),
        (["reproduce", "--json", "--params"], "--params: expected one argument"),
        (["reproduce", "--no-such-option"], "unrecognized arguments: --no-such-option"),
        (["reproduce", "extra"], "unrecognized arguments: extra"),
        (["run"], "the following arguments are required: SCENARIO"),
        (["frobnicate", "--json"], "invalid choice: 'frobnicate'"),
    ],
)
def test_bad_arguments_are_refused_in_one_line(tmp_path, monkeypatch, capsys, argv, fragment):
    monkeypatch.chdir(tmp_path)
    code, stdout, err = call(capsys, argv)
    assert code == 2
    assert_one_line(err, fragment)
    assert stdout == ""
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("value", ["-1e-3", "-2.5E-1", "-.5", "-1."])
def test_negative_numbers_in_any_notation_are_values_not_options(capsys, value):
    code, stdout, err = call(
        capsys, ["stiffness", "--alpha", value, "--omega", value, "--a1", "1", "--a2", "1", "--json"]
    )
    assert (code, err) == (0, "")
    assert '"alpha": ' + repr(float(value)) in stdout


@pytest.mark.parametrize(
    ("scenario", "options", "fragment"),
    [
        (
            "fig3-hihg",
            [],
            "scenario: no shipped scenario named 'fig3-hihg'; "
            "shipped: arm-reach, arm-reach-curl, arm-reach-matrix, delay-probe, fig3-high,",
        ),
        ("Fig7", [], "scenario: no shipped scenario named 'Fig7'"),
        ("", [], "SCENARIO: must name a scenario file or a shipped scenario, got ''"),
        ("missing.toml", [], "missing.toml: scenario file not found"),
        ("{folder}", [], "is a directory, not a regular file"),
        ("{binary}", [], "cannot read the scenario file"),
        ("{broken}", [], "broken.toml"),
        ("fig7", ["--params", "nope"], "--params: unknown preset 'nope'; choose one of: paper, calibrated"),
        ("fig7", ["--gains", "papr"], "--gains: unknown gain preset 'papr'; choose one of: paper, sample-sum"),
        ("fig7", ["--json", "--bogus"], "unrecognized arguments: --bogus"),
        ("fig7", ["--no-figure=yes"], "--no-figure: ignored explicit argument 'yes'"),
    ],
)
def test_bad_run_inputs_are_refused_before_simulating(tmp_path, capsys, never_simulated, scenario, options, fragment):
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "binary.toml").write_bytes(bytes(range(256)))
    (tmp_path / "broken.toml").write_text("name = 'x'\nduration = [\n")
    given = scenario.format(
        folder=tmp_path / "folder.toml", binary=tmp_path / "binary.toml", broken=tmp_path / "broken.toml"
    )
    out = tmp_path / "out"
    code, stdout, err = call(capsys, ["run", given, *options, "--out", out])
    assert code == 2
    assert_one_line(err, fragment)
    assert stdout == ""
    assert not out.exists()
