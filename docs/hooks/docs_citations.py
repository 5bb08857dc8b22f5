"""Citations of the project's specification in the docstrings, made into links of the site.

The docstrings cite the specification the project was built from as ``MODEL.md 5.2``;
that file is not part of the repository. The same material is on the site, in
``docs/model.md`` and ``docs/controller.md``: :data:`MODEL_MD_SECTIONS` says where, and
:func:`cite_links` turns each citation in a rendered page into links there.
:func:`strip_roles` shows the docstrings' Sphinx roles (``:class:`~a.b.C```) as plain code.
"""

from __future__ import annotations

import html as html_lib
import logging
import re
from collections.abc import Callable

__all__ = ["MODEL_MD_SECTIONS", "cite_links", "sections", "strip_roles"]

log = logging.getLogger("mkdocs.hooks.antagonist")

#: Section of the project's specification (``MODEL.md``, kept outside the repository)
#: cited by the docstrings -> (page, anchor, label) of the site that holds that material.
MODEL_MD_SECTIONS: dict[str, tuple[str, str, str]] = {
    "1": ("model.md", "conventions", "the model: conventions"),
    "2": ("model.md", "where-we-depart-from-the-printed-paper-or-fill-a-gap", "the model: departures from the paper"),
    "3": ("model.md", "static-analysis", "the model: static analysis"),
    "4": ("controller.md", "blocks-in-the-order-they-run-at-each-sample", "the controller: blocks"),
    "5": ("model.md", "where-we-depart-from-the-printed-paper-or-fill-a-gap", "the model: departures from the paper"),
    "5.1": ("model.md", "where-we-depart-from-the-printed-paper-or-fill-a-gap", "the model: load mass"),
    "5.2": ("model.md", "where-we-depart-from-the-printed-paper-or-fill-a-gap", "the model: V_max"),
    "5.3": ("controller.md", "choices-where-the-paper-is-silent-or-ambiguous", "the controller: gain c_S"),
    "5.4": ("controller.md", "choices-where-the-paper-is-silent-or-ambiguous", "the controller: offset sign"),
    "5.5": ("controller.md", "choices-where-the-paper-is-silent-or-ambiguous", "the controller: unstated details"),
}

# "MODEL.md 5.2", "MODEL.md 4, 5.3-5.5", "MODEL.md 4 and 5.5", "MODEL.md 3, 5.1"
_SECTION = r"\d(?:\.\d)?"
_CITATION = re.compile(rf"MODEL\.md\s+({_SECTION}(?:\s*(?:,|and|-|–)\s*{_SECTION})*)")
_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):<code>(~?)([^<]+)</code>")


def sections(text: str) -> list[str]:
    """``"4, 5.3-5.5"`` -> ``["4", "5.3", "5.4", "5.5"]``."""
    out: list[str] = []
    parts = re.split(r"\s*(,|and|-|–)\s*", text)
    i = 0
    while i < len(parts):
        token = parts[i]
        if token in ("-", "–") and out and i + 1 < len(parts):
            lo, hi = out[-1], parts[i + 1]
            if "." in lo and "." in hi and lo.split(".")[0] == hi.split(".")[0]:
                major = lo.split(".")[0]
                out += [f"{major}.{k}" for k in range(int(lo.split(".")[1]) + 1, int(hi.split(".")[1]) + 1)]
            else:
                out.append(hi)
            i += 2
            continue
        if token not in (",", "and", ""):
            out.append(token)
        i += 1
    return out


def cite_links(html: str, url_of: Callable[[str], str]) -> tuple[str, list[tuple[str, str]]]:
    """``html`` with every ``MODEL.md N`` citation replaced by links; also the (page, anchor) pairs."""
    used: list[tuple[str, str]] = []

    def replace(match: re.Match) -> str:
        links, seen = [], set()
        for section in sections(match.group(1)):
            if section not in MODEL_MD_SECTIONS:
                log.warning(
                    "a citation of section %s of the specification has no page to link to: %r", section, match[0]
                )
                continue
            page, anchor, label = MODEL_MD_SECTIONS[section]
            if (page, anchor, label) in seen:
                continue
            seen.add((page, anchor, label))
            used.append((page, anchor))
            links.append(f'<a href="{url_of(page)}#{anchor}">{html_lib.escape(label)}</a>')
        return ", ".join(links) or match[0]

    # Not inside code blocks: a link there would break the highlighted code.
    pieces = re.split(r"(<pre\b.*?</pre>)", html, flags=re.S)
    text = "".join(p if p.startswith("<pre") else _CITATION.sub(replace, p) for p in pieces)
    return text, used


def strip_roles(html: str) -> str:
    """``:class:`~a.b.C``` (a Sphinx role, rendered as text and code) -> ``C`` as code."""

    def replace(match: re.Match) -> str:
        target = match.group(2)
        return f"<code>{target.rsplit('.', 1)[-1] if match.group(1) else target}</code>"

    return _ROLE.sub(replace, html)
