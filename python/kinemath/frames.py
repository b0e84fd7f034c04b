"""Coordinate frames: object (local) and global coordinates.

A frame is a :class:`RigidTransform` ``T`` that maps **object coordinates to global
coordinates**: its rotation's columns are the object's axes written in global
coordinates and its translation is the object's origin in global coordinates. So

- a point ``p`` given in the object frame is at ``T.apply(p)`` globally;
- a global point ``x`` has object coordinates ``T.apply(x, inverse=True)``;
- directions (vectors, normals) ignore the translation: ``T.rotation.apply(d)``.

Frames compose along a chain: if ``T_parent`` places the parent in the world and
``T_local`` places the child in the parent, the child's global frame is
``T_parent * T_local`` (this is forward kinematics).

Examples
--------
>>> from kinemath import RigidTransform, frames
>>> T = RigidTransform.from_components([1, 0, 0], Rotation.from_euler("z", 90, degrees=True))
>>> frames.to_global(T, [1, 0, 0]).round(12)
array([1., 1., 0.])
>>> frames.to_object(T, [1, 1, 0]).round(12) + 0.0
array([1., 0., 0.])
"""

from __future__ import annotations

import numpy as np

from kinemath import _core
from kinemath._arrays import as_vectors
from kinemath._rigid import RigidTransform, _tf
from kinemath._skeleton import _parents_array

__all__ = ["to_global", "to_object", "direction_to_global", "direction_to_object", "chain"]


def _frame(frame) -> RigidTransform:
    if not isinstance(frame, RigidTransform):
        raise TypeError(f"`frame` must be a RigidTransform, got {type(frame).__name__}")
    return frame


def to_global(frame: RigidTransform, points) -> np.ndarray:
    """Object-frame points ``(..., 3)`` in global coordinates: ``R p + t``."""
    return _frame(frame).apply(as_vectors(points, "points"))


def to_object(frame: RigidTransform, points) -> np.ndarray:
    """Global points ``(..., 3)`` in object coordinates: ``R^T (x - t)``."""
    return _frame(frame).apply(as_vectors(points, "points"), inverse=True)


def direction_to_global(frame: RigidTransform, directions) -> np.ndarray:
    """Object-frame directions in global coordinates: ``R d``."""
    return _frame(frame).rotation.apply(as_vectors(directions, "directions"))


def direction_to_object(frame: RigidTransform, directions) -> np.ndarray:
    """Global directions in object coordinates: ``R^T d``."""
    return _frame(frame).rotation.apply(as_vectors(directions, "directions"), inverse=True)


def chain(local: RigidTransform, parents=None) -> RigidTransform:
    """Global frames from local ones along a chain or a tree.

    Parameters
    ----------
    local : RigidTransform, shape (..., J)
        Each element's frame relative to its parent (a root's: relative to the world).
    parents : array_like of int, shape (J,), optional
        Topological parent indices (``-1`` for roots). Default: a chain
        ``[-1, 0, 1, ...]``, so element ``j`` is ``local[0] * ... * local[j]``.

    Returns
    -------
    RigidTransform, shape (..., J)
        ``G_j = G_parent(j) * local[..., j]`` (one core kernel, ``rigid::chain_batch``).

    Examples
    --------
    >>> step = RigidTransform.from_translation([[1, 0, 0], [0, 2, 0], [0, 0, 3]])
    >>> chain(step).translation
    array([[1., 0., 0.],
           [1., 2., 0.],
           [1., 2., 3.]])
    """
    loc = _frame(local)._tf
    if parents is None:  # a chain along the last axis (the binding checks that there is one)
        parents = np.arange(loc.shape[-2] if loc.ndim > 1 else 0) - 1
    return _tf(_core.rigid_chain(_parents_array(parents), loc))
