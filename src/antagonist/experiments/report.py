"""A small document model for the reproduction report, rendered as Markdown and as HTML.

The report is built once as a list of blocks (headings, Markdown paragraphs, tables, the
verdict table, rows of figures) and written twice: ``REPORT.md`` links the figures,
``report.html`` (:mod:`~antagonist.experiments.report_html`) embeds them as base64 PNG, so
the HTML file is self-contained apart from the links to each figure's SVG and CSV.

Text given to :meth:`Report.text` is Markdown; table cells and captions are plain text
(their ``*`` are escaped, so ``K*`` stays ``K*``), except that `code` spans stay code.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from antagonist.experiments.claims import VERDICTS

__all__ = ["Report", "figure_links", "md_escape", "summary_line", "verdict_counts"]

AGREES = "agrees"
assert AGREES in VERDICTS


@dataclass
class Report:
    """Blocks of a report, in order."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def heading(self, text: str, level: int = 2):
        self.blocks.append(("heading", level, text))

    def text(self, markdown: str):
        self.blocks.append(("text", markdown))

    def table(self, header: list[str], rows: list[list[str]]):
        self.blocks.append(("table", header, rows))

    def claims(self, claims: list[dict], params: tuple[str, ...]):
        """The verdict table: one row per claim, ours and the verdict for each parameter set."""
        self.blocks.append(("claims", claims, tuple(params)))

    def figure(self, path: Path, caption: str):
        """A figure: ``path`` is the PNG (an SVG and a CSV of the same name sit beside it)."""
        self.figures([(path, caption)])

    def figures(self, figures: list[tuple[Path, str]]):
        """Figures to compare, side by side where the page is wide enough."""
        self.blocks.append(("figures", [(Path(p), c) for p, c in figures]))

    def to_markdown(self, base: Path) -> str:
        out = [f"# {self.title}", ""]
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                out += ["#" * block[1] + " " + block[2], ""]
            elif kind == "text":
                out += [block[1], ""]
            elif kind == "table":
                out += [*_md_table(block[1], block[2]), ""]
            elif kind == "claims":
                out += [summary_line(block[1], block[2]), ""]
                out += [*_md_table(*claims_table(block[1], block[2])), ""]
            elif kind == "figures":
                for path, caption in block[1]:
                    rel = path.relative_to(base).as_posix()
                    text = md_escape(caption)
                    links = ", ".join(f"[{label}]({target})" for label, target in figure_links(path, base))
                    out += [f"![{text}]({rel})", "", f"*{text}*" + (f" ({links})" if links else ""), ""]
        return "\n".join(out).rstrip() + "\n"

    def to_html(self, base: Path) -> str:
        """The report as one HTML page; ``base`` is the folder it is written to."""
        from antagonist.experiments.report_html import render

        return render(self, base)


def figure_links(path: Path, base: Path) -> list[tuple[str, str]]:
    """The files beside a figure's PNG that the report links to: ("SVG", rel) and ("data", rel), where they exist."""
    found = []
    for label, suffix in (("SVG", ".svg"), ("data", ".csv")):
        if path.with_suffix(suffix).is_file():
            found.append((label, path.with_suffix(suffix).relative_to(base).as_posix()))
    return found


def claims_table(claims: list[dict], params) -> tuple[list[str], list[list[str]]]:
    """The verdict table's header and rows, as plain text."""
    header = ["source", "quantity", "paper"]
    for p in params:
        header += [f"ours ({p})", f"verdict ({p})"]
    header.append("reason")
    rows = []
    for c in claims:
        r = [c["section"], c["quantity"], c["paper"]]
        for p in params:
            r += [c["ours"][p], c["verdict"][p]]
        r.append(claim_reason(c, params))
        rows.append(r)
    return header, rows


def claim_reason(claim: dict, params) -> str:
    """The reason, once if every parameter set gives the same one."""
    reasons = {claim["reason"][p] for p in params}
    return "; ".join(f"{p}: {claim['reason'][p]}" for p in params) if len(reasons) > 1 else reasons.pop()


def verdict_counts(claims: list[dict], params=None) -> Counter:
    """How many verdicts of each kind (over ``params``, default all parameter sets)."""
    return Counter(v for c in claims for p, v in c["verdict"].items() if params is None or p in params)


def summary_line(claims: list[dict], params) -> str:
    """E.g. "34 of 48 verdicts agree with the paper (paper: 16 of 24; calibrated: 18 of 24)."."""
    total = verdict_counts(claims, params)
    agree = AGREES
    line = f"{total[agree]} of {sum(total.values())} verdicts agree with the paper"
    if len(params) > 1:
        parts = []
        for p in params:
            n = verdict_counts(claims, (p,))
            parts.append(f"{p}: {n[agree]} of {sum(n.values())}")
        line += " (" + "; ".join(parts) + ")"
    return line + "."


def md_escape(text: str) -> str:
    """Plain text as Markdown: ``*`` and ``\\`` escaped outside `code` spans."""
    parts = str(text).split("`")
    return "`".join(p if i % 2 else re.sub(r"([\\*])", r"\\\1", p) for i, p in enumerate(parts))


def _cell(value) -> str:
    return md_escape(str(value)).replace("|", "\\|").replace("\n", " ")


def _md_table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    return out + ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
