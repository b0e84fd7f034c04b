"""The browser viewer (kinemath.viewer, ``kinemath bvh view``, ``Motion._repr_html_``).

The page's embedded data is checked in Python: decoded from the HTML and compared with
``Motion.fk()`` in float32. The page itself is driven in Debian's chromium through
Playwright (``make browser`` installs chromium; without it only the browser tests skip).
No request may leave the machine: every request that is not ``file:`` or ``data:`` fails
the test.
"""

from __future__ import annotations

import base64
import html as htmllib
import io
import json
import os
import re
import signal
import subprocess
import sys
import urllib.request
import warnings

import numpy as np
import pytest

import kinemath
from kinemath import viewer
from kinemath.cli import main
from kinemath.plot import show

CHROMIUM = os.environ.get("KINEMATH_CHROMIUM", "/usr/bin/chromium")  # Debian's, from `make browser`
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
WALK = kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")
CMU = kinemath.sample_bvh("deep-motion-editing_example.bvh")


def decode_page(page: str) -> dict:
    """The JSON block of a page, with each clip's positions decoded to (F, J, 3) float32."""
    found = re.search(r'<script type="application/json" id="km-data">(.*?)</script>', page, re.S)
    assert found, "no data block in the page"
    data = json.loads(found.group(1))
    for c in data["clips"]:
        raw = base64.b64decode(c["positions"])
        c["positions"] = np.frombuffer(raw, dtype="<f4").reshape(c["frames"], c["joints"], 3)
    return data


def long_clip(frames: int) -> kinemath.Motion:
    """The 31-joint CMU clip (38 joints with end sites) repeated to ``frames`` frames."""
    m = kinemath.read_bvh(CMU)
    return kinemath.Motion.concatenate([m] * (frames // len(m) + 1))[:frames]


# ------------------------------------------------------------------ the embedded data


def test_embedded_positions_are_the_fk_positions_in_float32():
    walk = kinemath.read_bvh(WALK)
    cmu = kinemath.read_bvh(CMU)
    data = decode_page(viewer.html([walk, cmu], labels=["walk", "cmu"], colors=["#123456", (1, 0.5, 0)]))
    assert [c["label"] for c in data["clips"]] == ["walk", "cmu"]
    assert [c["color"] for c in data["clips"]] == ["#123456", "#ff8000"]
    for c, m in zip(data["clips"], (walk, cmu)):
        expected = m.fk()[0]
        assert c["positions"].shape == expected.shape
        np.testing.assert_array_equal(c["positions"], expected.astype(np.float32))
        # float32 is within half an ulp of the float64 positions
        np.testing.assert_allclose(c["positions"], expected, rtol=2**-24, atol=0)
        assert c["names"] == list(m.skeleton.names)
        assert c["parents"] == m.skeleton.parents.tolist()
        assert c["frameTime"] == m.frame_time and c["step"] == 1
    assert data["up"] == "y" and data["layout"] == "overlay"


def test_step_keeps_every_nth_frame_and_says_so():
    walk = kinemath.read_bvh(WALK)
    page = viewer.html(walk, step=4)
    c = decode_page(page)["clips"][0]
    np.testing.assert_array_equal(c["positions"], walk.fk()[0][::4].astype(np.float32))
    assert c["step"] == 4 and c["frames"] == 46  # frames 0, 4, ..., 180 of 182
    assert "one frame in 4" in page
    assert "frame in" not in re.search(r'<div id="km-note">(.*?)</div>', viewer.html(walk)).group(1)


def test_page_for_1064_frames_of_31_joints_is_under_2_mb():
    # No bundled clip has 1,064 frames: the CMU clip (31 joints + 7 end sites) repeated.
    page = viewer.html(long_clip(1064))
    data = decode_page(page)
    assert data["clips"][0]["positions"].shape == (1064, 38, 3)
    assert len(page.encode()) < 2_000_000


def test_page_needs_no_network():
    page = viewer.html(kinemath.read_bvh(WALK))
    imports = json.loads(re.search(r'<script type="importmap">(.*?)</script>', page, re.S).group(1))["imports"]
    assert set(imports) == {"three", "three/addons/controls/OrbitControls.js"}
    assert all(url.startswith("data:text/javascript,") for url in imports.values())
    assert not re.search(r"<(script|link|img|iframe)[^>]*\s(src|href)=", page)


def test_vendored_three_is_the_version_it_says():
    folder = os.path.join(os.path.dirname(viewer.__file__), "vendor", "three")
    version = open(os.path.join(folder, "VERSION")).read().strip()
    assert re.fullmatch(r"0\.\d+\.\d+", version)
    source = open(os.path.join(folder, "three.module.min.js")).read()
    assert re.search(r'="%s"' % version.split(".")[1], source), "REVISION of the bundle differs from VERSION"
    assert "MIT License" in open(os.path.join(folder, "LICENSE")).read()
    assert 'from"three"' in open(os.path.join(folder, "OrbitControls.min.js")).read().replace(" ", "")


def test_inline_view_is_bounded_and_decimates_long_clips():
    m = long_clip(10_000)
    view = show(m)
    assert view.step == int(np.ceil(10_000 * 38 * 3 / viewer.INLINE_VALUES)) == 6
    inline = view._repr_html_()
    assert inline.startswith("<iframe srcdoc=") and 'sandbox="allow-scripts"' in inline
    assert len(inline) < 2_000_000
    page = htmllib.unescape(re.search(r'srcdoc="(.*?)"', inline, re.S).group(1))
    assert page == view.html and "one frame in 6" in page
    assert decode_page(page)["clips"][0]["frames"] == 1667
    assert m._repr_html_() == inline
    assert show(long_clip(1064)).step == 1


def test_view_reads_an_iterator_of_clips_once():
    walk = kinemath.read_bvh(WALK)
    view = viewer.View(m for m in (walk, walk[:50]))
    clips = decode_page(view.html)["clips"]
    assert [c["frames"] for c in clips] == [182, 50]


def test_save_and_write_html(tmp_path):
    m = kinemath.read_bvh(WALK)
    view = show(m, title="walk")
    view.save(tmp_path / "a.html")
    assert (tmp_path / "a.html").read_text() == view.html
    viewer.write_html(tmp_path / "b.htm", m, title="walk")
    assert (tmp_path / "b.htm").read_text() == viewer.html(m, title="walk")
    for write in (lambda p: view.save(p), lambda p: viewer.write_html(p, m)):
        with pytest.raises(ValueError, match=r"unsupported output format '\.gif'; use one of \.html, \.htm"):
            write(tmp_path / "c.gif")
    assert sorted(os.listdir(tmp_path)) == ["a.html", "b.htm"]


def test_failed_write_leaves_the_old_file(tmp_path):
    out = tmp_path / "page.html"
    out.write_text("old")
    with pytest.raises(ValueError, match="layout"):
        viewer.write_html(out, kinemath.read_bvh(WALK), layout="stacked")
    assert out.read_text() == "old" and os.listdir(tmp_path) == ["page.html"]


@pytest.mark.parametrize("call, error, message", [
    (lambda m: viewer.html(m.skeleton), TypeError, r"Motion or a sequence of Motions, got Skeleton"),
    (lambda m: viewer.html([m, 3]), TypeError, r"`motions\[1\]` must be a Motion, got int"),
    (lambda m: viewer.html([]), ValueError, r"`motions` is empty"),
    (lambda m: viewer.html(m[:0]), ValueError, r"`motions\[0\]` has no frames"),
    (lambda m: viewer.html([m, m], labels=["a"]), ValueError, r"`labels` must have one entry per clip: expected 2, got 1"),
    (lambda m: viewer.html(m, colors=["red"]), ValueError, r"`colors\[0\]` must be a hex colour"),
    (lambda m: viewer.html(m, colors=[(2, 0, 0)]), ValueError, r"`colors\[0\]` must be a hex colour or 3 numbers"),
    (lambda m: viewer.html(m, colors=[(1, "a", 0)]), ValueError, r"`colors\[0\]` must be a hex colour or 3 numbers"),
    (lambda m: viewer.html(m, colors=[None]), ValueError, r"`colors\[0\]` must be a hex colour or 3 numbers"),
    (lambda m: viewer.html(m, layout="grid"), ValueError, r"`layout` must be one of 'overlay', 'side', got 'grid'"),
    (lambda m: viewer.html(m, up="w"), ValueError, r"`up` must be one of 'x', 'y', 'z', got 'w'"),
    (lambda m: viewer.html(m, step=0), ValueError, r"`step` must be a whole number of at least 1, got 0"),
    (lambda m: show(m, step=1.5), ValueError, r"`step` must be a whole number"),
    (lambda m: show(m, height=-5), ValueError, r"^`height` must be a whole number of at least 1, got -5$"),
    (lambda m: show(m, height="big"), ValueError, r"^`height` must be a whole number of at least 1, got 'big'$"),
])
def test_bad_arguments(call, error, message):
    m = kinemath.read_bvh(WALK)
    before = m.values.copy()
    with pytest.raises(error, match=message):
        call(m)
    np.testing.assert_array_equal(m.values, before)


# ------------------------------------------------------------------ the command


def test_cli_view_writes_one_page_for_several_files(tmp_path, capsys):
    out = tmp_path / "both.html"
    assert main(["bvh", "view", WALK, CMU, "-o", str(out), "--layout", "side", "-q"]) == 0
    assert f"wrote {out}: 2 clip(s) of 182, 278 frames" in capsys.readouterr().out
    data = decode_page(out.read_text())
    assert [c["label"] for c in data["clips"]] == [os.path.basename(WALK), os.path.basename(CMU)]
    assert data["layout"] == "side"
    np.testing.assert_array_equal(data["clips"][1]["positions"], kinemath.read_bvh(CMU).fk()[0].astype(np.float32))


def test_cli_view_bad_file_names_the_line_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.bvh"
    text = open(WALK, newline="").read().splitlines()
    line = next(n for n, s in enumerate(text) if "OFFSET" in s) + 1
    text[line - 1] = text[line - 1].replace("OFFSET", "OFFSET x")
    bad.write_text("\n".join(text))
    out = tmp_path / "out.html"
    assert main(["bvh", "view", WALK, str(bad), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kinemath: error: ") and f"line {line}" in err
    assert sorted(os.listdir(tmp_path)) == ["bad.bvh"]


@pytest.mark.parametrize("argv, message", [
    (["-o", "OUT.gif"], "unsupported output format '.gif'; use one of .html, .htm"),
    (["-o", "OUT"], "unsupported output format '(none)'; use one of .html, .htm"),
    ([], "give -o OUT.html, --serve, or both"),
])
def test_cli_view_output_errors(tmp_path, capsys, argv, message):
    argv = [a.replace("OUT", str(tmp_path / "out")) for a in argv]
    assert main(["bvh", "view", WALK, *argv]) == 2
    assert message in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_cli_view_serves_the_page_on_localhost_until_interrupted():
    proc = subprocess.Popen([sys.executable, "-m", "kinemath.cli", "bvh", "view", WALK, "--serve", "--port", "0",
                             "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        address = re.match(r"serving (http://127\.0\.0\.1:\d+/) \(Ctrl-C to stop\)$", line.strip())
        assert address, line + proc.stderr.read()
        with urllib.request.urlopen(address.group(1), timeout=30) as response:
            body = response.read().decode()
            assert response.headers["Content-Type"] == "text/html; charset=utf-8"
        assert body == viewer.html(kinemath.read_bvh(WALK), labels=[os.path.basename(WALK)])
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(address.group(1) + "other.js", timeout=30)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


# ------------------------------------------------------------------ in the browser


@pytest.fixture(scope="module")
def browser():
    if not os.access(CHROMIUM, os.X_OK):
        message = (f"{CHROMIUM} is missing: the viewer's browser tests are SKIPPED "
                   "(make browser installs Debian's chromium as root)")
        warnings.warn(f"!!! {message} !!!", stacklevel=1)  # listed in pytest's warnings summary
        pytest.skip(message)
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


class Page:
    """One page of the viewer, recording console errors and requests leaving the machine."""

    def __init__(self, browser, path=None, content=None):
        self.context = browser.new_context(viewport={"width": 900, "height": 600})
        self.errors, self.outside = [], []
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        if path is not None:
            self.page.goto(path.as_uri())
            self.frame = self.page.main_frame
        else:
            self.page.set_content(content)
            self.frame = self.page.wait_for_selector("iframe").content_frame()
        self.frame.wait_for_function("window.kinemathViewer && window.kinemathViewer.ready", timeout=60_000)

    def _route(self, route):
        url = route.request.url
        if url.startswith(("file:", "data:", "about:")):
            route.continue_()
        else:
            self.outside.append(url)
            route.abort()

    def js(self, expression, arg=None):
        return self.frame.evaluate(expression, arg)

    def pixels(self) -> np.ndarray:
        from PIL import Image

        shot = self.frame.locator("#km-view canvas").screenshot()
        return np.asarray(Image.open(io.BytesIO(shot)).convert("RGB")).astype(int)

    def close(self):
        problems = (self.errors, self.outside)
        self.context.close()
        assert problems == ([], []), f"console errors / requests leaving the machine: {problems}"


@pytest.fixture
def open_page(browser, tmp_path):
    pages = []

    def opener(motions=None, content=None, **options):
        if content is None:
            path = tmp_path / f"page{len(pages)}.html"
            viewer.write_html(path, motions, **options)
            pages.append(Page(browser, path=path))
        else:
            pages.append(Page(browser, content=content))
        return pages[-1]

    yield opener
    for p in pages:
        p.close()


def test_page_loads_offline_and_draws(open_page):
    p = open_page([kinemath.read_bvh(WALK), kinemath.read_bvh(WALK).scale(0.8)], labels=["walk", "small walk"],
                  colors=["#1f5fbf", "#e0662a"])
    assert p.js("window.kinemathViewer.frameCount") == 182
    legend = p.frame.locator("#km-legend").inner_text()
    assert "walk: 25 joints, 182 frames at 60 fps" in legend and "small walk" in legend
    img = p.pixels()
    background = np.array([0xF3, 0xF4, 0xF6])
    drawn = np.abs(img - background).sum(axis=2) > 30
    assert drawn.mean() > 0.005, "the canvas is blank"
    # both clips' colours are on screen: pixels far more blue than red, and the reverse
    assert ((img[..., 2] - img[..., 0]) > 60).sum() > 100
    assert ((img[..., 0] - img[..., 2]) > 60).sum() > 100
    print(f"\nfirst frame drawn {p.js('window.kinemathViewer.firstFrameMs'):.0f} ms after navigation")


def test_frames_differ_and_slider_moves_the_frame(open_page):
    p = open_page(kinemath.read_bvh(WALK))
    p.js("window.kinemathViewer.setFrame(0)")
    first = p.pixels()
    assert np.array_equal(first, p.pixels()), "the same frame draws differently"
    p.js("window.kinemathViewer.setFrame(120)")
    later = p.pixels()
    assert (np.abs(first - later).sum(axis=2) > 30).mean() > 0.001
    slider = p.frame.locator("#km-slider")
    slider.fill("40")
    assert p.js("window.kinemathViewer.frame()") == 40
    assert "frame 40 / 181" in p.frame.locator("#km-time").inner_text()
    box = slider.bounding_box()
    p.page.mouse.click(box["x"] + 0.75 * box["width"], box["y"] + box["height"] / 2)
    frame = p.js("window.kinemathViewer.frame()")
    assert abs(frame - 0.75 * 181) < 10 and int(slider.input_value()) == frame
    p.js("window.kinemathViewer.setFrame(40)")
    assert np.array_equal(p.pixels(), p.pixels())


def test_play_advances_and_pause_stops(open_page):
    p = open_page(kinemath.read_bvh(WALK))
    p.frame.locator("#km-play").click()
    p.frame.wait_for_function("window.kinemathViewer.frame() > 5", timeout=30_000)
    p.frame.locator("#km-play").click()
    assert not p.js("window.kinemathViewer.playing()")
    stopped = p.js("window.kinemathViewer.frame()")
    p.page.wait_for_timeout(200)
    assert p.js("window.kinemathViewer.frame()") == stopped


def spread_joint(p, clip: int) -> tuple[int, dict]:
    """The joint of ``clip`` farthest on screen from every other joint, and its position."""
    n = len(p.js(f"window.kinemathViewer.clips[{clip}].names"))
    points = [p.js(f"window.kinemathViewer.projectJoint({clip}, {j})") for j in range(n)]
    xy = np.array([[q["x"], q["y"]] for q in points])
    gaps = np.linalg.norm(xy[:, None] - xy[None], axis=2) + np.eye(n) * 1e9
    j = int(np.argmax(gaps.min(axis=1)))
    assert gaps[j].min() > 8  # the pointer picks the nearest joint within 12 px
    return j, points[j]


def test_hover_names_the_joint_under_the_pointer(open_page):
    walk = kinemath.read_bvh(WALK)
    p = open_page(walk)
    p.js("window.kinemathViewer.setFrame(90)")
    j, at = spread_joint(p, 0)
    p.page.mouse.move(at["x"], at["y"])
    tip = p.frame.locator("#km-tip")
    tip.wait_for(state="visible")
    assert tip.inner_text() == walk.skeleton.names[j]
    assert p.js("window.kinemathViewer.hovered()") == walk.skeleton.names[j]
    p.page.mouse.click(at["x"], at["y"])  # click keeps the name shown
    p.page.mouse.move(5, 5)
    tip.wait_for(state="hidden")
    assert p.frame.locator("#km-pin").inner_text() == walk.skeleton.names[j]
    assert f"joint {j}, parent {walk.skeleton.parents[j]}" in p.frame.locator("#km-joint").inner_text()


def test_side_by_side_and_overlay(open_page):
    walk = kinemath.read_bvh(WALK)
    side = open_page([walk, walk], labels=["a", "b"], layout="side")
    over = open_page([walk, walk], labels=["a", "b"], layout="overlay")
    roots = [[pg.js(f"window.kinemathViewer.projectJoint({c}, 0)") for c in (0, 1)] for pg in (side, over)]
    assert roots[0][1]["x"] - roots[0][0]["x"] > 50
    assert roots[1][0] == roots[1][1]
    j, at = spread_joint(side, 1)
    side.page.mouse.move(at["x"], at["y"])
    side.frame.locator("#km-tip").wait_for(state="visible")
    assert side.frame.locator("#km-tip").inner_text() == f"{walk.skeleton.names[j]} (b)"


def test_inline_view_plays_in_a_sandboxed_frame(open_page):
    m = long_clip(6000)
    view = show(m, up="y")
    assert view.step == 4
    p = open_page(content=view._repr_html_())
    assert p.js("window.kinemathViewer.frameCount") == 1500
    assert "one frame in 4" in p.frame.locator("#km-note").inner_text()
    img = p.pixels()
    assert (np.abs(img - np.array([0xF3, 0xF4, 0xF6])).sum(axis=2) > 30).mean() > 0.005


def renamed(m: kinemath.Motion, joint: int, name: str) -> kinemath.Motion:
    sk = m.skeleton
    names = list(sk.names)
    names[joint] = name
    skeleton = kinemath.Skeleton(names, sk.parents.copy(), sk.offsets.copy(), list(sk.channels), sk.end_site.copy())
    return kinemath.Motion(skeleton, m.values, m.frame_time)


def test_names_and_labels_are_text_not_markup(open_page):
    hostile = '</script><b id="x">"Hips" & <!-- \u00e9'
    walk = kinemath.read_bvh(WALK)
    m = renamed(walk, 0, hostile)
    p = open_page(m, labels=["<i>clip</i>"], title="</title><b>t</b>")
    assert p.js("window.kinemathViewer.clips[0].names[0]") == hostile
    assert p.frame.title() == "</title><b>t</b>"
    assert p.frame.locator("b, i").count() == 0
    assert "<i>clip</i>: 25 joints" in p.frame.locator("#km-legend").inner_text()
    at = p.js("window.kinemathViewer.projectJoint(0, 0)")
    p.page.mouse.move(at["x"], at["y"])
    p.frame.locator("#km-tip").wait_for(state="visible")
    # the root is the nearest joint to its own projection (its children are not on it)
    assert p.frame.locator("#km-tip").inner_text() == hostile


def test_up_axis_turns_the_clip_upright(open_page):
    # The y-up walk turned so that its up is z, (x, y, z) -> (z, x, y), shown with up="z",
    # is on screen exactly where the original is with up="y".
    walk = kinemath.read_bvh(WALK)
    positions, rotations = walk.fk()
    cycle = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]])
    turned = kinemath.Motion.from_global(walk.skeleton, positions @ cycle.T,
                                         kinemath.Rotation.from_matrix(cycle) * rotations, walk.frame_time)
    np.testing.assert_allclose(turned.fk()[0], positions @ cycle.T, atol=1e-9)
    pages = open_page(walk, up="y"), open_page(turned, up="z"), open_page(turned, up="y")
    for p in pages:
        p.js("window.kinemathViewer.setFrame(60)")
    screen = [np.array([[q["x"], q["y"]] for q in (p.js(f"window.kinemathViewer.projectJoint(0, {j})")
                                                   for j in range(len(walk.skeleton)))]) for p in pages]
    np.testing.assert_allclose(screen[1], screen[0], atol=0.05)
    head, feet = int(np.argmax(positions[60, :, 1])), int(np.argmin(positions[60, :, 1]))
    assert screen[0][head, 1] < screen[0][feet, 1] - 50  # upright: the head above the feet
    assert np.abs(screen[2] - screen[0]).max() > 20  # the wrong up axis shows it otherwise


def test_loop_wraps_and_no_loop_stops_at_the_end(open_page):
    p = open_page(kinemath.read_bvh(WALK))
    p.frame.locator("#km-speed").select_option("4")
    p.js("window.kinemathViewer.setFrame(170)")
    p.frame.locator("#km-play").click()
    p.frame.wait_for_function("window.kinemathViewer.frame() < 100", timeout=30_000)  # wrapped round
    assert p.js("window.kinemathViewer.playing()")
    p.frame.locator("#km-loop").uncheck()
    p.frame.wait_for_function("!window.kinemathViewer.playing()", timeout=30_000)
    assert p.js("window.kinemathViewer.frame()") == 181
    assert p.frame.locator("#km-play").inner_text() == "Play"


def test_follow_keeps_the_first_clip_in_view(open_page):
    p = open_page(kinemath.read_bvh(WALK))

    def root_moves(follow: bool) -> float:
        p.frame.locator("#km-follow").set_checked(follow)
        p.js("window.kinemathViewer.setFrame(0)")
        a = p.js("window.kinemathViewer.projectJoint(0, 0)")
        p.js("window.kinemathViewer.setFrame(181)")
        b = p.js("window.kinemathViewer.projectJoint(0, 0)")
        return float(np.hypot(b["x"] - a["x"], b["y"] - a["y"]))

    still = root_moves(False)
    assert still > 40  # the walk crosses the screen
    assert root_moves(True) < 0.2 * still
