"""Skeletons and forward kinematics.

A skeleton lists its joints in topological order: ``parents[j] < j``, ``-1`` for a
root. Forward kinematics composes each joint's local transform onto its parent's::

    G_j = G_parent * R_j        p_j = p_parent + G_parent.apply(t_j)

where ``t_j`` is the joint's offset (or its per-frame translation), and a root's
global transform is its local one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array
from kinemath._rotation import Rotation, _raw

__all__ = ["Skeleton", "forward_kinematics", "local_from_global"]


def _parents_array(parents) -> np.ndarray:
    """``parents`` as a contiguous int64 array, for the kernels that check its order
    themselves (``skeleton::check_parents`` in the core)."""
    p = np.asarray(parents)
    if p.ndim != 1 or (p.size and p.dtype.kind not in "iu"):
        raise ValueError(f"Expected `parents` to be a 1-D integer array, got shape {p.shape} and dtype {p.dtype}.")
    return np.ascontiguousarray(p, dtype=np.int64)


def _parents(parents) -> np.ndarray:
    """``parents`` as a contiguous int64 array in topological order (checked in the core)."""
    p = _parents_array(parents)
    _core.skeleton_check_parents(p)
    return p


def forward_kinematics(parents, offsets, local_rotations: Rotation, local_translations=None):
    """Global joint positions and rotations of a skeleton over frames.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Topological order (``parents[j] < j``), ``-1`` for roots.
    offsets : array_like, shape (J, 3)
        Each joint's translation from its parent (a root's: from the origin).
    local_rotations : Rotation, shape (F, J)
    local_translations : array_like, shape (F, J, 3), optional
        Per-frame translations replacing ``offsets``.

    Returns
    -------
    positions : ndarray, shape (F, J, 3)
    rotations : Rotation, shape (F, J)

    Examples
    --------
    >>> r = Rotation.from_euler("z", [[[90], [0]]], degrees=True)   # 1 frame, 2 joints
    >>> pos, rot = forward_kinematics([-1, 0], [[0, 0, 0], [1, 0, 0]], r)
    >>> pos.round(12) + 0.0
    array([[[0., 0., 0.],
            [0., 1., 0.]]])
    """
    par = _parents_array(parents)
    off = as_float_array(offsets, "offsets")
    q = _rotation_arg(local_rotations, "local_rotations")._quat
    if q.ndim != 3:
        raise ValueError(f"Expected `local_rotations` to have shape (F, J), got {local_rotations.shape}.")
    lt = None if local_translations is None else as_float_array(local_translations, "local_translations")
    pos, rot = _core.skeleton_forward_kinematics(par, off, q, lt)
    return pos, _raw(rot)


def _rotation_arg(r, name: str) -> Rotation:
    if not isinstance(r, Rotation):
        t = type(r)
        raise TypeError(
            f"`{name}` must be a kinemath.Rotation, got {t.__module__}.{t.__qualname__}"
            + ("; convert with kinemath.Rotation.from_quat(r.as_quat())" if hasattr(r, "as_quat") else "")
        )
    return r


def local_from_global(parents, positions, rotations: Rotation):
    """The inverse of :func:`forward_kinematics`: local rotations and translations from
    global positions ``(F, J, 3)`` and rotations (Rotation ``(F, J)``), taken in the
    order ``forward_kinematics`` returns them.

    ``R_j = G_parent^-1 G_j`` and ``t_j = G_parent^-1 (p_j - p_parent)``.

    Returns
    -------
    local_rotations : Rotation, shape (F, J)
    local_translations : ndarray, shape (F, J, 3)
    """
    par = _parents_array(parents)
    rotations = _rotation_arg(rotations, "rotations")
    p = as_float_array(positions, "positions")
    lr, lt = _core.skeleton_local_from_global(par, p, rotations._quat)
    return _raw(lr), lt


_NAME_ENCODINGS = ("utf-8", "latin-1")


@dataclass(eq=False)
class Skeleton:
    """A joint hierarchy: names, parents, rest offsets and BVH channel layout.

    Attributes
    ----------
    names : list of str
        Joint names; they may repeat (look such a joint up by index).
    parents : ndarray of int64, shape (J,)
        ``-1`` for roots; topological order.
    offsets : ndarray, shape (J, 3)
    channels : list of tuple of str
        Per joint, its BVH channel labels in file order (``()`` for none).
    end_site : ndarray of bool, shape (J,)
        True for joints that come from ``End Site`` blocks.
    name_encoding : {"utf-8", "latin-1"}
        How the names are stored in a BVH file: ``"latin-1"`` for files whose names
        are not valid UTF-8 (see CONVENTIONS.md, "BVH files"). Not part of equality.

    Examples
    --------
    >>> sk = Skeleton(["Hips", "Leg", "Leg"], [-1, 0, 0], [[0, 0, 0], [1, 0, 0], [-1, 0, 0]])
    >>> sk.index("Hips")
    0
    >>> sk.index("Leg")
    Traceback (most recent call last):
    ...
    ValueError: joint name 'Leg' is ambiguous: joints 1 and 2 are named so; use an index
    """

    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    channels: list[tuple[str, ...]] = field(default_factory=list)
    end_site: np.ndarray | None = None
    name_encoding: str = "utf-8"

    def __post_init__(self):
        self.names = [str(n) for n in self.names]
        self.parents = _parents(self.parents)
        j = self.parents.size
        self.offsets = np.array(as_float_array(self.offsets, "offsets"), copy=True)
        if self.offsets.shape != (j, 3):
            raise ValueError(f"Expected `offsets` to have shape ({j}, 3), got {self.offsets.shape}.")
        if len(self.names) != j:
            raise ValueError(f"Expected {j} joint names, got {len(self.names)}.")
        if not self.channels:
            self.channels = [() for _ in range(j)]
        self.channels = [tuple(c) for c in self.channels]
        if len(self.channels) != j:
            raise ValueError(f"Expected channels for {j} joints, got {len(self.channels)}.")
        self.end_site = np.zeros(j, bool) if self.end_site is None else np.asarray(self.end_site, bool).copy()
        if self.name_encoding not in _NAME_ENCODINGS:
            raise ValueError(f"`name_encoding` must be 'utf-8' or 'latin-1', got {self.name_encoding!r}.")

    def __len__(self) -> int:
        return self.parents.size

    def index(self, name: str) -> int:
        """The index of the joint called ``name``.

        Raises ValueError if no joint or several joints have that name (the message
        lists their indices)."""
        hits = [i for i, n in enumerate(self.names) if n == name]
        if not hits:
            raise ValueError(f"no joint named {name!r}")
        if len(hits) > 1:
            listed = ", ".join(map(str, hits[:-1])) + f" and {hits[-1]}"
            raise ValueError(f"joint name {name!r} is ambiguous: joints {listed} are named so; use an index")
        return hits[0]

    def rest_positions(self) -> np.ndarray:
        """Joint positions in the rest pose (every rotation the identity): the offsets
        summed along each chain, shape (J, 3).

        Examples
        --------
        >>> Skeleton(["a", "b", "c"], [-1, 0, 1], [[1, 0, 0], [0, 2, 0], [0, 0, 3]]).rest_positions()
        array([[1., 0., 0.],
               [1., 2., 0.],
               [1., 2., 3.]])
        """
        return _core.skeleton_rest_positions(self.parents, as_float_array(self.offsets, "offsets"))

    def rotation_order(self, joint: int) -> str:
        """The joint's rotation channel order as an intrinsic sequence, e.g. ``"ZXY"``."""
        return "".join(c[0] for c in self.channels[joint] if c.endswith("rotation"))

    def copy(self) -> Skeleton:
        return Skeleton(list(self.names), self.parents.copy(), self.offsets.copy(), list(self.channels),
                        self.end_site.copy(), self.name_encoding)

    def __eq__(self, other) -> bool:
        return (
            isinstance(other, Skeleton)
            and self.names == other.names
            and np.array_equal(self.parents, other.parents)
            and np.array_equal(self.offsets, other.offsets)
            and self.channels == other.channels
            and np.array_equal(self.end_site, other.end_site)
        )
