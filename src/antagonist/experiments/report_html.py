"""The reproduction report as one HTML page (see :class:`~antagonist.experiments.report.Report`).

Markdown (the report's text, its table cells and captions) is rendered by markdown-it-py
(CommonMark with tables; raw HTML in the text is escaped, not passed through). The page
adds what a browser can show and Markdown cannot: a summary of the verdicts at the top, a
table of contents, verdicts as coloured badges, and each experiment's figures side by side
(one column on narrow screens). The PNGs are embedded as base64 data, so the page needs no
other file to be read; each figure links to its SVG and CSV beside it. Wide tables scroll
sideways in their own box, so the page itself never does (down to 400 px wide).
"""

from __future__ import annotations

import base64
import html
import struct
from pathlib import Path

from markdown_it import MarkdownIt

from antagonist.experiments.claims import VERDICTS, slug
from antagonist.experiments.report import (
    AGREES,
    Report,
    _md_table,
    claim_reason,
    figure_links,
    md_escape,
    summary_line,
    verdict_counts,
)

__all__ = ["render"]

STYLE = """
:root{--fg:#1f2328;--muted:#59636e;--line:#d1d9e0;--bg-alt:#f6f8fa;--link:#0969da;
--agrees:#1a7f37;--agrees-bg:#dafbe1;--differs:#bc4c00;--differs-bg:#fff1e5;--other:#59636e;--other-bg:#eaeef2}
*{box-sizing:border-box}
html{-webkit-text-size-adjust:100%}
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif;color:var(--fg);
line-height:1.5;margin:0 auto;max-width:1400px;padding:0 1.25rem 3rem}
h1{font-size:1.7rem;margin:1.5rem 0 .5rem;line-height:1.25}
h2{font-size:1.35rem;margin:2.5rem 0 .75rem;padding-bottom:.3rem;border-bottom:1px solid var(--line)}
h3{font-size:1.1rem;margin:1.75rem 0 .5rem}
h1,h2,h3,p,li,figcaption{overflow-wrap:anywhere}
a{color:var(--link)}
.anchor{color:var(--muted);text-decoration:none;font-weight:normal;margin-left:.35em;opacity:.4}
h2:hover .anchor,h3:hover .anchor{opacity:1}
code{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.9em;background:var(--bg-alt);
padding:.1em .3em;border-radius:4px}
.summary{font-size:1.1rem;margin:.5rem 0 1rem;padding:.75rem 1rem;background:var(--bg-alt);border-radius:8px;
border-left:4px solid var(--agrees)}
.summary .badge{margin-left:.25em}
nav.toc{border:1px solid var(--line);border-radius:8px;padding:.5rem 1rem;margin:1rem 0}
nav.toc>ul{padding-left:1.1rem;margin:.25rem 0}
nav.toc ul ul{padding-left:1.1rem;font-size:.92em;columns:2 20rem;column-gap:2rem}
nav.toc li li{break-inside:avoid}
nav.toc h2{font-size:1rem;border:0;margin:.25rem 0;padding:0}
.badge{display:inline-block;padding:.05em .55em;border-radius:999px;font-size:.85em;font-weight:600;
white-space:nowrap;border:1px solid currentColor;color:var(--other);background:var(--other-bg)}
.badge-agrees{color:var(--agrees);background:var(--agrees-bg)}
.badge-differs{color:var(--differs);background:var(--differs-bg)}
.table-wrap{overflow-x:auto;margin:1rem 0;border:1px solid var(--line);border-radius:8px}
table{border-collapse:collapse;font-size:.88rem;width:100%}
th,td{border-bottom:1px solid var(--line);padding:.4rem .55rem;vertical-align:top;text-align:left}
th{background:var(--bg-alt);white-space:nowrap}
tbody tr:nth-child(even){background:#fbfcfd}
tbody tr:target{background:#fff8c5}
td.source{white-space:nowrap}td.quantity{min-width:14rem}td.paper{min-width:6rem}td.ours{min-width:11rem}
td.reason{min-width:16rem;color:var(--muted)}
.figure-row{display:grid;grid-template-columns:repeat(auto-fit,minmax(min(100%,28rem),1fr));gap:1rem 1.5rem;
align-items:start}
figure{margin:0}
figure img{display:block;width:100%;height:auto;border:1px solid var(--line);border-radius:6px;background:#fff}
figcaption{font-size:.9rem;color:var(--muted);margin-top:.35rem}
figcaption .links{white-space:nowrap}
"""


def render(report: Report, base: Path) -> str:
    """``report`` as one HTML page, to be written into the folder ``base``."""
    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    ids: set[str] = set()
    toc: list[tuple[int, str, str]] = []
    body: list[str] = []
    for block in report.blocks:
        kind = block[0]
        if kind == "heading":
            level, text = block[1], block[2]
            anchor = _unique(slug(text) or "section", ids)
            inline = md.renderInline(md_escape(text))
            toc.append((level, anchor, inline))
            body.append(
                f'<h{level} id="{anchor}">{inline}<a class="anchor" href="#{anchor}" aria-label="link to this section">'
                f"#</a></h{level}>"
            )
        elif kind == "text":
            body.append(md.render(block[1]))
        elif kind == "table":
            body.append(_wrap(md.render("\n".join(_md_table(block[1], block[2])))))
        elif kind == "claims":
            body.append(_claims(md, block[1], block[2]))
        elif kind == "figures":
            body.append(_figures(md, block[1], base))
    head = [f"<h1>{html.escape(report.title)}</h1>"]
    for block in report.blocks:
        if block[0] == "claims":
            head.append(_summary(block[1], block[2]))
    head.append(_toc(toc))
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(report.title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        + "\n".join([*head, "<main>", *body, "</main>"])
        + "\n</body>\n</html>\n"
    )


def _unique(anchor: str, taken: set[str]) -> str:
    out, n = anchor, 1
    while out in taken:
        n += 1
        out = f"{anchor}-{n}"
    taken.add(out)
    return out


def _wrap(table_html: str) -> str:
    """A table in a box of its own that scrolls sideways, so the page does not."""
    return f'<div class="table-wrap">{table_html}</div>'


def badge(verdict: str, text: str | None = None, title: str = "") -> str:
    """A verdict as a coloured badge; ``text`` (default: the verdict) is what it says."""
    kind = verdict if verdict in VERDICTS else "other"
    tip = f' title="{html.escape(title)}"' if title else ""
    return f'<span class="badge badge-{kind}"{tip}>{html.escape(verdict if text is None else text)}</span>'


def _summary(claims: list[dict], params) -> str:
    counts = verdict_counts(claims, params)
    kinds = [k for k in VERDICTS if counts[k]] + sorted(k for k in counts if k not in VERDICTS)
    badges = " ".join(badge(k, f"{counts[k]} {k}", VERDICTS.get(k, "")) for k in kinds)
    return (
        f'<p class="summary" data-agree="{counts[AGREES]}" data-total="{sum(counts.values())}">'
        f"{html.escape(summary_line(claims, params))} {badges}</p>"
    )


def _toc(entries: list[tuple[int, str, str]]) -> str:
    out = ['<nav class="toc" aria-label="contents"><h2>Contents</h2><ul>']
    open_sub = False
    for level, anchor, inline in entries:
        if level == 2:
            if open_sub:
                out.append("</ul></li>")
                open_sub = False
            elif len(out) > 1:
                out.append("</li>")
            out.append(f'<li><a href="#{anchor}">{inline}</a>')
        else:
            if not open_sub:
                out.append("<ul>")
                open_sub = True
            out.append(f'<li><a href="#{anchor}">{inline}</a></li>')
    out.append("</ul></li>" if open_sub else "</li>" if len(out) > 1 else "")
    out.append("</ul></nav>")
    return "".join(out)


def _claims(md: MarkdownIt, claims: list[dict], params) -> str:
    def cell(text) -> str:
        return md.renderInline(md_escape(str(text)))

    head = ["source", "quantity", "paper"]
    for p in params:
        head += [f"ours (<code>{html.escape(p)}</code>)", f"verdict (<code>{html.escape(p)}</code>)"]
    head.append("reason")
    rows = []
    for c in claims:
        tds = [
            f'<td class="source">{cell(c["section"])}</td>',
            f'<td class="quantity">{cell(c["quantity"])}</td>',
            f'<td class="paper">{cell(c["paper"])}</td>',
        ]
        for p in params:
            tds.append(f'<td class="ours">{cell(c["ours"][p])}</td>')
            tds.append(f"<td>{badge(c['verdict'][p], title=c.get('criterion', ''))}</td>")
        tds.append(f'<td class="reason">{cell(claim_reason(c, params))}</td>')
        row_id = f' id="{html.escape(c["id"])}"' if c.get("id") else ""
        rows.append(f"<tr{row_id}>" + "".join(tds) + "</tr>")
    table = (
        "<table><thead><tr>"
        + "".join(f"<th>{h}</th>" for h in head)
        + "</tr></thead><tbody>\n"
        + "\n".join(rows)
        + "\n</tbody></table>"
    )
    return _wrap(table)


def _figures(md: MarkdownIt, figures: list[tuple[Path, str]], base: Path) -> str:
    out = ['<div class="figure-row">']
    for path, caption in figures:
        data = path.read_bytes()
        size = _png_size(data)
        dims = f' width="{size[0]}" height="{size[1]}"' if size else ""
        alt = html.escape(caption)
        out.append(
            f'<figure id="{html.escape(slug(path.stem))}">'
            f'<img alt="{alt}"{dims} src="data:image/png;base64,{base64.b64encode(data).decode("ascii")}">'
            f"<figcaption>{md.renderInline(md_escape(caption))}{_links(path, base)}</figcaption></figure>"
        )
    out.append("</div>")
    return "\n".join(out)


def _links(path: Path, base: Path) -> str:
    found = figure_links(path, base)
    links = [f'<a href="{html.escape(rel)}">{"CSV" if label == "data" else label}</a>' for label, rel in found]
    return f' <span class="links">({", ".join(links)})</span>' if links else ""


def _png_size(data: bytes) -> tuple[int, int] | None:
    if data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR":
        return struct.unpack(">II", data[16:24])
    return None
