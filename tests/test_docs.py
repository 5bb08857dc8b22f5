"""The documentation site: its generated reference covers the code, it builds with
``mkdocs build --strict``, and its tutorial runs.

The reference tables are generated from the code by ``docs/hooks/`` (plain Python, no
MkDocs needed); the site build and the tutorial need the ``docs`` extra. Without it they
are skipped on a developer's machine, never in CI (``CI`` set), where a missing extra must
fail.
"""

import argparse
import dataclasses
import importlib.util
import os
import re
import subprocess
import sys
import typing
from pathlib import Path

import pytest

import antagonist
from antagonist.cli.app import build_parser
from antagonist.control.controller import ControllerGains, ControllerOptions, ReferencePiece
from antagonist.inputs.loads import LOAD_TYPES
from antagonist.inputs.schedule import ActivationSchedule
from antagonist.model.activation_dynamics import ActivationDynamics
from antagonist.model.parameters import JointParams, LimitParams, MuscleParams, PlantParams
from antagonist.scenario.model import InitialState, OutputOptions, SolverOptions
from antagonist.validation import Bounds

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "hooks"))
import docs_citations
import docs_cli_ref
import docs_scenario_ref
import docs_sweep_ref
import docs_tables

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

DOCS_EXTRA = ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers", "jupytext", "nbclient", "ipykernel")
_missing = [m for m in DOCS_EXTRA if importlib.util.find_spec(m) is None]
needs_docs_extra = pytest.mark.skipif(
    bool(_missing) and not os.environ.get("CI"),
    reason=f"the docs extra is not installed ({', '.join(_missing)}): pip install -e '.[docs]'",
)


@pytest.fixture(scope="module")
def scenario_page():
    return docs_scenario_ref.scenario_reference()


def _rows(page: str, section: str | None = None) -> dict[str, list[str]]:
    """The table rows of a generated page by their first cell (a key in backticks), in one
    ``### section`` if given."""
    if section is not None:
        page = page.split(f"\n### {section}\n", 1)[1].split("\n## ", 1)[0].split("\n### ", 1)[0]
    rows = {}
    for line in page.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if cells and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = cells
    return rows


# Every record a scenario file maps to, and the key path of its fields.
RECORDS = [
    (InitialState, "initial."),
    (OutputOptions, "output."),
    (SolverOptions, "solver."),
    (ActivationSchedule, "activation."),
    (ControllerOptions, "controller."),
    (ControllerGains, "controller.gains."),
    (ReferencePiece, "controller.position.pieces[i]."),
    (ActivationDynamics, "params.activation_dynamics."),
    (PlantParams, "params.overrides."),
    (JointParams, "params.overrides.joint."),
    (LimitParams, "params.overrides.joint.limits."),
    (MuscleParams, "params.overrides.extensor."),
    (MuscleParams, "params.overrides.flexor."),
    (ActivationDynamics, "params.overrides.activation_dynamics."),
    *[(cls, "loads[i].") for cls in LOAD_TYPES.values()],
]
_LOAD_SECTIONS = {cls: f'type = "{name}"' for name, cls in LOAD_TYPES.items()}


@pytest.mark.parametrize(("cls", "prefix"), RECORDS, ids=[f"{c.__name__}:{p}" for c, p in RECORDS])
def test_scenario_reference_has_every_field_with_its_unit_and_range(scenario_page, cls, prefix):
    rows = _rows(scenario_page, _LOAD_SECTIONS.get(cls))
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(hints[f.name])]
    assert fields
    for f in fields:
        key = prefix + f.name
        assert key in rows, f"{cls.__name__}.{f.name} is not in the scenario file reference as {key}"
        _, _type, unit, _default, allowed, choices, source, doc = rows[key]
        assert unit == (f.metadata["unit"] or "-")
        assert doc.replace("\\", "").startswith(" ".join(f.metadata["doc"].split()).replace("<", "&lt;"))
        assert source.replace("\\", "") == f.metadata["source"]
        for choice in f.metadata["choices"] or ():
            assert f'`"{choice}"`' in choices
        if hints[f.name] is float:
            assert allowed == (f.metadata["bounds"] or Bounds()).describe()


def test_scenario_reference_rows_read_as_expected(scenario_page):
    rows = _rows(scenario_page)
    assert rows["solver.dt"][1:5] == ["number", "s", "`0.001`", "in [1e-07, 1]"]
    assert rows["params.overrides.extensor.v_max"][3] == "`150` (calibrated: `9.26435`)"
    assert rows["controller.gains.c_s"][3] == "`0.25` (sample-sum: `250`)"
    assert rows["loads[i].stop"][3] == "omitted"
    assert rows["initial.a1"][1] == "number (optional)"
    assert "## Shipped scenarios" in scenario_page
    assert "`fig8-activation`" in scenario_page


def test_a_key_the_reader_accepts_but_the_page_lacks_stops_the_build():
    accepted = docs_tables.accepted_keys(
        docs_scenario_ref.probe({"duration": 1.0, "activation": {"a1": 0, "a2": 0}, "solver": {"bogus": 1}}),
        "solver.bogus",
    )
    assert accepted == {f.name for f in dataclasses.fields(SolverOptions)}
    with pytest.raises(docs_tables.DocsDriftError, match=r"undocumented \['rtol'\]"):
        docs_tables.check_documented("[solver]", accepted - {"rtol"}, accepted)


def test_sweep_reference_has_every_metric_figure_and_shipped_sweep():
    from antagonist.analysis.metrics import METRICS
    from antagonist.scenario.bundled import bundled_sweeps
    from antagonist.viz.sweep_figures import SWEEP_FIGURES

    page = docs_sweep_ref.sweep_reference()
    rows = _rows(page)
    for name, metric in METRICS.items():
        assert rows[name][1] == (metric.unit or "-"), name
    for name in [*SWEEP_FIGURES, *bundled_sweeps()]:
        assert f"`{name}`" in page
    for key in ("sweep.base", "sweep.chunk_size", "axes[i].paths", "axes[i].range.scale", "axes[i].random.n"):
        assert key in rows


def test_cli_reference_has_every_command_and_option():
    page = docs_cli_ref.cli_reference()
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for name, command in sub.choices.items():
        section = page.split(f"\n## {name}\n", 1)[1].split("\n## ", 1)[0]
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for option in action.option_strings:
                assert f"`{option}" in section or f", {option}" in section, f"{name} {option}"
            if not action.option_strings:
                assert f"`{action.metavar or action.dest}`" in section
    assert "`results`" in page.split("\n## run\n", 1)[1]  # a default, read from the parser


# ------------------------------------------------------------------ citations and mentions


def _slug(heading: str) -> str:
    """The anchor Python-Markdown's toc gives a heading."""
    import unicodedata

    text = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode()
    return re.sub(r"[-\s]+", "-", re.sub(r"[^\w\s-]", "", text).strip().lower())


def test_every_citation_of_the_spec_in_the_sources_has_a_page_section():
    cited = set()
    for path in (ROOT / "src" / "antagonist").rglob("*"):
        if path.suffix in (".py", ".toml"):
            for match in docs_citations._CITATION.finditer(path.read_text(encoding="utf-8")):
                cited |= set(docs_citations.sections(match.group(1)))
    assert cited, "no citations found: the pattern no longer matches the sources"
    assert cited <= set(docs_citations.MODEL_MD_SECTIONS), cited - set(docs_citations.MODEL_MD_SECTIONS)
    for page, anchor, _ in docs_citations.MODEL_MD_SECTIONS.values():
        headings = re.findall(r"^#+\s+(.+)$", (DOCS / page).read_text(encoding="utf-8"), flags=re.M)
        assert anchor in {_slug(h) for h in headings}, f"{page} has no heading with the anchor {anchor}"


def test_citations_become_links():
    html, used = docs_citations.cite_links("(MODEL.md 4, 5.3-5.5) and MODEL.md 1's", lambda page: f"../{page}")
    assert "MODEL.md" not in html
    assert used == [
        ("controller.md", "blocks-in-the-order-they-run-at-each-sample"),
        ("controller.md", "choices-where-the-paper-is-silent-or-ambiguous"),
        ("controller.md", "choices-where-the-paper-is-silent-or-ambiguous"),
        ("controller.md", "choices-where-the-paper-is-silent-or-ambiguous"),
        ("model.md", "conventions"),
    ]
    assert docs_citations.strip_roles(":class:<code>~antagonist.Scenario</code>") == "<code>Scenario</code>"


_OUTPUTS = ("results/", "OUT/", "DIR/")  # folders a command writes, named in the pages


def test_pages_mention_only_files_that_exist(scenario_page):
    """A path in a page (a link, or a file named in the text) exists: relative to the page
    (links), or to the project's root, the package or docs/ (files named in the text)."""
    pages = {p: p.read_text(encoding="utf-8") for p in [*DOCS.glob("*.md"), *(DOCS / "reference").rglob("*.md")]}
    pages[DOCS / "reference" / "scenario-file.md"] = scenario_page
    pages[DOCS / "reference" / "sweep-file.md"] = docs_sweep_ref.sweep_reference()
    pages[DOCS / "changelog.md"] = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8").replace("](docs/", "](")
    mention = re.compile(r"[A-Za-z0-9_.-]+(?:/[A-Za-z0-9_.-]+)*/[A-Za-z0-9_-]+\.(?:py|toml|md|cff|txt)\b")
    generated = {DOCS / p for p in ("reference/scenario-file.md", "reference/sweep-file.md", "reference/cli.md")}
    generated.add(DOCS / "changelog.md")

    def exists(path: Path) -> bool:
        return path.exists() or path.resolve() in generated

    missing = []
    for page, text in pages.items():
        text = re.sub(r"https?://\S+", "", text)  # web addresses
        bases = (page.parent, ROOT, ROOT / "src" / "antagonist", DOCS)
        for path in set(mention.findall(text)):
            if not path.startswith(_OUTPUTS) and not any(exists(base / path) for base in bases):
                missing.append(f"{page.name}: {path}")
    assert not missing, missing
    for name in ("index.md", "getting-started.md", "tutorial.md", "citing.md"):
        assert "MODEL.md" not in pages[DOCS / name]


def test_citation_file_license_and_typing_marker():
    cff = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(r"^version: (.+)$", cff, flags=re.M).group(1) == antagonist.__version__
    assert "Physiologically based control laws featuring antagonistic muscle co-activation" in " ".join(cff.split())
    assert "Copyright (c) 2026 antagonist developers" in (ROOT / "LICENSE").read_text(encoding="utf-8")
    from importlib.resources import files

    assert (files("antagonist") / "py.typed").is_file()


# ------------------------------------------------------------------ the site and the tutorial


@needs_docs_extra
def test_tutorial_runs_from_top_to_bottom():
    import docs_tutorial

    notebook = docs_tutorial.execute(DOCS / "tutorial.md", env={"MPLBACKEND": "Agg", "JUPYTER_PLATFORM_DIRS": "1"})
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(str(o.get("text", "")) + str(o.get("data", {}).get("text/plain", "")) for o in outputs)
    assert "['alpha', 'omega', 'a1', 'a2']" in text  # the last cell: the states with activation dynamics
    assert "flexor.f_max: must be > 0 [N], got -1" in text


@needs_docs_extra
def test_site_builds_strict_with_generated_reference_and_rendered_tutorial(tmp_path):
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "JUPYTER_PLATFORM_DIRS": "1"}
    env.pop("ANTAGONIST_DOCS_EXECUTE", None)
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "-d", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-5000:]
    html = {p.relative_to(site).as_posix(): p.read_text(encoding="utf-8") for p in site.rglob("*.html")}
    for page in ("reference/scenario-file/index.html", "reference/sweep-file/index.html", "reference/cli/index.html"):
        assert page in html
    assert "<code>solver.dt</code>" in html["reference/scenario-file/index.html"]
    assert 'id="antagonist.simulate"' in html["reference/api/index.html"]
    assert html["tutorial/index.html"].count('src="../tutorial-figures/') >= 5  # its figures, rendered
    assert "Unreleased" in html["changelog/index.html"]
    assert not [p for p, text in html.items() if "MODEL.md" in text]
