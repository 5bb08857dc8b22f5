"""`antagonist reproduce`: the whole output directory, the report's table, determinism."""

import re

import matplotlib.image as mpimg
import numpy as np
import pytest

from antagonist.cli import main

PAPER_FIGURES = ["fig2a", "fig2b", "fig3a", "fig3b", "fig3c", "fig7a", "fig7b", "fig8"]
AMBIGUITIES = [
    "table3-load-mass",
    "vmax-fig3c",
    "appendix-b",
    "eq15",
    "adaptation-gain",
    "offset-sign",
    "algebraic-loop",
    "collision",
    "joint-limits",
]
# Every number and claim the paper states, as the report names them.
STATED = [
    "K_max, max co-activation, low velocity",
    "B_max, max co-activation, low velocity",
    "a2 for a1 = 0 (low)",
    "a2 for a1 = 0.5 (medium)",
    "a2 for a1 = 1 (high)",
    "α* is a stable equilibrium in all analysed cases",
    "oscillations decrease with co-activation",
    "low: the impulse makes the oscillations higher",
    "medium: the impulse has a slighter effect",
    "high: reaches the equilibrium after 2 s",
    "high: the impulse produces a small perturbation",
    "stiffness jumps near α ≈ 0.8 rad",
    "the position controller activates one muscle at a time",
    "both muscles receive a_K",
    "the adaptive block raises K* while the error is large",
    "doubling K* reduces the load's effect on α",
    "K* rises at the collision and returns to K*_CNS",
    "K* stays low at 4 rad/s and rises at 40 rad/s",
    "K* rises at each torque pulse",
]


@pytest.fixture(scope="module")
def output(reproduction_dir):
    return reproduction_dir  # the session's one reproduce run, shared with test_regression


def expected_files():
    names = [f"{f}-{p}" for f in PAPER_FIGURES for p in ("paper", "calibrated")]
    names += [f"fig8-{p}-literal-gain" for p in ("paper", "calibrated")]
    names += [f"ambiguity-{a}" for a in AMBIGUITIES]
    return names


def test_every_expected_file_exists_and_every_png_is_a_picture(output):
    for name in expected_files():
        for suffix in ("png", "svg", "csv"):
            assert (output / "figures" / f"{name}.{suffix}").stat().st_size > 0, f"{name}.{suffix}"
        img = mpimg.imread(output / "figures" / f"{name}.png")
        assert min(img.shape[:2]) > 200
        changed = np.any(np.abs(img[..., :3] - img[0, 0, :3]) > 0.1, axis=-1)
        assert changed.mean() > 0.02, f"{name}.png looks blank"
    assert not list(output.rglob("*.part"))


def test_report_has_a_row_for_each_stated_number(output):
    text = (output / "REPORT.md").read_text()
    table = [line for line in text.splitlines() if line.startswith("| ")]
    for quantity in STATED:
        rows = [r for r in table if quantity in r]
        assert rows, quantity
        for r in rows:
            assert re.search(r"\| (agrees|differs) \|.*\| (agrees|differs) \|", r), r
    # The Table 3 values the paper prints are reproduced.
    assert "| 0.215 | agrees | 0.215 | agrees |" in text
    # Each ambiguity section shows its figure.
    for a in AMBIGUITIES:
        assert f"figures/ambiguity-{a}.png" in text


def test_html_report_is_self_contained(output):
    html = (output / "report.html").read_text()
    images = re.findall(r'<img [^>]*src="([^"]+)"', html)
    assert len(images) == len(expected_files())
    assert all(src.startswith("data:image/png;base64,") for src in images)


def test_csv_files_are_byte_identical_across_runs(output, tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--params", "calibrated", "--no-reference-check"]) == 0
    captured = capsys.readouterr()
    progress = captured.err.splitlines()  # progress goes to stderr, the outcome to stdout
    assert re.match(r"\[ 1/\d+\] Fig. 2a \(calibrated\)", progress[0])  # one line per step
    assert captured.out.splitlines()[-1].startswith("total time ")
    assert not any(re.match(r"\[ *\d+/\d+\]", line) for line in captured.out.splitlines())
    second = sorted(p.name for p in (tmp_path / "figures").glob("*.csv"))
    assert second
    for name in second:
        assert (tmp_path / "figures" / name).read_bytes() == (output / "figures" / name).read_bytes(), name


def test_bad_reproduce_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--params", "fast", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "--params: invalid choice: 'fast'" in capsys.readouterr().err
