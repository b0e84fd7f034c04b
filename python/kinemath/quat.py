"""General quaternion algebra over arrays of shape ``(..., 4)``.

Quaternions are ``[x, y, z, w]`` by default and ``[w, x, y, z]`` with
``scalar_first=True``. Unlike :class:`kinemath.Rotation`, nothing here is
normalised: these are the algebra's operations on any quaternion. Binary
functions broadcast their operands like numpy.

Examples
--------
>>> from kinemath import quat
>>> quat.mul([1, 0, 0, 0], [0, 1, 0, 0])  # i j = k
array([0., 0., 1., 0.])
"""

from __future__ import annotations

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array, broadcast_pair

__all__ = ["mul", "conj", "inv", "norm", "normalize", "dot", "exp", "log", "pow", "rotate"]

_TO_XYZW = [1, 2, 3, 0]
_TO_WXYZ = [3, 0, 1, 2]


def _q(q, name: str, scalar_first: bool) -> np.ndarray:
    a = as_float_array(q, name)
    if a.ndim == 0 or a.shape[-1] != 4:
        raise ValueError(f"Expected `{name}` to have shape (..., 4), got {a.shape}.")
    return np.ascontiguousarray(a[..., _TO_XYZW]) if scalar_first else a


def _out(q: np.ndarray, scalar_first: bool) -> np.ndarray:
    return np.ascontiguousarray(q[..., _TO_WXYZ]) if scalar_first else q


def _unary(kernel, q, scalar_first: bool) -> np.ndarray:
    """``kernel`` of the quaternions ``q`` ``(..., 4)``, read and written in the
    component order ``scalar_first`` chooses."""
    return _out(kernel(_q(q, "q", scalar_first)), scalar_first)


def _pair(a, b, names):
    return broadcast_pair(a, a.shape[:-1], b, b.shape[:-1], lambda: f"Cannot broadcast `{names[0]}` of shape "
                          f"{a.shape} against `{names[1]}` of shape {b.shape}.")


def mul(p, q, *, scalar_first: bool = False) -> np.ndarray:
    """The Hamilton product ``p q``, shape ``(..., 4)``; associative, not commutative.

    Examples
    --------
    >>> mul([0, 0, 0, 2], [1, 2, 3, 4])
    array([2., 4., 6., 8.])
    """
    a, b = _pair(_q(p, "p", scalar_first), _q(q, "q", scalar_first), ("p", "q"))
    return _out(_core.quaternion_mul(a, b), scalar_first)


def conj(q, *, scalar_first: bool = False) -> np.ndarray:
    """The conjugate ``(-v, w)``; ``q conj(q) = |q|^2``.

    Examples
    --------
    >>> conj([1, 2, 3, 4])
    array([-1., -2., -3.,  4.])
    """
    return _unary(_core.quaternion_conj, q, scalar_first)


def inv(q, *, scalar_first: bool = False) -> np.ndarray:
    """The reciprocal ``conj(q) / |q|^2``; zero quaternions raise ValueError.

    Examples
    --------
    >>> inv([0, 0, 0, 2])
    array([-0. , -0. , -0. ,  0.5])
    """
    return _unary(_core.quaternion_inv, q, scalar_first)


def norm(q, *, scalar_first: bool = False) -> np.ndarray:
    """``|q|``, shape ``(...)`` (overflow-safe).

    Examples
    --------
    >>> norm([1, 2, 2, 4])
    array(5.)
    """
    return _core.quaternion_norm(_q(q, "q", scalar_first))


def normalize(q, *, scalar_first: bool = False) -> np.ndarray:
    """``q / |q|``; zero quaternions raise ValueError.

    Examples
    --------
    >>> normalize([0, 0, 0, -3])
    array([ 0.,  0.,  0., -1.])
    """
    return _unary(_core.quaternion_normalize, q, scalar_first)


def dot(p, q, *, scalar_first: bool = False) -> np.ndarray:
    """The 4-vector dot product, shape ``(...)``.

    Examples
    --------
    >>> dot([1, 0, 0, 1], [1, 0, 0, -1])
    array(0.)
    """
    a, b = _pair(_q(p, "p", scalar_first), _q(q, "q", scalar_first), ("p", "q"))
    return _core.quaternion_dot(a, b)


def exp(q, *, scalar_first: bool = False) -> np.ndarray:
    """The exponential ``e^w (cos|v|, sin|v| v/|v|)``; exact near ``v = 0``.

    Examples
    --------
    >>> exp([0, 0, np.pi / 2, 0]).round(12)
    array([0., 0., 1., 0.])
    """
    return _unary(_core.quaternion_exp, q, scalar_first)


def log(q, *, scalar_first: bool = False) -> np.ndarray:
    """The principal logarithm ``(atan2(|v|, w) v/|v|, ln|q|)``; ``exp(log(q)) == q``.

    For negative reals the axis is undetermined and x is used. ``log(0)`` raises.

    Examples
    --------
    >>> log([0, 0, 1, 0]).round(6)
    array([0.      , 0.      , 1.570796, 0.      ])
    """
    return _unary(_core.quaternion_log, q, scalar_first)


def pow(q, t, *, scalar_first: bool = False) -> np.ndarray:
    """``q^t = exp(t log q)`` for real ``t`` (broadcast against ``q``'s leading shape).

    Examples
    --------
    >>> pow([0, 0, 0, 4], 0.5)
    array([0., 0., 0., 2.])
    """
    a = _q(q, "q", scalar_first)
    tt = as_float_array(t, "t")[..., None]
    a, tt = _pair(a, tt, ("q", "t"))
    return _out(_core.quaternion_pow(a, np.asarray(tt[..., 0], order="C")), scalar_first)


def rotate(q, v, *, scalar_first: bool = False) -> np.ndarray:
    """``q v q^-1``: ``v`` (shape ``(..., 3)``) rotated by ``q / |q|``.

    Examples
    --------
    >>> rotate([0, 0, 1, 1], [1, 0, 0]).round(12)
    array([0., 1., 0.])
    """
    a = _q(q, "q", scalar_first)
    b = as_float_array(v, "v")
    if b.ndim == 0 or b.shape[-1] != 3:
        raise ValueError(f"Expected `v` to have shape (..., 3), got {b.shape}.")
    a, b = _pair(a, b, ("q", "v"))
    return _core.quaternion_rotate(a, b)
