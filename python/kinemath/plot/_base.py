"""What every picture shares: the lazy matplotlib import, the view axes of an up
direction, frame choices, limits and bone segments."""

from __future__ import annotations

import re

import numpy as np

from kinemath._arrays import axis_index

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
    k = axis_index(up)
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


_WORD = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|\d+")


def joint_sides(names) -> np.ndarray:
    """The body side of each joint from its name: ``-1`` left, ``+1`` right, ``0``
    neither (the spine, the head, names that do not say).

    A name says "left" with a word ``left`` or ``l`` (``LeftArm``, ``lHip``,
    ``Bip01 L Thigh``, ``l_knee``), "right" likewise; words are split at
    non-letters and at lower-to-upper case changes.

    Parameters
    ----------
    names : sequence of str, length J

    Returns
    -------
    ndarray of int, shape (J,)

    Examples
    --------
    >>> joint_sides(["Hips", "LeftUpLeg", "rKnee", "Bip01 L Thigh", "Spine", "RIGHT_hand"]).tolist()
    [0, -1, 1, -1, 0, 1]
    """
    out = np.zeros(len(names), dtype=int)
    for j, name in enumerate(names):
        words = {w.lower() for w in _WORD.findall(str(name))}
        left, right = bool(words & {"l", "left"}), bool(words & {"r", "right"})
        out[j] = -1 if left and not right else (1 if right and not left else 0)
    return out
