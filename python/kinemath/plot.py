"""Pictures of motion clips with matplotlib (an optional dependency:
``pip install kinemath[plot]``).

Views keep the clip's handedness: the vertical axis ``up`` is drawn upwards and the
two horizontal axes follow it cyclically (``up="y"``: horizontal ``z``, ``x``;
``up="z"``: ``x``, ``y``; ``up="x"``: ``y``, ``z``), so a character is never mirrored.
matplotlib is imported only when a function here draws something.

Examples
--------
>>> import kinemath
>>> from kinemath.plot import plot_motion
>>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
>>> fig = plot_motion(m, frames=[0, 60, 119], up="y")
>>> len(fig.axes)    # 3D stick figures, top-down root trajectory, colour bar
3
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_skeleton", "plot_motion", "plot_interpolation_comparison", "view_axes", "default_frames", "guess_units"]

_AXIS_NAMES = "xyz"
_VIEWS = ("side", "front", "top")


def _matplotlib():
    """The matplotlib module, or an ImportError saying how to install it."""
    try:
        import matplotlib
    except ImportError as e:
        raise ImportError(
            "kinemath's plotting needs matplotlib, which is not installed: "
            "pip install 'kinemath[plot]' (or pip install matplotlib)"
        ) from e
    return matplotlib


def view_axes(up: str = "y") -> tuple[int, int, int]:
    """Data axis indices drawn as (first horizontal, second horizontal, vertical).

    A cyclic permutation of ``(0, 1, 2)`` ending in ``up``, hence a rotation: the
    view is right-handed like the data.

    >>> view_axes("y"), view_axes("z")
    ((2, 0, 1), (0, 1, 2))
    """
    if not isinstance(up, str) or up.lower() not in _AXIS_NAMES:
        raise ValueError(f"`up` must be one of 'x', 'y', 'z', got {up!r}")
    k = _AXIS_NAMES.index(up.lower())
    return (k + 1) % 3, (k + 2) % 3, k


def default_frames(n_frames: int, count: int = 6) -> list[int]:
    """``count`` frame indices spread evenly from the first to the last frame.

    >>> default_frames(182)
    [0, 36, 72, 109, 145, 181]
    """
    if n_frames <= 0:
        return []
    return sorted({int(round(f)) for f in np.linspace(0, n_frames - 1, min(count, n_frames))})


def guess_units(skeleton) -> str:
    """A guess of a skeleton's length unit from its rest-pose size (BVH files do not
    say): ``"m"`` for a largest extent in [0.3, 3), ``"cm"`` in [30, 300), else
    ``"units"``."""
    rest = skeleton.rest_positions()
    extent = float(np.ptp(rest, axis=0).max()) if len(skeleton) else 0.0
    if 0.3 <= extent < 3.0:
        return "m"
    if 30.0 <= extent < 300.0:
        return "cm"
    return "units"


def _segments(positions, parents, axes) -> np.ndarray:
    """Bone segments ``(B, 2, len(axes))``: parent to child, in view coordinates."""
    p = np.asarray(positions, dtype=float)
    par = np.asarray(parents)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"Expected `positions_frame` to have shape (J, 3), got {p.shape}.")
    if par.shape != (p.shape[0],):
        raise ValueError(f"Expected `parents` to have shape ({p.shape[0]},), got {par.shape}.")
    child = np.flatnonzero(par >= 0)
    return np.stack([p[par[child]], p[child]], axis=1)[..., list(axes)]


def plot_skeleton(ax, positions_frame, parents, up: str = "y", *, view: str = "side", **style):
    """Draw one pose as a stick figure: a line from every joint to its parent.

    Parameters
    ----------
    ax : matplotlib Axes or 3D Axes
        On a 3D axes the pose is drawn in 3D with ``up`` vertical; on a 2D axes it is
        projected as ``view``: ``"side"`` (first horizontal axis and up), ``"front"``
        (second horizontal axis and up) or ``"top"`` (both horizontal axes, seen from
        above). See :func:`view_axes`.
    positions_frame : array_like, shape (J, 3)
        Global joint positions of one frame (a row of ``Motion.fk()[0]``).
    parents : array_like of int, shape (J,)
        ``-1`` for roots.
    up : {"x", "y", "z"}
    **style
        Passed to the line collection (``color``, ``linewidth``, ``alpha``, ...).

    Returns
    -------
    The line collection added to ``ax``.
    """
    _matplotlib()
    h1, h2, v = view_axes(up)
    style = {"color": "C0", "linewidth": 2.0, "capstyle": "round", **style}
    if hasattr(ax, "get_zlim"):
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        seg = _segments(positions_frame, parents, (h1, h2, v))
        lines = Line3DCollection(seg, **style)
        ax.add_collection3d(lines)
        if len(seg):
            pts = seg.reshape(-1, 3)
            ax.auto_scale_xyz(pts[:, 0], pts[:, 1], pts[:, 2], had_data=ax.has_data())
        return lines
    from matplotlib.collections import LineCollection

    if view not in _VIEWS:
        raise ValueError(f"`view` must be one of {', '.join(_VIEWS)}, got {view!r}")
    axes = {"side": (h1, v), "front": (h2, v), "top": (h1, h2)}[view]
    lines = LineCollection(_segments(positions_frame, parents, axes), **style)
    ax.add_collection(lines)
    ax.autoscale_view()
    return lines


def _limits(points: np.ndarray, margin: float = 0.05, min_fraction: float = 0.15):
    """Per-axis (low, high) around finite ``points`` (N, k): a margin, and no axis
    thinner than ``min_fraction`` of the widest, so a flat path keeps some depth."""
    finite = points[np.all(np.isfinite(points), axis=1)]
    if not len(finite):
        finite = np.zeros((1, points.shape[1]))
    lo, hi = finite.min(axis=0), finite.max(axis=0)
    span = max(float((hi - lo).max()), 1e-9)
    half = np.maximum((hi - lo) / 2, min_fraction * span / 2) + margin * span
    mid = (lo + hi) / 2
    return mid - half, mid + half


def _validate_frames(frames, n_frames: int) -> list[int]:
    if frames is None:
        return default_frames(n_frames)
    out = []
    for f in np.atleast_1d(np.asarray(frames)).tolist():
        if not isinstance(f, int) or not 0 <= f < n_frames:
            raise ValueError(f"frame {f!r} is not an index of a clip of {n_frames} frames (0 to {n_frames - 1})")
        out.append(f)
    if not out:
        raise ValueError("`frames` is empty")
    return out


def plot_motion(motion, frames=None, up: str = "y", *, units: str | None = None, fig=None,
                cmap: str = "viridis", title: str | None = None):
    """A picture of a clip: stick figures at several frames and the root's path.

    One panel is a 3D view of the skeleton at ``frames`` coloured by time (the
    root's path dashed on the floor); the other the root trajectory over the whole
    clip seen from above, coloured by time, with the same poses seen from above.
    Every axis of a panel has the same scale. The panels sit one above the other
    when the clip travels far along the first horizontal axis, else side by side.

    Parameters
    ----------
    motion : Motion
    frames : sequence of int, optional
        Frame indices to draw; default six evenly spaced (see :func:`default_frames`).
    up : {"x", "y", "z"}
        The clip's vertical axis (BVH files are usually y-up).
    units : str, optional
        Length unit for the axis labels; default :func:`guess_units`.
    fig : matplotlib Figure, optional
        Draw into this (empty) figure, e.g. ``plt.figure()``; by default a new
        standalone Figure with an Agg canvas (save it with ``fig.savefig``).
    cmap : str
        Colour map of the time ramp.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    _matplotlib()
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    view = view_axes(up)
    positions, _ = motion.fk()
    n = len(motion)
    frames = _validate_frames(frames, n)
    units = guess_units(motion.skeleton) if units is None else units
    times = np.arange(n) * motion.frame_time
    norm = Normalize(0.0, max(times[-1], motion.frame_time))
    colours = colormaps[cmap]
    pose_colours = [colours(norm(times[f])) for f in frames]
    # view coordinates: (first horizontal, second horizontal, up)
    pos = positions[..., list(view)]
    lo, hi = _limits(np.concatenate([pos[frames].reshape(-1, 3), pos[:, 0]]))
    span = hi - lo
    stacked = span[0] > 2.0 * max(span[1], span[2])

    if fig is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11, 8.5) if stacked else (13, 6), layout="constrained")
        FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 1, height_ratios=[1.6, 1]) if stacked else fig.add_gridspec(1, 2, width_ratios=[1.4, 1])
    ax3 = fig.add_subplot(grid[0], projection="3d")
    ax2 = fig.add_subplot(grid[1])
    labels = [f"{_AXIS_NAMES[a]} ({units})" for a in view]
    parents = motion.skeleton.parents

    _draw_poses_3d(ax3, pos, frames, parents, pose_colours, lo, hi, labels)
    ax3.set_title(f"{len(frames)} of {n} frames")
    _draw_top_view(ax2, pos, frames, parents, pose_colours, times, norm, colours, labels)
    ax2.set_title(f"root trajectory from above ({_AXIS_NAMES[view[2]]} up)")
    fig.colorbar(ScalarMappable(norm=norm, cmap=colours), ax=ax2, label="time (s)", shrink=0.9)
    if title is None:
        title = f"{len(motion.skeleton)} joints, {n} frames at {motion.fps:.6g} fps ({motion.duration:.3g} s)"
    fig.suptitle(title)
    return fig


def _draw_poses_3d(ax, pos, frames, parents, colours, lo, hi, labels) -> None:
    """Stick figures of ``frames`` (``pos`` in view coordinates) in the box lo..hi."""
    from matplotlib.ticker import MaxNLocator

    root = pos[:, 0]
    shown_up = pos[frames][..., 2]
    floor = float(np.nanmin(shown_up)) if np.isfinite(shown_up).any() else 0.0
    ax.plot(root[:, 0], root[:, 1], np.full(len(root), floor), color="0.6", linewidth=1.0, linestyle="--")
    for f, c in zip(frames, colours):
        plot_skeleton(ax, pos[f], parents, "z", color=c, linewidth=2.0)  # already in view coordinates
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    span = hi - lo
    ax.set_box_aspect(tuple(span), zoom=1.15)
    for axis, s, label in zip((ax.xaxis, ax.yaxis, ax.zaxis), span / span.max(), labels):
        axis.set_major_locator(MaxNLocator(nbins=max(3, int(round(8 * s)))))
        axis.set_label_text(label)
        axis.labelpad = 12
    ax.view_init(elev=15, azim=-60)


def _draw_top_view(ax, pos, frames, parents, pose_colours, times, norm, colours, labels) -> None:
    """The root's path coloured by time, and the poses of ``frames``, seen from above."""
    from matplotlib.collections import LineCollection

    path = pos[:, 0, :2]
    if len(path) > 1:
        seg = np.stack([path[:-1], path[1:]], axis=1)
        ax.add_collection(LineCollection(seg, cmap=colours, norm=norm, array=times[:-1], linewidth=2.5))
    for f, c in zip(frames, pose_colours):
        plot_skeleton(ax, pos[f], parents, "z", view="top", color=c, linewidth=1.0, alpha=0.6)
    ax.scatter(path[frames, 0], path[frames, 1], c=times[frames], cmap=colours, norm=norm, s=25,
               edgecolors="k", linewidths=0.5, zorder=3)
    ax.annotate("start", path[0], textcoords="offset points", xytext=(6, 6), fontsize=9)
    lo, hi = _limits(np.concatenate([path, pos[frames][..., :2].reshape(-1, 2)]))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(True, linewidth=0.5, alpha=0.5)


def plot_interpolation_comparison(a=None, b=None, *, samples: int = 201, fig=None):
    """The lecture's interpolation methods side by side, from rotation ``a`` to ``b``.

    Left: the angular speed of each method over ``t`` in ``[0, 1]`` (measured with
    :func:`kinemath.interp.angular_speed`): slerp and the offset method are flat at
    the angle between ``a`` and ``b``; nlerp and Euler-angle lerp vary; rotation-vector
    lerp takes a longer, non-geodesic path. Right: ``det`` of the entry-wise matrix
    lerp, which leaves the rotations (``det = 1``).

    Parameters
    ----------
    a, b : Rotation, optional
        Defaults: 150 deg about x and 150 deg about (-0.6, 0.8, 0), a pair where every
        difference is visible.
    samples : int, optional
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    _matplotlib()
    from matplotlib.figure import Figure

    from kinemath import Rotation, interp

    if a is None:
        a = Rotation.from_rotvec(np.radians(150) * np.array([1.0, 0.0, 0.0]))
    if b is None:
        b = Rotation.from_rotvec(np.radians(150) * np.array([-0.6, 0.8, 0.0]))
    t = np.linspace(0.0, 1.0, samples)
    dt = t[1] - t[0]
    ea, eb = a.as_euler("XYZ"), b.as_euler("XYZ")
    methods = {
        "slerp": interp.slerp(a, b, t),
        "rotvec offset  a·exp(t log(a⁻¹b))": interp.rotvec_offset(a, b, t),
        "nlerp": interp.nlerp(a, b, t),
        "rotation-vector lerp": interp.rotvec_lerp(a, b, t),
        "Euler XYZ lerp": Rotation.from_euler("XYZ", (1 - t)[:, None] * ea + t[:, None] * eb),
    }
    fig = fig or Figure(figsize=(11, 4.2), layout="constrained")
    ax_speed, ax_det = fig.subplots(1, 2, width_ratios=[1.6, 1])
    mid = 0.5 * (t[1:] + t[:-1])
    styles = ["-", "--", "-.", ":", (0, (5, 1, 1, 1))]
    for (label, rot), style in zip(methods.items(), styles):
        ax_speed.plot(mid, np.degrees(interp.angular_speed(rot, dt)), linestyle=style, lw=2, label=label)
    ax_speed.set_xlabel("t")
    ax_speed.set_ylabel("angular speed (deg per unit t)")
    ax_speed.set_title("speed along the interpolation")
    ax_speed.legend(loc="best", fontsize=8)
    ax_speed.grid(alpha=0.3)
    m = interp.matrix_lerp(a, b, t)
    ax_det.plot(t, np.linalg.det(m), lw=2, color="crimson", label="matrix lerp")
    ax_det.axhline(1.0, color="grey", lw=1, ls="--", label="rotations (det = 1)")
    ax_det.set_xlabel("t")
    ax_det.set_ylabel("det")
    ax_det.set_title("entry-wise matrix lerp leaves SO(3)")
    ax_det.legend(loc="best", fontsize=8)
    ax_det.grid(alpha=0.3)
    return fig


def show(motions, **options):
    """The motion viewer of :mod:`kinemath.viewer` for a notebook (or a file).

    Parameters
    ----------
    motions : Motion or sequence of Motion
    **options
        Those of :class:`kinemath.viewer.View`: ``labels``, ``colors``, ``layout``
        (``"overlay"`` or ``"side"``), ``title``, ``up``, ``step``, ``height``.

    Returns
    -------
    kinemath.viewer.View
        Jupyter shows it inline (``_repr_html_``); ``.save(path)`` writes the page.
        Long clips keep every n-th frame (:func:`kinemath.viewer.inline_step`).

    Examples
    --------
    >>> import kinemath
    >>> from kinemath.plot import show
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
    >>> show([m, m.scale(1.5)], labels=["1x", "1.5x"], layout="side").step
    1
    """
    from kinemath.viewer import View

    return View(motions, **options)
