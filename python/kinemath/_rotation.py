"""``kinemath.Rotation``: a drop-in replacement for scipy's ``Rotation``.

A rotation holds unit quaternions ``[x, y, z, w]`` in a C-contiguous float64 array
``_quat`` of shape ``(4,)`` (a single rotation) or ``(*shape, 4)``, kept by the
compiled base class ``kinemath._core.RotationBase``, which also provides the
conversions ``as_quat``, ``as_matrix``, ``as_rotvec``, ``as_mrp``, ``as_euler`` and
``magnitude``. Every computation is a call into the Rust core
(``kinemath._core.rotation_*`` or a method of the base class); this module only
validates arguments and shapes and arranges arrays (the identity's
``[0, 0, 0, 1]``, concatenation, indexing, the ``scalar_first`` component order, the
axes of a mean, one kernel call per distinct set of Davenport axes).
"""

from __future__ import annotations

import copyreg
import operator
import warnings

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array, broadcast_pair, call, exponent, paired
from kinemath._batch import Batched, mean_groups

__all__ = ["Rotation"]

_DEG = np.pi / 180.0
_RAD = 180.0 / np.pi
# read-only and shared by the single identities (no method writes into a rotation's
# array; every output is a new one)
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
_IDENTITY.flags.writeable = False
_TRUE, _FALSE = np.array([True]), np.array([False])
_GIMBAL_MESSAGE = _core.GIMBAL_MESSAGE  # scipy's text, shared with as_euler


def _legacy_random_state(seed) -> np.random.RandomState:
    """numpy's legacy seeding: None is the global RandomState, an int seeds a new one."""
    if seed is None:
        return np.random.mtrand._rand
    if isinstance(seed, np.random.RandomState):
        return seed
    if isinstance(seed, (int, np.integer)):
        return np.random.RandomState(seed)
    raise ValueError(f"{seed!r} cannot be used to seed a numpy.random.RandomState instance")


def _count(num) -> int:
    """scipy's ``num`` argument: an int, or a real number truncated to one."""
    if isinstance(num, (float, np.floating)) or (isinstance(num, np.ndarray) and num.ndim == 0):
        num = int(num)
    try:
        n = operator.index(num)
    except TypeError:
        raise TypeError(f"Argument 'num' has incorrect type (expected int, got {type(num).__name__})") from None
    if n < 0:
        raise ValueError("negative dimensions are not allowed")
    return n


def _batch_shape(num, shape) -> tuple:
    """The batch shape of ``identity`` / ``random``: from ``num`` or ``shape`` (an int or
    a tuple of ints, as scipy checks them), ``()`` for neither."""
    if num is not None and shape is not None:
        raise ValueError("Only one of `num` or `shape` can be specified.")
    if num is not None:
        return (_count(num),)
    if shape is None:
        return ()
    if type(shape) is int:
        shape = (shape,)
    elif isinstance(shape, bool):
        raise TypeError("an integer is required")
    elif not isinstance(shape, tuple):
        raise ValueError("`shape` must be an int or a tuple of ints or None.")
    if any(isinstance(d, (bool, np.bool_)) for d in shape):
        raise TypeError("an integer is required")
    dims = tuple(operator.index(d) for d in shape)
    if any(d < 0 for d in dims):
        raise ValueError("negative dimensions are not allowed")
    return dims


def _davenport_axes(axes) -> np.ndarray:
    """Davenport axes as an array of shape ``(..., k, 3)``; the core checks the rest
    (``k`` from 1 to 3, no zero axis, consecutive axes orthogonal)."""
    ax = as_float_array(axes, "axes")
    if ax.ndim == 0 or ax.shape[-1] != 3:
        raise ValueError("Axes must be vectors of length 3.")
    if ax.ndim == 1:
        ax = ax.reshape(1, 3)
    return ax


def _per_axes_set(axes: np.ndarray, x: np.ndarray, kernel, width: int) -> np.ndarray:
    """``kernel(axes_set, x_part)`` over N-D Davenport axes: ``axes`` of shape
    ``(..., k, 3)`` and ``x`` of shape ``(..., m)`` broadcast over their leading shapes;
    each distinct axes set is one kernel call on the elements that use it. Returns
    shape ``broadcast + (width,)``."""
    lead = np.broadcast_shapes(axes.shape[:-2], x.shape[:-1])
    ax = np.broadcast_to(axes, lead + axes.shape[-2:]).reshape(-1, axes.shape[-2] * 3)
    xs = np.broadcast_to(x, lead + x.shape[-1:]).reshape(-1, x.shape[-1])
    out = np.empty((xs.shape[0], width))
    sets, which = np.unique(ax, axis=0, return_inverse=True)
    which = which.reshape(-1)
    for i, flat in enumerate(sets):
        sel = which == i
        out[sel] = kernel(np.ascontiguousarray(flat.reshape(-1, 3)), np.ascontiguousarray(xs[sel]))
    return out.reshape(lead + (width,))


def _davenport_order(order: str) -> bool:
    if order in ("e", "extrinsic"):
        return True
    if order in ("i", "intrinsic"):
        return False
    raise ValueError(
        "order should be 'e'/'extrinsic' for extrinsic sequences or 'i'/'intrinsic' "
        f"for intrinsic sequences, got {order}"
    )


# The error of a mean over no rotations (scipy's message).
EMPTY_MEAN = "Mean of an empty rotation set is undefined."

class Rotation(_core.RotationBase, Batched):
    """Rotations in 3 dimensions, compatible with ``scipy.spatial.transform.Rotation``.

    Construct with the ``from_*`` class methods, convert with ``as_*``. A rotation
    object holds one rotation or an array of rotations of any ``shape``. ``p * q``
    applies ``q`` first, then ``p``.

    Examples
    --------
    >>> from kinemath import Rotation
    >>> r = Rotation.from_euler("z", 90, degrees=True)
    >>> r.apply([1.0, 0.0, 0.0]).round(12)
    array([0., 1., 0.])
    """

    __slots__ = ()
    _field = "_quat"
    _noun = "rotation"
    _empty_take = "cannot do a non-empty take from an empty axes."

    def __init__(self, quat, normalize: bool = True, copy: bool = True, scalar_first: bool = False):
        q = as_float_array(quat, "quat")
        if q.ndim == 0 or q.shape[-1] != 4:
            raise ValueError(f"Expected `quat` to have shape (..., 4), got {q.shape}.")
        if normalize:
            q = _core.rotation_from_quat(q, scalar_first)
        elif scalar_first:
            q = np.ascontiguousarray(q[..., [1, 2, 3, 0]])
        elif copy and q is quat:
            q = q.copy()
        self._quat = q

    # ------------------------------------------------------------ constructors

    @staticmethod
    def from_quat(quat, *, scalar_first: bool = False) -> Rotation:
        """Rotations from quaternions, normalised.

        Parameters
        ----------
        quat : array_like, shape (..., 4)
            ``[x, y, z, w]`` (or ``[w, x, y, z]`` with ``scalar_first=True``). Need
            not be unit; zero-norm quaternions raise ValueError. NaN propagates.
        scalar_first : bool, optional

        Returns
        -------
        Rotation
            Single if ``quat`` is 1-D.

        Examples
        --------
        >>> Rotation.from_quat([0, 0, 1, 1]).as_quat().round(6)
        array([0.      , 0.      , 0.707107, 0.707107])
        """
        return _raw(call(_core.rotation_from_quat, quat, "quat", scalar_first))

    @staticmethod
    def from_matrix(matrix, *, assume_valid: bool = False) -> Rotation:
        """Rotations from rotation matrices, shape ``(..., 3, 3)``.

        Unless ``assume_valid``, matrices with ``det <= 0`` raise ValueError and
        non-orthogonal ones are replaced by the nearest rotation (Frobenius norm).
        Exact at angle pi (Shepperd's method). NaN propagates.

        Examples
        --------
        >>> Rotation.from_matrix([[0, -1, 0], [1, 0, 0], [0, 0, 1]]).as_rotvec().round(6)
        array([0.      , 0.      , 1.570796])
        """
        return _raw(call(_core.rotation_from_matrix, matrix, "matrix", assume_valid))

    @staticmethod
    def from_rotvec(rotvec, degrees: bool = False) -> Rotation:
        """Rotations from rotation vectors (axis times angle), shape ``(..., 3)``.

        Exact for tiny angles (series expansion below 1e-3 rad).

        Examples
        --------
        >>> Rotation.from_rotvec([0, 0, np.pi / 2]).as_quat().round(6)
        array([0.      , 0.      , 0.707107, 0.707107])
        """
        return _raw(call(_core.rotation_from_rotvec, rotvec, "rotvec", _DEG if degrees else 1.0))

    @staticmethod
    def from_mrp(mrp) -> Rotation:
        """Rotations from modified Rodrigues parameters ``n tan(angle / 4)``, shape ``(..., 3)``.

        Examples
        --------
        >>> Rotation.from_mrp([0, 0, 1]).magnitude().round(6)
        np.float64(3.141593)
        """
        return _raw(call(_core.rotation_from_mrp, mrp, "mrp"))

    @staticmethod
    def from_euler(seq: str, angles, degrees: bool = False) -> Rotation:
        """Rotations from Euler angles.

        Parameters
        ----------
        seq : str
            1 to 3 axes: uppercase ``"XYZ"`` intrinsic (rotating axes), lowercase
            ``"xyz"`` extrinsic (fixed axes); consecutive axes must differ.
        angles : float or array_like, shape (..., len(seq))
        degrees : bool, optional

        Examples
        --------
        >>> Rotation.from_euler("ZYX", [90, 0, 0], degrees=True).as_rotvec().round(6)
        array([0.      , 0.      , 1.570796])
        """
        if not isinstance(seq, str):
            raise TypeError(f"Expected `seq` to be a string, got {type(seq).__name__}")
        scale = _DEG if degrees else 1.0
        try:
            return _raw(_core.rotation_from_euler(seq, angles, scale))
        except TypeError:
            return _raw(_core.rotation_from_euler(seq, as_float_array(angles, "angles"), scale))

    @staticmethod
    def from_davenport(axes, order: str, angles, degrees: bool = False) -> Rotation:
        """Rotations from Davenport angles about 1 to 3 consecutively orthogonal axes.

        Parameters
        ----------
        axes : array_like, shape (3,), (k, 3) or (..., k, 3)
            One set of axes for all rotations, or sets broadcast against ``angles``.
        order : {'e', 'extrinsic', 'i', 'intrinsic'}
        angles : float or array_like, shape (..., k)
        degrees : bool, optional

        Examples
        --------
        >>> Rotation.from_davenport(np.eye(3), "e", [0, 0, 90], degrees=True).as_rotvec().round(6)
        array([0.      , 0.      , 1.570796])
        """
        if not isinstance(order, str):
            raise TypeError(f"Argument 'order' has incorrect type (expected str, got {type(order).__name__})")
        extrinsic = _davenport_order(order)
        ax = _davenport_axes(axes)
        a = as_float_array(angles, "angles")
        scale = _DEG if degrees else 1.0
        k = ax.shape[-2]
        matched = (a.ndim == 0 and k == 1) or (a.ndim != 0 and a.shape[-1] == k)
        if matched and ax.ndim == 2:  # one set of axes, which the kernel checks
            return _raw(_core.rotation_from_davenport(ax, extrinsic, a, scale))
        _core.rotation_check_davenport_axes(ax)  # every set, before the angles (scipy's order)
        if not matched:
            raise ValueError(f"Expected `angles` to match number of axes, got {a.shape} angles and {ax.shape} axes.")
        return _raw(_per_axes_set(ax, a, lambda s, x: _core.rotation_from_davenport(s, extrinsic, x, scale), 4))

    @staticmethod
    def identity(num: int | None = None, *, shape=None) -> Rotation:
        """The identity rotation: single, ``num`` of them, or an array of ``shape``.

        Examples
        --------
        >>> Rotation.identity(2).as_quat()
        array([[0., 0., 0., 1.],
               [0., 0., 0., 1.]])
        """
        if num is None and shape is None:
            return _raw(_IDENTITY)
        shape = _batch_shape(num, shape)
        q = np.zeros(shape + (4,))
        q[..., 3] = 1.0
        return _raw(q)

    @staticmethod
    def random(num: int | None = None, *legacy, rng=None, shape=None, random_state=None) -> Rotation:
        """Uniformly distributed random rotations (the same as scipy's for the same seed).

        Parameters
        ----------
        num : int, optional
        rng : int or numpy.random.Generator, optional
            Passed positionally, as in scipy, a seed means a legacy
            ``numpy.random.RandomState`` (the deprecated ``random_state``).
        shape : tuple of int, optional

        Examples
        --------
        >>> Rotation.random(3, rng=0).shape
        (3,)
        """
        if num is None and shape is None and random_state is None and not legacy and type(rng) is _Generator:
            # one rotation from a Generator (the common call in a loop), without the checks below:
            # rng.standard_normal(4) (= normal(size=4)) normalised, in one compiled call
            return _random_one(rng)
        size = _batch_shape(num, shape) + (4,)
        if len(legacy) > 1:
            raise TypeError(f"random() takes from 0 to 2 positional arguments but {1 + len(legacy)} were given")
        if legacy:
            # scipy's transition rule: a positional seed keeps the legacy meaning of
            # `random_state` (numpy's RandomState), only the `rng=` keyword means a Generator.
            if rng is not None or random_state is not None:
                raise TypeError("random() got the random generator both positionally and by keyword")
            random_state = legacy[0]
        if rng is not None and random_state is not None:
            raise TypeError("Use only one of `rng` and `random_state`.")
        if rng is None and random_state is not None:
            rng = random_state if isinstance(random_state, np.random.Generator) else _legacy_random_state(random_state)
        elif not isinstance(rng, (np.random.Generator, np.random.RandomState)):
            # seeds (ints, sequences of ints, SeedSequence); TypeError for anything else
            rng = np.random.default_rng(rng)
        return _raw(_core.rotation_from_quat(rng.normal(size=size), False))

    @staticmethod
    def concatenate(rotations) -> Rotation:
        """Join rotations along the first axis into one object.

        Examples
        --------
        >>> Rotation.concatenate([Rotation.identity(), Rotation.identity(2)]).shape
        (3,)
        """
        if type(rotations) in (list, tuple):
            # single rotations and 1-D batches, joined in the core (None: anything else)
            q = _core.rotation_concatenate(rotations)
            if q is not None:
                return _raw(q)
        return Rotation._concatenate(rotations)

    @staticmethod
    def align_vectors(a, b, weights=None, return_sensitivity: bool = False):
        """The rotation ``C`` that best maps vectors ``b`` onto ``a`` (Wahba's problem).

        Minimises ``sum w_i |a_i - C b_i|^2``. One infinite weight (or a single
        pair) aligns that pair exactly and uses the rest for the remaining angle.

        Returns
        -------
        rotation : Rotation
        rssd : float
        sensitivity : ndarray, shape (3, 3), only with ``return_sensitivity``

        Examples
        --------
        >>> r, rssd = Rotation.align_vectors([[0, 1, 0]], [[1, 0, 0]])
        >>> r.apply([1, 0, 0]).round(12) + 0.0
        array([0., 1., 0.])
        """
        a0 = as_float_array(a, "a")
        b0 = as_float_array(b, "b")
        a2, b2 = np.atleast_2d(a0), np.atleast_2d(b0)
        if a2.shape[-1] != 3:
            raise ValueError(f"Expected input `a` to have shape (3,) or (N, 3), got {a0.shape}")
        if b2.shape[-1] != 3:
            raise ValueError(f"Expected input `b` to have shape (3,) or (N, 3), got {b0.shape}")
        if a2.shape != b2.shape:
            raise ValueError(
                f"Expected inputs `a` and `b` to have same shapes, got {a0.shape} and {b0.shape} respectively."
            )
        if a2.ndim > 2:
            raise ValueError(
                f"Expected inputs `a` and `b` to have shape (3,) or (N, 3), got {a0.shape} and {b0.shape} respectively."
            )
        n = a2.shape[0]
        if weights is None:
            w = np.ones(n)
        else:
            w = as_float_array(weights, "weights")
            if w.ndim != 1:
                raise ValueError(f"Expected `weights` to be 1 dimensional, got shape {w.shape}.")
            if n > 1 and w.shape[0] != n:
                raise ValueError(
                    "Expected `weights` to have number of values equal to number of input vectors, "
                    f"got {w.shape[0]} values and {n} vectors."
                )
            if n == 1 and w.shape[0] != 1:
                raise ValueError(
                    "Expected `weights` to have number of values equal to number of input vectors, "
                    f"got {w.shape[0]} values and 1 vectors."
                )
        q, rssd, sens, unique = _core.rotation_align_vectors(a2, b2, w, bool(return_sensitivity))
        if not unique:
            warnings.warn(
                "Optimal rotation is not uniquely or poorly defined for the given sets of vectors.",
                UserWarning,
                stacklevel=2,
            )
        if return_sensitivity:
            return _raw(q), np.float64(rssd), sens
        return _raw(q), np.float64(rssd)

    @classmethod
    def create_group(cls, group: str, axis: str = "Z") -> Rotation:
        """A 3D rotation group: ``'I'``, ``'O'``, ``'T'``, ``'Dn'`` or ``'Cn'``.

        Examples
        --------
        >>> len(Rotation.create_group("O"))
        24
        """
        from kinemath._groups import create_group

        return create_group(group, axis)

    # ------------------------------------------------------------- conversions

    def as_davenport(self, axes, order: str, degrees: bool = False, *, suppress_warnings: bool = False) -> np.ndarray:
        """Davenport angles about three consecutively orthogonal axes, shape ``(..., 3)``.

        ``axes`` has shape ``(3, 3)``, or ``(..., 3, 3)`` broadcast against the rotations.

        Examples
        --------
        >>> r = Rotation.from_euler("xyz", [0.1, 0.2, 0.3])
        >>> r.as_davenport(np.eye(3), "e").round(6)
        array([0.1, 0.2, 0.3])
        """
        if not isinstance(order, str):
            raise TypeError(f"Argument 'order' has incorrect type (expected str, got {type(order).__name__})")
        extrinsic = _davenport_order(order)
        ax = as_float_array(axes, "axes")
        if ax.ndim < 2 or ax.shape[-2] != 3:
            raise ValueError(f"Expected 3 axes, got {ax.shape}.")
        if ax.shape[-1] != 3:
            raise ValueError("Axes must be vectors of length 3.")
        scale = _RAD if degrees else 1.0
        if ax.ndim == 2:
            angles, locked = _core.rotation_to_davenport(ax, extrinsic, self._quat, scale)
        else:
            locks = []

            def run(s, q):
                out, n = _core.rotation_to_davenport(s, extrinsic, q, scale)
                locks.append(n)
                return out

            angles, locked = _per_axes_set(ax, self._quat, run, 3), sum(locks)
        if locked and not suppress_warnings:
            warnings.warn(_GIMBAL_MESSAGE, UserWarning, stacklevel=2)
        return angles

    # -------------------------------------------------------------- operations

    def apply(self, vectors, inverse: bool = False) -> np.ndarray:
        """Rotate vectors: ``R v`` (or ``R^T v`` with ``inverse``), shape ``(..., 3)``.

        Rotations and vectors broadcast against each other.

        Examples
        --------
        >>> Rotation.from_euler("z", 90, degrees=True).apply([[1, 0, 0], [0, 1, 0]]).round(12)
        array([[ 0.,  1.,  0.],
               [-1.,  0.,  0.]])
        """
        q = self._quat
        try:
            return _core.rotation_apply(q, vectors, inverse)
        except (TypeError, ValueError):  # converted and checked below, with scipy's messages
            pass
        v = as_float_array(vectors, "vectors")
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected input of shape (..., 3), got {v.shape}.")
        q, v = broadcast_pair(
            q, q.shape[:-1], v, v.shape[:-1],
            lambda: f"Cannot broadcast {q.shape[:-1]} rotations to {v.shape[:-1]} vectors.",
        )
        return _core.rotation_apply(q, v, bool(inverse))

    def __mul__(self, other):
        """Composition ``self * other``: apply ``other`` first, then ``self``."""
        if not isinstance(other, Rotation):
            return NotImplemented
        return _raw(paired(_core.rotation_compose, self._quat, other._quat,
                           "Cannot broadcast {} rotations in first to {} rotations in second object."))

    def __pow__(self, n, modulus=None) -> Rotation:
        """``n``-fold composition; fractional ``n`` interpolates along the geodesic.

        Examples
        --------
        >>> (Rotation.from_rotvec([0, 0, 1.0]) ** 0.5).as_rotvec()
        array([0. , 0. , 0.5])
        """
        return self._pow(Rotation, exponent(n, modulus))

    def inv(self) -> Rotation:
        """The inverse rotations: ``r * r.inv()`` is the identity.

        Examples
        --------
        >>> r = Rotation.from_rotvec([0.1, 0.2, 0.3])
        >>> (r * r.inv()).magnitude().round(12)
        np.float64(0.0)
        """
        return _raw(_core.rotation_inv(self._quat))

    def approx_equal(self, other: Rotation, atol: float | None = None, degrees: bool = False) -> np.ndarray:
        """Whether the rotations are within ``atol`` (radians, or degrees) of ``other``.

        Examples
        --------
        >>> Rotation.identity().approx_equal(Rotation.from_rotvec([0, 0, 1e-9]))
        array([ True])
        """
        if atol is None:
            if degrees:
                warnings.warn(
                    "atol must be set to use the degrees flag, defaulting to 1e-8 radians.", stacklevel=2
                )
            atol = 1e-8
        elif degrees:
            atol = atol * _DEG
        p, q = self._quat, other._quat
        if p.ndim == 1 and q.ndim == 1 and type(atol) in (float, int):
            # two single rotations: a (1,) result, as scipy's, without array arithmetic
            return (_TRUE if _core.rotation_angle_between(p, q) < atol else _FALSE).copy()
        p, q = np.atleast_2d(p), np.atleast_2d(q)
        p, q = broadcast_pair(
            p, p.shape[:-1], q, q.shape[:-1],
            lambda: "Expected broadcastable shapes in both rotations, got "
            f"{self._quat.shape[:-1]} rotations in first and {other._quat.shape[:-1]} rotations in second object.",
        )
        return _core.rotation_angle_between(p, q) < atol

    def mean(self, weights=None, axis=None) -> Rotation:
        """The weighted chordal mean (Markley's quaternion average) over ``axis``.

        Invariant under ``q -> -q``. Weights must be non-negative.

        Examples
        --------
        >>> Rotation.from_euler("z", [[-10], [10]], degrees=True).mean().magnitude().round(12)
        np.float64(0.0)
        """
        q = self._quat
        if q.ndim == 1:
            if axis is None:
                # the mean of one rotation (with a positive finite weight) is that
                # rotation, exactly
                if weights is None:
                    return _raw(q.copy())
                # a Python number, alone or as the one item of a list or tuple, is read
                # as is (not through an array); anything else is converted once
                w = weights[0] if type(weights) in (list, tuple) and len(weights) == 1 else weights
                if type(w) in (float, int) and 0.0 < w < np.inf:
                    return _raw(q.copy())
                weights = as_float_array(weights, "weights")
                if weights.shape in ((), (1,)) and 0.0 < float(weights.reshape(())) < np.inf:
                    return _raw(q.copy())
            q = q.reshape(1, 4)
        if q.shape[0] == 0:
            raise ValueError(EMPTY_MEAN)
        # an empty group (e.g. shape (2, 0) over all axes) raises in the core
        groups, order, kept = mean_groups(q, axis, "rotation")
        w = None
        if weights is not None:
            w = as_float_array(weights, "weights")
            if (w < 0).any():
                raise ValueError("`weights` must be non-negative.")
            if w.shape != q.shape[:-1]:
                try:
                    w = np.broadcast_to(w, q.shape[:-1])
                except ValueError:
                    raise ValueError(
                        f"Expected `weights` to be broadcastable to rotation shape, got shape {w.shape} "
                        f"for {q.shape[:-1]} rotations."
                    ) from None
            if order != tuple(range(len(order))):
                w = np.transpose(w, order)
            w = np.ascontiguousarray(w).reshape(groups.shape[:2])
        return _raw(_core.rotation_mean(groups, w).reshape(kept + (4,)))

    def reduce(self, left: Rotation | None = None, right: Rotation | None = None, return_indices: bool = False):
        """Reduce by symmetry groups: the ``l * self * r`` of smallest angle.

        Examples
        --------
        >>> g = Rotation.create_group("O")
        >>> Rotation.from_euler("z", 80, degrees=True).reduce(g).magnitude() < np.pi / 4
        np.True_
        """
        empty = np.zeros((0, 4))
        lq = np.ascontiguousarray(left._quat.reshape(-1, 4)) if left is not None else empty
        rq = np.ascontiguousarray(right._quat.reshape(-1, 4)) if right is not None else empty
        reduced, li, ri = _core.rotation_reduce(self._quat, lq, rq)
        rot = _raw(reduced)
        if return_indices:
            return rot, (li if left is not None else None), (ri if right is not None else None)
        return rot

    # -------------------------------------------------------- container protocol

    def __getstate__(self):
        # a copy: the state must not alias the rotation (pickle protocol 5 or a
        # caller could otherwise write into it)
        return (self._quat.copy(), self._quat.ndim == 1)

    def __reduce__(self):
        # the state goes through __getstate__ / __setstate__ for every pickle protocol
        # (protocols 0 and 1 could not rebuild the compiled base class by themselves)
        return (copyreg.__newobj__, (type(self),), self.__getstate__())

    def __setstate__(self, state) -> None:
        quat, single = state
        q = np.array(quat, dtype=np.float64, copy=True, order="C")
        if single and q.ndim == 2:
            q = q[0]
        self._quat = q

    def __repr__(self) -> str:
        m = f"{self.as_matrix()!r}".splitlines()
        m[1:] = [" " * 21 + line for line in m[1:]]
        return "Rotation.from_matrix(" + "\n".join(m) + ")"


# Wraps an owned, normalised, C-contiguous ``(..., 4)`` quaternion array in a new
# Rotation without copying or checking it.
_raw = Rotation._wrap
_random_one = Rotation._random_one
_Generator = np.random.Generator  # one lookup, for random()'s fast path
