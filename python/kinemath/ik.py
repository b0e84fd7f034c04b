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

:func:`solve` builds the problem and solves it in one call. To solve the same problem
(skeleton, effectors, movable and fixed joints, limits, weights, method) for pose
after pose, build a :class:`Problem` once and call :meth:`Problem.solve`: that skips
the argument checks and the set-up, which cost more than solving a single frame.

:meth:`kinemath.Motion.ik` runs :func:`solve` on a clip by joint name and returns a
new Motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array
from kinemath._rotation import Rotation, _raw
from kinemath._skeleton import _parents_array, _rotation_arg

__all__ = ["Cone", "Hinge", "Problem", "Report", "solve", "METHODS"]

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
    iterations : ndarray of int, shape (F,), or int for a single pose
    converged : ndarray of bool, shape (F,), or bool for a single pose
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


def _tolerance(value, name: str) -> float:
    """A tolerance: a finite number >= 0 (0 iterates to ``max_iterations``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"`{name}` must be a number, got {type(value).__name__}.")
    if not (0 <= value < math.inf):
        raise ValueError(f"`{name}` must be a finite number >= 0, got {value}.")
    return float(value)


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


class Problem:
    """An inverse-kinematics problem, built once and solved for any number of poses.

    It holds everything but the pose and the targets: the skeleton's parents, the
    effectors, the joints that may move, the fixed joint, the limits, the weights and
    the solver's options. :meth:`solve` then takes a pose and targets, for one frame
    or for ``F``, with no further set-up; :func:`solve` is ``Problem(...).solve(...)``.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Topological order (``parents[j] < j``), ``-1`` for roots.
    effectors : sequence of int, length E
        The joints to place.
    movable : array_like of bool (J,) or of int, optional
        The joints that may turn (a mask or indices); default all.
    fixed : int, optional
        A joint whose global frame stays in place (see the module docs).
    method : {"dls", "ccd", "fabrik"}
    weights, orientation_weights : array_like, shape (E,), optional
        Weights of the position and orientation errors (default 1; an orientation
        weight counts only where :meth:`solve` is given orientation targets).
    limits : dict of int to Hinge or Cone, optional
    tolerance : float
        Converged when every position error is at most this (units of the offsets).
    angle_tolerance : float
        ... and every orientation error at most this (radians).
    max_iterations : int, optional
        Steps (DLS) or sweeps (CCD, FABRIK); default 100 for DLS, 500 otherwise.
    from_previous : bool
        Start each frame from the previous frame's solution instead of its input pose.

    Attributes
    ----------
    joints : int
        ``J``.
    effectors : list of int
    moving_joints : list of int
        The joints a solve may turn: the movable ones that move an effector (its
        position, or its orientation: an effector's own rotation counts).

    Examples
    --------
    A two-bone arm along x, solved for one target after another:

    >>> import numpy as np
    >>> from kinemath import Rotation, ik
    >>> arm = ik.Problem([-1, 0, 1], [2], movable=[0, 1])
    >>> pose, offsets = Rotation.identity(3), [[0, 0, 0], [1, 0, 0], [1, 0, 0]]
    >>> for target in ([[1, 1, 0]], [[0, 1.5, 0.5]]):
    ...     rot, tr, report = arm.solve(pose, offsets, target)
    ...     print(bool(report.converged), report.position_error.round(6))
    True [0.]
    True [0.]
    >>> arm.moving_joints
    [0, 1]
    """

    __slots__ = ("_core", "effectors", "joints", "method")

    def __init__(
        self,
        parents,
        effectors,
        *,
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
        if method not in METHODS:
            raise ValueError(f"`method` must be one of {METHODS}, got {method!r}.")
        par = _parents_array(parents)
        n = par.size
        eff = np.asarray(effectors)
        if eff.ndim != 1 or (eff.size and eff.dtype.kind not in "iu"):
            raise ValueError(f"Expected `effectors` to be a 1-D sequence of joint indices, got {eff.tolist()!r}.")
        eff = np.ascontiguousarray(eff, dtype=np.int64)
        ne = eff.size
        if ne == 0:
            raise ValueError("`effectors` must name at least one joint.")
        if np.any((eff < 0) | (eff >= n)):
            raise ValueError(f"`effectors` holds joint indices outside [0, {n}): {eff.tolist()}.")
        w = np.ones((ne, 2))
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
        tolerance, angle_tolerance = _tolerance(tolerance, "tolerance"), _tolerance(angle_tolerance, "angle_tolerance")
        self._core = _core.IkProblem(
            par, _mask(movable, n), fixed_index, eff, w, lim, method, tolerance, angle_tolerance,
            iters, bool(from_previous),
        )
        self.joints = n
        self.effectors = eff.tolist()
        self.method = method

    @property
    def moving_joints(self) -> list[int]:
        return self._core.moving_joints

    def __repr__(self) -> str:
        return f"ik.Problem(joints={self.joints}, effectors={self.effectors}, method={self.method!r})"

    def solve(self, local_rotations: Rotation, local_translations, target_positions,
              target_orientations: Rotation | None = None):
        """Solves the problem for one pose or for every frame of a clip.

        Parameters
        ----------
        local_rotations : Rotation, shape (J,) or (F, J)
            The starting pose (each frame is warm-started from it).
        local_translations : array_like, shape (J, 3) or (F, J, 3)
            Offsets or per-frame translations, as in :func:`kinemath.forward_kinematics`.
        target_positions : array_like, shape (E, 3) or (F, E, 3)
            One target per effector (and frame); a single set is used for every frame.
        target_orientations : Rotation, shape (E,) or (F, E), optional
            Global orientations for the effectors; used where the orientation weight
            is positive.

        Any of these may be one frame (used for every frame) or ``F`` frames; the
        frame counts must agree.

        Returns
        -------
        local_rotations : Rotation, shape (J,) if ``local_rotations`` is and there is one frame, else (F, J)
        local_translations : ndarray, shape (J, 3) or (F, J, 3), likewise
            Only the root of the fixed joint's tree changes, and only with ``fixed``.
        report : Report
            Per frame, or for the one frame.
        """
        # A Rotation's quaternions are always a C-contiguous float64 array of its own.
        if type(local_rotations) is not Rotation:
            _rotation_arg(local_rotations, "local_rotations")
        to = None
        if target_orientations is not None:
            if type(target_orientations) is not Rotation:
                _rotation_arg(target_orientations, "target_orientations")
            to = target_orientations._quat
        rot, tr, pos_err, ang_err, its, conv = self._core.solve(
            local_rotations._quat,
            as_float_array(local_translations, "local_translations"),
            as_float_array(target_positions, "target_positions"),
            to,
        )
        return _raw(rot), tr, Report(pos_err, ang_err, its, conv)


def solve(
    parents,
    local_rotations: Rotation,
    local_translations,
    effectors,
    target_positions,
    *,
    target_orientations: Rotation | None = None,
    **problem,
):
    """Solves inverse kinematics for one pose or for every frame of a clip.

    ``Problem(parents, effectors, ...).solve(local_rotations, local_translations,
    target_positions, target_orientations)``: to solve the same problem again, keep
    the :class:`Problem`.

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
        positive (without them, only positions count).
    **problem
        The keyword arguments of :class:`Problem`: ``movable``, ``fixed``, ``method``,
        ``weights``, ``orientation_weights`` (default 1), ``limits``, ``tolerance``, ``angle_tolerance``, ``max_iterations``,
        ``from_previous``.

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
    held = Problem(parents, effectors, **problem)
    return held.solve(local_rotations, local_translations, target_positions, target_orientations)
