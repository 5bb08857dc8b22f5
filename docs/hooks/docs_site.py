"""MkDocs hooks of the documentation site (``hooks:`` in ``mkdocs.yml``).

At build time they:

* add the generated reference pages (the scenario and sweep file references from the
  code's field tables and readers, :mod:`docs_scenario_ref`, :mod:`docs_sweep_ref`; the
  command line from its parser, :mod:`docs_cli_ref`);
* add ``changelog.md``, the project's ``CHANGELOG.md`` with its links made relative to the site;
* run the tutorial and render it with its outputs and figures (:mod:`docs_tutorial`);
  with ``ANTAGONIST_DOCS_EXECUTE=0`` in the environment (quicker, for ``mkdocs serve``)
  it is shown as the Markdown it is stored as, without outputs;
* turn the docstrings' citations of the project's specification (``MODEL.md 5.2``; that
  file is not part of the repository) into links to the section of this site that holds
  the same material, and Sphinx roles (``:class:`X```) into plain code
  (:mod:`docs_citations`), and check that every such link's anchor exists.

Warnings go through MkDocs' logger, so ``mkdocs build --strict`` fails on them.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

# Imported now: MkDocs puts this folder on sys.path only while it loads the hook.
import docs_cli_ref
import docs_scenario_ref
import docs_sweep_ref
import docs_tutorial
from docs_citations import cite_links, log, strip_roles
from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]

_links: list[tuple[str, str, str]] = []  # (page, target page, anchor) of every citation link made

#: Site path of each generated reference page -> the function that writes its Markdown.
GENERATED_PAGES = {
    "reference/scenario-file.md": docs_scenario_ref.scenario_reference,
    "reference/sweep-file.md": docs_sweep_ref.sweep_reference,
    "reference/cli.md": docs_cli_ref.cli_reference,
}


def _changelog_markdown() -> str:
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    # Links into docs/ are written from the repository's root; the site's root is docs/.
    return re.sub(r"\]\(docs/", "](", text)


def on_files(files: Files, config) -> Files:
    for path, make in GENERATED_PAGES.items():
        files.append(File.generated(config, path, content=make()))
    files.append(File.generated(config, "changelog.md", content=_changelog_markdown()))
    if os.environ.get("ANTAGONIST_DOCS_EXECUTE", "1").lower() not in ("0", "false", "no"):
        tutorial = files.get_file_from_path("tutorial.md")
        files.remove(tutorial)
        markdown, images = docs_tutorial.executed_markdown(Path(tutorial.abs_src_path))
        files.append(File.generated(config, "tutorial.md", content=markdown))
        for name, data in images.items():
            files.append(File.generated(config, name, content=data))
    return files


def on_page_content(html: str, page, config, files: Files) -> str:
    def url_of(src: str) -> str:
        target = files.get_file_from_path(src)
        if target is None:
            log.warning("a citation links to %s, which is not a page of this site", src)
            return src
        return target.url_relative_to(page.file)

    html, used = cite_links(html, url_of)
    _links.extend((page.file.src_uri, target, anchor) for target, anchor in used)
    return strip_roles(html)


def _anchors(toc) -> set[str]:
    out: set[str] = set()
    for item in toc:
        out.add(item.id)
        out |= _anchors(item.children)
    return out


def on_env(env, config, files: Files):
    # Every page has been rendered by now: check that the anchors the citations link to exist.
    for src, target, anchor in sorted(set(_links)):
        page = files.get_file_from_path(target).page
        if page is None or anchor not in _anchors(page.toc):
            log.warning("%s: a citation links to %s#%s, which has no such heading", src, target, anchor)
    _links.clear()
    return env
