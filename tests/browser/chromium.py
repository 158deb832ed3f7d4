"""Headless Chromium for the tests that look at a page as a reader does: find or install it, and measure a page's
layout after it has rendered (every image loaded, nothing wider than the window, no two blocks on top of each
other), plus the text a reader sees."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars")

# Runs in a page that holds the page under test in a same-origin iframe (file URLs, --allow-file-access-from-files):
# what a reader would see of it, as JSON in <pre id="layout">.
PROBE = """
<!doctype html><meta charset="utf-8"><pre id="layout"></pre>
<iframe id="page" src="%s" style="width:%dpx;height:800px;border:0"></iframe>
<script>
document.getElementById('page').addEventListener('load', () => {
  const doc = document.getElementById('page').contentDocument;
  const win = document.getElementById('page').contentWindow;
  const box = e => { const r = e.getBoundingClientRect();
    return {tag: e.tagName, id: e.id || e.className || '', x0: r.left, x1: r.right, y0: r.top + win.scrollY,
            y1: r.bottom + win.scrollY}; };
  const blocks = [...doc.querySelectorAll('img, table, h1, h2, h3, p, ul, pre, figure')]
    .filter(e => !e.parentElement.closest('table, figure, ul, p, pre'));
  const boxes = blocks.map(box);
  const overlaps = [];
  for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++) {
    const a = boxes[i], b = boxes[j];
    if (blocks[i].contains(blocks[j]) || blocks[j].contains(blocks[i])) continue;
    const w = Math.min(a.x1, b.x1) - Math.max(a.x0, b.x0), h = Math.min(a.y1, b.y1) - Math.max(a.y0, b.y0);
    if (w > 1 && h > 1) overlaps.push([a, b]);
  }
  const images = [...doc.images].map(i => ({alt: i.alt, complete: i.complete, natural: i.naturalWidth,
                                           shown: i.getBoundingClientRect().width}));
  document.getElementById('layout').textContent = JSON.stringify({
    width: win.innerWidth, scroll_width: doc.documentElement.scrollWidth, images, overlaps,
    text: doc.body.innerText});
});
</script>
"""


def chromium() -> str:
    """The browser's path; skips the test where none can be had (fails under CI, DPFDI_REQUIRE_BROWSER set)."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    done = subprocess.run(["bash", str(HERE / "install_chromium.sh")], capture_output=True, text=True)
    if shutil.which("chromium"):
        return shutil.which("chromium")
    message = ("Chromium could not be installed here (tests/browser/install_chromium.sh said: "
               f"{(done.stdout + done.stderr).strip()[-400:]!r})")
    if os.environ.get("DPFDI_REQUIRE_BROWSER"):  # CI sets it: there a missing browser fails the run
        pytest.fail(message)
    pytest.skip(message)


def run(browser: str, profile: Path, *args: str) -> str:
    done = subprocess.run([browser, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True,
                          timeout=180)
    return done.stdout


def layout(browser: str, page: Path, work: Path, width: int = 1200) -> dict:
    """The rendered page's layout and text at a window `width` px wide."""
    probe = work / f"probe-{page.stem}.html"
    probe.write_text(PROBE % (page.resolve().as_uri(), width))
    dom = run(browser, work / "profile", "--allow-file-access-from-files", f"--window-size={width + 40},900",
              "--virtual-time-budget=20000", "--dump-dom", probe.as_uri())
    m = re.search(r'<pre id="layout">(.*?)</pre>', dom, flags=re.S)
    assert m and m.group(1).strip(), f"the layout probe of {page.name} gave nothing: {dom[-400:]!r}"
    import html

    return json.loads(html.unescape(m.group(1)))
