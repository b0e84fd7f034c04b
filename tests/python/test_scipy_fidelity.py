"""Drop-in fidelity with scipy's ``Rotation``: scale invariance of every norm, the
NaN/inf rule, argument validation and exception types as scipy's, no aliasing of the
internal state, pickling. References are scipy or values derived by hand.
"""

from __future__ import annotations

import copy
import pickle
import warnings

import numpy as np
import pytest

from conftest import KR, SR

TINY = 5e-324
MAX = np.finfo(np.float64).max
_R0 = SR.from_rotvec([0.3, -0.7, 1.1])


# ------------------------------------------------------------ scale invariance


@pytest.mark.parametrize("s", [1e-310, 1e-300, 1e-200, 1e200, 1e300])
def test_from_quat_any_scale(s):
    q = np.array([0.1, -0.4, 0.3, 0.8])
    want = q / np.sqrt(np.sum(q * q))  # the unit quaternion, computed at scale 1
    np.testing.assert_allclose(KR.from_quat(q * s).as_quat(), want, rtol=0, atol=2e-10 if s < 1e-300 else 1e-15)


def test_from_quat_smallest_subnormal_is_rotation_by_pi():
    # scipy raises zero-norm here (its squared norm underflows); see CONVENTIONS.md
    np.testing.assert_array_equal(KR.from_quat([TINY, 0, 0, 0]).as_quat(), [1.0, 0, 0, 0])
    np.testing.assert_array_equal(KR.from_quat([0, 0, -TINY, 0]).as_quat(), [0, 0, -1.0, 0])


@pytest.mark.parametrize("s", [1e300, 1e-310, 1e-300, 2.0**-1000])
def test_from_matrix_any_scale(s):
    m = _R0.as_matrix()
    got = KR.from_matrix(m * s).as_rotvec()
    np.testing.assert_allclose(got, _R0.as_rotvec(), atol=1e-12 if s >= 1e-300 else 1e-9)


def test_from_matrix_huge_matches_scipy():
    m = _R0.as_matrix() * 1e300
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = SR.from_matrix(m).as_quat(canonical=True)
    np.testing.assert_allclose(KR.from_matrix(m).as_quat(canonical=True), want, atol=1e-15)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_from_matrix_non_finite_gives_nan(bad):
    m = np.stack([np.eye(3), _R0.as_matrix()])
    m[1, 0, 0] = bad
    q = KR.from_matrix(m).as_quat()
    np.testing.assert_array_equal(q[0], [0, 0, 0, 1.0])
    assert np.isnan(q[1]).all()


def test_apply_largest_double():
    # rotation by pi about z maps x to -x: hand-derived, and scipy's answer
    r = KR.from_quat([0, 0, 1, 0])
    np.testing.assert_array_equal(r.apply([MAX, 0, 0]), [-MAX, 0, 0])
    np.testing.assert_array_equal(r.apply([MAX, 0, 0]), SR.from_quat([0, 0, 1, 0]).apply([MAX, 0, 0]))


@pytest.mark.parametrize("s", [TINY, 1e-310, 1e-300, 1e300, 1e307])
def test_apply_any_scale(s):
    v = np.array([0.3, -1.2, 0.7])
    r = KR.from_rotvec([0.4, 0.5, -0.6])
    want = _scaled(r.apply(v), s)
    got = r.apply(v * s)
    np.testing.assert_allclose(got, want, rtol=1e-15 if s >= 1e-300 else 0, atol=0 if s >= 1e-300 else 4 * TINY)


def _scaled(x, s):
    return x * s


def test_apply_subnormal_matches_scipy():
    r = [0, 0, 1, 1]
    np.testing.assert_array_equal(KR.from_quat(r).apply([TINY, 0, 0]), SR.from_quat(r).apply([TINY, 0, 0]))


def test_align_vectors_tiny_component_matches_scipy():
    a, b = [[1, 1e-310, 0]], [[0, 1, 0]]
    got, _ = KR.align_vectors(a, b)
    want, _ = SR.align_vectors(a, b)
    np.testing.assert_allclose(got.as_matrix(), want.as_matrix(), atol=1e-15)


def test_align_vectors_subnormal_pair():
    # scipy calls these zero length; their directions are x and y: rotation by -pi/2 about z
    got, _ = KR.align_vectors([[1e-310, 0, 0]], [[0, 1e-310, 0]])
    np.testing.assert_allclose(got.as_rotvec(), [0, 0, -np.pi / 2], atol=1e-15)


@pytest.mark.parametrize("s", [1e-310, 1e300])
def test_rotation_between_any_scale(s):
    from kinemath import vec

    q = vec.rotation_between(np.array([1.0, 2, 3]) * s, np.array([-2.0, 0.5, 1]) * s)
    want = vec.rotation_between([1.0, 2, 3], [-2.0, 0.5, 1])
    np.testing.assert_allclose(q.as_quat(), want.as_quat(), atol=1e-15)


# ----------------------------------------------------------- align_vectors


def test_align_single_pair_weights_must_match():
    with pytest.raises(ValueError):
        SR.align_vectors([[1, 0, 0]], [[0, 1, 0]], weights=[1.0, 5.0])
    with pytest.raises(ValueError, match="Expected `weights` to have number of values equal to number of input vectors"):
        KR.align_vectors([[1, 0, 0]], [[0, 1, 0]], weights=[1.0, 5.0])


def test_align_single_nearly_antiparallel_pair_is_exact():
    delta = 1e-9
    b = np.array([[-1.0, 0, 0]])
    a = np.array([[np.cos(delta), np.sin(delta), 0]])  # at angle pi - delta from b
    r, _ = KR.align_vectors(a, b)
    np.testing.assert_allclose(r.apply(b[0]), a[0], atol=4e-16)


def test_align_not_unique_warns_like_scipy():
    a = [[1, 0, 0], [2, 0, 0]]
    b = [[0, 1, 0], [0, 2, 0]]
    with pytest.warns(UserWarning, match="Optimal rotation is not uniquely or poorly defined"):
        SR.align_vectors(a, b)
    with pytest.warns(UserWarning, match="Optimal rotation is not uniquely or poorly defined for the given sets of vectors."):
        KR.align_vectors(a, b)


# ------------------------------------------------------ identity / random


@pytest.mark.parametrize("num, n", [(2.0, 2), (True, 1), (np.int64(3), 3), (2.5, 2), (np.array(2), 2)])
def test_identity_and_random_num_like_scipy(num, n):
    assert SR.identity(num).shape == (n,)
    assert KR.identity(num).shape == (n,)
    assert KR.random(num, rng=0).shape == (n,)


@pytest.mark.parametrize(
    "shape, exc",
    [(2.5, ValueError), (2.0, ValueError), ([2, 3], ValueError), (np.int64(2), ValueError),
     ((2.5,), TypeError), (True, TypeError), ((-1,), ValueError)],
)
def test_identity_and_random_shape_validated_like_scipy(shape, exc):
    for f in (lambda R: R.identity(shape=shape), lambda R: R.random(shape=shape)):
        with pytest.raises(exc):
            f(SR)
        with pytest.raises(exc):
            f(KR)


@pytest.mark.parametrize(
    "call",
    [
        lambda R: R.identity().as_euler(3),
        lambda R: R.random(rng="5"),
        lambda R: R.from_davenport(np.eye(3), None, [0.1, 0.2, 0.3]),
        lambda R: R.identity() ** "2",
        lambda R: R.identity() ** None,
        lambda R: R.identity("2"),
    ],
    ids=["as_euler_int", "random_rng_str", "davenport_order_none", "pow_str", "pow_none", "identity_str"],
)
def test_type_errors_as_scipy(call):
    with pytest.raises(TypeError):
        call(SR)
    with pytest.raises(TypeError):
        call(KR)


def test_pow_array_exponent_errors_as_scipy():
    for bad in (np.array([[2.0]]), np.array([1.0, 2.0])):
        with pytest.raises(ValueError, match="Array exponent must be a scalar"):
            SR.identity() ** bad
        with pytest.raises(ValueError, match="Array exponent must be a scalar"):
            KR.identity() ** bad
    r = KR.from_rotvec([0, 0, 1.0])
    np.testing.assert_allclose((r ** np.array([2.0])).as_rotvec(), [0, 0, 2.0], atol=1e-15)


# ------------------------------------------------------------------ Davenport


_NOT_ORTHOGONAL = [[1.0, 0, 0], [1, 1, 0], [0, 0, 1]]


@pytest.mark.parametrize(
    "axes, angles",
    [
        (np.eye(4, 3), [1.0, 2, 3]),  # 4 axes, 3 angles: the count first
        (np.zeros((0, 3)), [1.0, 2, 3]),
        (np.ones((2, 5, 3)), np.ones((2, 5))),  # N-D axes sets of 5
        (_NOT_ORTHOGONAL, [1.0, 2]),  # the orthogonality before the angles
        (np.stack([np.eye(3), _NOT_ORTHOGONAL]), np.ones((2, 3))),
        (np.stack([np.eye(3)] * 2), np.ones((2, 2))),  # then the angles
    ],
    ids=["4_axes", "no_axes", "nd_5_axes", "not_orthogonal", "nd_not_orthogonal", "angles"],
)
def test_davenport_errors_in_scipys_order(axes, angles):
    with pytest.raises(ValueError) as want:
        SR.from_davenport(axes, "e", angles)
    with pytest.raises(ValueError) as got:
        KR.from_davenport(axes, "e", angles)
    assert str(got.value) == str(want.value)


def test_davenport_nd_axes_match_scipy():
    rng = np.random.default_rng(0)
    axes = SR.from_quat(rng.normal(size=(4, 1, 4))).as_matrix()
    angles = rng.uniform(-1, 1, size=(1, 5, 3))
    want = SR.from_davenport(axes, "e", angles)
    got = KR.from_davenport(axes, "e", angles)
    assert got.shape == (4, 5)
    np.testing.assert_allclose(got.as_quat(canonical=True), want.as_quat(canonical=True), atol=1e-14)
    np.testing.assert_allclose(got.as_davenport(axes, "e"), want.as_davenport(axes, "e"), atol=1e-12)


# ------------------------------------------------------------ messages


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda R: R.from_rotvec([1.0, 2.0]), "Expected `rot_vec` to have shape"),
        (lambda R: R.from_euler("xyz", [1.0, 2.0]), "Expected last dimension of `angles` to match number of sequence axes specified, got 2."),
        (lambda R: R.identity().apply([1.0, 2.0]), r"Expected input of shape \(\.\.\., 3\), got \(2,\)\."),
        (lambda R: R.identity(2).approx_equal(R.identity(0)), "Expected broadcastable shapes in both rotations"),
        (lambda R: R.from_matrix(-np.eye(3)), r"Non-positive determinant \(left-handed or null coordinate frame\) in rotation matrix 0"),
    ],
    ids=["rotvec", "euler", "apply", "approx_equal", "determinant"],
)
def test_messages_as_scipy(call, message):
    with pytest.raises(ValueError, match=message):
        call(SR)
    with pytest.raises(ValueError, match=message):
        call(KR)


# --------------------------------------------------------- container protocol


@pytest.mark.parametrize("cls", ["Rotation", "RigidTransform"])
def test_setitem_on_empty_as_scipy(cls):
    import kinemath
    import scipy.spatial.transform as sst

    for lib in (sst, kinemath):
        C = getattr(lib, cls)
        x = C.identity(0)
        x[np.array([], dtype=int)] = C.identity(0)
        x[[]] = C.identity(1)
        assert len(x) == 0
        with pytest.raises(ValueError):
            x[:] = C.identity(2)
        with pytest.raises(IndexError):
            x[[0]] = C.identity(1)


def test_bool_of_empty_as_scipy():
    from scipy.spatial.transform import RigidTransform as ST

    from kinemath import RigidTransform as KT

    assert bool(SR.identity(0)) and bool(KR.identity(0)) and bool(KR.identity())
    assert not bool(ST.identity(0)) and not bool(KT.identity(0))
    assert bool(ST.identity(2)) and bool(KT.identity(2))
    for T in (ST, KT):
        with pytest.raises(TypeError):
            bool(T.identity())


# ------------------------------------------------------------------ aliasing

_OUTPUTS = {
    "as_quat": lambda r: r.as_quat(),
    "as_quat_canonical": lambda r: r.as_quat(canonical=True),
    "as_quat_scalar_first": lambda r: r.as_quat(scalar_first=True),
    "as_matrix": lambda r: r.as_matrix(),
    "as_rotvec": lambda r: r.as_rotvec(),
    "as_mrp": lambda r: r.as_mrp(),
    "as_euler": lambda r: r.as_euler("xyz"),
    "as_davenport": lambda r: r.as_davenport(np.eye(3), "e"),
    "magnitude": lambda r: r.magnitude(),
    "getstate": lambda r: r.__getstate__()[0],
    "reduce": lambda r: r.__reduce_ex__(2)[2][0],
}


@pytest.mark.parametrize("single", [True, False])
@pytest.mark.parametrize("name", list(_OUTPUTS))
def test_outputs_do_not_alias_state(name, single):
    q = np.array([0.1, -0.2, 0.3, 0.9])
    r = KR.from_quat(q if single else np.stack([q, q]))
    before = r.as_quat().copy()
    out = np.asarray(_OUTPUTS[name](r))
    if out.flags.writeable:
        out[...] = 7.0
    else:
        assert not out.flags.writeable
    np.testing.assert_array_equal(r.as_quat(), before)


def test_constructor_does_not_alias_input():
    q = np.array([0.0, 0, 0, 1.0])
    r = KR.from_quat(q, scalar_first=False)
    q[:] = [1.0, 0, 0, 0]
    np.testing.assert_array_equal(r.as_quat(), [0, 0, 0, 1.0])


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
@pytest.mark.parametrize("single", [True, False])
def test_pickle_every_protocol(protocol, single):
    r = KR.from_rotvec([0.1, 0.2, 0.3] if single else [[0.1, 0.2, 0.3], [0, 0, 1.0]])
    back = pickle.loads(pickle.dumps(r, protocol=protocol))
    assert back.single == r.single and back.shape == r.shape
    np.testing.assert_array_equal(back.as_quat(), r.as_quat())


def test_copy_and_deepcopy_are_independent():
    r = KR.from_rotvec([[0.1, 0.2, 0.3], [0, 0, 1.0]])
    for c in (copy.copy(r), copy.deepcopy(r)):
        c[0] = KR.identity()
        np.testing.assert_allclose(r[0].as_rotvec(), [0.1, 0.2, 0.3], atol=1e-15)


# --------------------------------------------------- align_vectors accuracy


def test_align_sensitivity_two_exact_pairs_matches_scipy():
    a = np.array([[1.0, 0, 0], [0, 1, 0]])
    b = _R0.inv().apply(a)
    _, _, want = SR.align_vectors(a, b, return_sensitivity=True)
    _, _, got = KR.align_vectors(a, b, return_sensitivity=True)
    np.testing.assert_allclose(got, want, rtol=1e-15, atol=1e-15)


def test_align_infinite_weight_agrees_with_huge_weight():
    # scipy's expectation (its test_align_vectors_antiparallel): 1e-12
    dr = SR.random(20, rng=1)
    b = np.array([[-1.0, 0, 0], [0, 1, 0]])
    for d in SR.from_rotvec(dr.as_rotvec() * 1e-4):
        a = np.array([d.apply([1.0, 0, 0]), [0, 1, 0]])
        r_inf, _ = KR.align_vectors(a, b, weights=[np.inf, 1])
        r_big, _ = KR.align_vectors(a, b, weights=[1e10, 1])
        np.testing.assert_allclose(r_inf.as_matrix(), r_big.as_matrix(), atol=1e-12)
