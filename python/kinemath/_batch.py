"""The container protocol shared by ``Rotation`` and ``RigidTransform``, and the
grouping of their elements for a mean over some axes.

Both hold one C-contiguous float64 array whose last axis is one element (4 numbers
for a rotation, 7 for a transform) and whose leading axes are the batch ``shape``; a
1-D array is a single element. Indexing copies, so no two objects share writable
memory (the single identities share one read-only array).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np


class Batched:
    """Mixin: ``_field`` names the storage attribute, ``_noun`` the element in messages.

    ``_empty_take`` is the IndexError message of an integer-array index into an empty
    batch (scipy's wording differs by class). ``_empty_is_false`` makes an empty batch
    falsy (``bool(x) == (len(x) != 0)``, so a single element raises TypeError as
    ``len`` does), as scipy's ``RigidTransform``; scipy's ``Rotation`` is always true.
    """

    __slots__ = ()
    _field: str
    _noun: str
    _empty_take: str
    _empty_is_false: bool = False

    @classmethod
    def _wrap(cls, data: np.ndarray):
        obj = object.__new__(cls)
        setattr(obj, cls._field, data)
        return obj

    @property
    def _data(self) -> np.ndarray:
        return getattr(self, self._field)

    @property
    def single(self) -> bool:
        """Whether this object holds a single element (no leading dimensions)."""
        return self._data.ndim == 1

    @property
    def shape(self) -> tuple[int, ...]:
        """The leading shape of the batch (``()`` for a single element)."""
        return self._data.shape[:-1]

    def __len__(self) -> int:
        if self._data.ndim == 1:
            raise TypeError(f"Single {self._noun} has no len().")
        return self._data.shape[0]

    def __bool__(self) -> bool:
        if self._empty_is_false:
            return len(self) != 0
        return True

    def _index(self, indexer, take: bool = True):
        """``indexer`` extended to the storage array; ``take`` for reading (scipy
        refuses an integer-array read from an empty batch, but not a write)."""
        data = self._data
        if data.ndim == 1:
            raise TypeError(f"Single {self._noun} is not subscriptable.")
        if take and isinstance(indexer, np.ndarray) and indexer.dtype.kind in "iu" and data.shape[0] == 0:
            raise IndexError(self._empty_take)
        # the trailing slice keeps the element axis out of reach of the indexer
        if isinstance(indexer, tuple):
            return indexer + (slice(None),)
        return (indexer, slice(None))

    def __getitem__(self, indexer):
        data = getattr(self, self._field)
        if type(indexer) is int and data.ndim > 1:  # one element (or row): a contiguous copy
            return self._wrap(data[indexer].copy())
        return self._wrap(np.array(self._data[self._index(indexer)], copy=True, order="C"))

    def __setitem__(self, indexer, value) -> None:
        idx = self._index(indexer, take=False)
        if not isinstance(value, type(self)):
            raise TypeError(f"value must be a {type(self).__name__} object")
        self._data[idx] = value._data

    def __iter__(self) -> Iterator:
        data = self._data
        if data.ndim == 1:
            raise TypeError(f"Single {self._noun} is not iterable.")
        for i in range(data.shape[0]):
            yield self._wrap(data[i].copy())

    @classmethod
    def _concatenate(cls, items):
        """``items`` (one object, copied, or an iterable of them) joined along the first
        axis; anything but objects of this class raises TypeError (scipy's message)."""
        if isinstance(items, cls):
            return cls._wrap(items._data.copy())
        items = list(items)
        if not all(isinstance(x, cls) for x in items):
            raise TypeError(f"input must contain {cls.__name__} objects only")
        return cls._wrap(np.concatenate([np.atleast_2d(x._data) for x in items]))

    def __copy__(self):
        return self._wrap(self._data.copy())

    def __deepcopy__(self, memo):
        return self._wrap(self._data.copy())


def mean_groups(data: np.ndarray, axis, noun: str) -> tuple[np.ndarray, tuple, tuple]:
    """The elements of ``data`` ``(..., n)`` (at least 2-D) regrouped for means over
    ``axis`` (None: all leading axes, an int, or a tuple of ints; scipy's checks and
    messages, naming ``noun``).

    Returns ``(groups, order, kept)``: ``groups`` of shape ``(G, K, n)`` holds the
    ``K`` elements of each of the ``G`` means (a new array, or a view of ``data`` when
    one mean takes a 2-D ``data`` whole), ``order`` is the
    permutation of the leading axes that puts the reduced ones last (for weights),
    ``kept`` the leading shape of the result.

    >>> g, order, kept = mean_groups(np.zeros((2, 3, 4)), 0, "rotation")
    >>> g.shape, order, kept
    ((3, 2, 4), (1, 0), (3,))
    """
    nd = data.ndim - 1
    if axis is None and nd == 1:
        # one mean over every element (the usual call): no regrouping
        return np.ascontiguousarray(data).reshape(1, *data.shape), (0,), ()
    all_axes = tuple(range(nd))
    if axis is None:
        axis = all_axes
    elif isinstance(axis, (int, np.integer)):
        axis = (int(axis),)
    if not isinstance(axis, tuple):
        raise ValueError("`axis` must be None, int, or tuple of ints.")
    if axis != () and (min(axis) < -nd or max(axis) > nd - 1):
        raise ValueError(f"axis {axis} is out of bounds for {noun} with shape {data.shape[:-1]}.")
    axis = tuple(sorted({x % nd for x in axis}))
    keep = tuple(i for i in all_axes if i not in axis)
    order = keep + axis
    kept = tuple(data.shape[i] for i in keep)
    k = math.prod(data.shape[i] for i in axis)
    moved = np.ascontiguousarray(np.transpose(data, order + (nd,)))
    return moved.reshape(math.prod(kept), k, data.shape[-1]), order, kept
