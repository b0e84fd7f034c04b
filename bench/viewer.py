"""Size of the viewer page and its time to first frame in headless chromium.

    .venv/bin/python bench/viewer.py [--runs N] [--screenshot OUT.png]

For clips of 1,064 frames (the 31-joint CMU sample clip repeated: 38 joints with end
sites) and 10,000 frames, prints the page size, the time to build it in Python, and
the time from navigation to the first drawn frame in Debian's chromium (the page's
``window.kinemathViewer.firstFrameMs``, and the wall time of ``goto`` until the viewer
is ready), the median over ``--runs`` fresh pages. Needs /usr/bin/chromium
(``make browser``) and Playwright (requirements-dev.txt).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

import kinemath
from kinemath import viewer

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def clip(frames: int) -> kinemath.Motion:
    m = kinemath.read_bvh(kinemath.sample_bvh("deep-motion-editing_example.bvh"))
    return kinemath.Motion.concatenate([m] * (frames // len(m) + 1))[:frames]


def first_frame(browser, path: str, runs: int, screenshot: str | None):
    page_ms, wall_ms = [], []
    for n in range(runs):
        context = browser.new_context(viewport={"width": 1000, "height": 650})
        context.route("**/*", lambda r: r.continue_() if r.request.url.startswith(("file:", "data:"))
                      else r.abort())
        page = context.new_page()
        start = time.perf_counter()
        page.goto("file://" + path)
        page.wait_for_function("window.kinemathViewer && window.kinemathViewer.ready", polling=5)
        wall_ms.append(1000 * (time.perf_counter() - start))
        page_ms.append(page.evaluate("window.kinemathViewer.firstFrameMs"))
        if screenshot and n == 0:
            page.screenshot(path=screenshot)
        context.close()
    return statistics.median(page_ms), statistics.median(wall_ms)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--screenshot", default=None, help="save a screenshot of the 1,064-frame page")
    args = ap.parse_args()
    if not os.access(CHROMIUM, os.X_OK):
        print(f"{CHROMIUM} is missing (make browser installs it): no browser timings")
        return 1
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        print(f"{'clip':>28} {'page MB':>8} {'build s':>8} {'first frame ms (page)':>22} {'goto->ready ms':>15}")
        for frames in (1064, 10_000):
            m = clip(frames)
            start = time.perf_counter()
            page = viewer.html(m)
            build = time.perf_counter() - start
            path = os.path.join(tmp, f"clip{frames}.html")
            with open(path, "w", encoding="utf-8") as f:
                f.write(page)
            shot = args.screenshot if frames == 1064 else None
            page_ms, wall_ms = first_frame(browser, path, args.runs, shot)
            name = f"{frames} frames x {len(m.skeleton)} joints"
            print(f"{name:>28} {len(page.encode()) / 1e6:8.2f} {build:8.3f} {page_ms:22.0f} {wall_ms:15.0f}")
        browser.close()
    print(f"(median of {args.runs} fresh pages; budget for 1,064 frames: under 2 MB and 1,000 ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
