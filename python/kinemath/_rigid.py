"""``kinemath.RigidTransform``: a drop-in replacement for scipy's ``RigidTransform``.

A transform maps ``x -> R x + t`` (column vectors, active). It is stored as seven
numbers ``[qx, qy, qz, qw, tx, ty, tz]`` per transform in a C-contiguous array
``_tf`` of shape ``(7,)`` (single) or ``(*shape, 7)``; ``as_matrix`` builds the 4x4
homogeneous matrix ``[[R, t], [0, 0, 0, 1]]`` on demand.
"""

from __future__ import annotations

import operator

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array, broadcast_pair, call, exponent, paired
from kinemath._batch import Batched, mean_groups
from kinemath._rotation import Rotation, _raw

__all__ = ["RigidTransform"]


def _tf(data: np.ndarray) -> RigidTransform:
    """Wrap an owned ``(..., 7)`` array without copying."""
    t = object.__new__(RigidTransform)
    t._tf = data
    return t


def _from_state(tf) -> RigidTransform:
    """Rebuild a transform from its pickled ``(..., 7)`` array (see ``__reduce__``)."""
    return _tf(np.array(tf, dtype=np.float64, copy=True, order="C"))


def _from_rotation(rotation: Rotation) -> np.ndarray:
    q = rotation._quat
    out = np.zeros(q.shape[:-1] + (7,))
    out[..., :4] = q
    return out


class RigidTransform(Batched):
    """Rigid transforms (rotation and translation), compatible with
    ``scipy.spatial.transform.RigidTransform``.

    ``T.apply(x) = R x + t``; ``T1 * T2`` applies ``T2`` first. A transform maps
    coordinates in its object frame to the frame it is expressed in (see
    :mod:`kinemath.frames`).

    Examples
    --------
    >>> from kinemath import RigidTransform
    >>> T = RigidTransform.from_components([1, 0, 0], Rotation.from_euler("z", 90, degrees=True))
    >>> T.apply([1, 0, 0]).round(12)
    array([1., 1., 0.])
    """

    __slots__ = ("_tf", "_shared", "__weakref__")
    _field = "_tf"
    _noun = "transform"
    _empty_take = "cannot take from an empty array"
    _empty_is_false = True

    def __init__(self, matrix, normalize: bool = True, copy: bool = True):
        m = as_float_array(matrix, "matrix")
        if m.ndim < 2 or m.shape[-2:] != (4, 4):
            raise ValueError(f"Expected `matrix` to have shape (..., 4, 4), got {m.shape}.")
        if normalize:
            self._tf = _core.rigid_from_matrix(m, 0.0)
            return
        # trust the rotation block (no orthogonalisation), still check the last row
        bad = np.any(m[..., 3, :] != [0.0, 0.0, 0.0, 1.0], axis=-1)
        if np.any(bad):
            raise ValueError(f"Expected last row of transformation matrix to be exactly [0, 0, 0, 1], got {m[..., 3, :][bad][0]}")
        if not copy and m is matrix:
            # scipy keeps a reference to the caller's array: so does the view class,
            # which reads the matrix on every use (same slots, so the class can switch)
            self.__class__ = _SharedMatrixTransform
            self._shared = m
        else:
            self._tf = _core.rigid_from_matrix(m, 0.0, False)  # rotation block taken as is

    # ------------------------------------------------------------ constructors

    @staticmethod
    def from_matrix(matrix) -> RigidTransform:
        """Transforms from homogeneous matrices ``(..., 4, 4)``.

        The last row must be exactly ``[0, 0, 0, 1]``; the rotation block is
        orthogonalised like :meth:`Rotation.from_matrix` (``det <= 0`` raises).

        Examples
        --------
        >>> RigidTransform.from_matrix(np.eye(4)).translation
        array([0., 0., 0.])
        """
        return RigidTransform(matrix)

    @staticmethod
    def from_rotation(rotation: Rotation) -> RigidTransform:
        """Pure rotations as transforms (zero translation)."""
        if not isinstance(rotation, Rotation):
            raise TypeError(f"Expected `rotation` to be a `Rotation` instance, got {type(rotation)}.")
        return _tf(_from_rotation(rotation))

    @staticmethod
    def from_translation(translation) -> RigidTransform:
        """Pure translations ``(..., 3)`` as transforms."""
        t = as_float_array(translation, "translation")
        if t.ndim == 0 or t.shape[-1] != 3:
            raise ValueError(f"Expected `translation` to have shape (..., 3), got {t.shape}.")
        out = np.zeros(t.shape[:-1] + (7,))
        out[..., 3] = 1.0
        out[..., 4:] = t
        return _tf(out)

    @staticmethod
    def from_components(translation, rotation: Rotation) -> RigidTransform:
        """``x -> R x + t`` from a translation ``(..., 3)`` and a Rotation (broadcast).

        Examples
        --------
        >>> RigidTransform.from_components([0, 0, 1], Rotation.identity()).apply([1, 2, 3])
        array([1., 2., 4.])
        """
        if not isinstance(rotation, Rotation):
            raise TypeError(f"Expected `rotation` to be a `Rotation` instance, got {type(rotation)}.")
        q = rotation._quat
        try:
            return _tf(_core.rigid_from_components(translation, q))
        except (TypeError, _core.ShapeMismatch):
            pass
        t = as_float_array(translation, "translation")
        if t.ndim == 0 or t.shape[-1] != 3:
            raise ValueError(f"Expected `translation` to have shape (..., 3), got {t.shape}.")
        t, q = broadcast_pair(t, t.shape[:-1], q, q.shape[:-1], lambda: (
            f"Cannot broadcast translations of shape {t.shape[:-1]} against rotations of shape {q.shape[:-1]}."))
        return _tf(_core.rigid_from_components(t, q))

    @staticmethod
    def from_exp_coords(exp_coords) -> RigidTransform:
        """Transforms from exponential coordinates ``(..., 6)`` ``[rotvec, v]`` (the
        twist whose exponential is the transform); exact near angle 0.

        Examples
        --------
        >>> RigidTransform.from_exp_coords([0, 0, 0, 1, 2, 3]).translation
        array([1., 2., 3.])
        """
        return _tf(call(_core.rigid_from_exp_coords, exp_coords, "exp_coords"))

    @staticmethod
    def from_dual_quat(dual_quat, *, scalar_first: bool = False) -> RigidTransform:
        """Transforms from unit dual quaternions ``(..., 8)`` ``[real, dual]``, each part
        ``[x, y, z, w]`` (``[w, x, y, z]`` with ``scalar_first``); normalised first."""
        return _tf(call(_core.rigid_from_dual_quat, dual_quat, "dual_quat", scalar_first))

    @staticmethod
    def identity(num: int | None = None, *, shape=None) -> RigidTransform:
        """The identity transform: single, ``num`` of them, or an array of ``shape``."""
        if num is not None and shape is not None:
            raise ValueError("Only one of `num` and `shape` can be specified.")
        if num is not None:
            shape = (operator.index(num),)  # a bool counts as 0 or 1, as in scipy
        elif shape is None:
            shape = ()
        elif isinstance(shape, (int, np.integer)):
            shape = (operator.index(shape),)
        elif not isinstance(shape, tuple):
            raise ValueError("`shape` must be an int or a tuple of ints or None.")
        out = np.zeros(tuple(operator.index(n) for n in shape) + (7,))
        out[..., 3] = 1.0
        return _tf(out)

    @staticmethod
    def concatenate(transforms) -> RigidTransform:
        """Join transforms along the first axis."""
        return RigidTransform._concatenate(transforms)

    # ------------------------------------------------------------- conversions

    def as_matrix(self) -> np.ndarray:
        """Homogeneous matrices ``(..., 4, 4)``."""
        return _core.rigid_to_matrix(self._tf)

    def as_components(self) -> tuple[np.ndarray, Rotation]:
        """``(translation, rotation)``: a new array and a new Rotation (no view of this
        transform)."""
        return self.translation, self.rotation

    def as_exp_coords(self) -> np.ndarray:
        """Exponential coordinates ``(..., 6)`` ``[rotvec, v]``."""
        return _core.rigid_to_exp_coords(self._tf)

    def as_dual_quat(self, *, scalar_first: bool = False) -> np.ndarray:
        """Unit dual quaternions ``(..., 8)`` ``[real, dual]``; of the pair ``+-(real,
        dual)`` scipy's: the real part's component of largest magnitude is positive
        (ties: ``x`` before ``y``, ``z``, ``w``), as scipy's ``Rotation.from_matrix``
        of the rotation block gives it.

        Examples
        --------
        An exact tie of ``x`` and ``w`` (90 degrees about ``-x``) goes to ``x``:

        >>> m = [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]]
        >>> RigidTransform.from_matrix(m).as_dual_quat()[:4].round(6) + 0.0
        array([ 0.707107,  0.      ,  0.      , -0.707107])
        """
        return _core.rigid_to_dual_quat(self._tf, scalar_first)

    @property
    def rotation(self) -> Rotation:
        """The rotation parts, a new Rotation of the same shape (quaternion signs as
        scipy's, see :meth:`as_dual_quat`)."""
        return _raw(_core.rigid_rotation(self._tf))

    @property
    def translation(self) -> np.ndarray:
        """The translation parts ``(..., 3)``, a new array.

        Examples
        --------
        >>> T = RigidTransform.from_translation([1, 2, 3])
        >>> t = T.translation
        >>> t[0] = 99
        >>> T.translation
        array([1., 2., 3.])
        """
        return self._tf[..., 4:].copy()

    # -------------------------------------------------------------- operations

    def apply(self, vector, inverse: bool = False) -> np.ndarray:
        """``R x + t`` (or ``R^T (x - t)`` with ``inverse``) for points ``(..., 3)``.

        Examples
        --------
        >>> T = RigidTransform.from_translation([1, 2, 3])
        >>> T.apply([0, 0, 0], inverse=True)
        array([-1., -2., -3.])
        """
        tf = self._tf
        try:
            return _core.rigid_apply(tf, vector, inverse)
        except (TypeError, ValueError):
            pass  # not a float64 array, not pairable as is, or invalid: scipy's messages below
        v = as_float_array(vector, "vector")
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected vector to have shape (..., 3), got {v.shape}.")
        lead_t, lead_v = tf.shape[:-1], v.shape[:-1]
        tf, v = broadcast_pair(tf, lead_t, v, lead_v, lambda: "operands could not be broadcast together")
        return _core.rigid_apply(tf, v, bool(inverse))

    def __mul__(self, other):
        """``self * other``: apply ``other`` first. ``other`` may be a Rotation."""
        if isinstance(other, Rotation):
            other = RigidTransform.from_rotation(other)
        if not isinstance(other, RigidTransform):
            return NotImplemented
        return _tf(paired(_core.rigid_compose, self._tf, other._tf,
                          "Cannot broadcast {} transforms in first to {} transforms in second object."))

    def __rmul__(self, other):
        """``rotation * transform`` for a Rotation on the left."""
        if isinstance(other, Rotation):
            return RigidTransform.from_rotation(other) * self
        return NotImplemented

    def __pow__(self, n, modulus=None) -> RigidTransform:
        """``n``-fold composition; fractional ``n`` follows the screw motion."""
        return _tf(_core.rigid_pow(self._tf, exponent(n, modulus)))

    def inv(self) -> RigidTransform:
        """The inverse transforms ``(R^T, -R^T t)``."""
        return _tf(_core.rigid_inv(self._tf))

    def mean(self, weights=None, axis=None) -> RigidTransform:
        """The chordal mean of the rotations (as ``Rotation.mean``) and the weighted
        mean of the translations over ``axis``.

        Examples
        --------
        >>> T = RigidTransform.from_translation([[0, 0, 0], [2, 0, 0], [4, 0, 3]])
        >>> T.mean(weights=[1, 1, 2]).translation
        array([2.5, 0. , 1.5])
        """
        tf = np.atleast_2d(self._tf)
        if tf.shape[0] == 0:
            raise ValueError("Mean of an empty transform set is undefined.")
        if weights is not None:
            w = as_float_array(weights, "weights")
            if np.any(w < 0):
                raise ValueError("`weights` must be non-negative.")
            if w.shape != tf.shape[:-1]:
                raise ValueError(
                    f"Expected `weights` to match transform shape, got shape {w.shape} for {tf.shape[:-1]} transformations."
                )
        # an empty group (e.g. shape (2, 0) over all axes) raises in the core
        groups, order, kept = mean_groups(tf, axis, "transform")
        if weights is None:
            return _tf(_core.rigid_mean(groups).reshape(kept + (7,)))
        w = np.ascontiguousarray(np.transpose(w, order)).reshape(groups.shape[:2])
        out = _core.rigid_mean(groups, w)  # first: an empty group is that error, not this one
        if np.any(np.sum(w, axis=1) == 0):
            raise ZeroDivisionError("Weights sum to zero, can't be normalized")
        return _tf(out.reshape(kept + (7,)))

    # -------------------------------------------------------- container protocol

    def __reduce__(self):
        """Pickles (every protocol) as the ``(..., 7)`` array, copied."""
        return (_from_state, (self._tf.copy(),))

    def __repr__(self) -> str:
        m = f"{self.as_matrix()!r}".splitlines()
        m[1:] = [" " * 27 + line for line in m[1:]]
        return "RigidTransform.from_matrix(" + "\n".join(m) + ")"


class _SharedMatrixTransform(RigidTransform):
    """``RigidTransform(matrix, normalize=False, copy=False)``: the transforms of the
    caller's ``(..., 4, 4)`` float64 array, read on every use, so that writes into that
    array show (scipy's semantics). Results of operations are ordinary transforms."""

    __slots__ = ()

    @property
    def _tf(self) -> np.ndarray:
        return _core.rigid_from_matrix(self._shared, 0.0, False)

    @classmethod
    def _wrap(cls, data: np.ndarray) -> RigidTransform:
        return _tf(data)

    def __setitem__(self, indexer, value) -> None:
        self._index(indexer, take=False)  # validates like the plain class
        if not isinstance(value, RigidTransform):
            raise TypeError("value must be a RigidTransform object")
        self._shared[(indexer if isinstance(indexer, tuple) else (indexer,)) + (Ellipsis,)] = value.as_matrix()

    def as_matrix(self) -> np.ndarray:
        return self._shared.copy()

    @property
    def translation(self) -> np.ndarray:
        return self._shared[..., :3, 3].copy()

    def apply(self, vector, inverse: bool = False) -> np.ndarray:
        m = self._shared
        v = as_float_array(vector, "vector")
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected vector to have shape (..., 3), got {v.shape}.")
        m, v = broadcast_pair(m, m.shape[:-2], v, v.shape[:-1], lambda: "operands could not be broadcast together")
        return _core.rigid_apply_matrix(m, v, bool(inverse))
