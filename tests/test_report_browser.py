"""`report.html` in a real browser: headless Chromium lays it out at 1400 and 400 px.

Chromium loads a copy of the session's report (``reproduction_dir`` in conftest.py) with a
probe script appended; after load the script writes what it measured into the page as
JSON, and ``--dump-dom`` prints the page. The checks: the page never scrolls sideways (wide
tables scroll in their own box), every image decoded, each experiment's figures stand side
by side when wide and stack when narrow, and every link of the contents has its target.
Screenshots at both widths must be pictures, not blank pages.

Skipped where Chromium is missing, except in CI (``CI=true``), where that fails: .ci/run
installs Debian's ``chromium``.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess

import matplotlib.image as mpimg
import numpy as np
import pytest

CHROMIUM = next(
    (
        p
        for p in (shutil.which("chromium"), shutil.which("chromium-browser"), "/usr/bin/chromium")
        if p and os.path.exists(p)
    ),
    None,
)

if CHROMIUM is None:
    if os.environ.get("CI") == "true":
        pytest.fail("Chromium is missing in CI: .ci/run installs Debian's chromium", pytrace=False)
    pytest.skip("headless Chromium is not installed (Debian: apt-get install chromium)", allow_module_level=True)

WIDTHS = (1400, 400)
N_IMAGES = 35  # 18 paper figures (9 experiments x 2 parameter sets), 9 ambiguities, 8 beyond the paper

# Headless Chromium lays a page out at least 500 px wide, whatever --window-size says (its
# screenshots are then cropped, not narrower layouts). So the report is shown in an iframe
# of the width under test, inside a wider window; the iframe is the page's viewport.
FRAME = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><style>html,body{{margin:0}}iframe{{border:0;display:block}}</style></head>
<body><iframe id="report" style="width:{width}px;height:{height}px" srcdoc="{srcdoc}"></iframe>
<script>{script}</script></body></html>
"""
HEIGHT = 3000

PROBE = """
const frame = document.getElementById("report");
function probe() {
  const w = frame.contentWindow, d = frame.contentDocument;
  const imgs = [...d.images];
  const rows = [...d.querySelectorAll(".figure-row")].filter(r => r.children.length > 1);
  const sideBySide = rows.map(r => {
    const [a, b] = [...r.children].map(f => f.getBoundingClientRect());
    return Math.abs(a.top - b.top) < 1 && b.left >= a.right;
  });
  const targets = [...d.querySelectorAll("nav.toc a")].map(a => a.getAttribute("href").slice(1));
  const out = document.createElement("pre");
  out.id = "probe-result";
  out.textContent = JSON.stringify({
    innerWidth: w.innerWidth,
    scrollWidth: d.documentElement.scrollWidth,
    bodyScrollWidth: d.body.scrollWidth,
    viewport: (d.querySelector('meta[name="viewport"]') || {}).content,
    images: imgs.length,
    broken: imgs.filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt),
    wider: imgs.filter(i => i.getBoundingClientRect().right > w.innerWidth + 1).map(i => i.alt),
    sideBySide: sideBySide,
    tables: d.querySelectorAll("table").length,
    wrapped: d.querySelectorAll(".table-wrap > table").length,
    tocLinks: targets.length,
    missingTargets: targets.filter(t => !d.getElementById(t)),
    badges: d.querySelectorAll("td .badge").length,
  });
  document.body.appendChild(out);
}
if (frame.contentDocument && frame.contentDocument.readyState === "complete" && frame.contentDocument.body
    && frame.contentDocument.body.childElementCount) probe();
else frame.addEventListener("load", probe);
"""


def framed(report, folder, width: int, script: str = "") -> str:
    """A page showing ``report`` in an iframe ``width`` px wide, as a file:// URL."""
    page = folder / f"frame-{width}.html"
    srcdoc = html.escape(report.read_text(), quote=True)
    page.write_text(FRAME.format(width=width, height=HEIGHT, srcdoc=srcdoc, script=script))
    return page.as_uri()


def chromium(tmp_path, width: int, *args: str) -> subprocess.CompletedProcess:
    """Run headless Chromium with a window wider than ``width`` and a profile of its own."""
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        f"--user-data-dir={tmp_path / 'profile'}",
        f"--window-size={width + 100},{HEIGHT}",
        *args,
    ]
    return subprocess.run(command, capture_output=True, text=True, timeout=180, check=True)


@pytest.fixture(scope="module")
def report(reproduction_dir):
    return reproduction_dir / "report.html"


@pytest.mark.parametrize("width", WIDTHS)
def test_report_lays_out_without_sideways_scrolling(report, tmp_path, width):
    url = framed(report, tmp_path, width, PROBE)
    dom = chromium(tmp_path, width, "--virtual-time-budget=10000", "--dump-dom", url).stdout
    m = re.search(r'<pre id="probe-result">(.*?)</pre>', dom, re.S)
    assert m, "the probe did not run:\n" + dom[-2000:]
    probe = json.loads(html.unescape(m[1]))
    assert probe["innerWidth"] == width
    assert probe["viewport"] == "width=device-width, initial-scale=1"
    assert probe["scrollWidth"] <= width, probe  # the page itself does not scroll sideways
    assert probe["bodyScrollWidth"] <= width, probe
    assert probe["images"] == N_IMAGES
    assert probe["broken"] == [], probe["broken"]
    assert probe["wider"] == [], probe["wider"]
    assert probe["tables"] >= 1
    assert probe["wrapped"] == probe["tables"]
    assert probe["tocLinks"] > 20
    assert probe["missingTargets"] == []
    assert probe["badges"] == 48  # 24 claims x 2 parameter sets
    # Each experiment's paper and calibrated figures (and the arm's four beyond the paper): side by
    # side when wide, stacked when narrow.
    assert len(probe["sideBySide"]) == 10
    assert all(probe["sideBySide"]) if width >= 1000 else not any(probe["sideBySide"])


@pytest.mark.parametrize("width", WIDTHS)
def test_report_screenshot_is_a_page_not_a_blank(report, tmp_path, width):
    shot = tmp_path / f"report-{width}.png"
    chromium(tmp_path, width, f"--screenshot={shot}", framed(report, tmp_path, width))
    img = mpimg.imread(shot)
    assert img.shape[:2] == (HEIGHT, width + 100)
    assert np.all(img[:, width:, :3] == 1.0)  # the window beyond the frame: white
    img = img[:, :width]
    mpimg.imsave(shot, img)  # the report at this width, for a person to look at
    ink = np.any(np.abs(img[..., :3] - 1.0) > 0.2, axis=-1)  # pixels clearly not white
    assert ink.mean() > 0.01
    # Text reaches down the page: ink in the lowest third too.
    assert ink[2000:].mean() > 0.005
