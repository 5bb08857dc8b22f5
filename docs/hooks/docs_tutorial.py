"""The tutorial notebook (``docs/tutorial.md``, jupytext Markdown): run it, render it.

:func:`execute` reads the notebook with jupytext and runs it top to bottom in a fresh
``python3`` kernel (nbclient; the kernel inherits this process's environment, so
``NUMBA_CACHE_DIR`` reaches it). :func:`to_markdown` turns the executed notebook back into
Markdown for the site: each code cell as a code block followed by its printed output and
its figures (written as PNG files next to the page). ``docs_site.py`` does both when the
site is built; ``tests/test_docs.py`` runs :func:`execute` on its own.
"""

from __future__ import annotations

import base64
import os
from pathlib import Path

__all__ = ["FIGURE_FOLDER", "execute", "executed_markdown", "to_markdown"]

#: Where the tutorial's figures go in the site (beside the page).
FIGURE_FOLDER = "tutorial-figures"

#: matplotlib's inline backend: figures become PNG outputs of their cells.
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


class TutorialError(RuntimeError):
    """A cell of the tutorial raised, or printed no output where one was expected."""


def execute(path: Path, *, timeout: float = 300, env: dict[str, str] | None = None):
    """The notebook at ``path``, executed; raises nbclient's error naming the failing cell."""
    import tempfile

    import jupytext
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient

    notebook = jupytext.read(path)
    before = dict(os.environ)
    os.environ.update(env or {})
    try:
        # The kernel talks over Unix sockets in a folder of its own, not over TCP.
        with tempfile.TemporaryDirectory() as sockets:
            km = KernelManager(kernel_name="python3", transport="ipc", ip=os.path.join(sockets, "kernel"))
            client = NotebookClient(
                notebook,
                km=km,
                timeout=timeout,
                shutdown_kernel="immediate",
                resources={"metadata": {"path": str(Path(path).parent)}},
            )
            try:
                # cleanup_kc: nbclient stops a kernel it was given, and closes its channels.
                client.execute(cleanup_kc=True)
            finally:
                if km.has_kernel:
                    km.shutdown_kernel(now=True)
    finally:
        os.environ.clear()
        os.environ.update(before)
    return notebook


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def to_markdown(notebook, *, folder: str = FIGURE_FOLDER) -> tuple[str, dict[str, bytes]]:
    """Markdown of an executed notebook, and its figures as ``{site path: PNG bytes}``."""
    parts: list[str] = []
    images: dict[str, bytes] = {}
    for i, cell in enumerate(notebook.cells):
        if cell.cell_type == "markdown":
            parts.append(_text(cell.source).strip() + "\n")
            continue
        if cell.cell_type != "code":
            continue
        parts.append("```python\n" + _text(cell.source).strip() + "\n```\n")
        for k, output in enumerate(cell.get("outputs", [])):
            kind = output.get("output_type")
            if kind == "error":
                raise TutorialError(f"cell {i} raised {output.get('ename')}: {output.get('evalue')}")
            if kind == "stream":
                text = _text(output.get("text", "")).rstrip()
                if text and output.get("name") == "stdout":
                    parts.append("```text\n" + text + "\n```\n")
                continue
            data = output.get("data", {})
            if "image/png" in data:
                name = f"{folder}/cell-{i:02d}-{k}.png"
                images[name] = base64.b64decode(_text(data["image/png"]))
                parts.append(f"![Output of the cell above]({name})\n")
            elif "text/plain" in data:
                parts.append("```text\n" + _text(data["text/plain"]).rstrip() + "\n```\n")
    return "\n".join(parts), images


def executed_markdown(path: Path) -> tuple[str, dict[str, bytes]]:
    """Run the tutorial with matplotlib's inline backend and render it (see :func:`to_markdown`)."""
    return to_markdown(execute(path, env={"MPLBACKEND": INLINE_BACKEND}))
