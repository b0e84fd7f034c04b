"""Vector helpers of the rotation math: the skew matrix, its inverse, the minimal
rotation between two directions, and Rodrigues' formula. All broadcast over
leading dimensions.

Examples
--------
>>> from kinemath import vec
>>> vec.skew([1.0, 2.0, 3.0]) @ [4.0, 5.0, 6.0]
array([-3.,  6., -3.])
"""

from __future__ import annotations

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array, as_vectors, broadcast_pair, call
from kinemath._rotation import Rotation, _raw

__all__ = ["skew", "vee", "rotation_between", "rodrigues"]

def skew(a) -> np.ndarray:
    """The skew-symmetric matrices ``[a]x`` with ``[a]x @ b == cross(a, b)``, shape ``(..., 3, 3)``.

    Examples
    --------
    >>> skew([1, 2, 3])
    array([[ 0., -3.,  2.],
           [ 3.,  0., -1.],
           [-2.,  1.,  0.]])
    """
    return call(_core.vector_skew, a, "a")


def vee(m) -> np.ndarray:
    """The inverse of :func:`skew`: ``vee(skew(a)) == a``; for other matrices the vector
    of the skew-symmetric part ``(M - M^T) / 2``. Shape ``(..., 3)``.

    Examples
    --------
    >>> vee(skew([1, 2, 3]))
    array([1., 2., 3.])
    """
    return call(_core.vector_vee, m, "m")


def rotation_between(a, b) -> Rotation:
    """The minimal rotation taking direction ``a`` to direction ``b``.

    ``r.apply(a / |a|) == b / |b|``, about the axis ``a x b`` by the angle between
    them. With unit ``a``, ``b``, the part of ``b`` perpendicular to ``a``,
    ``d = b - (a . b) a``, gives the axis ``a x d / |a x d|`` and the angle
    ``atan2(|d|, a . b)``, accurate at every angle, tiny ones included.
    Antiparallel vectors give a rotation by pi about an axis perpendicular to ``a``;
    zero vectors raise ValueError.

    Examples
    --------
    >>> rotation_between([1, 0, 0], [0, 0, 2]).as_rotvec().round(6)
    array([ 0.      , -1.570796,  0.      ])
    """
    x, y = as_vectors(a, "a"), as_vectors(b, "b")
    x, y = broadcast_pair(x, x.shape[:-1], y, y.shape[:-1],
                          lambda: f"Cannot broadcast `a` of shape {x.shape} against `b` of shape {y.shape}.")
    return _raw(_core.vector_rotation_between(x, y))


def rodrigues(axis, angle, v) -> np.ndarray:
    """Rodrigues' rotation formula ``v cos t + (k x v) sin t + k (k . v)(1 - cos t)``.

    ``k = axis / |axis|`` (zero axes raise ValueError), ``t = angle`` in radians.
    Equals ``Rotation.from_rotvec(k * t).apply(v)``.

    Examples
    --------
    >>> rodrigues([0, 0, 1], np.pi / 2, [1, 0, 0]).round(12)
    array([0., 1., 0.])
    """
    k = as_vectors(axis, "axis")
    t = as_float_array(angle, "angle")
    try:
        lead = np.broadcast_shapes(k.shape[:-1], t.shape)
    except ValueError:
        raise ValueError(f"Cannot broadcast `axis` of shape {k.shape} against `angle` of shape {t.shape}.") from None
    kt = np.empty(lead + (4,))
    kt[..., :3] = k
    kt[..., 3] = t
    w = as_vectors(v, "v")
    kt, w = broadcast_pair(kt, kt.shape[:-1], w, w.shape[:-1],
                           lambda: f"Cannot broadcast `axis` of shape {k.shape} against `v` of shape {w.shape}.")
    return _core.rotvec_rodrigues(kt, w)
