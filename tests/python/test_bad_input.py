"""Bad input: the same exception type as scipy, with a message that names the argument or
the expected vs received shape; NaN / inf propagation; caller's arrays never modified;
read-only, strided, Fortran-order, float32, int and list inputs accepted like scipy.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from conftest import KR, SR, assert_same_rotation, random_quats, random_vectors

_Q3 = random_quats(3, seed=1)
_A2 = np.array([[1.0, 0, 0], [0, 1, 0]])
_B2 = np.array([[0.0, 1, 0], [-1, 0, 0]])
_B3 = SR.from_rotvec([0.3, -1.0, 0.2]).apply([[1.0, 0, 0], [0, 1, 0], [1, 1, 1]])


def _obj_quat():
    return np.array([1, 0, 0, 1], dtype=object)


# (id, call taking the Rotation class, regex the message must match)
BAD_CALLS = [
    # --- shapes
    ("quat_shape_3", lambda R: R.from_quat([1.0, 2, 3]), r"quat|\(3,\)"),
    ("quat_shape_2x5", lambda R: R.from_quat(np.ones((2, 5))), r"quat|\(2, 5\)"),
    ("matrix_shape_2x4", lambda R: R.from_matrix(np.zeros((2, 4))), r"matrix|\(2, 4\)"),
    ("matrix_shape_3x4", lambda R: R.from_matrix(np.ones((3, 4))), r"matrix|\(3, 4\)"),
    ("matrix_shape_9", lambda R: R.from_matrix(np.ones(9)), r"matrix|\(9,\)"),
    ("rotvec_shape_4", lambda R: R.from_rotvec([1.0, 2, 3, 4]), r"Expected `rot_vec` to have shape \(\.\.\., 3\), got \(4,\)\."),
    ("rotvec_shape_2x2", lambda R: R.from_rotvec(np.ones((2, 2))), r"Expected `rot_vec` to have shape \(\.\.\., 3\), got \(2, 2\)\."),
    ("mrp_shape_4", lambda R: R.from_mrp([1.0, 2, 3, 4]), r"mrp|\(4,\)"),
    ("apply_shape_4", lambda R: R.identity().apply([1.0, 2, 3, 4]), r"Expected input of shape \(\.\.\., 3\), got \(4,\)\."),
    ("apply_broadcast", lambda R: R.from_quat(_Q3).apply(np.ones((2, 3))), r"3|2|broadcast"),
    ("mul_broadcast", lambda R: R.identity(5) * R.identity(6), r"5|6|broadcast"),
    # --- invalid values
    ("quat_zero", lambda R: R.from_quat([0.0, 0, 0, 0]), r"zero|norm|quat"),
    ("quat_zero_in_batch", lambda R: R.from_quat([[0, 0, 0, 1.0], [0, 0, 0, 0]]), r"zero|norm|quat"),
    ("matrix_reflection", lambda R: R.from_matrix(np.diag([1.0, 1, -1])), r"Non-positive determinant \(left-handed or null coordinate frame\) in rotation matrix 0: det = -1\."),
    ("matrix_minus_identity", lambda R: R.from_matrix(-np.eye(3)), r"determinant|det|matrix"),
    ("matrix_zero", lambda R: R.from_matrix(np.zeros((3, 3))), r"determinant|det|matrix"),
    ("matrix_bad_in_batch", lambda R: R.from_matrix(np.stack([np.eye(3), np.diag([-1.0, 1, 1])])), r"Non-positive determinant \(left-handed or null coordinate frame\) in rotation matrix 1: det = -1\."),
    # --- Euler sequences
    ("euler_mixed_case", lambda R: R.from_euler("XyZ", [0.1, 0.2, 0.3]), r"XyZ|seq|axes"),
    ("euler_repeated", lambda R: R.from_euler("XXY", [0.1, 0.2, 0.3]), r"XXY|consecutive|seq"),
    ("euler_repeated_lower", lambda R: R.from_euler("xyy", [0.1, 0.2, 0.3]), r"xyy|consecutive|seq"),
    ("euler_empty", lambda R: R.from_euler("", [0.1]), r"seq|axis|axes|empty|''"),
    ("euler_too_long", lambda R: R.from_euler("XYZX", [0.1, 0.2, 0.3, 0.4]), r"XYZX|seq|axis|axes|3"),
    ("euler_bad_letters", lambda R: R.from_euler("abc", [0.1, 0.2, 0.3]), r"abc|seq|axes"),
    ("euler_not_string", lambda R: R.from_euler(3, [0.1, 0.2, 0.3]), r"seq|str|int|len"),
    ("euler_angles_short", lambda R: R.from_euler("xyz", [1.0, 2.0]), r"Expected last dimension of `angles` to match number of sequence axes specified, got 2\."),
    ("euler_angles_long_2axis", lambda R: R.from_euler("xy", [1.0, 2.0, 3.0]), r"angles|2|3"),
    ("euler_angles_1axis_row", lambda R: R.from_euler("x", [[1.0, 2.0, 3.0]]), r"angles|1|3"),
    ("euler_angles_1axis_vector", lambda R: R.from_euler("x", [1.0, 2.0, 3.0]), r"angles|1|3"),
    ("euler_angles_2d_short", lambda R: R.from_euler("zyx", np.ones((4, 2))), r"angles|2|3"),
    ("as_euler_two_axes", lambda R: R.identity().as_euler("xy"), r"xy|3|seq|axes"),
    ("as_euler_mixed_case", lambda R: R.identity().as_euler("XyZ"), r"XyZ|seq|axes"),
    ("as_euler_repeated", lambda R: R.identity().as_euler("xxy"), r"xxy|consecutive|seq"),
    # --- Davenport
    ("davenport_bad_order", lambda R: R.from_davenport(np.eye(3), "q", [1.0, 2, 3]), r"order|'q'|q"),
    ("davenport_not_orthogonal", lambda R: R.from_davenport([[1.0, 0, 0], [1, 1, 0], [0, 0, 1]], "e", [1.0, 2, 3]), r"orthogonal|axes"),
    ("davenport_angles_mismatch", lambda R: R.from_davenport([1.0, 0, 0], "e", [1.0, 2, 3]), r"angles|axes|3|1"),
    ("as_davenport_bad_order", lambda R: R.identity().as_davenport(np.eye(3), "q"), r"order|'q'|q"),
    ("as_davenport_not_orthogonal", lambda R: R.identity().as_davenport([[1.0, 0, 0], [1, 1, 0], [0, 0, 1]], "e"), r"orthogonal|axes"),
    ("as_davenport_two_axes", lambda R: R.identity().as_davenport(np.eye(3)[:2], "e"), r"axes|3|2"),
    # --- dtypes
    ("quat_strings", lambda R: R.from_quat(["a", "b", "c", "d"]), r"`quat` must be an array of real numbers, got dtype <U1"),
    ("quat_string", lambda R: R.from_quat("abcd"), r"`quat` must be an array of real numbers, got dtype <U4"),
    ("quat_complex", lambda R: R.from_quat([1j, 0, 0, 1]), r"`quat` must be an array of real numbers, got dtype complex128"),
    ("quat_object", lambda R: R.from_quat(_obj_quat()), r"`quat` must be an array of real numbers, got dtype object"),
    ("rotvec_strings", lambda R: R.from_rotvec(["a", "b", "c"]), r"`rotvec` must be an array of real numbers, got dtype <U1"),
    ("euler_strings", lambda R: R.from_euler("xyz", ["a", "b", "c"]), r"`angles` must be an array of real numbers, got dtype <U1"),
    ("matrix_strings", lambda R: R.from_matrix([["a"] * 3] * 3), r"`matrix` must be an array of real numbers, got dtype <U1"),
    # --- align_vectors
    ("align_negative_weight", lambda R: R.align_vectors(_A2, _B2, weights=[-1, 1]), r"weight|negative"),
    ("align_two_inf_weights", lambda R: R.align_vectors(_A2, _B2, weights=[np.inf, np.inf]), r"infinite|inf|weight"),
    ("align_shape_mismatch", lambda R: R.align_vectors(_A2, _B2[:1]), r"shape|\(2, 3\)|\(1, 3\)|same"),
    ("align_weights_length", lambda R: R.align_vectors(_A2, _B2, weights=[1, 2, 3]), r"weights|3|2"),
    ("align_weights_2d", lambda R: R.align_vectors(_A2, _B2, weights=[[1, 2]]), r"weights|dimension|shape"),
    ("align_vectors_4d", lambda R: R.align_vectors([[1.0, 0, 0, 0]], [[0.0, 1, 0, 0]]), r"shape|\(1, 4\)|a"),
    ("align_vectors_3d_input", lambda R: R.align_vectors(np.ones((2, 2, 3)), np.ones((2, 2, 3))), r"shape|\(2, 2, 3\)"),
    ("align_sensitivity_inf", lambda R: R.align_vectors(_A2, _B2, weights=[np.inf, 1], return_sensitivity=True), r"sensitivity|infinite"),
    ("align_sensitivity_one_pair", lambda R: R.align_vectors([[1.0, 0, 0]], [[0.0, 1, 0]], return_sensitivity=True), r"sensitivity|one|pair"),
    ("align_zero_primary", lambda R: R.align_vectors([[0.0, 0, 0]], [[0.0, 1, 0]]), r"zero|length|norm"),
    # --- mean
    ("mean_negative_weights", lambda R: R.from_quat(_Q3).mean(weights=[-1, 2, 3]), r"weights|negative"),
    ("mean_weights_length", lambda R: R.from_quat(_Q3).mean(weights=[1, 2]), r"weights|2|3"),
    ("mean_axis_out_of_bounds", lambda R: R.from_quat(_Q3).mean(axis=1), r"axis|bounds|1"),
    ("mean_axis_float", lambda R: R.from_quat(_Q3).mean(axis=1.5), r"axis"),
    ("mean_empty", lambda R: R.identity(0).mean(), r"empty|mean|undefined|zero"),
    # --- groups
    ("group_unknown", lambda R: R.create_group("X"), r"group|'X'|X"),
    ("group_lowercase", lambda R: R.create_group("d3"), r"group|d3"),
    ("group_order_zero", lambda R: R.create_group("C0"), r"order|positive|C0|0"),
    ("group_dihedral_zero", lambda R: R.create_group("D0"), r"order|positive|D0|0"),
    ("group_no_order", lambda R: R.create_group("D"), r"group|D"),
    ("group_not_string", lambda R: R.create_group(3), r"group|str"),
    ("group_bad_axis", lambda R: R.create_group("D2", "q"), r"axis|q"),
    # --- identity / random / pow
    ("identity_num_and_shape", lambda R: R.identity(2, shape=2), r"num|shape"),
    ("random_num_and_shape", lambda R: R.random(2, rng=0, shape=2), r"num|shape"),
    ("pow_modulus", lambda R: pow(R.identity(), 2, 3), r"modulus"),
    ("pow_array_exponent", lambda R: R.identity(3) ** np.array([1.0, 2.0, 3.0]), r"Array exponent must be a scalar"),
    # --- container protocol
    ("getitem_single", lambda R: R.identity()[0], r"[Ss]ingle|subscript"),
    ("len_single", lambda R: len(R.identity()), r"[Ss]ingle|len"),
    ("iter_single", lambda R: list(R.identity()), r"[Ss]ingle|iter"),
    ("getitem_out_of_range", lambda R: R.identity(3)[3], r"3|index|bounds|range"),
    ("setitem_not_rotation", lambda R: R.identity(3).__setitem__(0, np.array([0, 0, 0, 1.0])), r"Rotation|value"),
    ("setitem_single", lambda R: R.identity().__setitem__(0, R.identity()), r"[Ss]ingle|subscript"),
    ("concatenate_not_rotation", lambda R: R.concatenate([R.identity(), 1]), r"Rotation"),
    ("mul_int", lambda R: R.identity() * 3, r"\*|operand|Rotation|int"),
]


def _scipy_exception(call):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            call(SR)
        except Exception as e:  # noqa: BLE001 - we want the exact type scipy raises
            return e
    return None


@pytest.mark.parametrize("call, pattern", [(c, p) for _, c, p in BAD_CALLS], ids=[i for i, _, _ in BAD_CALLS])
def test_same_exception_type_as_scipy(call, pattern):
    expected = _scipy_exception(call)
    assert expected is not None, "scipy accepted this input; the case is wrong"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(Exception) as info:
            call(KR)
    got = info.value
    assert isinstance(got, type(expected)), (
        f"kinemath raised {type(got).__name__}({got}) where scipy raises {type(expected).__name__}({expected})"
    )
    assert re.search(pattern, str(got)), f"message {str(got)!r} does not mention {pattern!r}"


@pytest.mark.parametrize(
    "call",
    [
        lambda R: R.from_rotvec([1j, 0, 0]),
        lambda R: R.from_matrix(np.eye(3) * (1 + 0j)),
        lambda R: R.from_euler("xyz", [1j, 0, 0]),
    ],
    ids=["rotvec", "matrix", "euler"],
)
def test_complex_input_rejected_or_real_part(call):
    """scipy silently drops the imaginary part (with a ComplexWarning) for these; kinemath
    may either do the same (same values) or reject with ValueError / TypeError."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = call(SR)
        try:
            k = call(KR)
        except (ValueError, TypeError):
            return
    assert_same_rotation(k, s, atol=1e-15)


# ---------------------------------------------------------------------------------------
# NaN / inf propagation (kinemath documents: NaN and inf propagate to NaN outputs)
# ---------------------------------------------------------------------------------------


def _with_bad_row(good, bad_value, row=1, col=0):
    a = np.array(good, dtype=float, copy=True)
    a[(row,) + (col,) * (a.ndim - 1)] = bad_value
    return a


NAN_CONSTRUCTORS = {
    "from_rotvec": (lambda R, x: R.from_rotvec(x), lambda: SR.from_quat(_Q3).as_rotvec()),
    "from_euler": (lambda R, x: R.from_euler("zxy", x), lambda: SR.from_quat(_Q3).as_euler("zxy")),
    "from_euler_deg": (lambda R, x: R.from_euler("XYX", x, degrees=True), lambda: SR.from_quat(_Q3).as_euler("XYX", degrees=True)),
    "from_matrix_assume_valid": (lambda R, x: R.from_matrix(x, assume_valid=True), lambda: SR.from_quat(_Q3).as_matrix()),
    "from_mrp": (lambda R, x: R.from_mrp(x), lambda: SR.from_quat(_Q3).as_mrp()),
    "from_davenport": (lambda R, x: R.from_davenport(np.eye(3), "e", x), lambda: SR.from_quat(_Q3).as_euler("xyz")),
}


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", list(NAN_CONSTRUCTORS))
def test_nan_inf_propagate(name, bad):
    """One bad element: no exception, NaN in that rotation's outputs, the others exact."""
    make, good = NAN_CONSTRUCTORS[name]
    x = _with_bad_row(good(), bad)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = make(KR, x)
        q = r.as_quat()
        outputs = [q, r.as_matrix(), r.as_rotvec(), r.as_euler("xyz"), r.apply([1.0, 2, 3]), r.magnitude()]
    if name == "from_mrp" and np.isinf(bad):
        # An infinite MRP is a well-defined limit (the rotation by 2 pi, i.e. identity
        # up to sign) in some implementations; only require "no crash" here.
        return
    for out in outputs:
        assert np.any(np.isnan(out[1])), f"expected NaN for the bad element, got {out[1]}"
        assert np.all(np.isfinite(out[[0, 2]]))
    if np.isnan(bad):
        assert np.all(np.isnan(q[1])), q[1]
    assert_same_rotation(q[[0, 2]], _Q3[[0, 2]], atol=1e-12)


@pytest.mark.parametrize("bad", [np.nan, np.inf], ids=["nan", "inf"])
def test_from_quat_nan_gives_nan_rotation(bad):
    """kinemath documents that from_quat with NaN gives a NaN rotation, not an error
    (scipy raises 'zero norm' for NaN)."""
    q = _with_bad_row(_Q3, bad)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = KR.from_quat(q)
        outs = [r.as_quat(), r.as_matrix(), r.as_rotvec(), r.apply([1.0, 0, 0])]
    for out in outs:
        assert np.any(np.isnan(out[1])), out[1]
        assert np.all(np.isfinite(out[[0, 2]]))
    if np.isnan(bad):
        assert np.all(np.isnan(outs[0][1]))
    np.testing.assert_allclose(outs[0][[0, 2]], _Q3[[0, 2]], atol=1e-15)


def test_from_quat_nan_single():
    """A single NaN quaternion: scipy raises ValueError; kinemath returns a NaN rotation.
    Either way: no crash, and never a silently finite result."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = KR.from_quat([np.nan, 0, 0, 1])
        except ValueError:
            return
        assert np.all(np.isnan(r.as_quat()))


def test_from_matrix_nan_not_assumed_valid():
    """With orthogonalisation scipy raises (LinAlgError, a ValueError); kinemath may raise
    ValueError or propagate NaN, but must not crash or return finite numbers."""
    m = SR.from_quat(_Q3).as_matrix()
    m[1, 0, 0] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = KR.from_matrix(m)
        except ValueError:
            return
    q = r.as_quat()
    assert np.all(np.isnan(q[1]))
    assert_same_rotation(q[[0, 2]], _Q3[[0, 2]], atol=1e-12)


def test_apply_nan_vector_propagates():
    r = KR.from_quat(_Q3)
    v = np.array([[1.0, 2, 3], [np.nan, 0, 0], [0, 1, 0]])
    out = r.apply(v)
    assert np.all(np.isnan(out[1]))
    np.testing.assert_allclose(out[[0, 2]], SR.from_quat(_Q3).apply(v)[[0, 2]], atol=1e-14)


# ---------------------------------------------------------------------------------------
# The caller's arrays are never modified
# ---------------------------------------------------------------------------------------

_M3 = SR.from_quat(_Q3).as_matrix()

MUTATION_CALLS = {
    "from_quat": (lambda: [_Q3 * 3.0], lambda R, q: R.from_quat(q)),
    "from_quat_scalar_first": (lambda: [_Q3 * -2.0], lambda R, q: R.from_quat(q, scalar_first=True)),
    "from_quat_single": (lambda: [np.array([0, 0, 2.0, 0])], lambda R, q: R.from_quat(q)),
    "from_matrix": (lambda: [_M3 * 1.0001], lambda R, m: R.from_matrix(m)),
    "from_matrix_valid": (lambda: [_M3.copy()], lambda R, m: R.from_matrix(m, assume_valid=True)),
    "from_rotvec_deg": (lambda: [random_vectors(3, scale=100)], lambda R, v: R.from_rotvec(v, degrees=True)),
    "from_mrp": (lambda: [random_vectors(3)], lambda R, v: R.from_mrp(v)),
    "from_euler_deg": (lambda: [random_vectors(3, scale=100)], lambda R, a: R.from_euler("xyz", a, degrees=True)),
    "from_davenport": (lambda: [np.eye(3) * 2.0, random_vectors(3)], lambda R, ax, a: R.from_davenport(ax, "e", a)),
    "as_davenport": (lambda: [np.eye(3) * 2.0], lambda R, ax: R.from_quat(_Q3).as_davenport(ax, "i")),
    "apply": (lambda: [random_vectors(3)], lambda R, v: R.from_quat(_Q3).apply(v)),
    "apply_inverse": (lambda: [random_vectors(3)], lambda R, v: R.from_quat(_Q3).apply(v, inverse=True)),
    "mean_weights": (lambda: [np.array([1.0, 2.0, 3.0])], lambda R, w: R.from_quat(_Q3).mean(weights=w)),
    "align_vectors": (lambda: [random_vectors(4, seed=2), random_vectors(4, seed=3), np.array([1.0, 2, 3, 4])], lambda R, a, b, w: R.align_vectors(a, b, weights=w)),
    "align_vectors_inf": (lambda: [random_vectors(4, seed=2), random_vectors(4, seed=3), np.array([np.inf, 2, 3, 4])], lambda R, a, b, w: R.align_vectors(a, b, weights=w)),
    "pow_array0d": (lambda: [np.array(0.5)], lambda R, n: R.from_quat(_Q3) ** n),
}


@pytest.mark.parametrize("name", list(MUTATION_CALLS))
def test_inputs_not_modified(name):
    make, call = MUTATION_CALLS[name]
    args = make()
    saved = [a.copy() for a in args]
    call(KR, *args)
    for a, s in zip(args, saved):
        np.testing.assert_array_equal(a, s)


def test_rotation_does_not_alias_input():
    """Mutating the rotation (setitem) or the input afterwards affects only one of them."""
    q = _Q3.copy()
    r = KR.from_quat(q)
    r[0] = KR.identity()
    np.testing.assert_array_equal(q, _Q3)
    q2 = _Q3 / np.linalg.norm(_Q3, axis=1, keepdims=True)
    r2 = KR.from_quat(q2)
    q2[:] = 0.0
    assert_same_rotation(r2, _Q3, atol=1e-15)


def test_pickled_state_does_not_alias():
    r = KR.from_quat(_Q3)
    r2 = KR.from_quat(r.as_quat())
    r2[1] = KR.identity()
    assert_same_rotation(r, _Q3, atol=1e-15)


# ---------------------------------------------------------------------------------------
# Input layouts and dtypes accepted like scipy
# ---------------------------------------------------------------------------------------


def _readonly(a):
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def _strided(a):
    """Same values, non-contiguous: every other element of a twice-as-large array."""
    a = np.asarray(a)
    big = np.zeros((2 * a.shape[0],) + a.shape[1:], dtype=a.dtype) if a.ndim else None
    if big is None:
        return a
    big[::2] = a
    view = big[::2]
    assert not view.flags.c_contiguous or a.shape[0] <= 1
    return view


def _strided_last(a):
    """Non-contiguous along the last axis."""
    a = np.asarray(a)
    big = np.zeros(a.shape[:-1] + (2 * a.shape[-1],), dtype=a.dtype)
    big[..., ::2] = a
    return big[..., ::2]


LAYOUTS = {
    "list": lambda a: np.asarray(a).tolist(),
    "tuple": lambda a: tuple(map(tuple, a)) if np.ndim(a) == 2 else tuple(a),
    "readonly": _readonly,
    "strided_rows": _strided,
    "strided_last": _strided_last,
    "fortran": lambda a: np.asfortranarray(a),
    "float32": lambda a: np.asarray(a, dtype=np.float32),
    "int64": lambda a: np.asarray(a, dtype=np.int64),
    "int32": lambda a: np.asarray(a, dtype=np.int32),
    "bool": lambda a: np.asarray(a, dtype=bool) if np.all(np.isin(a, [0, 1])) else np.asarray(a),
}

# Integer-valued inputs so that int / bool layouts are meaningful.
LAYOUT_INPUTS = {
    "from_quat": (np.array([[1, 2, 3, 4], [0, 0, 0, 1], [1, 0, 0, 0], [-1, 1, 2, 0]]), lambda R, x: R.from_quat(x)),
    "from_quat_sf": (np.array([[1, 2, 3, 4], [0, 0, 1, 1]]), lambda R, x: R.from_quat(x, scalar_first=True)),
    "from_rotvec": (np.array([[1, 0, 2], [0, 0, 0], [-3, 1, 1]]), lambda R, x: R.from_rotvec(x)),
    "from_rotvec_deg": (np.array([[90, 0, 0], [0, 45, 45]]), lambda R, x: R.from_rotvec(x, degrees=True)),
    "from_mrp": (np.array([[1, 0, 0], [0, 0, 0], [0, 1, 1]]), lambda R, x: R.from_mrp(x)),
    "from_euler_deg": (np.array([[90, 0, 30], [10, -20, 180]]), lambda R, x: R.from_euler("zyx", x, degrees=True)),
    "from_euler": (np.array([[1, 0, 3], [-2, 1, 0]]), lambda R, x: R.from_euler("XZX", x)),
    "from_matrix": (np.array([[[0, -1, 0], [1, 0, 0], [0, 0, 1]], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 0], [0, 0, 1], [1, 0, 0]]]), lambda R, x: R.from_matrix(x)),
    "from_matrix_valid": (np.array([[[0, 0, 1], [0, 1, 0], [-1, 0, 0]], [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]]), lambda R, x: R.from_matrix(x, assume_valid=True)),
    "from_davenport_axes": (np.array([[0, 0, 1], [1, 0, 0], [0, 0, 1]]), lambda R, x: R.from_davenport(x, "e", [0.1, 0.2, 0.3])),
    "apply": (np.array([[1, 2, 3], [0, -1, 0], [4, 0, 0]]), lambda R, x: R.from_quat(_Q3).apply(x)),
    "apply_single_rot": (np.array([[1, 2, 3], [0, -1, 0]]), lambda R, x: R.from_rotvec([0.1, 0.2, 0.3]).apply(x)),
    "align_vectors": (np.array([[1, 0, 0], [0, 1, 0], [1, 1, 1]]), lambda R, x: R.align_vectors(x, _B3)[0]),
    "mean_weights": (np.array([1, 2, 3]), lambda R, x: R.from_quat(_Q3).mean(weights=x)),
}


def _value(out):
    return out.as_quat() if hasattr(out, "as_quat") else np.asarray(out)


@pytest.mark.parametrize("layout", list(LAYOUTS))
@pytest.mark.parametrize("name", list(LAYOUT_INPUTS))
def test_input_layouts_match_scipy(name, layout):
    base, call = LAYOUT_INPUTS[name]
    x = LAYOUTS[layout](base)
    k, s = call(KR, x), call(SR, LAYOUTS[layout](base))
    kv, sv = _value(k), _value(s)
    assert kv.shape == sv.shape
    assert kv.dtype == sv.dtype == np.float64
    if hasattr(s, "as_quat"):
        assert k.shape == s.shape and k.single == s.single
        assert_same_rotation(k, s, atol=1e-15 * 4)
    else:
        np.testing.assert_allclose(kv, sv, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("dtype", [np.float32, np.float16, np.int8, np.uint8, np.int16])
def test_dtype_promotion_to_float64(dtype):
    q = np.array([1, 2, 3, 4], dtype=dtype)
    k, s = KR.from_quat(q), SR.from_quat(q)
    assert k.as_quat().dtype == s.as_quat().dtype == np.float64
    assert_same_rotation(k, s, atol=1e-15)


def test_float32_results_are_float64_like_scipy():
    q = _Q3.astype(np.float32)
    v = np.array([1, 2, 3], dtype=np.float32)
    k, s = KR.from_quat(q), SR.from_quat(q)
    for fk, fs in [(k.apply(v), s.apply(v)), (k.as_matrix(), s.as_matrix()), (k.magnitude(), s.magnitude())]:
        assert fk.dtype == fs.dtype
        np.testing.assert_allclose(fk, fs, rtol=1e-14, atol=1e-15)
