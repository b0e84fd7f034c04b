"""Input conversion shared by every public entry point.

Every array the user passes goes through :func:`as_float_array`, which returns a
C-contiguous float64 array without ever modifying the input: a new array when a
conversion or copy is needed, the input itself when it already fits (kernels only
read it and always write their results into fresh arrays).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from kinemath import _core

_REAL_KINDS = frozenset("fiub")
# numpy's native float64 and int64 descriptors, singletons: `x.dtype is _FLOAT64` is
# the fast test (another byte order or metadata takes the general path)
_FLOAT64 = np.dtype(np.float64)
INT64 = np.dtype(np.int64)


def as_float_array(x, name: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 array; ValueError naming ``name`` otherwise.

    Integers, booleans and float32 are promoted to float64 (as scipy does). Complex
    numbers, strings and object arrays are rejected.
    """
    if type(x) is np.ndarray and x.dtype is _FLOAT64 and x.flags.c_contiguous:
        return x
    try:
        a = np.asarray(x)
    except (ValueError, TypeError) as e:  # ragged nested lists
        raise ValueError(f"`{name}` must be an array of real numbers: {e}") from None
    if a.dtype.kind not in _REAL_KINDS:
        raise ValueError(f"`{name}` must be an array of real numbers, got dtype {a.dtype}")
    return np.asarray(a, dtype=np.float64, order="C")


def as_vectors(x, name: str) -> np.ndarray:
    """``x`` as a float64 array of shape ``(..., 3)`` (:func:`as_float_array`);
    ValueError naming ``name`` and the shape received otherwise.

    >>> as_vectors([1, 2, 3], "points")
    array([1., 2., 3.])
    """
    a = as_float_array(x, name)
    if a.ndim == 0 or a.shape[-1] != 3:
        raise ValueError(f"Expected `{name}` to have shape (..., 3), got {a.shape}.")
    return a


def real_scalar(x, name: str) -> float:
    """``x`` as a float: a real number (Python or numpy, or a 0-d array). Complex
    numbers, strings and other objects raise TypeError (the imaginary part is never
    dropped); arrays of any other shape raise ValueError, both naming ``name``.

    >>> real_scalar(np.float32(0.5), "dt")
    0.5
    """
    a = np.asarray(x) if not isinstance(x, (str, bytes)) else None
    if a is None or a.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"`{name}` must be a real number, got {type(x).__name__}")
    if a.ndim != 0:
        raise ValueError(f"`{name}` must be a scalar, got an array of shape {a.shape}")
    return float(a)


def axis_index(up, name: str = "up") -> int:
    """The index (0, 1, 2) of the axis named ``"x"``, ``"y"`` or ``"z"`` (either case);
    ValueError naming ``name`` otherwise.

    >>> axis_index("Y")
    1
    """
    if not isinstance(up, str) or up.lower() not in ("x", "y", "z"):
        raise ValueError(f"`{name}` must be one of 'x', 'y', 'z', got {up!r}")
    return "xyz".index(up.lower())


def whole_number(x, name: str, least: int) -> int:
    """``x`` as an int: a Python or numpy integer (not a bool) of at least ``least``;
    ValueError naming ``name`` otherwise.

    >>> whole_number(np.int64(3), "step", 1)
    3
    """
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)) or x < least:
        raise ValueError(f"`{name}` must be a whole number of at least {least}, got {x!r}")
    return int(x)


def call(kernel, x, name: str, *args):
    """``kernel(x, *args)``, converting ``x`` with :func:`as_float_array` only when needed.

    The kernels take C-contiguous float64 arrays as they are and raise TypeError for
    anything else (lists, other dtypes, strided views); only then is ``x`` converted,
    so the common case pays no conversion cost. Shapes are validated by the kernels.
    """
    try:
        return kernel(x, *args)
    except TypeError:
        return kernel(as_float_array(x, name), *args)


def broadcast_pair(a: np.ndarray, lead_a: tuple, b: np.ndarray, lead_b: tuple, message):
    """Arrays ``a``, ``b`` whose leading shapes the kernels can pair directly.

    Needed because the kernels pair only equal leading shapes or a single element
    against many (no strides, no copies), while scipy broadcasts numpy-style
    (``(2, 1)`` against ``(3,)``): such pairs are broadcast (copied) here, the rare
    case; incompatible shapes raise ``ValueError(message())`` (a callable, so the
    text is only built on failure).
    """
    if lead_a == lead_b or math.prod(lead_a) == 1 or math.prod(lead_b) == 1:
        return a, b
    try:
        shape = np.broadcast_shapes(lead_a, lead_b)
    except ValueError:
        raise ValueError(message()) from None
    a = np.ascontiguousarray(np.broadcast_to(a, shape + a.shape[len(lead_a) :]))
    b = np.ascontiguousarray(np.broadcast_to(b, shape + b.shape[len(lead_b) :]))
    return a, b


def paired(kernel, a: np.ndarray, b: np.ndarray, message: str):
    """``kernel(a, b)`` of two ``(..., n)`` arrays whose leading shapes broadcast:
    straight away when the kernel pairs them, through :func:`broadcast_pair` when
    it raises ``ShapeMismatch``; ``message.format(lead_a, lead_b)`` is the error of
    leading shapes that do not broadcast (a template: nothing is built on success)."""
    try:
        return kernel(a, b)
    except _core.ShapeMismatch:
        pass
    la, lb = a.shape[:-1], b.shape[:-1]
    return kernel(*broadcast_pair(a, la, b, lb, lambda: message.format(la, lb)))


def exponent(n, modulus=None) -> float:
    """The exponent of ``**`` as a float, checked as scipy does: a real scalar or a
    one-element 1-D array (else ValueError "Array exponent must be a scalar"); strings,
    ``None`` and other non-numbers raise TypeError; a complex exponent keeps its real
    part with numpy's ComplexWarning; ``modulus`` is not supported.

    >>> exponent(np.array([2]))
    2.0
    """
    if modulus is not None:
        raise NotImplementedError("modulus not supported")
    # the common case without a numpy round trip (ints numpy holds as int64)
    if type(n) is float or (type(n) is int and -(2**63) <= n < 2**63):
        return float(n)
    a = np.asarray(n)
    if a.dtype.kind not in "biufc":
        raise TypeError(f"unsupported operand type(s) for ** or pow(): exponent of type {type(n).__name__}")
    if a.ndim != 0 and a.shape != (1,):
        raise ValueError("Array exponent must be a scalar")
    a = a.reshape(())
    if a.dtype.kind == "c":
        warnings.warn("Casting complex values to real discards the imaginary part", np.exceptions.ComplexWarning, stacklevel=3)
        a = a.real
    return float(a)
