"""Still pictures of clips: stick figures of poses and the root trajectory."""

from __future__ import annotations

import numpy as np

from kinemath.plot._base import (
    _AXIS_NAMES,
    _VIEWS,
    _limits,
    _matplotlib,
    _segments,
    _validate_frames,
    guess_units,
    view_axes,
)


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
