"""`antagonist reproduce`: the whole output directory, the report's table, determinism."""

import json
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
        rows = [r for r in table if quantity.replace("*", "\\*") in r]  # Markdown escapes the *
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
    assert len(images) == len(expected_files()) + len(BEYOND_FIGURES)
    assert all(src.startswith("data:image/png;base64,") for src in images)
    # Each figure links to its SVG and its numbers, beside report.html.
    for name in expected_files():
        for suffix in ("svg", "csv"):
            assert f'href="figures/{name}.{suffix}"' in html, name


def test_html_report_renders_the_markdown_and_the_verdicts(output):
    html = (output / "report.html").read_text()
    assert '<meta name="viewport" content="width=device-width, initial-scale=1">' in html
    assert "<em>Physiologically based control laws" in html  # the intro's *...* is italic, not literal
    assert "*Physiologically" not in html
    agree = len(re.findall(r'<span class="badge badge-agrees"[^>]*>agrees</span>', html))
    differ = len(re.findall(r'<span class="badge badge-differs"[^>]*>differs</span>', html))
    assert agree + differ == 2 * (len(STATED) + 5)  # five claims are checked with both gain sets
    assert f"{agree} of {agree + differ} verdicts agree with the paper" in html
    assert 'class="badge badge-agrees"' in html
    assert 'class="badge badge-differs"' in html
    # A contents list whose every link has its target.
    toc = re.search(r'<nav class="toc".*?</nav>', html, re.S)[0]
    targets = re.findall(r'href="#([^"]+)"', toc)
    assert len(targets) > 20
    for t in targets:
        assert f'id="{t}"' in html, t
    # Every table scrolls in a box of its own; the paper and calibrated figures share a row.
    assert html.count("<table") == html.count('<div class="table-wrap"><table')
    for f in PAPER_FIGURES:
        row = re.search(rf'<div class="figure-row">\n<figure id="{f}-paper">.*?</div>', html, re.S)
        assert row, f
        assert f'<figure id="{f}-calibrated">' in row[0], f
    # K* in a caption stays K*, not the start of an italic run.
    assert "K* doubles at 3 s" in html
    assert "K<em>" not in html


def test_markdown_report_keeps_plain_text_plain(output):
    text = (output / "REPORT.md").read_text()
    assert re.search(
        r"^\d+ of 48 verdicts agree with the paper \(paper: \d+ of 24; calibrated: \d+ of 24\)\.$", text, re.M
    )
    assert "K\\* doubles at 3 s" in text  # escaped, so Markdown shows K* and keeps the caption italic


def test_csv_files_are_byte_identical_across_runs(output, tmp_path, capsys):
    args = ["reproduce", "--out", str(tmp_path), "--params", "calibrated", "--no-reference-check", "--paper-only"]
    args.append("--json")
    assert main(args) == 0
    captured = capsys.readouterr()
    progress = captured.err.splitlines()  # progress goes to stderr; stdout is one JSON document
    assert re.match(r"\[ 1/\d+\] Fig. 2a \(calibrated\)", progress[0])  # one line per step
    record = json.loads(captured.out)
    check_json_verdicts(record["claims"], ("calibrated",))
    second = sorted(p.name for p in (tmp_path / "figures").glob("*.csv"))
    assert second
    for name in second:
        assert (tmp_path / "figures" / name).read_bytes() == (output / "figures" / name).read_bytes(), name


BEYOND_FIGURES = ["curve-families-stiffness", "fig3c-beyond", "fig8-delay", "delay-stability"]
BEYOND_FIGURES += ["arm-reach-paths", "arm-reach-deviation", "arm-reach-ellipses", "arm-reachable"]
BEYOND_DATA = ["delay-agreement.csv", "delay-tolerance.csv", "delay-stability.nc", "arm-reaching.csv", "arm-reach.gif"]


def beyond_table(text: str, heading: str) -> list[list[str]]:
    """The rows of the first table after ``### heading`` in REPORT.md, as cells."""
    section = text.split(f"### {heading}\n", 1)[1].split("\n### ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in r.strip("|").split(" | ")] for r in rows[1:]]


def test_the_section_beyond_the_paper_has_its_figures_and_numbers(output):
    text = (output / "REPORT.md").read_text()
    beyond = text.split("## Beyond the paper\n", 1)[1].split("\n## Run", 1)[0]
    verdicts = text.split("## Beyond the paper", 1)[0]
    assert "curve-families" not in verdicts
    assert "fig3c-beyond" not in verdicts
    assert text.index("## Ambiguities") < text.index("## Beyond the paper") < text.index("## Run")
    for name in BEYOND_FIGURES:
        assert f"(figures/{name}.png)" in beyond, name
        img = mpimg.imread(output / "figures" / f"{name}.png")
        assert np.any(np.abs(img[..., :3] - img[0, 0, :3]) > 0.1, axis=-1).mean() > 0.02, name
    for name in BEYOND_DATA:
        assert (output / "figures" / name).stat().st_size > 0, name
    # Predicted critical delays within one controller sample of the simulated onsets (issue: 5 points).
    rows = beyond_table(beyond, "Reflex delays: predicted against simulated onset of instability")
    assert len(rows) == 5
    assert all(abs(int(r[-1])) <= 1 for r in rows), rows
    agreement = np.genfromtxt(output / "figures" / "delay-agreement.csv", delimiter=",", names=True, dtype=None)
    assert [f"{x:g} ms" for x in agreement["predicted_critical_ms"]] == [r[2] for r in rows]
    # Fig. 3c: the rigid run holds alpha* = -0.4 rad (Table 3); compliant tendons let the loads pull it lower.
    fig3c = np.genfromtxt(output / "figures" / "fig3c-beyond.csv", delimiter=",", names=True)
    assert fig3c["alpha_rigid"][-1] == pytest.approx(-0.4, abs=1e-4)
    assert fig3c["alpha_tendon"][-1] < -0.41
    assert fig3c["alpha_activation"][0] == fig3c["alpha_rigid"][0]
    # every family's row: the paper's curves have K = 0 without activation, De Groote's passive force gives K > 0
    families = {r[0]: r for r in beyond_table(beyond, "Muscle curve families")}
    assert set(families) == {"paper", "gaussian", "millard2012", "degroote2016", "degroote2016_opensim"}
    assert families["paper"][2] == "0"
    assert float(families["degroote2016"][2]) > 0
    assert re.search(r"the two verdicts agree at (\d+) of 294 points", beyond)
    # The arm: co-activation solved for a stiffness matrix ends on target; the curl field's effect
    # on the path shrinks as K*_CNS (co-activation) grows from 1 to 6 Nm/rad.
    arm = np.genfromtxt(output / "figures" / "arm-reaching.csv", delimiter=",", names=True)
    assert arm["free_end_mean_mm"][arm["matrix"] == 1.0][0] < 1.0
    sweep = arm[(arm["matrix"] == 0.0) & (arm["adaptive"] == 0.0)]
    effect = dict(zip(sweep["k_star_cns"], sweep["field_effect_mean_mm"], strict=True))
    assert effect[6.0] < effect[2.0] < effect[1.0]
    assert "reachable with all six muscles, 0 % without the biarticular pair" in beyond


def test_bad_reproduce_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--params", "fast", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "--params: invalid choice: 'fast'" in capsys.readouterr().err


def check_json_verdicts(claims, params):
    """`reproduce --json`: every verdict with its numbers, consistent with its text and tolerance."""
    assert len(claims) == len(STATED) + 5
    assert len({c["id"] for c in claims}) == len(claims)
    numeric = 0
    for c in claims:
        assert set(c["verdict"]) == set(params) == set(c["numbers"])
        for p in params:
            n, verdict = c["numbers"][p], c["verdict"][p]
            assert verdict in ("agrees", "differs")
            assert {"ours", "deviation"} <= set(n)
            if c["paper_value"] is None:
                assert c["tolerance"] is None
                assert c["tolerance_kind"] is None
                assert n["deviation"] is None
                continue
            numeric += 1
            assert isinstance(n["ours"], int | float)
            assert isinstance(c["tolerance"], int | float)
            assert n["deviation"] == pytest.approx(n["ours"] - c["paper_value"], abs=1e-12)
            if c["tolerance_kind"] == "relative":
                within = abs(n["ours"] / c["paper_value"] - 1) <= c["tolerance"]
            else:
                assert c["tolerance_kind"] == "absolute"
                within = abs(n["deviation"]) <= c["tolerance"]
            assert within == (verdict == "agrees"), c["id"]
        assert c["criterion"]
    assert numeric == 8 * len(params)  # K_max, B_max, three a2, the jump, one muscle, the sum
    by_id = {c["id"]: c for c in claims}
    k_max = by_id["table-1-k-max-max-co-activation-low-velocity"]
    assert (k_max["paper_value"], k_max["unit"], k_max["tolerance"]) == (35.0, "Nm/rad", 0.02)
    low = by_id["table-3-a2-for-a1-0-low"]
    assert low["paper_value"] == 0.21
    assert low["tolerance_kind"] == "absolute"
    assert all(round(low["numbers"][p]["ours"], 3) == 0.215 for p in params)
