"""Skeletons and forward kinematics.

A skeleton lists its joints in topological order: ``parents[j] < j``, ``-1`` for a
root. Forward kinematics composes each joint's local transform onto its parent's::

    G_j = G_parent * R_j        p_j = p_parent + G_parent.apply(t_j)

where ``t_j`` is the joint's offset (or its per-frame translation), and a root's
global transform is its local one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinemath import _core
from kinemath._arrays import INT64, as_float_array
from kinemath._rotation import Rotation, _raw

__all__ = ["Skeleton", "forward_kinematics", "local_from_global"]


def _parents_array(parents) -> np.ndarray:
    """``parents`` as a contiguous int64 array, for the kernels that check its order
    themselves (``skeleton::check_parents`` in the core)."""
    if type(parents) is np.ndarray and parents.dtype is INT64 and parents.ndim == 1 and parents.flags.c_contiguous:
        return parents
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
    """Global joint positions and rotations of a skeleton, for one pose or over frames.

    A single pose (rotations of shape ``(J,)``) gives single-pose results, as
    Rotation's single/stacked rule does.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Topological order (``parents[j] < j``), ``-1`` for roots.
    offsets : array_like, shape (J, 3)
        Each joint's translation from its parent (a root's: from the origin).
    local_rotations : Rotation, shape (F, J) or (J,)
    local_translations : array_like, shape (F, J, 3) or (J, 3), optional
        Per-frame translations replacing ``offsets``.

    Returns
    -------
    positions : ndarray, shape (F, J, 3), or (J, 3) for a single pose
    rotations : Rotation, shape (F, J), or (J,) for a single pose

    Examples
    --------
    >>> r = Rotation.from_euler("z", [[[90], [0]]], degrees=True)   # 1 frame, 2 joints
    >>> pos, rot = forward_kinematics([-1, 0], [[0, 0, 0], [1, 0, 0]], r)
    >>> pos.round(12) + 0.0
    array([[[0., 0., 0.],
            [0., 1., 0.]]])
    >>> pos, rot = forward_kinematics([-1, 0], [[0, 0, 0], [1, 0, 0]], r[0])  # a single pose
    >>> pos.round(12) + 0.0, rot.shape
    (array([[0., 0., 0.],
           [0., 1., 0.]]), (2,))
    """
    # one pose given as the kernel reads it (int64 parents, float64 (J, 3) arrays): no
    # conversion or check here, one compiled call
    pose = _core.skeleton_forward_kinematics_pose(parents, offsets, local_rotations, local_translations)
    if pose is not None:
        return pose
    par = _parents_array(parents)
    off = as_float_array(offsets, "offsets")
    q = _rotation_arg(local_rotations, "local_rotations")._quat
    if q.ndim not in (2, 3):
        raise ValueError(f"Expected `local_rotations` to have shape (J,) or (F, J), got {local_rotations.shape}.")
    single = q.ndim == 2
    lt = None if local_translations is None else as_float_array(local_translations, "local_translations")
    if single:
        if q.shape[0] != par.size:
            raise ValueError(
                f"Expected `local_rotations` to have shape ({par.size},) or (F, {par.size}), got {local_rotations.shape}."
            )
        if lt is not None and lt.ndim != 2:
            raise ValueError(f"Expected `local_translations` to have shape (J, 3) for a single pose, got {lt.shape}.")
    # a single pose (J, 4) / (J, 3) gives (J, 3) / (J, 4) straight from the core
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
    global positions and rotations, taken in the order ``forward_kinematics`` returns
    them.

    ``R_j = G_parent^-1 G_j`` and ``t_j = G_parent^-1 (p_j - p_parent)``.

    Parameters
    ----------
    parents : array_like of int, shape (J,)
    positions : array_like, shape (F, J, 3) or (J, 3)
    rotations : Rotation, shape (F, J) or (J,)
        A single pose (``(J, 3)`` and ``(J,)``) gives single-pose results.

    Returns
    -------
    local_rotations : Rotation, shape (F, J) or (J,)
    local_translations : ndarray, shape (F, J, 3) or (J, 3)

    Examples
    --------
    >>> lr, lt = local_from_global([-1, 0], [[0, 0, 0], [0, 1, 0]], Rotation.from_euler("z", [[90], [90]], degrees=True))
    >>> lr.as_euler("zyx", degrees=True).round(12) + 0.0, lt.round(12) + 0.0
    (array([[90.,  0.,  0.],
           [ 0.,  0.,  0.]]), array([[0., 0., 0.],
           [1., 0., 0.]]))
    """
    par = _parents_array(parents)
    rotations = _rotation_arg(rotations, "rotations")
    p = as_float_array(positions, "positions")
    q = rotations._quat
    single = q.ndim == 2
    if single:
        if p.ndim != 2:
            raise ValueError(f"Expected `positions` to have shape (J, 3) for a single pose, got {p.shape}.")
        p, q = p[None], q[None]
    lr, lt = _core.skeleton_local_from_global(par, np.ascontiguousarray(p), np.ascontiguousarray(q))
    if single:
        return _raw(lr[0]), lt[0]
    return _raw(lr), lt


_NAME_ENCODINGS = ("utf-8", "latin-1")


ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")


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
    channels : list of tuple of str, optional
        Per joint, its BVH channel labels in file order (``()`` for none). Default:
        each root ``Xposition Yposition Zposition Zrotation Xrotation Yrotation``,
        every other joint ``Zrotation Xrotation Yrotation``, and none for end sites.
    end_site : ndarray of bool, shape (J,), optional
        True for joints that come from ``End Site`` blocks. Default: the joints
        without children (nor channels, where ``channels`` is given) whose names end
        in ``_end``.
    name_encoding : {"utf-8", "latin-1"}
        How the names are stored in a BVH file: ``"latin-1"`` for files whose names
        are not valid UTF-8 (see CONVENTIONS.md, "BVH files"). Not part of equality.

    Wherever a method takes a joint, it takes its index or its name.

    Examples
    --------
    >>> sk = Skeleton(["Hips", "Leg", "Leg"], [-1, 0, 0], [[0, 0, 0], [1, 0, 0], [-1, 0, 0]])
    >>> sk.index("Hips"), sk["Hips"]
    (0, 0)
    >>> sk.index("Leg")
    Traceback (most recent call last):
    ...
    ValueError: joint name 'Leg' is ambiguous: joints 1 and 2 are named so; use an index
    >>> sk = Skeleton(["Hips", "Spine", "Head_end"], [-1, 0, 1], [[0, 0, 0], [0, 1, 0], [0, 1, 0]])
    >>> sk.channels[0], sk.channels[1], sk.channels[2], sk.end_site.tolist()
    (('Xposition', 'Yposition', 'Zposition', 'Zrotation', 'Xrotation', 'Yrotation'), \
('Zrotation', 'Xrotation', 'Yrotation'), (), [False, False, True])
    """

    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    channels: list[tuple[str, ...]] | None = None
    end_site: np.ndarray | None = None
    name_encoding: str = "utf-8"

    def __post_init__(self):
        self.names = [str(n) for n in self.names]
        self.parents = _parents(self.parents).copy()  # owned, as the offsets are
        j = self.parents.size
        self.offsets = np.array(as_float_array(self.offsets, "offsets"), copy=True)
        if self.offsets.shape != (j, 3):
            raise ValueError(f"Expected `offsets` to have shape ({j}, 3), got {self.offsets.shape}.")
        if len(self.names) != j:
            raise ValueError(f"Expected {j} joint names, got {len(self.names)}.")
        if self.end_site is None:
            has_child = np.zeros(j, bool)
            has_child[self.parents[self.parents >= 0]] = True
            self.end_site = np.array([n.endswith("_end") for n in self.names], bool) & ~has_child
            if self.channels is not None and len(self.channels) == j:
                self.end_site &= np.array([len(c) == 0 for c in self.channels], bool)
        else:
            self.end_site = np.asarray(self.end_site, bool).copy()
            if self.end_site.shape != (j,):
                raise ValueError(f"Expected `end_site` to have shape ({j},), got {self.end_site.shape}.")
        if self.channels is None:
            self.channels = [
                () if self.end_site[i] else ROOT_CHANNELS if self.parents[i] < 0 else JOINT_CHANNELS for i in range(j)
            ]
        self.channels = [tuple(c) for c in self.channels]
        if len(self.channels) != j:
            raise ValueError(f"Expected channels for {j} joints, got {len(self.channels)}.")
        if self.name_encoding not in _NAME_ENCODINGS:
            raise ValueError(f"`name_encoding` must be 'utf-8' or 'latin-1', got {self.name_encoding!r}.")

    def joint(self, joint) -> int:
        """The index of a joint given by index (negative counts from the end) or name.

        Raises
        ------
        ValueError
            For an index out of range, or a name no joint or several joints have.
        TypeError
            For anything else.

        Examples
        --------
        >>> sk = Skeleton(["a", "b"], [-1, 0], [[0, 0, 0], [1, 0, 0]])
        >>> sk.joint("b"), sk.joint(-1)
        (1, 1)
        """
        if isinstance(joint, str):
            return self.index(joint)
        if isinstance(joint, (bool, np.bool_)) or not isinstance(joint, (int, np.integer)):
            raise TypeError(f"a joint is an index or a name, got {type(joint).__name__}")
        n = len(self)
        if not -n <= int(joint) < n:
            raise ValueError(f"joint index {int(joint)} is out of range for {n} joints")
        return int(joint) % n

    def __getitem__(self, name) -> int:
        """``skeleton["name"]``: the joint's index, as :meth:`index`."""
        return self.joint(name)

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

    def children(self, joint) -> list[int]:
        """The indices of the joint's children, in order.

        Examples
        --------
        >>> Skeleton(["r", "a", "b"], [-1, 0, 0], [[0, 0, 0], [1, 0, 0], [-1, 0, 0]]).children("r")
        [1, 2]
        """
        return np.flatnonzero(self.parents == self.joint(joint)).tolist()

    def _label(self, j: int) -> str:
        return f"{self.names[j]!r} ({j})"

    def path(self, a, b) -> list[int]:
        """The joints from ``a`` to ``b`` through their common ancestor, inclusive.

        ValueError if they are in different trees.

        Examples
        --------
        >>> sk = Skeleton(["r", "a", "a2", "b"], [-1, 0, 1, 0], [[0, 0, 0], [1, 0, 0], [1, 0, 0], [-1, 0, 0]])
        >>> sk.path("a2", "b")
        [2, 1, 0, 3]
        """
        ia, ib = self.joint(a), self.joint(b)
        joints = _core.skeleton_path(self.parents, ia, ib)
        if joints is None:
            raise ValueError(f"joints {self._label(ia)} and {self._label(ib)} are in different trees: no path joins them")
        return joints

    def chain(self, a, b) -> list[int]:
        """The joints from ``a`` down to ``b``, inclusive; ``a`` must be an ancestor of
        ``b`` (or ``b`` itself).

        Examples
        --------
        >>> sk = Skeleton(["r", "a", "a2", "b"], [-1, 0, 1, 0], [[0, 0, 0], [1, 0, 0], [1, 0, 0], [-1, 0, 0]])
        >>> sk.chain("r", "a2")
        [0, 1, 2]
        >>> sk.chain("a", "b")
        Traceback (most recent call last):
        ...
        ValueError: joint 'a' (1) is not an ancestor of joint 'b' (3); Skeleton.path(a, b) joins them through their common ancestor
        """
        ia, ib = self.joint(a), self.joint(b)
        joints = _core.skeleton_chain(self.parents, ia, ib)
        if joints is None:
            raise ValueError(
                f"joint {self._label(ia)} is not an ancestor of joint {self._label(ib)}; Skeleton.path(a, b) joins"
                " them through their common ancestor"
            )
        return joints

    def subtree(self, joint) -> np.ndarray:
        """A boolean mask of shape (J,): the joint and its descendants.

        Examples
        --------
        >>> Skeleton(["r", "a", "a2", "b"], [-1, 0, 1, 0], np.zeros((4, 3))).subtree("a").tolist()
        [False, True, True, False]
        """
        return _core.skeleton_subtree(self.parents, self.joint(joint))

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
        return "".join(c[0] for c in self.channels[self.joint(joint)] if c.endswith("rotation"))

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
