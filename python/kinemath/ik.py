"""Inverse kinematics: joint rotations that bring end effectors to targets.

Three solvers share one model, all in the Rust core:

- ``"ccd"``: cyclic coordinate descent. Each joint in turn, from the effectors
  towards the fixed side, takes the rotation that best aligns what it moves with the
  targets.
- ``"fabrik"``: forward and backward reaching on the joint positions of each
  effector's path, turned back into joint rotations, so bone lengths stay exact.
  Orientation targets get one coordinate-descent sweep after each pass.
- ``"dls"``: damped least squares (Levenberg-Marquardt) on the analytic Jacobian.
  It converges quadratically near the solution and gives the least-squares pose for
  unreachable targets.

A *fixed* joint keeps its global position and orientation. When it is not a root,
the chain runs through the root: turning a joint between the root and the fixed
joint swings the rest of the body about that joint, and the root's rotation and
translation follow, as with a planted foot. Without a fixed joint the roots keep
their translations.

Targets that cannot be reached are approached as far as the chain allows. The
:class:`Report` gives the remaining miss. The result is always finite.

:meth:`kinemath.Motion.ik` runs :func:`solve` on a clip by joint name and returns a
new Motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array
from kinemath._rotation import Rotation, _raw
from kinemath._skeleton import _parents, _rotation_arg

__all__ = ["Cone", "Hinge", "Report", "solve", "METHODS"]

#: The solver names :func:`solve` accepts.
METHODS = ("ccd", "fabrik", "dls")

_DEFAULT_ITERATIONS = {"dls": 100, "ccd": 500, "fabrik": 500}


def _unit_axis(axis, name: str) -> np.ndarray:
    a = as_float_array(axis, name)
    if a.shape != (3,):
        raise ValueError(f"Expected `{name}` to have shape (3,), got {a.shape}.")
    n = np.linalg.norm(a)
    if not np.isfinite(n) or n == 0:
        raise ValueError(f"`{name}` must be a finite non-zero vector, got {a.tolist()}.")
    return a / n


@dataclass(frozen=True)
class Hinge:
    """A hinge joint: its local rotation is about ``axis`` (in the joint's frame) by an
    angle in ``[min, max]``.

    Parameters
    ----------
    axis : array_like, shape (3,)
    min, max : float
        The angle range, within ``[-pi, pi]`` (or ``[-180, 180]`` with ``degrees``).
    degrees : bool, default False

    Examples
    --------
    >>> Hinge([1, 0, 0], 0, 150, degrees=True).max   # a knee, in radians
    2.6179938779914944
    """

    axis: np.ndarray
    min: float = -np.pi
    max: float = np.pi
    degrees: bool = field(default=False, repr=False)

    def __post_init__(self):
        s = np.pi / 180 if self.degrees else 1.0
        object.__setattr__(self, "axis", _unit_axis(self.axis, "axis"))
        object.__setattr__(self, "min", float(self.min) * s)
        object.__setattr__(self, "max", float(self.max) * s)
        object.__setattr__(self, "degrees", False)
        if not (-np.pi <= self.min <= self.max <= np.pi):
            raise ValueError(f"Hinge range must satisfy -pi <= min <= max <= pi, got [{self.min}, {self.max}].")

    def _row(self) -> list[float]:
        return [1.0, *self.axis, self.min, self.max, 0.0]


@dataclass(frozen=True)
class Cone:
    """A ball joint with a swing cone and a twist range: the local rotation is
    ``swing * twist``, the twist about ``axis`` within ``twist`` and the swing (about
    an axis perpendicular to ``axis``) at most ``swing``.

    Parameters
    ----------
    axis : array_like, shape (3,)
        The twist axis in the joint's frame, usually the bone's direction.
    swing : float
        The cone's half-angle.
    twist : (float, float), default (-pi, pi)
    degrees : bool, default False

    Examples
    --------
    >>> Cone([0, 1, 0], 60, (-30, 30), degrees=True).twist
    (-0.5235987755982988, 0.5235987755982988)
    """

    axis: np.ndarray
    swing: float = np.pi
    twist: tuple[float, float] = (-np.pi, np.pi)
    degrees: bool = field(default=False, repr=False)

    def __post_init__(self):
        s = np.pi / 180 if self.degrees else 1.0
        lo, hi = self.twist
        object.__setattr__(self, "axis", _unit_axis(self.axis, "axis"))
        object.__setattr__(self, "swing", float(self.swing) * s)
        object.__setattr__(self, "twist", (float(lo) * s, float(hi) * s))
        object.__setattr__(self, "degrees", False)
        lo, hi = self.twist
        if not (self.swing >= 0 and -np.pi <= lo <= hi <= np.pi):
            raise ValueError(
                f"Cone needs swing >= 0 and -pi <= twist[0] <= twist[1] <= pi, got swing {self.swing}, twist {self.twist}."
            )

    def _row(self) -> list[float]:
        return [2.0, *self.axis, self.swing, *self.twist]


@dataclass(frozen=True)
class Report:
    """What a solve reached, per frame (leading axis absent for a single pose).

    Attributes
    ----------
    position_error : ndarray, shape (F, E)
        ``|p_e - target_e|`` per effector (0 where the position weight is 0).
    angle_error : ndarray, shape (F, E)
        The angle in radians between each effector's orientation and its target (0
        without an orientation target).
    iterations : ndarray of int, shape (F,)
    converged : ndarray of bool, shape (F,)
        Every error within the tolerances.
    """

    position_error: np.ndarray
    angle_error: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray

    @property
    def all_converged(self) -> bool:
        """Whether every frame converged."""
        return bool(np.all(self.converged))


def _mask(movable, n: int) -> np.ndarray:
    if movable is None:
        return np.ones(n, dtype=bool)
    m = np.asarray(movable)
    if m.dtype == bool:
        if m.shape != (n,):
            raise ValueError(f"Expected `movable` as a boolean mask to have shape ({n},), got {m.shape}.")
        return np.ascontiguousarray(m)
    idx = np.asarray(movable, dtype=np.int64).reshape(-1)
    if np.any((idx < 0) | (idx >= n)):
        raise ValueError(f"`movable` holds joint indices outside [0, {n}): {idx[(idx < 0) | (idx >= n)].tolist()}.")
    out = np.zeros(n, dtype=bool)
    out[idx] = True
    return out


def _frames(a: np.ndarray, name: str, single: tuple, frames: int | None) -> tuple[np.ndarray, int]:
    """`a` of shape `single` or `(F, *single)` as `(F, *single)`."""
    if a.shape == single:
        return a[None], 1 if frames is None else frames
    if a.ndim == len(single) + 1 and a.shape[1:] == single:
        return a, a.shape[0]
    lead = "(F, " + ", ".join(map(str, single)) + ")"
    raise ValueError(f"Expected `{name}` to have shape {single} or {lead}, got {a.shape}.")


def solve(
    parents,
    local_rotations: Rotation,
    local_translations,
    effectors,
    target_positions,
    *,
    target_orientations: Rotation | None = None,
    movable=None,
    fixed: int | None = None,
    method: str = "dls",
    weights=None,
    orientation_weights=None,
    limits: dict | None = None,
    tolerance: float = 1e-6,
    angle_tolerance: float = 1e-6,
    max_iterations: int | None = None,
    from_previous: bool = False,
):
    """Solves inverse kinematics for one pose or for every frame of a clip.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Topological order (``parents[j] < j``), ``-1`` for roots.
    local_rotations : Rotation, shape (J,) or (F, J)
        The starting pose (each frame is warm-started from it).
    local_translations : array_like, shape (J, 3) or (F, J, 3)
        Offsets or per-frame translations, as in :func:`kinemath.forward_kinematics`.
    effectors : sequence of int, length E
        The joints to place.
    target_positions : array_like, shape (E, 3) or (F, E, 3)
        One target per effector (and frame); a single set is used for every frame.
    target_orientations : Rotation, shape (E,) or (F, E), optional
        Global orientations for the effectors; used where ``orientation_weights`` is
        positive (default 1 when orientations are given, else 0).
    movable : array_like of bool (J,) or of int, optional
        The joints that may turn (a mask or indices); default all.
    fixed : int, optional
        A joint whose global frame stays in place (see the module docs).
    method : {"dls", "ccd", "fabrik"}
    weights, orientation_weights : array_like, shape (E,), optional
        Weights of the position and orientation errors (default 1).
    limits : dict of int to Hinge or Cone, optional
    tolerance : float
        Converged when every position error is at most this (units of the offsets).
    angle_tolerance : float
        ... and every orientation error at most this (radians).
    max_iterations : int, optional
        Steps (DLS) or sweeps (CCD, FABRIK); default 100 for DLS, 500 otherwise.
    from_previous : bool
        Start each frame from the previous frame's solution instead of its input pose.

    Returns
    -------
    local_rotations : Rotation, shape like the input
    local_translations : ndarray, shape like the input
        Only the root of the fixed joint's tree changes, and only with ``fixed``.
    report : Report

    Examples
    --------
    A two-bone arm along x reaches for a point it can reach:

    >>> import numpy as np
    >>> from kinemath import Rotation, forward_kinematics, ik
    >>> parents, offsets = [-1, 0, 1], [[0, 0, 0], [1, 0, 0], [1, 0, 0]]
    >>> rot, tr, report = ik.solve(parents, Rotation.identity(3), offsets, [2], [[1, 1, 0]])
    >>> bool(report.converged)
    True
    >>> pos, _ = forward_kinematics(parents, offsets, rot[None])
    >>> np.abs(pos[0, 2] - [1, 1, 0]).max() < 1e-6
    np.True_
    """
    if method not in METHODS:
        raise ValueError(f"`method` must be one of {METHODS}, got {method!r}.")
    par = _parents(parents)
    n = par.size
    q = _rotation_arg(local_rotations, "local_rotations")._quat
    single = q.ndim == 2
    q, frames = _frames(q, "local_rotations", (n, 4), None)
    t = as_float_array(local_translations, "local_translations")
    t, tf = _frames(t, "local_translations", (n, 3), frames)
    eff = np.asarray(effectors)
    if eff.ndim != 1 or (eff.size and eff.dtype.kind not in "iu"):
        raise ValueError(f"Expected `effectors` to be a 1-D sequence of joint indices, got {eff.tolist()!r}.")
    eff = np.ascontiguousarray(eff, dtype=np.int64)
    ne = eff.size
    if ne == 0:
        raise ValueError("`effectors` must name at least one joint.")
    if np.any((eff < 0) | (eff >= n)):
        raise ValueError(f"`effectors` holds joint indices outside [0, {n}): {eff.tolist()}.")
    tp = as_float_array(target_positions, "target_positions")
    tp, pf = _frames(tp, "target_positions", (ne, 3), None)
    to = None
    if target_orientations is not None:
        to = _rotation_arg(target_orientations, "target_orientations")._quat
        to, of = _frames(to, "target_orientations", (ne, 4), None)
    counts = {frames, tf, pf} | ({of} if to is not None else set())
    counts.discard(1)
    if len(counts) > 1:
        raise ValueError(
            f"Frame counts differ: local_rotations {frames}, local_translations {tf}, target_positions {pf}"
            + (f", target_orientations {of}" if to is not None else "")
            + "."
        )
    f = counts.pop() if counts else 1
    single = single and f == 1

    def widen(a):
        if a.shape[0] == f:
            return a
        return np.ascontiguousarray(np.broadcast_to(a, (f, *a.shape[1:])))

    q, t, tp = widen(q), widen(t), widen(tp)
    if to is not None:
        to = widen(to)
    w = np.ones((ne, 2))
    w[:, 1] = 0.0 if to is None else 1.0
    for col, vals, name in ((0, weights, "weights"), (1, orientation_weights, "orientation_weights")):
        if vals is not None:
            v = as_float_array(vals, name)
            if v.shape not in ((ne,), ()):
                raise ValueError(f"Expected `{name}` to have shape ({ne},), got {v.shape}.")
            w[:, col] = v
    lim = np.zeros((0, 7))
    if limits:
        lim = np.zeros((n, 7))
        for j, limit in limits.items():
            if not isinstance(limit, (Hinge, Cone)):
                raise TypeError(f"`limits[{j!r}]` must be a kinemath.ik.Hinge or Cone, got {type(limit).__name__}.")
            if not (0 <= int(j) < n):
                raise ValueError(f"`limits` names joint {j}, outside [0, {n}).")
            lim[int(j)] = limit._row()
    iters = _DEFAULT_ITERATIONS[method] if max_iterations is None else int(max_iterations)
    if iters < 0:
        raise ValueError(f"`max_iterations` must be non-negative, got {iters}.")
    fixed_index = -1
    if fixed is not None:
        fixed_index = int(fixed)
        if not (0 <= fixed_index < n):
            raise ValueError(f"`fixed` = {fixed}: not a joint index in [0, {n}).")
    rot, tr, pos_err, ang_err, its, conv = _core.ik_solve(
        par, _mask(movable, n), fixed_index, eff, w, lim, q, t, tp, to, method,
        float(tolerance), float(angle_tolerance), iters, bool(from_previous),
    )
    report = Report(pos_err, ang_err, its, conv)
    if single:
        report = Report(pos_err[0], ang_err[0], its[0], conv[0])
        return _raw(rot[0]), tr[0], report
    return _raw(rot), tr, report
