"""Size of the viewer page and its time to first frame in headless chromium.

    .venv/bin/python bench/viewer.py [--runs N] [--screenshot OUT.png]

For clips of 1,064 frames (the 31-joint CMU sample clip repeated: 38 joints with end
sites) and 10,000 frames, prints the page size, the time to build it in Python, and
the time from navigation to the first drawn frame in Debian's chromium (the page's
``window.kinemathViewer.firstFrameMs``, and the wall time of ``goto`` until the viewer
is ready, which includes starting a fresh page's process; an empty page shows that
share), the median over ``--runs`` fresh pages. The peer is three.js's own BVHLoader
parsing the same clip (written as BVH with 4 decimals) in the page, on the same
three.js, and the ratio of the first-frame times is printed. Needs /usr/bin/chromium
(``make browser``), Playwright (requirements-dev.txt) and, for the peer, npm.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from importlib import resources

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
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        start = time.perf_counter()
        page.goto("file://" + path)
        page.wait_for_function("window.kinemathViewer && window.kinemathViewer.ready", polling=5)
        wall_ms.append(1000 * (time.perf_counter() - start))
        page_ms.append(page.evaluate("window.kinemathViewer.firstFrameMs"))
        if errors:
            raise RuntimeError(f"{path}: {errors}")
        if screenshot and n == 0:
            page.screenshot(path=screenshot)
        context.close()
    return statistics.median(page_ms), statistics.median(wall_ms)


def loader_page(bvh_text: str, folder: str) -> str | None:
    """The peer: three.js's own BVHLoader (from the npm package ``three`` of the vendored
    version, fetched with ``npm pack``) parsing the BVH text in the page, with a
    SkeletonHelper and an AnimationMixer at frame 0, on the same vendored three.js and
    the same import map. None when npm is missing or cannot fetch the package."""
    version = (resources.files("kinemath") / "vendor" / "three" / "VERSION").read_text().strip()
    try:
        subprocess.run(["npm", "pack", "--silent", f"three@{version}"], cwd=folder, check=True,
                       capture_output=True, timeout=300)
        with tarfile.open(os.path.join(folder, f"three-{version}.tgz")) as tar:
            member = tar.extractfile("package/examples/jsm/loaders/BVHLoader.js")
            loader = member.read().decode("utf-8")
    except (OSError, subprocess.SubprocessError, KeyError) as e:
        print(f"(no BVHLoader peer: {e})")
        return None
    imports = {"three": viewer._module_url(viewer._vendor("three.module.min.js")),
               "three/addons/loaders/BVHLoader.js": viewer._module_url(loader)}
    script = """
import * as THREE from "three";
import { BVHLoader } from "three/addons/loaders/BVHLoader.js";
const result = new BVHLoader().parse(document.getElementById("bvh").textContent);
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setSize(innerWidth, innerHeight);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
const root = result.skeleton.bones[0];
scene.add(root, new THREE.SkeletonHelper(root), new THREE.GridHelper(400, 40));
const mixer = new THREE.AnimationMixer(root);
mixer.clipAction(result.clip).play();
mixer.update(0);
const camera = new THREE.PerspectiveCamera(40, innerWidth / innerHeight, 1, 5000);
camera.position.set(150, 150, 400);
camera.lookAt(0, 80, 0);
renderer.render(scene, camera);
window.kinemathViewer = { ready: true, firstFrameMs: performance.now() };
"""
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><style>body{margin:0}</style>"
            f"<script type='importmap'>{viewer._script_json({'imports': imports})}</script></head><body>"
            f"<script type='text/plain' id='bvh'>{bvh_text}</script>"
            f"<script type='module'>{script}</script></body></html>")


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
        blank = os.path.join(tmp, "blank.html")
        with open(blank, "w") as f:  # the same steps on a page that draws nothing: the browser's share
            f.write("<!DOCTYPE html><script>window.kinemathViewer = {ready: true, firstFrameMs: performance.now()}"
                    "</script>")
        page_ms, wall_ms = first_frame(browser, blank, args.runs, None)
        print(f"{'(an empty page)':>28} {'':>8} {'':>8} {page_ms:22.0f} {wall_ms:15.0f}")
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
            peer = loader_page(m.to_bvh(decimals=4), tmp)
            if peer is not None:
                path = os.path.join(tmp, f"loader{frames}.html")
                with open(path, "w", encoding="utf-8") as f:
                    f.write(peer)
                peer_ms, peer_wall = first_frame(browser, path, args.runs, None)
                print(f"{'  three.js BVHLoader':>28} {len(peer.encode()) / 1e6:8.2f} {'':>8} {peer_ms:22.0f} "
                      f"{peer_wall:15.0f}   kinemath / BVHLoader first frame: {page_ms / peer_ms:.2f}")
        browser.close()
    print(f"(median of {args.runs} fresh pages; budget for 1,064 frames: under 2 MB and 1,000 ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
