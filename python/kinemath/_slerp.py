"""``Slerp`` and ``RotationSpline``, compatible with scipy's.

Both build a table of per-segment data once in the Rust core and evaluate any number
of query times against it (binary search per query, in parallel for large inputs).
Their attributes are scipy's, returned as new arrays and Rotations (never a view of
the table); both pickle (every protocol) and copy, the tables included.
"""

from __future__ import annotations

import operator

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array
from kinemath._rotation import Rotation, _raw

__all__ = ["Slerp", "RotationSpline", "PiecewiseCubic"]


def _keyframes(times, rotations):
    """The keyframe arrays ``(N,)`` and ``(N, 4)``, with the checks scipy words its own
    way; the core checks the counts and the times (finite, strictly increasing)."""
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
    return t, q


def _query(times, what: str) -> tuple[np.ndarray, bool]:
    t = as_float_array(times, "times")
    if t.ndim > 1:
        raise ValueError("`times` must be at most 1-dimensional.")
    return t, t.ndim == 0


def _slerp_attribute(name: str, doc: str) -> property:
    """A Slerp attribute: read from the table (a copy) until it is assigned, as
    scipy's plain attributes can be; afterwards the assigned value."""

    def get(self):
        if self._attrs is None:
            return getattr(self, "_table_" + name)()
        value = self._attrs[name]
        return value.copy() if isinstance(value, np.ndarray) else value

    def set_(self, value) -> None:
        attrs = dict(self._attrs) if self._attrs is not None else {
            k: getattr(self, "_table_" + k)() for k in ("times", "timedelta", "rotations", "rotvecs")
        }
        attrs[name] = value  # a new dict: copies of this object keep theirs
        self._attrs = attrs

    return property(get, set_, doc=doc)


class Slerp:
    """Spherical linear interpolation of rotations between keyframes (constant
    angular speed within each segment), compatible with scipy's ``Slerp``.

    Parameters
    ----------
    times : array_like, shape (N,)
        Strictly increasing keyframe times.
    rotations : Rotation, shape (N,)
        The keyframe rotations.

    Attributes
    ----------
    times : ndarray, shape (N,)
        The keyframe times.
    timedelta : ndarray, shape (N - 1,)
        The segment durations.
    rotations : Rotation, shape (N - 1,)
        The keyframe rotation that starts each segment.
    rotvecs : ndarray, shape (N - 1, 3)
        Per segment, the rotation vector from its start to its end keyframe.

    Reading an attribute gives a new array (or Rotation). Assigning one is allowed, as
    in scipy, and has scipy's effect: later calls use the assigned values in scipy's
    formula ``rotations[i] * exp(rotvecs[i] (t - times[i]) / timedelta[i])``.

    Examples
    --------
    >>> from kinemath import Slerp
    >>> s = Slerp([0, 1], Rotation.from_euler("z", [[0], [90]], degrees=True))
    >>> s(0.5).as_euler("xyz", degrees=True).round(6)
    array([ 0.,  0., 45.])
    >>> s.times
    array([0., 1.])
    """

    def __init__(self, times, rotations: Rotation):
        t, q = _keyframes(times, rotations)
        self._table = _core.SlerpTable(t, q)
        self._attrs = None

    def _table_times(self) -> np.ndarray:
        return self._table.table[:, 7].copy()

    def _table_timedelta(self) -> np.ndarray:
        return np.diff(self._table.table[:, 7])

    def _table_rotations(self) -> Rotation:
        return _raw(self._table.table[:-1, :4].copy())  # copy(): a 1-row slice is contiguous

    def _table_rotvecs(self) -> np.ndarray:
        return self._table.rotvecs()

    times = _slerp_attribute("times", "The keyframe times ``(N,)``.")
    timedelta = _slerp_attribute("timedelta", "The segment durations ``(N - 1,)``.")
    rotations = _slerp_attribute("rotations", "The keyframe rotations that start each segment (``N - 1``).")
    rotvecs = _slerp_attribute("rotvecs", "Per segment, the rotation vector from its start to its end keyframe.")

    def __call__(self, times) -> Rotation:
        """The interpolated rotations at ``times`` (scalar or 1-D) within the keyframe
        range, both ends inclusive (ValueError otherwise)."""
        t, single = _query(times, "times")
        if self._attrs is not None:
            return self._assigned_eval(t, single)
        return _raw(self._table(t))

    def _assigned_eval(self, t: np.ndarray, single: bool) -> Rotation:
        """scipy's evaluation over assigned attributes."""
        a = self._attrs
        knots = np.asarray(a["times"], dtype=np.float64)
        tq = np.atleast_1d(t)
        ind = np.searchsorted(knots, tq) - 1
        ind[tq == knots[0]] = 0
        if np.any((ind < 0) | (ind > len(a["rotations"]) - 1)):
            raise ValueError(
                f"Interpolation times must be within the range [{knots[0]}, {knots[-1]}], both inclusive."
            )
        alpha = (tq - knots[ind]) / np.asarray(a["timedelta"], dtype=np.float64)[ind]
        rotvecs = np.asarray(a["rotvecs"], dtype=np.float64)[ind] * alpha[:, None]
        result = a["rotations"][ind] * Rotation.from_rotvec(rotvecs)
        return result[0] if single else result


class PiecewiseCubic:
    """A piecewise cubic ``(..., 3)``-valued polynomial, the interface of scipy's
    ``PPoly`` that ``RotationSpline.interpolator`` offers.

    On interval ``i`` (``x[i] <= t < x[i+1]``; the first and last intervals extend
    to infinity) the value is ``sum_k c[k, i] (t - x[i])^(3 - k)``.

    Attributes
    ----------
    c : ndarray, shape (4, N - 1, 3)
        Coefficients, highest power first (scipy's layout).
    x : ndarray, shape (N,)
        Breakpoints.

    Examples
    --------
    >>> s = RotationSpline([0, 1, 2], Rotation.from_euler("z", [[0], [30], [90]], degrees=True))
    >>> s.interpolator.c.shape
    (4, 2, 3)
    >>> np.degrees(s.interpolator(2.0)).round(6) + 0.0
    array([ 0.,  0., 60.])
    """

    axis = 0
    extrapolate = True

    def __init__(self, c, x):
        self.c = np.array(c, dtype=np.float64)
        self.x = np.array(x, dtype=np.float64)

    def __call__(self, x, nu: int = 0, extrapolate=None) -> np.ndarray:
        """The ``nu``-th derivative at ``x`` (scalar or array): shape ``x.shape + (3,)``."""
        nu = operator.index(nu)
        if nu < 0:
            raise ValueError("Order of derivative cannot be negative")
        t = np.asarray(x, dtype=np.float64)
        i = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, len(self.x) - 2)
        s = (t - self.x[i])[..., None]
        c = self.c[:, i]
        k = c.shape[0] - 1
        out = np.zeros(t.shape + self.c.shape[2:])
        for j in range(k - nu + 1):  # term c[j] s^(k - j), differentiated nu times
            p = k - j
            coef = np.prod(np.arange(p - nu + 1, p + 1, dtype=np.float64))
            out = out * s + coef * c[j]
        return np.where(np.isnan(s), np.nan, out)

    def derivative(self, nu: int = 1) -> PiecewiseCubic:
        """The ``nu``-th derivative as a piecewise polynomial of lower degree."""
        c = self.c
        for _ in range(operator.index(nu)):
            k = c.shape[0] - 1
            c = c[:-1] * np.arange(k, 0, -1, dtype=np.float64)[:, None, None] if k > 0 else np.zeros_like(c[:1])
        return PiecewiseCubic(c, self.x)


class RotationSpline:
    """Cubic interpolation of rotations with continuous angular rate and
    acceleration, compatible with scipy's ``RotationSpline``.

    Parameters
    ----------
    times, rotations
        The keyframes, as for :class:`Slerp`.

    Attributes
    ----------
    times : ndarray, shape (N,)
        The keyframe times.
    rotations : Rotation, shape (N,)
        The keyframe rotations.
    interpolator : PiecewiseCubic
        The rotation vector relative to the segment's first keyframe, a piecewise
        cubic in time (scipy's ``PPoly`` of the same coefficients ``(4, N - 1, 3)``).

    Reading an attribute gives a new object; they are read-only.

    Examples
    --------
    >>> from kinemath import RotationSpline
    >>> r = Rotation.from_euler("z", [[0], [30], [90]], degrees=True)
    >>> s = RotationSpline([0, 1, 2], r)
    >>> s(1.0).as_euler("xyz", degrees=True).round(6)
    array([ 0.,  0., 30.])
    """

    def __init__(self, times, rotations: Rotation):
        t, q = _keyframes(times, rotations)
        self._table = _core.RotationSplineTable(t, q)

    @property
    def times(self) -> np.ndarray:
        """The keyframe times ``(N,)`` (a new array)."""
        return self._table.times

    @property
    def rotations(self) -> Rotation:
        """The keyframe rotations ``(N,)`` (a new Rotation)."""
        return _raw(self._table.quats)

    @property
    def interpolator(self) -> PiecewiseCubic:
        """The piecewise cubic rotation vectors (a new object), scipy's ``PPoly``."""
        c = self._table.coefficients  # (N - 1, 3, 3): [c0, c1, c2] per segment
        coeffs = np.zeros((4,) + c.shape[:1] + (3,))
        coeffs[:3] = c.transpose(1, 0, 2)
        return PiecewiseCubic(coeffs, self._table.times)

    def __call__(self, times, order: int = 0):
        """Rotations (``order=0``), angular rates (1) or angular accelerations (2) at
        ``times`` (scalar or 1-D) within the keyframe range."""
        if order not in (0, 1, 2):  # scipy accepts any object equal to 0, 1 or 2
            raise ValueError("`order` must be 0, 1 or 2.")
        order = int(order)
        t, single = _query(times, "times")
        out = self._table(t, order)
        return _raw(out) if order == 0 else out
