"""The interpolation methods of rotations and rigid transforms, pairwise and batched,
so that they can be compared.

Each function interpolates from ``a`` (``t = 0``) to ``b`` (``t = 1``) element-wise;
``a``, ``b`` and ``t`` broadcast (each has the common leading shape or a single
element). Rotations are :class:`kinemath.Rotation` objects.

- :func:`lerp` — straight lines for vectors and translations.
- :func:`matrix_lerp` — entry-wise matrix lerp: the naive method; the result is in
  general not a rotation (returned as raw matrices so the failure is visible).
- :func:`rotvec_lerp` — lerp of rotation vectors: a valid rotation, non-constant speed.
- :func:`nlerp` — normalised quaternion lerp: valid, speed varies.
- :func:`slerp` — spherical lerp: constant angular speed, shortest path by default.
- :func:`rotvec_offset` — ``a * exp(t log(a^-1 b))``: exactly slerp.
- :func:`sclerp` and :func:`decoupled_lerp` — rigid transforms: screw-linear, or
  translation lerp plus rotation slerp.
- :func:`angular_speed` — for plots and tests.

Examples
--------
>>> from kinemath import interp
>>> a, b = Rotation.identity(), Rotation.from_euler("z", 90, degrees=True)
>>> interp.slerp(a, b, 0.5).as_euler("xyz", degrees=True).round(6)
array([ 0.,  0., 45.])
"""

from __future__ import annotations

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array, real_scalar
from kinemath._rigid import RigidTransform, _tf
from kinemath._rotation import Rotation, _raw

__all__ = ["lerp", "nlerp", "slerp", "rotvec_lerp", "rotvec_offset", "matrix_lerp", "sclerp", "decoupled_lerp",
           "angular_speed"]


def _rot(r, name: str) -> np.ndarray:
    if not isinstance(r, Rotation):
        raise TypeError(f"`{name}` must be a Rotation, got {type(r).__name__}")
    return r._quat


def _t(t) -> np.ndarray:
    return as_float_array(t, "t")


def lerp(a, b, t) -> np.ndarray:
    """``(1 - t) a + t b`` for vectors ``(..., 3)``.

    Examples
    --------
    >>> lerp([0, 0, 0], [2, 4, 6], 0.25)
    array([0.5, 1. , 1.5])
    """
    return _core.interpolation_lerp(as_float_array(a, "a"), as_float_array(b, "b"), _t(t))


def nlerp(a: Rotation, b: Rotation, t, shortest: bool = True) -> Rotation:
    """Normalised quaternion lerp (flips ``b`` to ``a``'s hemisphere if ``shortest``)."""
    return _raw(_core.interpolation_nlerp(_rot(a, "a"), _rot(b, "b"), _t(t), shortest))


def slerp(a: Rotation, b: Rotation, t, shortest: bool = True) -> Rotation:
    """Spherical linear interpolation: constant angular speed, exact endpoints; stable
    for nearly equal and exactly opposite rotations. ``shortest=False`` keeps the
    hemisphere of the quaternions as stored (the long way when they differ)."""
    return _raw(_core.interpolation_slerp(_rot(a, "a"), _rot(b, "b"), _t(t), shortest))


def rotvec_lerp(a: Rotation, b: Rotation, t) -> Rotation:
    """Rotations from the lerp of the two rotation vectors (not constant speed)."""
    return _raw(_core.interpolation_rotvec_lerp(_rot(a, "a"), _rot(b, "b"), _t(t)))


def rotvec_offset(a: Rotation, b: Rotation, t) -> Rotation:
    """``a * exp(t log(a^-1 b))``: the offset rotation interpolated in rotation-vector
    space; equals :func:`slerp`."""
    return _raw(_core.interpolation_rotvec_offset(_rot(a, "a"), _rot(b, "b"), _t(t)))


def matrix_lerp(a, b, t) -> np.ndarray:
    """Entry-wise lerp of rotation matrices ``(..., 3, 3)`` (or Rotations): the naive
    method. ``matrix_lerp(R_y(-90 deg), R_y(90 deg), 0.5)`` is the singular
    ``diag(0, 1, 0)``.

    Examples
    --------
    >>> ry = Rotation.from_euler("y", [[-90], [90]], degrees=True).as_matrix()
    >>> matrix_lerp(ry[0], ry[1], 0.5).round(12) + 0.0
    array([[0., 0., 0.],
           [0., 1., 0.],
           [0., 0., 0.]])
    """
    ma = a.as_matrix() if isinstance(a, Rotation) else as_float_array(a, "a")
    mb = b.as_matrix() if isinstance(b, Rotation) else as_float_array(b, "b")
    return _core.interpolation_matrix_lerp(ma, mb, _t(t))


def _tfs(x, name: str) -> np.ndarray:
    if not isinstance(x, RigidTransform):
        raise TypeError(f"`{name}` must be a RigidTransform, got {type(x).__name__}")
    return x._tf


def sclerp(a: RigidTransform, b: RigidTransform, t) -> RigidTransform:
    """Screw-linear interpolation ``a * (a^-1 b)^t``: constant-speed screw motion."""
    return _tf(_core.rigid_sclerp(_tfs(a, "a"), _tfs(b, "b"), _t(t)))


def decoupled_lerp(a: RigidTransform, b: RigidTransform, t) -> RigidTransform:
    """Translation lerp plus rotation slerp, separately."""
    return _tf(_core.rigid_decoupled_lerp(_tfs(a, "a"), _tfs(b, "b"), _t(t)))


def angular_speed(rotations: Rotation, dt: float) -> np.ndarray:
    """Angular speed (rad per unit time) between successive rotations ``(N,)``: the
    angle of ``r[i]^-1 r[i+1]`` divided by ``dt``; shape ``(N - 1,)``.

    Examples
    --------
    >>> r = Rotation.from_euler("z", [[0], [10], [30]], degrees=True)
    >>> np.degrees(angular_speed(r, 1.0)).round(6)
    array([10., 20.])
    """
    q = _rot(rotations, "rotations")
    if q.ndim != 2:
        raise ValueError(f"Expected `rotations` to have shape (N,), got {rotations.shape}.")
    dt = real_scalar(dt, "dt")
    if not dt > 0:
        raise ValueError(f"`dt` must be positive, got {dt}")
    return _core.interpolation_angular_speed(q, dt)
