"""Watch motion clips in a web browser.

:func:`html` makes one self-contained HTML page that plays one or several clips:
play / pause, a frame slider, speed, loop, an orbit / pan / zoom camera (drag, right-drag
or shift-drag, wheel), a ground grid, and joint names on hover (click a joint to keep
its name shown). Several clips play on one timeline, overlaid in different colours or
side by side.

The joint positions come from :meth:`Motion.fk <kinemath.Motion.fk>`, embedded as
little-endian float32 in base64 with the parents, joint names, frame time and up
axis. three.js (MIT, vendored in ``kinemath/vendor/three`` with its licence) is
inlined as ES modules behind an import map of ``data:`` URLs, so the page opens from
a file, a notebook or a local server with no network.

In a notebook a :class:`Motion <kinemath.Motion>` shows this viewer inline, and
:func:`kinemath.plot.show` returns the same :class:`View`.

Examples
--------
>>> import kinemath
>>> from kinemath import viewer
>>> walk = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
>>> page = viewer.html([walk, walk.resample(30)], labels=["60 fps", "30 fps"], layout="side")
>>> page.startswith("<!DOCTYPE html>"), len(page) < 2_000_000
(True, True)
"""

from __future__ import annotations

import base64
import html as _html
import json
import math
import re
from collections.abc import Iterable
from importlib import resources

import numpy as np

from kinemath import _files
from kinemath._arrays import axis_index, whole_number
from kinemath._motion import Motion

__all__ = ["html", "write_html", "serve", "View", "inline_step", "check_suffix", "SUFFIXES", "INLINE_VALUES"]

#: Output file suffixes :func:`write_html` and ``kinemath bvh view -o`` accept.
SUFFIXES = (".html", ".htm")
#: At most this many float32 coordinates go into a page shown inline in a notebook
#: (1.07 MB of base64; with three.js the inline page stays under 2 MB); longer clips
#: keep one frame in n.
INLINE_VALUES = 200_000
_PALETTE = ("#2f6fbf", "#e0662a", "#2a9a55", "#a94cc0", "#c29a12", "#169c9c", "#c23b5a")
_LAYOUTS = ("overlay", "side")
_HEX = re.compile(r"#(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6})")


# ------------------------------------------------------------------ arguments


def _as_motions(motions) -> list[Motion]:
    if isinstance(motions, Motion):
        items = [motions]
    elif isinstance(motions, (str, bytes)) or not isinstance(motions, Iterable):
        raise TypeError(f"`motions` must be a Motion or a sequence of Motions, got {type(motions).__name__}")
    else:
        items = list(motions)
    if not items:
        raise ValueError("`motions` is empty; expected at least one Motion")
    for n, m in enumerate(items):
        if not isinstance(m, Motion):
            raise TypeError(f"`motions[{n}]` must be a Motion, got {type(m).__name__}")
        if len(m) == 0:
            raise ValueError(f"`motions[{n}]` has no frames; a clip needs at least one to be shown")
    return items


def _per_clip(values, n: int, name: str, default) -> list:
    if values is None:
        return [default(k) for k in range(n)]
    if isinstance(values, str):
        values = [values]
    values = list(values)
    if len(values) != n:
        raise ValueError(f"`{name}` must have one entry per clip: expected {n}, got {len(values)}")
    return values


def _colour(c, n: int) -> str:
    """A CSS hex colour from ``#rgb``, ``#rrggbb`` or an RGB triple of floats in [0, 1]."""
    if isinstance(c, str):
        if not _HEX.fullmatch(c):
            raise ValueError(f"`colors[{n}]` must be a hex colour like '#e0662a' or an RGB triple, got {c!r}")
        return c
    try:
        rgb = np.asarray(c, dtype=float)
    except (TypeError, ValueError):
        rgb = None
    if rgb is None or rgb.shape != (3,) or not np.all((rgb >= 0) & (rgb <= 1)):
        raise ValueError(f"`colors[{n}]` must be a hex colour or 3 numbers in [0, 1], got {c!r}")
    return "#" + "".join(f"{round(255 * v):02x}" for v in rgb)


def inline_step(motions, budget: int = INLINE_VALUES) -> int:
    """The frame step that keeps a page within ``budget`` embedded coordinates.

    Parameters
    ----------
    motions : Motion or sequence of Motion
    budget : int
        Largest number of float32 coordinates (frames x joints x 3, summed over clips).

    Returns
    -------
    int
        1 when every frame fits, else the smallest step that fits.

    Examples
    --------
    >>> import kinemath
    >>> walk = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
    >>> inline_step(walk), inline_step(walk, budget=3000)
    (1, 5)
    """
    budget = whole_number(budget, "budget", 1)
    total = sum(len(m) * len(m.skeleton) * 3 for m in _as_motions(motions))
    return max(1, math.ceil(total / budget))


# ------------------------------------------------------------------ the page


def _vendor(name: str) -> str:
    return (resources.files("kinemath") / "vendor" / "three" / name).read_text(encoding="utf-8")


def _module_url(source: str) -> str:
    """A ``data:`` URL of JavaScript text, percent-escaping only what a URL would
    change: ``%``, ``#`` (a fragment), tabs and line ends (which URL parsing drops)."""
    table = {"%": "%25", "#": "%23", "\t": "%09", "\n": "%0A", "\r": "%0D"}
    return "data:text/javascript," + re.sub(r"[%#\t\n\r]", lambda m: table[m.group()], source)


def _script_json(value) -> str:
    """JSON safe inside a ``<script>`` element: ``<`` never starts a tag there."""
    return json.dumps(value, ensure_ascii=True, separators=(",", ":")).replace("<", "\\u003c")


def _clip(motion: Motion, label: str, colour: str, step: int, n: int) -> dict:
    positions = motion.fk(slice(None, None, step))[0] if step > 1 else motion.fk()[0]
    if not np.all(np.isfinite(positions)):
        raise ValueError(f"`motions[{n}]` has non-finite joint positions; the viewer needs finite ones")
    sk = motion.skeleton
    return {
        "label": label,
        "color": colour,
        "names": list(sk.names),
        "parents": [int(p) for p in sk.parents],
        "frames": int(positions.shape[0]),
        "joints": int(positions.shape[1]),
        "frameTime": motion.frame_time,
        "step": step,
        "positions": base64.b64encode(np.ascontiguousarray(positions, dtype="<f4").tobytes()).decode("ascii"),
    }


_CSS = """
html, body { margin: 0; height: 100%; overflow: hidden; font: 13px/1.35 system-ui, sans-serif; color: #1d2430; }
#km-root { position: relative; width: 100vw; height: 100vh; background: #f3f4f6; }
#km-view { position: absolute; inset: 0 0 46px 0; }
#km-view canvas { display: block; touch-action: none; }
#km-info { position: absolute; left: 10px; top: 8px; pointer-events: none; max-width: 70%; }
#km-title { font-weight: 600; font-size: 15px; }
#km-note { color: #8a4b00; }
#km-help { color: #69707d; font-size: 12px; }
.km-swatch { display: inline-block; width: 11px; height: 11px; border-radius: 2px; margin-right: 6px; vertical-align: -1px; }
.km-label { position: absolute; padding: 2px 6px; border-radius: 3px; pointer-events: none; white-space: nowrap;
            background: rgba(20, 24, 32, 0.85); color: #fff; font-size: 12px; }
#km-pin { background: rgba(150, 100, 0, 0.85); }
#km-bar { position: absolute; left: 0; right: 0; bottom: 0; height: 46px; display: flex; align-items: center; gap: 10px;
          padding: 0 10px; box-sizing: border-box; background: #fff; border-top: 1px solid #d9dce1; }
#km-slider { flex: 1; min-width: 80px; }
#km-time { font-variant-numeric: tabular-nums; min-width: 150px; }
#km-joint { color: #4a5160; min-width: 0; overflow: hidden; text-overflow: ellipsis; white-space: nowrap; max-width: 25%; }
button { min-width: 60px; }
"""

_BODY = """<div id="km-root">
<div id="km-view"></div>
<div id="km-info"><div id="km-title">{title}</div><div id="km-legend"></div><div id="km-note">{note}</div>
<div id="km-help">drag: orbit &middot; right-drag: pan &middot; wheel: zoom &middot; hover a joint for its name, click to keep it</div></div>
<div id="km-tip" class="km-label" hidden></div><div id="km-pin" class="km-label" hidden></div>
<div id="km-bar">
<button id="km-play" type="button" aria-pressed="false">Play</button>
<input id="km-slider" type="range" min="0" max="0" step="1" value="0" aria-label="frame">
<span id="km-time"></span>
<label>speed <select id="km-speed">{speeds}</select></label>
<label><input id="km-loop" type="checkbox" checked> loop</label>
<label><input id="km-follow" type="checkbox"> follow</label>
<span id="km-joint"></span>
</div>
</div>"""


def _page(clips: list[dict], *, title: str, layout: str, up: str, note: str) -> str:
    imports = {
        "three": _module_url(_vendor("three.module.min.js")),
        "three/addons/controls/OrbitControls.js": _module_url(_vendor("OrbitControls.min.js")),
    }
    speeds = "".join(f'<option value="{s}"{" selected" if s == 1 else ""}>{s}x</option>'
                     for s in (0.1, 0.25, 0.5, 1, 2, 4))
    data = {"title": title, "layout": layout, "up": up, "clips": clips}
    script = (resources.files("kinemath") / "viewer.js").read_text(encoding="utf-8")
    return "".join([
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n',
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n',
        f"<title>{_html.escape(title)}</title>\n<style>{_CSS}</style>\n",
        f'<script type="importmap">{_script_json({"imports": imports})}</script>\n',
        "</head>\n<body>\n",
        _BODY.format(title=_html.escape(title), note=_html.escape(note), speeds=speeds),
        f'\n<script type="application/json" id="km-data">{_script_json(data)}</script>\n',
        f'<script type="module">\n{script}</script>\n</body>\n</html>\n',
    ])


def html(motions, *, labels=None, colors=None, layout: str = "overlay", title: str | None = None,
         up: str = "y", step: int = 1) -> str:
    """A self-contained HTML page that plays motion clips in the browser.

    Parameters
    ----------
    motions : Motion or sequence of Motion
        The clips; they play on one timeline in seconds (each at its own frame rate).
    labels : sequence of str, optional
        One name per clip for the legend and the joint labels (default ``clip 1``, ...).
    colors : sequence of str or RGB triples, optional
        One colour per clip: ``"#rrggbb"``, ``"#rgb"`` or 3 floats in [0, 1].
    layout : {"overlay", "side"}
        ``"overlay"`` draws the clips where they are; ``"side"`` moves each clip along
        the horizontal x axis of the view so they stand side by side.
    title : str, optional
        The page title (default: the labels).
    up : {"x", "y", "z"}
        The data axis that points up (BVH files are usually ``"y"``).
    step : int
        Embed every ``step``-th frame (the page says so when ``step > 1``).

    Returns
    -------
    str
        The page. Each clip adds ``frames * joints * 12`` bytes of float32, in base64
        (4/3 of that); three.js adds about 0.8 MB.

    Examples
    --------
    >>> import kinemath
    >>> from kinemath import viewer
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
    >>> page = viewer.html(m, title="sinusoid", up="y")
    >>> "<title>sinusoid</title>" in page
    True
    """
    items = _as_motions(motions)
    names = [str(s) for s in _per_clip(labels, len(items), "labels",
                                       lambda k: "motion" if len(items) == 1 else f"clip {k + 1}")]
    colours = [_colour(c, k) for k, c in enumerate(
        _per_clip(colors, len(items), "colors", lambda k: _PALETTE[k % len(_PALETTE)]))]
    if layout not in _LAYOUTS:
        raise ValueError(f"`layout` must be one of {', '.join(map(repr, _LAYOUTS))}, got {layout!r}")
    axis_index(up)
    step = whole_number(step, "step", 1)
    clips = [_clip(m, names[k], colours[k], step, k) for k, m in enumerate(items)]
    note = ""
    if step > 1:
        note = (f"Showing one frame in {step} to keep the page small; "
                "kinemath.viewer.write_html(path, motion) keeps every frame.")
    return _page(clips, title=", ".join(names) if title is None else str(title), layout=layout, up=up.lower(),
                 note=note)


def check_suffix(path) -> None:
    """Raise ValueError, listing :data:`SUFFIXES`, unless ``path`` ends in one of them.

    >>> check_suffix("clip.HTML")
    >>> check_suffix("clip.gif")
    Traceback (most recent call last):
    ...
    ValueError: clip.gif: unsupported output format '.gif'; use one of .html, .htm
    """
    _files.check_suffix(path, SUFFIXES)


def _write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` (UTF-8, ``\\n`` line ends) without ever leaving a
    half-written page (:func:`kinemath._files.replaced`)."""
    with _files.replaced(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def write_html(path, motions, **options) -> None:
    """Write the viewer page of :func:`html` to ``path`` (``.html`` or ``.htm``).

    Parameters
    ----------
    path : str or os.PathLike
    motions : Motion or sequence of Motion
    **options
        Those of :func:`html`.

    The page is built before the file is opened and written through a temporary
    file, so an error never leaves a half-written page.

    Examples
    --------
    >>> import os, tempfile, kinemath
    >>> from kinemath import viewer
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
    >>> out = os.path.join(tempfile.mkdtemp(), "clip.html")
    >>> viewer.write_html(out, m)
    >>> os.path.getsize(out) > 100_000
    True
    """
    check_suffix(path)
    _write_text(path, html(motions, **options))


def serve(page: str, *, port: int = 8000, host: str = "127.0.0.1", announce=print) -> None:
    """Serve a page of :func:`html` over HTTP on this machine until Ctrl-C.

    Parameters
    ----------
    page : str
        The page (from :func:`html`).
    port : int
        The TCP port; 0 picks a free one.
    host : str
        The address to listen on (default the loopback address only).
    announce : callable
        Called once with the line giving the page's address, when it is being served.

    Examples
    --------
    >>> import kinemath
    >>> from kinemath import viewer
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
    >>> viewer.serve(viewer.html(m), port=8000)  # doctest: +SKIP
    serving http://127.0.0.1:8000/ (Ctrl-C to stop)
    """
    import http.server

    body = page.encode("utf-8")

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            if self.path.split("?", 1)[0] not in ("/", "/index.html"):
                self.send_error(404, "only / is served")
                return
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    with http.server.ThreadingHTTPServer((host, port), Handler) as server:
        shown = f"[{host}]" if ":" in host else host
        announce(f"serving http://{shown}:{server.server_address[1]}/ (Ctrl-C to stop)")
        try:
            server.serve_forever()
        except KeyboardInterrupt:
            pass


class View:
    """The viewer of :func:`html`, shown inline by Jupyter and savable as a file.

    Parameters
    ----------
    motions : Motion or sequence of Motion
    step : int, optional
        Keep every ``step``-th frame; by default the smallest step that keeps the
        page within :data:`INLINE_VALUES` coordinates (:func:`inline_step`).
    height : int
        Height in pixels of the inline frame (at least 1).
    **options
        Those of :func:`html`.

    Attributes
    ----------
    html : str
        The page.
    step : int
        The frame step used.

    Examples
    --------
    >>> import kinemath
    >>> from kinemath.viewer import View
    >>> v = View(kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh")))
    >>> v._repr_html_().startswith("<iframe"), v.step
    (True, 1)
    """

    def __init__(self, motions, *, step: int | None = None, height: int = 480, **options):
        self.height = whole_number(height, "height", 1)
        motions = _as_motions(motions)  # once: an iterator of clips is read once
        self.step = inline_step(motions) if step is None else whole_number(step, "step", 1)
        self.html = html(motions, step=self.step, **options)

    def _repr_html_(self) -> str:
        # A sandboxed frame runs the page's scripts in every notebook front end, apart
        # from the notebook's own page and its styles.
        return (f'<iframe srcdoc="{_html.escape(self.html, quote=True)}" sandbox="allow-scripts" '
                f'style="width: 100%; height: {self.height}px; border: 1px solid #d9dce1" '
                'title="kinemath motion viewer"></iframe>')

    def save(self, path) -> None:
        """Write the page (as shown, with its frame step) to ``path``, ``.html`` or ``.htm``."""
        check_suffix(path)
        _write_text(path, self.html)

    def __repr__(self) -> str:
        return f"View({len(self.html) / 1e6:.2f} MB page, every {self.step} frame(s))"
