"""Motion in 3D, frame by frame: a clip's skeleton on a ground grid, projected by
its own camera into one reused 2D matplotlib axes, and renders of its frames to GIF,
MP4 and a PNG contact sheet.

Speed: one figure and one set of artists serve every frame; a frame only replaces the
line data (and moves the camera), draws the canvas and reads its RGBA buffer. A GIF
shares one palette, taken from its first frame, so each later frame is a plain
palette lookup.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import subprocess

import numpy as np

from kinemath import _files
from kinemath._arrays import real_scalar, whole_number
from kinemath.plot._base import _matplotlib, joint_sides, view_axes

RENDER_FORMATS = (".gif", ".mp4", ".png")
CAMERAS = ("follow", "fixed")
GIF_MAX_FPS = 50.0  # GIF delays are whole centiseconds, and players stretch those under 2
_DPI = 128  # a power of two: a size in pixels divided by it is exact, so frames have the size asked for
_SIDE_COLOURS = {-1: "#1f6fd1", 0: "#333333", 1: "#d13b1f"}  # left, centre, right
MP4_HINT = ("writing .mp4 needs the ffmpeg encoder: pip install imageio-ffmpeg (its wheel ships the binary), "
             "or put an ffmpeg executable on PATH")


def guess_up(motion) -> str:
    """A guess of a clip's vertical axis (BVH files do not say): the axis along which
    the body is longest, on average over the frames.

    Standing, walking and running bodies are taller than they are wide or deep, so
    this finds y for y-up files and z for z-up ones; a clip of a lying or T-posed
    body may need the axis given explicitly.

    Parameters
    ----------
    motion : Motion

    Returns
    -------
    str
        ``"x"``, ``"y"`` or ``"z"``.

    Examples
    --------
    >>> import kinemath
    >>> guess_up(kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")))
    'y'
    >>> guess_up(kinemath.read_bvh(kinemath.sample_bvh("pybvh_humanik_test3.bvh")))
    'z'
    """
    if not len(motion) or not len(motion.skeleton):
        return "y"
    step = max(1, len(motion) // 200)  # a few hundred frames say enough
    positions, _ = motion.fk(np.arange(0, len(motion), step))
    finite = np.isfinite(positions)
    extent = np.where(finite, positions, -np.inf).max(axis=1) - np.where(finite, positions, np.inf).min(axis=1)
    known = np.isfinite(extent)  # (frames, 3): frames with a finite coordinate on that axis
    if not known.any():
        return "y"
    mean = np.where(known, extent, 0.0).sum(axis=0) / np.maximum(known.sum(axis=0), 1)
    return "xyz"[int(np.argmax(np.where(known.any(axis=0), mean, -1.0)))]


def frame_selection(n_frames: int, clip_fps: float, fps: float | None = None, start: int = 0,
                    stop: int | None = None, *, max_fps: float | None = None):
    """Which frames of a clip to show, and at what rate.

    Without ``fps`` the clip is shown at its own rate, decimated by the smallest whole
    step that brings it to at most ``max_fps`` (every frame when it is already
    there). With ``fps`` the frames are sampled at that rate: each shown frame is the
    clip frame nearest its time.

    Parameters
    ----------
    n_frames : int
        Frames in the clip.
    clip_fps : float
    fps : float, optional
        The rate of the output.
    start, stop : int, optional
        The range of clip frames, ``stop`` excluded (default: the whole clip).
    max_fps : float, optional
        Refuse an ``fps`` above it, and decimate the default rate below it.

    Returns
    -------
    frames : ndarray of int, shape (N,)
        Clip frame indices.
    fps : float
        The rate of the output.
    step : int or None
        The decimation step (``None`` when ``fps`` was given).

    Examples
    --------
    >>> frames, fps, step = frame_selection(182, 60.0, max_fps=50)
    >>> len(frames), fps, step, frames[:3].tolist()
    (91, 30.0, 2, [0, 2, 4])
    >>> frame_selection(10, 30.0, fps=15.0, start=2)[0].tolist()
    [2, 4, 6, 8]
    """
    stop = n_frames if stop is None else stop
    if not 0 <= start < n_frames or not start < stop <= n_frames:
        raise ValueError(f"frame range {start}:{stop} is not a non-empty range of a clip of {n_frames} frames "
                         f"(0 to {n_frames})")
    if not (clip_fps > 0 and math.isfinite(clip_fps)):
        raise ValueError(f"the clip's frame rate must be positive, got {clip_fps}")
    if fps is None:
        step = 1 if max_fps is None else max(1, math.ceil(clip_fps / max_fps - 1e-9))
        return np.arange(start, stop, step), clip_fps / step, step
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"`fps` must be a positive number, got {fps}")
    if max_fps is not None and fps > max_fps + 1e-9:
        raise ValueError(f"`fps` {fps:g} is above the {max_fps:g} frames per second this format plays")
    last = (stop - 1 - start) / clip_fps  # seconds of the range
    count = int(math.floor(last * fps + 1e-9)) + 1
    frames = start + np.rint(np.arange(count) * (clip_fps / fps)).astype(int)
    return np.minimum(frames, stop - 1), float(fps), None


def gif_durations(count: int, fps: float) -> list[int]:
    """Frame durations in milliseconds, whole centiseconds as GIF stores them, that
    keep the clip's timing: frame ``k`` starts at ``k / fps`` rounded to 10 ms.

    >>> gif_durations(6, 30.0)
    [30, 40, 30, 30, 40, 30]
    """
    starts = np.rint(np.arange(count + 1) * (100.0 / fps)) * 10
    return np.diff(starts).astype(int).tolist()


def _nice_step(length: float) -> float:
    """A round grid spacing (1, 2 or 5 times a power of ten) near a quarter of ``length``."""
    if not (length > 0 and math.isfinite(length)):
        return 1.0
    raw = length / 4
    p = 10.0 ** math.floor(math.log10(raw))
    return min((m * p for m in (1, 2, 5, 10)), key=lambda x: abs(math.log(x / raw)))


def _finite_bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis min and max of the finite coordinates of ``points`` (N, 3); 0 for an
    axis without any (missing samples are NaN)."""
    finite = np.isfinite(points)
    lo = np.where(finite, points, np.inf).min(axis=0, initial=np.inf)
    hi = np.where(finite, points, -np.inf).max(axis=0, initial=-np.inf)
    known = np.isfinite(lo)
    return np.where(known, lo, 0.0), np.where(known, hi, 0.0)


def _smooth(path: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average of ``path`` (F, k) over ``width`` frames, edges held."""
    if width <= 1 or len(path) < 2:
        return path
    pad = width // 2
    padded = np.concatenate([np.repeat(path[:1], pad, 0), path, np.repeat(path[-1:], pad, 0)])
    kernel = np.ones(2 * pad + 1) / (2 * pad + 1)
    return np.stack([np.convolve(padded[:, i], kernel, mode="valid") for i in range(path.shape[1])], axis=1)


class Camera:
    """A perspective camera looking at a point from azimuth ``azim`` and elevation
    ``elev`` (degrees, as matplotlib's ``view_init``: the eye's direction from the
    point turns ``azim`` from +x towards +y and rises ``elev`` above the ground), at
    ``distance`` from it, in view coordinates (``z`` up).

    :meth:`project` maps points to the picture plane: ``x`` to the right, ``y`` up,
    both in the units of the data at the looked-at point, and the depth towards the
    eye. The picture is never mirrored: right, up and towards the eye are a
    right-handed frame.

    Examples
    --------
    >>> cam = Camera(azim=0.0, elev=0.0, distance=10.0)
    >>> xy, depth = cam.project(np.array([[0.0, 1.0, 2.0], [5.0, 0.0, 0.0]]), target=np.zeros(3))
    >>> xy.round(12) + 0.0, depth
    (array([[1., 2.],
           [0., 0.]]), array([0., 5.]))
    """

    def __init__(self, azim: float = -60.0, elev: float = 15.0, distance: float = 10.0):
        for name, value in (("azim", azim), ("elev", elev), ("distance", distance)):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(value):
                raise ValueError(f"`{name}` must be a finite number, got {value!r}")
        if not distance > 0:
            raise ValueError(f"`distance` must be positive, got {distance!r}")
        az, el = math.radians(azim), math.radians(elev)
        towards_eye = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        right = np.array([-math.sin(az), math.cos(az), 0.0])
        up = np.cross(towards_eye, right)
        self.azim, self.elev, self.distance = float(azim), float(elev), float(distance)
        self._basis = np.stack([right, up, towards_eye], axis=1)  # columns: right, up, towards the eye

    def project(self, points: np.ndarray, target: np.ndarray):
        """``(xy (..., 2), depth (...))`` of ``points (..., 3)`` seen looking at ``target``."""
        local = (np.asarray(points, dtype=float) - target) @ self._basis
        scale = self.distance / (self.distance - local[..., 2])
        return local[..., :2] * scale[..., None], local[..., 2]


class MotionAnimation:
    """A clip's skeleton in 3D, one frame at a time, drawn on a matplotlib axes.

    Bones are lines with round caps from each joint to its parent at the global
    positions of :meth:`kinemath.Motion.fk`, coloured by body side (left blue, right
    red, from the joint names, see :func:`joint_sides`), nearer bones over farther
    ones and a little wider, with their shadow on a ground grid. The clip's ``up``
    axis is drawn upright and the view keeps its handedness (:func:`view_axes`).
    The :class:`Camera` looks from ``azim``/``elev`` with a mild perspective and
    either follows the root (smoothed over half a second) or stays fixed on the
    whole path. Lengths have the same scale in every direction.

    The projection is done here, on a plain 2D axes, so a frame costs one
    matplotlib draw of a few line collections.

    Parameters
    ----------
    motion : Motion
    ax : matplotlib Axes, optional
        Draw into this (2D) axes of your figure (its frame is turned off and its
        aspect made equal); by default a new figure of ``size`` pixels with an Agg
        canvas, the axes filling it.
    frames : array_like of int, optional
        Clip frame indices to show, in order (default every frame).
    up : {"x", "y", "z"}, optional
        The clip's vertical axis; default :func:`guess_up`.
    camera : {"follow", "fixed"}
    azim, elev : float
        Camera azimuth and elevation in degrees.
    labels : bool
        Write the joint names (end sites left out) next to the joints.
    size : (int, int)
        Width and height in pixels of the figure made when ``ax`` is not given.
    linewidth : float
        Bone width in points at the looked-at point.
    info : bool
        Write the frame number and time in the top-left corner.

    Attributes
    ----------
    fig, ax : the matplotlib Figure and Axes drawn into
    frames : ndarray of int, shape (N,)
        The clip frames shown; ``update(k)`` shows ``frames[k]``.
    up : str
        The vertical axis used.
    bones, shadow, grid : matplotlib.collections.LineCollection
        The artists, to restyle (colours, widths) before drawing.
    labels : list of matplotlib.text.Text
        The joint names (empty unless ``labels=True``).

    Examples
    --------
    >>> import kinemath
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
    >>> anim = MotionAnimation(m, frames=range(0, 182, 30), size=(160, 120))
    >>> len(anim), anim.rgba(0).shape
    (7, (120, 160, 4))

    Into your own figure, with matplotlib's animation machinery:

    >>> import os, tempfile
    >>> from matplotlib.animation import FuncAnimation, PillowWriter
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(3, 3))
    >>> anim = MotionAnimation(m, ax=fig.add_subplot(), frames=range(0, 182, 20), camera="fixed", labels=True)
    >>> movie = FuncAnimation(fig, anim.update, frames=len(anim))
    >>> movie.save(os.path.join(tempfile.mkdtemp(), "walk.gif"), writer=PillowWriter(fps=m.fps / 20))
    """

    def __init__(self, motion, ax=None, *, frames=None, up: str | None = None, camera: str = "follow",
                 azim: float = -60.0, elev: float = 15.0, labels: bool = False, size=(320, 320),
                 linewidth: float = 2.2, info: bool = True):
        _matplotlib()
        if camera not in CAMERAS:
            raise ValueError(f"`camera` must be one of {', '.join(CAMERAS)}, got {camera!r}")
        Camera(azim, elev)  # checks the angles before any work
        n = len(motion)
        if n == 0:
            raise ValueError("the clip has no frames")
        frames = np.arange(n) if frames is None else np.asarray(frames)
        if frames.ndim != 1 or not len(frames) or not np.issubdtype(frames.dtype, np.integer):
            raise ValueError(f"`frames` must be a non-empty sequence of frame indices, got shape {frames.shape} "
                             f"of {frames.dtype}")
        if frames.min() < 0 or frames.max() >= n:
            bad = int(frames[(frames < 0) | (frames >= n)][0])
            raise ValueError(f"frame {bad} is not an index of a clip of {n} frames (0 to {n - 1})")
        if ax is not None and hasattr(ax, "get_zlim"):
            raise TypeError("`ax` must be a 2D axes (fig.add_subplot()); the 3D view is projected here")
        self.motion, self.frames, self.camera = motion, frames.astype(int), camera
        self.up = guess_up(motion) if up is None else up
        self.fps = motion.fps
        self._parents = np.asarray(motion.skeleton.parents)
        self._child = np.flatnonzero(self._parents >= 0)
        self._scene(view_axes(self.up))
        self._cam = Camera(azim, elev, 4.0 * self._extent)
        self._own = ax is None
        if ax is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            w, h = frame_size(size)
            fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
            FigureCanvasAgg(fig)
            ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        self.ax, self.fig = ax, ax.figure
        self._build(labels, linewidth, info)
        self.update(0)

    def _scene(self, view) -> None:
        """Positions in view coordinates, the floor, and the camera's path and box."""
        motion, frames = self.motion, self.frames
        first, last = int(frames.min()), int(frames.max())
        span, _ = motion.fk(np.arange(first, last + 1))  # the camera smooths over the whole span
        span = span[..., list(view)]
        self._positions = span[frames - first]
        lo, hi = _finite_bounds(self._positions.reshape(-1, 3))
        size = float((hi - lo).max())
        size = size if size > 0 else 1.0
        self._floor = float(lo[2])
        height = float(hi[2] - lo[2])
        height = height if height > 0.05 * size else size  # a flat clip still gets a box
        root = span[:, 0, :2]
        root = np.where(np.isfinite(root), root, (lo[:2] + hi[:2]) / 2)
        if self.camera == "follow":
            centres = _smooth(root, max(1, int(round(0.5 * motion.fps))))[frames - first]
            reach = np.abs(self._positions[..., :2] - centres[:, None, :])
            reach = float(np.nanmax(reach)) if np.isfinite(reach).any() else 0.0
            half = np.full(2, max(1.1 * reach, 0.3 * height))
        else:
            centres = np.repeat(((lo[:2] + hi[:2]) / 2)[None], len(frames), axis=0)
            half = np.maximum((hi[:2] - lo[:2]) / 2, 0.3 * height) * 1.05
        # about a quarter of the body's height, and at most some 50 lines across the box
        self._grid_step = max(_nice_step(height), _nice_step(2 * float(half.max()) / 12))
        mid = self._floor + 0.5 * height
        self._targets = np.concatenate([centres, np.full((len(frames), 1), mid)], axis=1)
        # the box the picture must show, relative to the looked-at point
        self._box = np.array([[sx * half[0], sy * half[1], z - mid] for sx in (-1, 1) for sy in (-1, 1)
                              for z in (self._floor, self._floor + height)])
        self._grid_half = half + 2.0 * self._grid_step  # the grid runs past the picture's edges
        self._extent = float(max(2 * half.max(), height))

    def _build(self, labels, linewidth, info) -> None:
        from matplotlib.collections import LineCollection
        from matplotlib.colors import to_rgba_array

        ax, names = self.ax, self.motion.skeleton.names
        sides = joint_sides(names)
        # a bone takes the side of its child unless that is the centre (lHip's bone from the root)
        self._colours = to_rgba_array([_SIDE_COLOURS[int(sides[c]) or int(sides[self._parents[c]])]
                                       for c in self._child])
        self._width = float(linewidth)
        self.grid = LineCollection([], colors="0.8", linewidths=0.6, zorder=1)
        self.shadow = LineCollection([], colors="0.82", linewidths=linewidth, capstyle="round", zorder=2)
        self.bones = LineCollection([], linewidths=linewidth, capstyle="round", joinstyle="round", zorder=3)
        for artist in (self.grid, self.shadow, self.bones):
            ax.add_collection(artist, autolim=False)
        end = self.motion.skeleton.end_site
        self._labelled = [j for j in range(len(names)) if not end[j]] if labels else []
        self.labels = [ax.text(0.0, 0.0, f" {names[j]}", fontsize=5.5, color="0.15", zorder=4, clip_on=True)
                        for j in self._labelled]
        self._info = None
        if info and not self._own:
            self._info = ax.text(0.02, 0.98, "", fontsize=7, va="top", color="0.3", transform=ax.transAxes)
        self._stamp = info and self._own  # own figure: the text is stamped on the pixels, much faster
        xy, _ = self._cam.project(self._box, np.zeros(3))
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        pad = 0.04 * (hi - lo).max()
        lo, hi = lo - pad, hi + pad
        if self._own:  # widen the short side to the figure's shape, so the axes fills it
            w, h = self.fig.bbox.width, self.fig.bbox.height
            mid, half = (lo + hi) / 2, (hi - lo) / 2
            half = np.maximum(half, half[::-1] * np.array([w / h, h / w]))
            lo, hi = mid - half, mid + half
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_axis_off()

    def __len__(self) -> int:
        return len(self.frames)

    def _grid_lines(self, k: int) -> np.ndarray:
        """Grid lines ``(L, 2, 3)`` on the floor around the camera's target at frame ``k``,
        at multiples of the spacing, so they stay put on the ground as the camera moves."""
        c, h, s, z = self._targets[k, :2], self._grid_half, self._grid_step, self._floor
        lo, hi = c - h, c + h
        lines = []
        for axis in (0, 1):
            at = np.arange(math.ceil(lo[axis] / s), math.floor(hi[axis] / s) + 1) * s
            seg = np.empty((len(at), 2, 3))
            seg[:, :, axis] = at[:, None]
            seg[:, 0, 1 - axis], seg[:, 1, 1 - axis] = lo[1 - axis], hi[1 - axis]
            seg[:, :, 2] = z
            lines.append(seg)
        return np.concatenate(lines)

    def _check(self, k: int) -> None:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < len(self.frames):
            raise IndexError(f"frame number {k!r} out of range for {len(self.frames)} frames")

    def picture(self, k: int) -> np.ndarray:
        """Where the joints of the ``k``-th frame of :attr:`frames` are in the picture:
        ``(J, 2)`` data coordinates of the axes (``x`` right, ``y`` up)."""
        self._check(k)
        return self._cam.project(self._positions[k], self._targets[k])[0]

    def update(self, k: int):
        """Show the ``k``-th frame of :attr:`frames`; returns the artists that changed
        (for ``matplotlib.animation.FuncAnimation``)."""
        self._check(k)
        target = self._targets[k]
        pose = self._positions[k]
        seg = np.stack([pose[self._parents[self._child]], pose[self._child]], axis=1)
        xy, depth = self._cam.project(seg, target)
        order = np.argsort(depth.mean(axis=1))  # far to near
        nearness = self._cam.distance / (self._cam.distance - depth.mean(axis=1))
        self.bones.set_segments(xy[order])
        self.bones.set_color(self._colours[order])
        self.bones.set_linewidths(self._width * nearness[order])
        shadow = seg.copy()
        shadow[..., 2] = self._floor
        self.shadow.set_segments(self._cam.project(shadow, target)[0])
        self.grid.set_segments(self._cam.project(self._grid_lines(k), target)[0])
        changed = [self.bones, self.shadow, self.grid]
        if self.labels:
            at, _ = self._cam.project(pose[self._labelled], target)
            for text, p in zip(self.labels, at):
                text.set_position(p)
            changed += self.labels
        if self._info is not None:
            self._info.set_text(self._caption(k))
            changed.append(self._info)
        return changed

    def _caption(self, k: int) -> str:
        f = int(self.frames[k])
        return f"frame {f}  {f / self.fps:.2f} s"

    def rgba(self, k: int) -> np.ndarray:
        """The ``k``-th frame drawn: a new ``(H, W, 4)`` uint8 array of the figure's pixels."""
        self.update(k)
        canvas = self.fig.canvas
        canvas.draw()
        image = np.array(canvas.buffer_rgba())
        if self._stamp:
            _stamp(image, self._caption(k))
        return image


def _stamp(image: np.ndarray, text: str) -> None:
    """Write ``text`` into the top-left corner of ``image`` (H, W, 4), in place."""
    from PIL import Image, ImageDraw

    h, w = image.shape[:2]
    font = _font(max(8, min(14, h // 28)))
    px = getattr(font, "size", 11)  # the bitmap fallback font has no size
    strip = image[:min(h, 2 * px + 6), :min(w, 16 * px)]
    picture = Image.fromarray(strip)
    ImageDraw.Draw(picture).text((4, 3), text, fill=(77, 77, 77, 255), font=font)
    strip[...] = np.asarray(picture)


_FONTS: dict = {}


def _font(size: int):
    from PIL import ImageFont

    if size not in _FONTS:
        try:
            _FONTS[size] = ImageFont.load_default(size)
        except (TypeError, OSError, ImportError):  # a Pillow without FreeType: the fixed bitmap font
            _FONTS[size] = ImageFont.load_default()
    return _FONTS[size]


def frame_size(size) -> tuple[int, int]:
    """``size`` as ``(width, height)`` in whole pixels, each from 16 to 4096, or ValueError."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"`size` must be (width, height) in pixels, got {size!r}") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise ValueError(f"`size` must be between 16 and 4096 pixels each way, got {w}x{h}")
    return w, h


def mp4_encoder() -> str | None:
    """The ffmpeg executable used for ``.mp4``: imageio-ffmpeg's, else ``ffmpeg`` on
    ``PATH``; ``None`` when there is neither."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return shutil.which("ffmpeg")
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return shutil.which("ffmpeg")


@dataclasses.dataclass(frozen=True)
class RenderInfo:
    """What :func:`render` wrote."""

    path: str
    format: str  # ".gif", ".mp4" or ".png"
    frames: np.ndarray  # clip frame indices shown (for a contact sheet: its tiles)
    fps: float  # the output's frame rate (the clip's for a contact sheet)
    step: int | None  # decimation step of the default rate, None when fps was given
    size: tuple[int, int]  # width, height of one frame (of one tile)
    bytes: int

    def describe(self) -> str:
        """One line: what was written."""
        w, h = self.size
        n = len(self.frames)
        frames = f"{n} frame{'s' if n != 1 else ''}"
        if self.format == ".png":
            return f"{self.path}: contact sheet of {frames}, tiles {w}x{h}"
        rate = f"{self.fps:.4g} fps"
        if self.step and self.step > 1:
            rate += f" (every {_ordinal(self.step)} frame of the clip, decimated for size)"
        return f"{self.path}: {frames} at {rate}, {w}x{h}, {self.bytes / 1024:.0f} KiB"


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def render(motion, path, *, start: int = 0, stop: int | None = None, fps: float | None = None, size=(320, 320),
           camera: str = "follow", azim: float = -60.0, elev: float = 15.0, labels: bool = False,
           up: str | None = None, tiles: int = 12, progress=None) -> RenderInfo:
    """Render a clip to ``path``: an animated ``.gif``, an ``.mp4`` video, or a
    ``.png`` contact sheet of ``tiles`` frames.

    The output is written to a temporary file beside ``path`` and renamed when
    complete, so a failure leaves no partial file.

    Parameters
    ----------
    motion : Motion
    path : str or os.PathLike
        Its extension chooses the format (:data:`RENDER_FORMATS`).
    start, stop : int, optional
        The range of clip frames, ``stop`` excluded.
    fps : float, optional
        Frame rate of a GIF or MP4; default the clip's, decimated by a whole step to
        at most 50 for a GIF (:func:`frame_selection`).
    size : (int, int)
        Width and height of a frame (of a tile of the contact sheet) in pixels.
    camera, azim, elev, labels, up
        As :class:`MotionAnimation`.
    tiles : int
        Frames on the contact sheet, spread evenly over the range.
    progress : callable, optional
        ``progress(done, total)`` after each frame.

    Returns
    -------
    RenderInfo

    Examples
    --------
    >>> import kinemath, os, tempfile
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
    >>> out = os.path.join(tempfile.mkdtemp(), "walk.gif")
    >>> info = render(m, out, stop=40, size=(96, 96))
    >>> len(info.frames), round(info.fps, 3), info.step
    (20, 29.999, 2)
    """
    path = os.fspath(path)
    ext = _files.check_suffix(path, RENDER_FORMATS)
    size = frame_size(size)
    start = whole_number(start, "start", 0)
    stop = None if stop is None else whole_number(stop, "stop", 0)
    fps = None if fps is None else real_scalar(fps, "fps")
    encoder = None
    if ext == ".mp4":
        encoder = mp4_encoder()
        if encoder is None:
            raise ImportError(MP4_HINT)
    if ext == ".png":
        if isinstance(tiles, bool) or not isinstance(tiles, (int, np.integer)) or not 1 <= tiles <= 400:
            raise ValueError(f"`tiles` must be a whole number from 1 to 400, got {tiles!r}")
        frames, _, _ = frame_selection(len(motion), motion.fps, None, start, stop)
        pick = np.unique(np.rint(np.linspace(0, len(frames) - 1, min(int(tiles), len(frames)))).astype(int))
        frames, rate, step = frames[pick], motion.fps, None
    else:
        if ext == ".gif" and fps is not None and fps > GIF_MAX_FPS:
            raise ValueError(f"a GIF plays at most {GIF_MAX_FPS:g} frames per second (its frame times are whole "
                             f"hundredths of a second, at least 2), got fps {fps:g}; write .mp4 for more")
        frames, rate, step = frame_selection(len(motion), motion.fps, fps, start, stop,
                                             max_fps=GIF_MAX_FPS if ext == ".gif" else None)
    anim = MotionAnimation(motion, frames=frames, up=up, camera=camera, azim=azim, elev=elev, labels=labels,
                           size=size)
    images = _frames(anim, progress)
    with _files.replaced(path) as tmp:
        if ext == ".gif":
            _write_gif(tmp, images, gif_durations(len(frames), rate))
        elif ext == ".mp4":
            _write_mp4(tmp, images, size, rate, encoder)
        else:
            _write_sheet(tmp, list(images))
    return RenderInfo(path, ext, frames, rate, step, size, os.path.getsize(path))


def _frames(anim: MotionAnimation, progress):
    total = len(anim)
    for k in range(total):
        image = anim.rgba(k)
        if progress is not None:
            progress(k + 1, total)
        yield image


def _write_gif(path: str, images, durations: list[int]) -> None:
    from PIL import Image

    def paletted():
        palette = None
        for rgba in images:
            rgb = Image.fromarray(rgba).convert("RGB")
            if palette is None:
                palette = rgb.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
                yield palette
            else:
                yield rgb.quantize(palette=palette, dither=Image.Dither.NONE)

    frames = paletted()
    first = next(frames)
    first.save(path, format="GIF", save_all=True, append_images=frames, duration=durations, loop=0,
               optimize=False, disposal=1)


def _write_mp4(path: str, images, size, fps: float, encoder: str) -> None:
    w, h = size
    command = [encoder, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba", "-s", f"{w}x{h}",
               "-r", f"{fps:.6f}", "-i", "-", "-an", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
               "-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "veryfast", "-crf", "23",
               "-movflags", "+faststart", "-f", "mp4", path]
    with subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        try:
            for rgba in images:
                proc.stdin.write(rgba.tobytes())
        except BrokenPipeError:
            pass
        finally:
            proc.stdin.close()
        err = proc.stderr.read().decode(errors="replace").strip()
        code = proc.wait()
    if code != 0:
        raise OSError(f"ffmpeg ({encoder}) failed with status {code}: {err or 'no message'}")


def contact_sheet(images, columns: int | None = None, gap: int = 2) -> np.ndarray:
    """Tiles ``(N, H, W, 4)`` side by side in rows: an ``(rows H + gaps, columns W + gaps, 4)``
    uint8 image, tiles apart by ``gap`` grey pixels, ``columns`` default ``ceil(sqrt(N))``.

    >>> contact_sheet(np.zeros((5, 10, 20, 4), np.uint8)).shape  # 3 columns, 2 rows
    (22, 64, 4)
    """
    tiles = np.asarray(images)
    if tiles.ndim != 4 or tiles.shape[-1] != 4 or not len(tiles):
        raise ValueError(f"Expected `images` to have shape (N, H, W, 4) with N >= 1, got {tiles.shape}.")
    n, h, w, _ = tiles.shape
    columns = columns or math.ceil(math.sqrt(n))
    rows = math.ceil(n / columns)
    sheet = np.full((rows * h + (rows - 1) * gap, columns * w + (columns - 1) * gap, 4), 200, np.uint8)
    for i, tile in enumerate(tiles):
        r, c = divmod(i, columns)
        sheet[r * (h + gap):r * (h + gap) + h, c * (w + gap):c * (w + gap) + w] = tile
    return sheet


def _write_sheet(path: str, images) -> None:
    from PIL import Image

    Image.fromarray(contact_sheet(images)[..., :3]).save(path, format="PNG")
