"""Pictures and renders of motion clips with matplotlib (an optional dependency:
``pip install kinemath[plot]``).

Views keep the clip's handedness: the vertical axis ``up`` is drawn upwards and the
two horizontal axes follow it cyclically (``up="y"``: horizontal ``z``, ``x``;
``up="z"``: ``x``, ``y``; ``up="x"``: ``y``, ``z``), so a character is never mirrored.
matplotlib is imported only when a function here draws something.

- Stills: :func:`plot_skeleton` (one pose into any axes), :func:`plot_motion`
  (poses and the root's path).
- Motion: :class:`MotionAnimation` (a clip in 3D, frame by frame, projected into
  your own 2D axes or its own figure), :func:`render` (GIF, MP4, PNG contact sheet).
- The lecture's figures and their numbers: :func:`plot_interpolation_comparison`
  (:func:`interpolation_speeds`, :func:`matrix_lerp_determinant`) and
  :func:`plot_gimbal_lock` (:func:`gimbal_axes`, :func:`gimbal_family`).
- The browser viewer in a notebook: :func:`show` (:mod:`kinemath.viewer`).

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

from kinemath.plot._animate import (
    CAMERAS,
    GIF_MAX_FPS,
    RENDER_FORMATS,
    Camera,
    MotionAnimation,
    RenderInfo,
    contact_sheet,
    frame_selection,
    gif_durations,
    guess_up,
    mp4_encoder,
    render,
)
from kinemath.plot._base import default_frames, guess_units, joint_sides, view_axes
from kinemath.plot._gimbal import gimbal_axes, gimbal_family, gimbal_family_sign, gimbal_lock_angles, plot_gimbal_lock
from kinemath.plot._interp import interpolation_speeds, matrix_lerp_determinant, plot_interpolation_comparison
from kinemath.plot._show import show
from kinemath.plot._stills import plot_motion, plot_skeleton

__all__ = [
    # stills
    "plot_skeleton", "plot_motion",
    # motion in 3D and its renders
    "MotionAnimation", "Camera", "render", "RenderInfo", "RENDER_FORMATS", "CAMERAS", "GIF_MAX_FPS", "frame_selection",
    "gif_durations", "contact_sheet", "mp4_encoder",
    # the lecture's figures and their numbers
    "plot_interpolation_comparison", "interpolation_speeds", "matrix_lerp_determinant",
    "plot_gimbal_lock", "gimbal_axes", "gimbal_family", "gimbal_family_sign", "gimbal_lock_angles",
    # the browser viewer, for a notebook
    "show",
    # helpers
    "view_axes", "default_frames", "guess_units", "guess_up", "joint_sides",
]
