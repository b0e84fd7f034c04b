"""``Slerp`` and ``RotationSpline``, compatible with scipy's.

Both build a table of per-segment data once in the Rust core and evaluate any number
of query times against it (binary search per query, in parallel for large inputs).
"""

from __future__ import annotations

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array
from kinemath._rotation import Rotation, _raw

__all__ = ["Slerp", "RotationSpline"]


def _keyframes(times, rotations, what: str):
    if not isinstance(rotations, Rotation):
        raise TypeError("`rotations` must be a `Rotation` instance.")
    if rotations.single or len(rotations) <= 1:
        raise ValueError("`rotations` must be a sequence of at least 2 rotations.")
    q = rotations._quat
    if q.ndim > 2:
        raise ValueError("Rotations with more than 1 leading dimension are not supported.")
    t = as_float_array(times, "times")
    if t.ndim != 1:
        raise ValueError(f"Expected times to be specified in a 1 dimensional array, got {t.ndim} dimensions.")
    if t.shape[0] != q.shape[0]:
        raise ValueError(
            "Expected number of rotations to be equal to number of timestamps given, "
            f"got {q.shape[0]} rotations and {t.shape[0]} timestamps."
        )
    return t, q  # the core checks that the times are finite and strictly increasing


def _query(times, what: str) -> tuple[np.ndarray, bool]:
    t = as_float_array(times, "times")
    if t.ndim > 1:
        raise ValueError("`times` must be at most 1-dimensional.")
    return t, t.ndim == 0


class Slerp:
    """Spherical linear interpolation of rotations between keyframes (constant
    angular speed within each segment), compatible with scipy's ``Slerp``.

    Parameters
    ----------
    times : array_like, shape (N,)
        Strictly increasing keyframe times.
    rotations : Rotation, shape (N,)

    Examples
    --------
    >>> from kinemath import Slerp
    >>> s = Slerp([0, 1], Rotation.from_euler("z", [[0], [90]], degrees=True))
    >>> s(0.5).as_euler("xyz", degrees=True).round(6)
    array([ 0.,  0., 45.])
    """

    def __init__(self, times, rotations: Rotation):
        t, q = _keyframes(times, rotations, "Slerp")
        self._table = _core.SlerpTable(t, q)

    @property
    def times(self) -> np.ndarray:
        """The keyframe times ``(N,)`` (read-only)."""
        return self._table.table[:, 7]

    @property
    def timedelta(self) -> np.ndarray:
        """The segment durations ``(N - 1,)``."""
        return np.diff(self.times)

    @property
    def rotations(self) -> Rotation:
        """The keyframe rotations that start each segment (``N - 1``)."""
        return _raw(np.ascontiguousarray(self._table.table[:-1, :4]))

    @property
    def rotvecs(self) -> np.ndarray:
        """Per segment, the rotation vector from its start to its end keyframe."""
        return np.ascontiguousarray(self._table.table[:-1, 4:7])

    def __call__(self, times) -> Rotation:
        """The interpolated rotations at ``times`` (scalar or 1-D) within the keyframe
        range, both ends inclusive (ValueError otherwise)."""
        t, single = _query(times, "times")
        q = self._table(t)
        return _raw(q)


class RotationSpline:
    """Cubic interpolation of rotations with continuous angular rate and
    acceleration, compatible with scipy's ``RotationSpline``.

    Parameters
    ----------
    times : array_like, shape (N,)
        Strictly increasing keyframe times.
    rotations : Rotation, shape (N,)

    Examples
    --------
    >>> from kinemath import RotationSpline
    >>> r = Rotation.from_euler("z", [[0], [30], [90]], degrees=True)
    >>> s = RotationSpline([0, 1, 2], r)
    >>> s(1.0).as_euler("xyz", degrees=True).round(6)
    array([ 0.,  0., 30.])
    """

    def __init__(self, times, rotations: Rotation):
        t, q = _keyframes(times, rotations, "RotationSpline")
        self._table = _core.RotationSplineTable(t, q)
        self.times = t.copy()
        self.rotations = _raw(q.copy())

    def __call__(self, times, order: int = 0):
        """Rotations (``order=0``), angular rates (1) or angular accelerations (2) at
        ``times`` (scalar or 1-D) within the keyframe range."""
        if order not in (0, 1, 2):
            raise ValueError("`order` must be 0, 1 or 2.")
        t, single = _query(times, "times")
        out = self._table(t, order)
        return _raw(out) if order == 0 else out
