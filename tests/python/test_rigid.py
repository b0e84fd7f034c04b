"""``kinemath.RigidTransform`` against scipy's ``RigidTransform``, mpmath and hand values.

References: scipy 1.17's ``scipy.spatial.transform.RigidTransform`` (``ST``) for every
constructor and method, evaluated on the same random data; mpmath (50 digits) for the
SE(3) exponential and logarithm at tiny angles; ``scipy.linalg.expm(n * logm(M))`` for
powers with exponents that scipy rounds to float32; numpy 4x4 matrix products by hand.
"""

from __future__ import annotations

import copy
import pickle
import warnings

import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import RigidTransform as ST

import kinemath
from conftest import (
    KR,
    SR,
    assert_same_rotation,
    axis_angle_quat,
    random_quats,
    random_vectors,
    unit_quats,
    vectors,
)

KT = kinemath.RigidTransform
SHAPES = [(), (5,), (2, 3)]


def make(shape=(), seed=0, scale=3.0):
    """Quaternions (xyzw) and translations of ``shape`` plus the kinemath and scipy transforms."""
    q = random_quats(shape, seed)
    t = random_vectors(shape, seed + 100, scale=scale)
    k = KT.from_components(t, KR.from_quat(q))
    s = ST.from_components(t, SR.from_quat(q))
    return q, t, k, s


def assert_tf(k, s, atol=1e-13):
    """Same shape, single-ness and 4x4 matrices."""
    assert isinstance(k, KT), type(k)
    assert k.single == s.single, (k.single, s.single)
    assert k.shape == s.shape, (k.shape, s.shape)
    np.testing.assert_allclose(k.as_matrix(), s.as_matrix(), rtol=0, atol=atol)


def homog(q, t):
    """4x4 matrices from quaternions (xyzw) and translations, by the textbook formula."""
    q = np.asarray(q, float)
    t = np.asarray(t, float)
    x, y, z, w = np.moveaxis(q, -1, 0)
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)
    M = np.zeros(q.shape[:-1] + (4, 4))
    M[..., :3, :3] = R
    M[..., :3, 3] = t
    M[..., 3, 3] = 1.0
    return M


# ---------------------------------------------------------------------------------------
# Constructors and conversions vs scipy
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", SHAPES)
def test_from_components_and_matrix_by_hand(shape):
    q, t, k, s = make(shape, 1)
    assert_tf(k, s)
    np.testing.assert_allclose(k.as_matrix(), homog(q, t), rtol=0, atol=1e-14)
    assert k.as_matrix().shape == shape + (4, 4)


@pytest.mark.parametrize("shape", SHAPES)
def test_from_matrix(shape):
    q, t, _, s = make(shape, 2)
    m = s.as_matrix()
    assert_tf(KT.from_matrix(m), ST.from_matrix(m))
    assert_tf(KT(m), ST(m))
    # a slightly non-orthogonal rotation block is orthogonalised as scipy does
    noisy = m.copy()
    noisy[..., :3, :3] += 1e-3 * np.random.default_rng(3).normal(size=shape + (3, 3))
    assert_tf(KT.from_matrix(noisy), ST.from_matrix(noisy), atol=1e-12)
    # integer input is promoted
    e = np.eye(4, dtype=int)
    e[:3, 3] = [1, 2, 3]
    assert_tf(KT.from_matrix(e), ST.from_matrix(e))


@pytest.mark.parametrize("shape", SHAPES)
def test_constructor_normalize_false_and_copy(shape):
    _, _, _, s = make(shape, 4)
    m = s.as_matrix()
    m0 = m.copy()
    for normalize in (True, False):
        for cp in (True, False):
            assert_tf(KT(m, normalize=normalize, copy=cp), ST(m, normalize=normalize, copy=cp))
    np.testing.assert_array_equal(m, m0)


@pytest.mark.parametrize("shape", SHAPES)
def test_from_rotation_and_translation(shape):
    q, t, _, _ = make(shape, 5)
    assert_tf(KT.from_rotation(KR.from_quat(q)), ST.from_rotation(SR.from_quat(q)))
    assert_tf(KT.from_translation(t), ST.from_translation(t))
    np.testing.assert_array_equal(KT.from_translation(t).translation, t)
    np.testing.assert_array_equal(KT.from_rotation(KR.from_quat(q)).translation, np.zeros(shape + (3,)))


@pytest.mark.parametrize("tshape,rshape", [((3,), (5,)), ((5, 3), ()), ((5, 3), (5,)), ((2, 1, 3), (3,)), ((3,), (2, 3))])
def test_from_components_broadcasting(tshape, rshape):
    t = random_vectors(tshape[:-1], 6)
    q = random_quats(rshape, 7)
    assert_tf(KT.from_components(t, KR.from_quat(q)), ST.from_components(t, SR.from_quat(q)))


@pytest.mark.parametrize("shape", SHAPES)
def test_as_components_rotation_translation(shape):
    q, t, k, s = make(shape, 8)
    kt, kr = k.as_components()
    st_, sr = s.as_components()
    np.testing.assert_allclose(kt, st_, rtol=0, atol=1e-15)
    # kinemath documents scipy's quaternion sign choice: compare without the double cover
    np.testing.assert_allclose(kr.as_quat(), sr.as_quat(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(k.rotation.as_quat(), s.rotation.as_quat(), rtol=0, atol=1e-15)
    assert k.rotation.shape == s.rotation.shape and k.rotation.single == s.rotation.single
    np.testing.assert_allclose(k.translation, t, rtol=0, atol=0)
    assert isinstance(k.rotation, KR)


@pytest.mark.parametrize("shape", SHAPES)
def test_exp_coords_vs_scipy(shape):
    rng = np.random.default_rng(9)
    e = np.concatenate([rng.uniform(-1.7, 1.7, shape + (3,)), rng.normal(size=shape + (3,))], -1)
    assert_tf(KT.from_exp_coords(e), ST.from_exp_coords(e))
    _, _, k, s = make(shape, 10)
    np.testing.assert_allclose(k.as_exp_coords(), s.as_exp_coords(), rtol=0, atol=1e-12)
    assert k.as_exp_coords().shape == shape + (6,)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("scalar_first", [False, True])
def test_dual_quat_vs_scipy(shape, scalar_first):
    _, _, k, s = make(shape, 11)
    kd, sd = k.as_dual_quat(scalar_first=scalar_first), s.as_dual_quat(scalar_first=scalar_first)
    assert kd.shape == shape + (8,)
    # same element, not just the same up to (real, dual) -> -(real, dual)
    np.testing.assert_allclose(kd, sd, rtol=0, atol=1e-15)
    assert_tf(KT.from_dual_quat(sd, scalar_first=scalar_first), ST.from_dual_quat(sd, scalar_first=scalar_first))
    # non-unit, non-orthogonal dual quaternions are normalised like scipy
    raw = np.random.default_rng(12).normal(size=shape + (8,))
    assert_tf(KT.from_dual_quat(raw, scalar_first=scalar_first), ST.from_dual_quat(raw, scalar_first=scalar_first),
              atol=1e-12)


def test_dual_quat_by_hand():
    # pure translation t: real = 1, dual = (t / 2, 0)
    d = KT.from_translation([2.0, -4.0, 6.0]).as_dual_quat()
    np.testing.assert_array_equal(d, [0, 0, 0, 1, 1, -2, 3, 0])
    d = KT.from_translation([2.0, -4.0, 6.0]).as_dual_quat(scalar_first=True)
    np.testing.assert_array_equal(d, [1, 0, 0, 0, 0, 1, -2, 3])
    # 90 deg about z, then translate by (1, 0, 0): dual = (t, 0) q / 2
    c = np.sqrt(0.5)
    T = KT.from_components([1.0, 0, 0], KR.from_quat([0, 0, c, c]))
    # i (c k + c) / 2 = (c i - c j) / 2
    np.testing.assert_allclose(T.as_dual_quat(), [0, 0, c, c, c / 2, -c / 2, 0, 0], rtol=0, atol=1e-16)
    # real = 90 deg about x = c + c i, t = 2 k: dual = k (c + c i) = c j + c k
    T2 = KT.from_dual_quat([c, c, 0, 0, 0, 0, c, c], scalar_first=True)
    np.testing.assert_allclose(T2.as_matrix(), [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 2], [0, 0, 0, 1]], atol=1e-15)


@pytest.mark.parametrize("shape", SHAPES)
def test_dual_quat_round_trip(shape):
    _, _, k, _ = make(shape, 13)
    for sf in (False, True):
        back = KT.from_dual_quat(k.as_dual_quat(scalar_first=sf), scalar_first=sf)
        np.testing.assert_allclose(back.as_matrix(), k.as_matrix(), rtol=0, atol=1e-14)
    d = k.as_dual_quat()
    d_sf = k.as_dual_quat(scalar_first=True)
    np.testing.assert_array_equal(d_sf[..., [1, 2, 3, 0, 5, 6, 7, 4]], d)


def test_identity():
    for args, kw in [((), {}), ((3,), {}), ((0,), {}), ((), {"shape": (2, 3)}), ((), {"shape": 4}), ((None,), {"shape": ()})]:
        k, s = KT.identity(*args, **kw), ST.identity(*args, **kw)
        assert_tf(k, s, atol=0)
    with pytest.raises(ValueError):
        ST.identity(2, shape=(2,))
    with pytest.raises(ValueError, match=r"^Only one of `num` and `shape` can be specified\.$"):
        KT.identity(2, shape=(2,))


def test_concatenate():
    _, _, k1, s1 = make((), 14)
    _, _, k2, s2 = make((3,), 15)
    _, _, k3, s3 = make((2,), 16)
    assert_tf(KT.concatenate([k1, k2, k3]), ST.concatenate([s1, s2, s3]))
    assert_tf(KT.concatenate([k1]), ST.concatenate([s1]))
    assert_tf(KT.concatenate(k2), ST.concatenate(s2))
    with pytest.raises(TypeError):
        ST.concatenate([s1, 3])
    with pytest.raises(TypeError, match=r"^input must contain RigidTransform objects only$"):
        KT.concatenate([k1, 3])


# ---------------------------------------------------------------------------------------
# Operations vs scipy
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("tshape,vshape", [((), ()), ((), (7,)), ((5,), ()), ((5,), (5,)), ((2, 3), (2, 3)),
                                           ((2, 3), ()), ((2, 3), (3,)), ((5,), (4, 5))])
@pytest.mark.parametrize("inverse", [False, True])
def test_apply_vs_scipy(tshape, vshape, inverse):
    _, _, k, s = make(tshape, 17)
    v = random_vectors(vshape, 18)
    kv, sv = k.apply(v, inverse=inverse), s.apply(v, inverse=inverse)
    assert kv.shape == sv.shape, (kv.shape, sv.shape)
    np.testing.assert_allclose(kv, sv, rtol=0, atol=1e-13)


def test_apply_by_hand():
    T = KT.from_components([1.0, 2.0, 3.0], KR.from_quat([0, 0, np.sqrt(0.5), np.sqrt(0.5)]))
    np.testing.assert_allclose(T.apply([1.0, 0, 0]), [1, 3, 3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(T.apply([1.0, 3, 3], inverse=True), [1, 0, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(T.apply([[0, 0, 0], [0, 0, 1]]), [[1, 2, 3], [1, 2, 4]], rtol=0, atol=1e-15)
    assert KT.identity().apply([1, 2, 3]).dtype == np.float64


@pytest.mark.parametrize("ashape,bshape", [((), ()), ((), (5,)), ((5,), ()), ((5,), (5,)), ((2, 3), (2, 3)),
                                           ((2, 1), (1, 3)), ((3,), (2, 3))])
def test_compose_vs_scipy(ashape, bshape):
    _, _, ka, sa = make(ashape, 19)
    _, _, kb, sb = make(bshape, 20)
    assert_tf(ka * kb, sa * sb)
    np.testing.assert_allclose((ka * kb).as_matrix(), ka.as_matrix() @ kb.as_matrix(), rtol=0, atol=1e-13)


@pytest.mark.parametrize("shape", SHAPES)
def test_inv_vs_scipy(shape):
    _, _, k, s = make(shape, 21)
    assert_tf(k.inv(), s.inv())
    np.testing.assert_allclose(k.inv().as_matrix(), np.linalg.inv(k.as_matrix()), rtol=0, atol=1e-13)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("n", [0, 1, -1, 2, -2, 3, 0.5, 0.375, 2.5, -1.25])
def test_pow_vs_scipy(shape, n):
    # exponents that are exact in float32 (scipy rounds n to float32 internally)
    _, _, k, s = make(shape, 22)
    assert_tf(k ** n, s ** n, atol=1e-12)


def _expm_logm_power(M, n):
    L = scipy.linalg.logm(M)
    return np.real(scipy.linalg.expm(n * np.real(L)))


@pytest.mark.parametrize("n", [0.1, 1 / 3, -0.7, 0.999, 1.0001, 1e-8, 2.2])
def test_pow_vs_expm_logm(n):
    rng = np.random.default_rng(23)
    axes = rng.normal(size=(6, 3))
    angles = rng.uniform(0.01, 3.0, 6)  # principal logarithm well away from pi
    q = axis_angle_quat(axes, angles)
    t = rng.normal(size=(6, 3)) * 2
    k = KT.from_components(t, KR.from_quat(q))
    kp = k ** n
    for i in range(6):
        ref = _expm_logm_power(homog(q[i], t[i]), n)
        np.testing.assert_allclose(kp[i].as_matrix(), ref, rtol=0, atol=1e-11)


def test_pow_integer_is_repeated_product():
    _, _, k, _ = make((4,), 24)
    np.testing.assert_allclose((k ** 3).as_matrix(), (k * k * k).as_matrix(), rtol=0, atol=1e-13)
    np.testing.assert_allclose((k ** -2).as_matrix(), (k.inv() * k.inv()).as_matrix(), rtol=0, atol=1e-13)
    np.testing.assert_array_equal((k ** 0).as_matrix(), np.broadcast_to(np.eye(4), (4, 4, 4)))
    half = k ** 0.5
    np.testing.assert_allclose((half * half).as_matrix(), k.as_matrix(), rtol=0, atol=1e-13)


@pytest.mark.parametrize("shape", [(5,), (2, 3)])
def test_mean_vs_scipy(shape):
    _, _, k, s = make(shape, 25)
    assert_tf(k.mean(), s.mean())
    w = np.random.default_rng(26).uniform(0.1, 2, shape)
    assert_tf(k.mean(weights=w), s.mean(weights=w))
    if len(shape) == 2:
        for axis in (0, 1, -1, (0, 1)):
            assert_tf(k.mean(axis=axis), s.mean(axis=axis))
            assert_tf(k.mean(weights=w, axis=axis), s.mean(weights=w, axis=axis))


@pytest.mark.parametrize("shape,axis", [((2, 3), -1), ((2, 4), -1), ((5,), -1), ((2, 3), -2), ((2, 4), (-1,)),
                                        ((2, 4), (0, -1)), ((2, 4, 2), -2)])
def test_mean_negative_axis_vs_scipy(shape, axis):
    _, t, k, s = make(shape, 46)
    ref = s.mean(axis=axis)
    assert_tf(k.mean(axis=axis), ref)
    # translation part by hand: the mean over the transform axes, never over x, y, z
    ax = (axis,) if isinstance(axis, int) else axis
    ax = tuple(a % len(shape) for a in ax)
    np.testing.assert_allclose(k.mean(axis=axis).translation, t.mean(axis=ax), rtol=0, atol=1e-14)
    w = np.random.default_rng(47).uniform(0.1, 2, shape)
    assert_tf(k.mean(weights=w, axis=axis), s.mean(weights=w, axis=axis))


def test_mean_many_groups_vs_scipy():
    # 300 means of 7 transforms each: the core's groups run in parallel
    _, t, k, s = make((300, 7), 49, scale=1e3)
    w = np.random.default_rng(50).uniform(0.0, 3, (300, 7))
    assert_tf(k.mean(axis=1), s.mean(axis=1), atol=1e-10)
    assert_tf(k.mean(weights=w, axis=1), s.mean(weights=w, axis=1), atol=1e-10)
    np.testing.assert_allclose(k.mean(weights=w, axis=1).translation,
                               np.sum(w[..., None] * t, axis=1) / np.sum(w, axis=1)[:, None], rtol=1e-15, atol=1e-12)


def test_mean_axis_errors_as_scipy():
    _, _, k, s = make((3,), 51)
    _both_raise_matching(ValueError, lambda: k.mean(axis=1), lambda: s.mean(axis=1),
                         r"^axis \(1,\) is out of bounds for transform with shape \(3,\)\.$")
    _both_raise_matching(ValueError, lambda: k.mean(axis=1.5), lambda: s.mean(axis=1.5),
                         r"^`axis` must be None, int, or tuple of ints\.$")


def test_mean_single_vs_scipy():
    _, _, k, s = make((), 27)
    assert_tf(k.mean(), s.mean())


# ---------------------------------------------------------------------------------------
# Container protocol, pickling, repr
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("idx", [0, -1, slice(1, 4), slice(None, None, -2), [0, 2, 2], np.array([4, 0]),
                                 np.array([True, False, True, False, True])])
def test_getitem_vs_scipy(idx):
    _, _, k, s = make((5,), 28)
    assert_tf(k[idx], s[idx])


# scipy documents a single (1-D style) indexer; tuples are interpreted differently by
# scipy (as an index list along axis 0) and kinemath (numpy multi-axis), so not compared.
@pytest.mark.parametrize("idx", [0, 1, -2, slice(0, 1), [1, 0], np.array([1]), np.array([True, False])])
def test_getitem_2d_vs_scipy(idx):
    _, _, k, s = make((2, 3), 29)
    assert_tf(k[idx], s[idx])


def test_setitem_vs_scipy():
    _, _, k, s = make((5,), 30)
    _, _, k2, s2 = make((2,), 31)
    _, _, k1, s1 = make((), 32)
    k[1:3] = k2
    s[1:3] = s2
    k[4] = k1
    s[4] = s1
    assert_tf(k, s)
    k[[0, 3]] = k1  # one transform into several places
    s[[0, 3]] = s1
    assert_tf(k, s)
    k[np.array([True, False, False, False, True])] = k2
    s[np.array([True, False, False, False, True])] = s2
    assert_tf(k, s)
    # the assigned value is copied, not aliased
    _, _, k3, _ = make((2,), 33)
    before = k.as_matrix().copy()
    k2[0] = k3[0]
    np.testing.assert_array_equal(k.as_matrix(), before)


def test_single_shape_len_iter():
    for shape in SHAPES:
        _, _, k, s = make(shape, 34)
        assert k.single == s.single and k.shape == s.shape
        if shape:
            assert len(k) == len(s) == shape[0]
            items_k, items_s = list(k), list(s)
            assert len(items_k) == len(items_s)
            for a, b in zip(items_k, items_s):
                assert_tf(a, b)
        else:
            with pytest.raises(TypeError):
                len(k)
            with pytest.raises(TypeError):
                list(k)
            with pytest.raises(TypeError):
                list(s)
            with pytest.raises(TypeError):
                k[0]
    assert KT.identity(0).shape == ST.identity(0).shape == (0,)
    assert len(KT.identity(0)) == 0
    # (bool() is not compared: scipy's comes from __len__, TypeError for a single transform)


@pytest.mark.parametrize("shape", SHAPES)
def test_pickle_copy(shape):
    _, _, k, _ = make(shape, 35)
    for back in (pickle.loads(pickle.dumps(k)), copy.copy(k), copy.deepcopy(k)):
        assert isinstance(back, KT)
        assert back.shape == k.shape and back.single == k.single
        np.testing.assert_array_equal(back.as_matrix(), k.as_matrix())
    if shape:
        c = copy.copy(k)
        c[0] = KT.identity()
        assert not np.allclose(k[0].as_matrix(), np.eye(4))


def test_repr_vs_scipy():
    for make_tf in (lambda m: m.identity(), lambda m: m.identity(2), lambda m: m.from_translation([1.5, -2, 3]),
                    lambda m: m.from_translation([[1, 2, 3], [4, 5, 6.25]])):
        assert repr(make_tf(KT)) == repr(make_tf(ST))
    _, _, k, _ = make((2,), 36)
    back = eval(repr(k), {"RigidTransform": KT, "array": np.array})
    np.testing.assert_allclose(back.as_matrix(), k.as_matrix(), rtol=0, atol=1e-7)


# ---------------------------------------------------------------------------------------
# Rotation operands (kinemath extension)
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("tshape,rshape", [((), ()), ((5,), ()), ((), (5,)), ((5,), (5,)), ((2, 3), (3,))])
def test_compose_with_rotation(tshape, rshape):
    _, _, k, s = make(tshape, 37)
    q = random_quats(rshape, 38)
    kr, sr = KR.from_quat(q), SR.from_quat(q)
    assert_tf(k * kr, s * ST.from_rotation(sr))
    assert_tf(kr * k, ST.from_rotation(sr) * s)
    assert isinstance(kr * k, KT) and isinstance(k * kr, KT)


def test_scipy_rotation_operand_not_implemented():
    # the scipy behaviour the extension departs from, kept as a record
    _, _, _, s = make((), 39)
    assert s.__mul__(SR.identity()) is NotImplemented


# ---------------------------------------------------------------------------------------
# Group laws (hypothesis)
# ---------------------------------------------------------------------------------------


@st.composite
def transforms(draw):
    return KT.from_components(draw(vectors(10.0)), KR.from_quat(draw(unit_quats())))


@given(transforms())
def test_law_inverse(T):
    np.testing.assert_allclose((T * T.inv()).as_matrix(), np.eye(4), rtol=0, atol=1e-13)
    np.testing.assert_allclose((T.inv() * T).as_matrix(), np.eye(4), rtol=0, atol=1e-13)


@given(transforms(), transforms(), transforms())
def test_law_associative(A, B, C):
    np.testing.assert_allclose(((A * B) * C).as_matrix(), (A * (B * C)).as_matrix(), rtol=0, atol=1e-12)


@given(transforms(), transforms(), vectors(10.0))
def test_law_apply_composition(A, B, x):
    np.testing.assert_allclose((A * B).apply(x), A.apply(B.apply(x)), rtol=0, atol=1e-12)


@given(transforms(), vectors(10.0))
def test_law_apply_inverse(T, x):
    np.testing.assert_allclose(T.apply(T.apply(x), inverse=True), x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(T.inv().apply(x), T.apply(x, inverse=True), rtol=0, atol=1e-13)


@given(transforms())
def test_law_matches_scipy_matrix(T):
    s = ST.from_matrix(homog(T._tf[:4], T._tf[4:]))
    np.testing.assert_allclose(T.as_matrix(), s.as_matrix(), rtol=0, atol=1e-14)
    ke, se = T.as_exp_coords(), s.as_exp_coords()
    if np.linalg.norm(se[:3]) < np.pi - 1e-6:
        np.testing.assert_allclose(ke, se, rtol=0, atol=1e-9)
    else:  # at angle pi the rotation vector's sign is arbitrary; both must give T back
        np.testing.assert_allclose(KT.from_exp_coords(ke).as_matrix(), T.as_matrix(), rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------
# Exponential coordinates: hand derivation in mpmath
# ---------------------------------------------------------------------------------------

mpmath.mp.dps = 50


def _mp_skew(r):
    return mpmath.matrix([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def mp_exp(e):
    """exp of the twist [r, v]: R = I + sin(th)/th K + (1-cos th)/th^2 K^2, t = V v with
    V = I + (1-cos th)/th^2 K + (th - sin th)/th^3 K^2 (K = [r]x), in 50 digits."""
    r = [mpmath.mpf(float(x)) for x in e[:3]]
    v = mpmath.matrix([mpmath.mpf(float(x)) for x in e[3:]])
    th = mpmath.sqrt(sum(x * x for x in r))
    K = _mp_skew(r)
    K2 = K * K
    eye = mpmath.eye(3)
    if th == 0:
        R, V = eye, eye
    else:
        R = eye + (mpmath.sin(th) / th) * K + ((1 - mpmath.cos(th)) / th**2) * K2
        V = eye + ((1 - mpmath.cos(th)) / th**2) * K + ((th - mpmath.sin(th)) / th**3) * K2
    t = V * v
    M = np.eye(4)
    for i in range(3):
        for j in range(3):
            M[i, j] = float(R[i, j])
        M[i, 3] = float(t[i])
    return M


def mp_log(q, t):
    """Exponential coordinates of (q, t) from the float quaternion and translation:
    r = 2 atan2(|u|, w) u / |u| (w >= 0), v = V^-1 t with
    V^-1 = I - K/2 + (1 - (th/2) cot(th/2)) / th^2 K^2."""
    qm = [mpmath.mpf(float(x)) for x in q]
    if qm[3] < 0:
        qm = [-x for x in qm]
    u = qm[:3]
    nu = mpmath.sqrt(sum(x * x for x in u))
    if nu == 0:
        r = [mpmath.mpf(0)] * 3
    else:
        th = 2 * mpmath.atan2(nu, qm[3])
        r = [th * x / nu for x in u]
    th = mpmath.sqrt(sum(x * x for x in r))
    K = _mp_skew(r)
    tm = mpmath.matrix([mpmath.mpf(float(x)) for x in t])
    if th == 0:
        v = tm
    else:
        c = (1 - (th / 2) * mpmath.cot(th / 2)) / th**2
        v = (mpmath.eye(3) - K / 2 + c * K * K) * tm
    return np.array([float(x) for x in r] + [float(v[i]) for i in range(3)])


EXP_CASES = [
    [0, 0, 0, 1, 2, 3],
    [1e-9, 0, 0, 1, 2, 3],
    [0, -1e-9, 0, 1, 2, 3],
    [3e-10, -4e-10, 1.2e-10, -5, 0.5, 2],
    [1e-300, 0, 0, 1, 1, 1],
    [1e-5, 2e-5, -1e-5, 3, -1, 0.5],
    [0.3, -0.2, 0.1, 1, 2, 3],
    [1.0, 2.0, -0.5, -2, 1, 4],
    [0, 0, 3.0, 1, 2, 3],
    [2.0, -2.0, 1.0, 0.1, 0.2, 0.3],
]


@pytest.mark.parametrize("e", EXP_CASES)
def test_from_exp_coords_vs_mpmath(e):
    e = np.array(e, dtype=float)
    ref = mp_exp(e)
    got = KT.from_exp_coords(e).as_matrix()
    np.testing.assert_allclose(got, ref, rtol=0, atol=4e-15 * max(1.0, np.abs(e[3:]).max()))


@pytest.mark.parametrize("e", EXP_CASES)
def test_as_exp_coords_vs_mpmath_and_round_trip(e):
    e = np.array(e, dtype=float)
    T = KT.from_exp_coords(e)
    q, t = T._tf[:4], T._tf[4:]
    ref = mp_log(q, t)
    got = T.as_exp_coords()
    th = np.linalg.norm(ref[:3])
    # rotvec: relative to its norm (tiny angles must keep their digits)
    np.testing.assert_allclose(got[:3], ref[:3], rtol=0, atol=1e-14 * max(th, 1e-300) + 1e-320)
    np.testing.assert_allclose(got[3:], ref[3:], rtol=0, atol=1e-14 * np.abs(ref[3:]).max())
    if np.linalg.norm(e[:3]) < np.pi:
        np.testing.assert_allclose(got[:3], e[:3], rtol=0, atol=1e-14 * max(np.linalg.norm(e[:3]), 1e-300) + 1e-320)
        np.testing.assert_allclose(got[3:], e[3:], rtol=0, atol=1e-14 * np.abs(e[3:]).max())


def test_exp_coords_angle_zero_is_pure_translation():
    T = KT.from_exp_coords([0, 0, 0, 1.5, -2, 3])
    np.testing.assert_array_equal(T.as_matrix(), [[1, 0, 0, 1.5], [0, 1, 0, -2], [0, 0, 1, 3], [0, 0, 0, 1]])
    np.testing.assert_array_equal(KT.from_translation([1.5, -2, 3]).as_exp_coords(), [0, 0, 0, 1.5, -2, 3])


def test_exp_coords_tiny_angle_first_order_by_hand():
    # for |r| = 1e-9: t = v + r x v / 2 + O(|r|^2 |v|), and the rotvec comes back exactly
    r = np.array([1e-9, -2e-9, 0.5e-9])
    v = np.array([1.0, 2.0, 3.0])
    T = KT.from_exp_coords(np.concatenate([r, v]))
    np.testing.assert_allclose(T.translation, v + np.cross(r, v) / 2, rtol=0, atol=1e-17 * 10)
    np.testing.assert_allclose(T.as_exp_coords()[:3], r, rtol=1e-14, atol=0)


# ---------------------------------------------------------------------------------------
# Bad input vs scipy
# ---------------------------------------------------------------------------------------


def _both_raise(exc, fk, fs, match=None):
    with pytest.raises(exc):
        fs()
    with pytest.raises(exc, match=match):
        fk()


BAD_MATRICES = [
    (np.eye(3), r"^Expected `matrix` to have shape \(\.\.\., 4, 4\), got \("),
    (np.ones((4, 3)), r"^Expected `matrix` to have shape \(\.\.\., 4, 4\), got \("),
    (np.ones((2, 4, 5)), r"^Expected `matrix` to have shape \(\.\.\., 4, 4\), got \("),
    (np.diag([-1.0, 1, 1, 1]), r"^Non-positive determinant \(left-handed or null coordinate frame\) in rotation matrix 0: "),
    (np.diag([0.0, 1, 1, 1]), r"^Non-positive determinant \(left-handed or null coordinate frame\) in rotation matrix 0: "),
]


@pytest.mark.parametrize("m,match", BAD_MATRICES)
def test_bad_matrix(m, match):
    _both_raise(ValueError, lambda: KT.from_matrix(m), lambda: ST.from_matrix(m), match)
    _both_raise(ValueError, lambda: KT(m), lambda: ST(m), match)


@pytest.mark.parametrize("row", [[1, 0, 0, 1], [0, 0, 0, 2], [0, 0, 1e-12, 1], [0, 0, 0, 0]])
@pytest.mark.parametrize("normalize", [True, False])
def test_bad_last_row(row, normalize):
    m = np.tile(np.eye(4), (3, 1, 1))
    m[1, 3] = row
    _both_raise(ValueError, lambda: KT(m, normalize=normalize), lambda: ST(m, normalize=normalize),
                r"^Expected last row of transformation matrix ")


def test_bad_shapes():
    _both_raise(ValueError, lambda: KT.from_translation([1, 2]), lambda: ST.from_translation([1, 2]),
                r"^Expected `translation` to have shape \(\.\.\., 3\), got \(2,\)\.$")
    _both_raise(ValueError, lambda: KT.from_translation(1.0), lambda: ST.from_translation(1.0),
                r"^Expected `translation` to have shape \(\.\.\., 3\), got \(\)\.$")
    _both_raise(ValueError, lambda: KT.from_exp_coords([1, 2, 3, 4, 5]), lambda: ST.from_exp_coords([1, 2, 3, 4, 5]),
                r"^Expected `exp_coords` to have shape \(\.\.\., 6\), got \(5,\)\.$")
    _both_raise(ValueError, lambda: KT.from_dual_quat(np.ones(7)), lambda: ST.from_dual_quat(np.ones(7)),
                r"^Expected `dual_quat` to have shape .*, got \(7,\)\.$")
    _both_raise(ValueError, lambda: KT.identity().apply([1, 2]), lambda: ST.identity().apply([1, 2]),
                r"^Expected vector to have shape .*, got \(2,\)\.$")
    _both_raise(ValueError, lambda: KT.identity(3).apply(np.zeros((4, 3))), lambda: ST.identity(3).apply(np.zeros((4, 3))),
                r"^operands could not be broadcast together")
    _both_raise(ValueError, lambda: KT.identity(3) * KT.identity(4), lambda: ST.identity(3) * ST.identity(4),
                r"^Cannot broadcast \(3,\) transforms in first to \(4,\) transforms in second object\.$")
    _both_raise(ValueError, lambda: KT.from_components(np.zeros((3, 3)), KR.identity(4)),
                lambda: ST.from_components(np.zeros((3, 3)), SR.identity(4)), r"^Cannot broadcast ")
    _both_raise(ValueError, lambda: KT.identity(3).mean(weights=[1, -1, 1]),
                lambda: ST.identity(3).mean(weights=np.array([1, -1, 1])), r"^`weights` must be non-negative\.$")


_NOT_A_ROTATION = r"^Expected `rotation` to be a `Rotation` instance, got <class 'numpy\.ndarray'>\.$"


def test_bad_types():
    k, s = KT.identity(), ST.identity()
    for other in (2, 2.5, "x", None, [1, 2, 3]):
        _both_raise(TypeError, lambda: k * other, lambda: s * other)
        _both_raise(TypeError, lambda: other * k, lambda: other * s)
    assert k.__mul__(3) is NotImplemented
    _both_raise(TypeError, lambda: KT.from_rotation(np.eye(3)), lambda: ST.from_rotation(np.eye(3)), _NOT_A_ROTATION)
    _both_raise(TypeError, lambda: KT.from_components([1, 2, 3], np.eye(3)),
                lambda: ST.from_components([1, 2, 3], np.eye(3)), _NOT_A_ROTATION)
    k3, s3 = KT.identity(3), ST.identity(3)

    def set_k():
        k3[0] = 3

    def set_s():
        s3[0] = 3

    _both_raise(TypeError, set_k, set_s, r"^value must be a RigidTransform object$")
    _both_raise(TypeError, lambda: k[0], lambda: s[0], r"^Single transform is not subscriptable\.$")


def test_complex_input_rejected():
    with pytest.raises((ValueError, TypeError)):
        KT.from_translation(np.array([1, 2, 3], dtype=complex))


# ---------------------------------------------------------------------------------------
# NaN and input immutability
# ---------------------------------------------------------------------------------------


def test_nan_translation_propagates():
    q = random_quats(3, 40)
    t = random_vectors(3, 41)
    t[1, 0] = np.nan
    T = KT.from_components(t, KR.from_quat(q))
    out = T.apply(np.ones((3, 3)))
    assert np.isnan(out[1, 0]) and np.all(np.isfinite(out[[0, 2]]))
    np.testing.assert_allclose(out[[0, 2]], ST.from_components(t[[0, 2]], SR.from_quat(q[[0, 2]])).apply(np.ones((2, 3))),
                               atol=1e-14)


def test_nan_rotation_block_propagates():
    m = homog(random_quats(3, 42), random_vectors(3, 43))
    m[1, 0, 0] = np.nan
    T = KT.from_matrix(m)
    out = T.as_matrix()
    assert np.all(np.isnan(out[1, :3, :3]))
    np.testing.assert_allclose(out[[0, 2]], m[[0, 2]], atol=1e-14)


def test_nan_exp_coords_and_vectors_propagate():
    e = np.array([[0.1, 0.2, 0.3, 1, 2, 3], [np.nan, 0, 0, 1, 2, 3], [0, 0, 0, np.nan, 0, 0]])
    T = KT.from_exp_coords(e)
    m = T.as_matrix()
    assert np.all(np.isfinite(m[0]))
    assert np.all(np.isnan(m[1, :3, :3]))
    assert np.isnan(m[2, 0, 3]) and np.all(np.isfinite(m[2, :3, :3]))
    v = np.array([[1, 2, 3], [np.nan, 0, 0]], dtype=float)
    out = KT.from_translation([1, 1, 1]).apply(v)
    assert np.isnan(out[1, 0]) and np.all(np.isfinite(out[0]))


def test_inputs_not_mutated():
    q, t, _, s = make((4,), 44)
    m = s.as_matrix()
    e = s.as_exp_coords()
    d = s.as_dual_quat()
    v = random_vectors(4, 45)
    arrays = [q, t, m, e, d, v]
    saved = [a.copy() for a in arrays]
    r = KR.from_quat(q)
    k = KT.from_components(t, r)
    KT.from_matrix(m)
    KT(m, normalize=False, copy=False)
    KT.from_translation(t)
    KT.from_exp_coords(e)
    KT.from_dual_quat(d)
    KT.from_dual_quat(d, scalar_first=True)
    k.apply(v)
    k.apply(v, inverse=True)
    k.mean(weights=np.ones(4))
    for a, b in zip(arrays, saved):
        np.testing.assert_array_equal(a, b)
    # the transform owns its data: changing the inputs afterwards does not change it
    before = k.as_matrix().copy()
    t[:] = 0
    np.testing.assert_array_equal(k.as_matrix(), before)
    r0 = r.as_quat().copy()
    k.rotation  # noqa: B018
    np.testing.assert_array_equal(r.as_quat(), r0)
    assert_same_rotation(k.rotation, r, atol=1e-15)


# ------------------------------------------------ drop-in fidelity: ownership, signs, scale


def _both_raise_matching(exc, fk, fs, match):
    """kinemath and scipy raise ``exc``, both messages matching ``match`` (if given)."""
    with pytest.raises(exc, match=match):
        fs()
    with pytest.raises(exc, match=match):
        fk()



def _mutate(a):
    a[...] = 99.0


@pytest.mark.parametrize("shape", SHAPES)
def test_returned_arrays_do_not_alias_the_transform(shape):
    _, t, k, s = make(shape, 60)
    before = k.as_matrix()
    outputs = [
        k.translation,
        k.as_components()[0],
        k.as_matrix(),
        k.as_exp_coords(),
        k.as_dual_quat(),
        k.as_dual_quat(scalar_first=True),
        k.__reduce__()[1][0],
    ]
    for out in outputs:
        _mutate(out)
    rot, rot2 = k.rotation, k.as_components()[1]
    if shape:
        rot[0] = KR.from_rotvec([1.0, 0, 0])
        rot2[0] = KR.from_rotvec([0, 1.0, 0])
    np.testing.assert_array_equal(k.as_matrix(), before)
    # scipy's translation is a copy too
    st_ = s.translation
    _mutate(st_)
    np.testing.assert_allclose(s.translation, t, atol=1e-15)


def test_translation_copy_single_by_hand():
    T = KT.from_translation([1, 2, 3])
    T.translation[0] = 99
    tr, _ = T.as_components()
    tr[1] = 99
    np.testing.assert_array_equal(T.apply([0, 0, 0]), [1, 2, 3])


def test_copy_false_shares_the_callers_matrix_like_scipy():
    for m_k, m_s in ((np.eye(4), np.eye(4)), (np.tile(np.eye(4), (2, 1, 1)), np.tile(np.eye(4), (2, 1, 1)))):
        k, s = KT(m_k, normalize=False, copy=False), ST(m_s, normalize=False, copy=False)
        assert isinstance(k, KT)
        m_k[..., 0, 3] = 5.0
        m_s[..., 0, 3] = 5.0
        m_k[..., 0, 0] = 2.0
        m_s[..., 0, 0] = 2.0
        np.testing.assert_array_equal(k.as_matrix(), s.as_matrix())
        np.testing.assert_array_equal(k.translation, s.translation)
        v = np.array([1.0, 2.0, 3.0])
        np.testing.assert_array_equal(k.apply(v), s.apply(v))
        # results of operations and copies are ordinary, independent transforms
        c = copy.copy(k)
        inv = k.inv()
        m_k[..., 0, 3] = 7.0
        assert type(c) is KT and type(inv) is KT
        assert np.all(c.translation[..., 0] == 5.0)
        back = pickle.loads(pickle.dumps(k))
        assert np.all(back.translation[..., 0] == 7.0)
    # copy=True, or normalize=True, copies (scipy: normalize always copies)
    for kw in ({"normalize": False, "copy": True}, {"normalize": True, "copy": False}):
        m = np.eye(4)
        k = KT(m, **kw)
        m[0, 3] = 5.0
        assert k.translation[0] == 0.0
    # a shared-matrix transform can be written through, like scipy's
    m_k, m_s = np.tile(np.eye(4), (3, 1, 1)), np.tile(np.eye(4), (3, 1, 1))
    k, s = KT(m_k, normalize=False, copy=False), ST(m_s, normalize=False, copy=False)
    k[1] = KT.from_translation([1, 2, 3])
    s[1] = ST.from_translation([1, 2, 3])
    np.testing.assert_array_equal(m_k, m_s)


def test_dual_quat_sign_matches_scipy_on_10000_random_transforms():
    rng = np.random.default_rng(61)
    q = rng.normal(size=(10_000, 4))
    t = rng.normal(size=(10_000, 3)) * 5
    k = KT.from_components(t, KR.from_quat(q))
    s = ST.from_components(t, SR.from_quat(q))
    kd, sd = k.as_dual_quat(), s.as_dual_quat()
    # element for element, not only up to the sign of the pair
    np.testing.assert_allclose(kd, sd, rtol=0, atol=1e-14)
    np.testing.assert_allclose(k.rotation.as_quat(), s.rotation.as_quat(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(k.as_dual_quat(scalar_first=True), s.as_dual_quat(scalar_first=True), rtol=0, atol=1e-14)


def test_dual_quat_sign_angle_pi_identity_and_exact_ties():
    c = np.sqrt(0.5)
    quats = [
        [0, 0, 0, 1], [0, 0, 0, -1],  # identity, both signs
        [1, 0, 0, 0], [-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 0],  # pi about the axes
        [c, c, 0, 0], [-c, -c, 0, 0], [c, -c, 0, 0], [0, -c, c, 0], [-c, 0, -c, 0],  # pi, diagonal axes
        [c, 0, 0, c], [-c, 0, 0, c], [0, -c, 0, c], [0, 0, c, -c],  # pi/2: |x| = |w| ties
        [0.5, 0.5, 0.5, 0.5], [-0.5, 0.5, -0.5, 0.5], [0.5, -0.5, 0.5, -0.5],  # four-way ties
    ]
    n = np.array([1.0, -2.0, 3.0]) / np.sqrt(14.0)
    generic_pi = [[*n, 0.0], [*-n, 0.0], [n[2], n[0], n[1], 0.0], [0.0, 1e-9, -1.0, 0.0]]
    for q in generic_pi:  # angle pi (w = 0), no ties: every constructor agrees
        k = KT.from_components([1.0, -2.0, 3.0], KR.from_quat(q))
        s = ST.from_components([1.0, -2.0, 3.0], SR.from_quat(q))
        np.testing.assert_allclose(k.as_dual_quat(), s.as_dual_quat(), rtol=0, atol=1e-15, err_msg=str(q))
    for q in quats:
        # scipy builds the matrix from the quaternion and derives the sign from it (at ties
        # within rounding its constructors differ among themselves: from_rotation is the
        # one that forms the matrix as Rotation.as_matrix does)
        k = KT.from_rotation(KR.from_quat(q))
        s = ST.from_rotation(SR.from_quat(q))
        np.testing.assert_allclose(k.as_dual_quat(), s.as_dual_quat(), rtol=0, atol=1e-15, err_msg=str(q))
        np.testing.assert_allclose(k.rotation.as_quat(), s.rotation.as_quat(), rtol=0, atol=1e-15, err_msg=str(q))
        # matrices with exact entries (exact ties among m00, m11, m22, trace)
        m = np.eye(4)
        m[:3, :3] = np.round(SR.from_quat(q).as_matrix())
        m[:3, 3] = [1.0, -2.0, 3.0]
        if len({*np.abs(q)} - {0}) == 1 and abs(np.linalg.det(m[:3, :3]) - 1) < 1e-12:
            np.testing.assert_allclose(KT.from_matrix(m).as_dual_quat(), ST.from_matrix(m).as_dual_quat(), rtol=0,
                                       atol=1e-15, err_msg=str(q))
    # by hand: the tie |x| = |w| of 90 degrees about -x goes to x (numpy argmax order)
    d = KT.from_matrix([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]]).as_dual_quat()
    np.testing.assert_allclose(d, [c, 0, 0, -c, 0, 0, 0, 0], rtol=0, atol=2e-16)
    np.testing.assert_array_equal(KT.identity().as_dual_quat(), [0, 0, 0, 1, 0, 0, 0, 0])


BIG = np.finfo(np.float64).max


@pytest.mark.parametrize("inverse", [False, True])
def test_apply_extreme_magnitudes_vs_scipy(inverse):
    rng = np.random.default_rng(62)
    q = rng.normal(size=(50, 4))
    for scale in (5e-324, 1e-320, 1e-310, 1e-300, 1.0, 1e300, 1e307, BIG):
        v = rng.uniform(-1, 1, size=(50, 3)) * scale
        v[::7, 1] = 0.0
        k = KT.from_rotation(KR.from_quat(q))
        s = ST.from_rotation(SR.from_quat(q))
        with np.errstate(over="ignore", invalid="ignore"):
            want = s.apply(v, inverse=inverse)
        got = k.apply(v, inverse=inverse)
        ok = np.isfinite(want)
        assert np.all(np.isfinite(got[ok])), scale
        # scipy's matrix product rounds subnormal products: compare on the scale of v
        np.testing.assert_allclose(got[ok], want[ok], rtol=1e-13, atol=1e-14 * scale + 2e-323, err_msg=str(scale))


def test_apply_scaling_never_changes_the_answer():
    rng = np.random.default_rng(63)
    k = KT.from_rotation(KR.from_quat(rng.normal(size=(20, 4))))
    v = rng.uniform(-1, 1, size=(20, 3))
    ref = k.apply(v)
    for e in (-1060, -1000, -700, -500, 500, 700, 1000, 1023):
        f = 2.0**e
        got = k.apply(v * f)
        np.testing.assert_allclose(got / f, ref, rtol=1e-15, atol=2.0**-1074 / f * 4, err_msg=str(e))


def test_exp_coords_huge_translation_vs_scipy():
    rng = np.random.default_rng(64)
    for rot_scale in (0.0, 1e-300, 1e-8, 1.0, 3.0):
        e = np.empty((40, 6))
        e[:, :3] = rng.uniform(-1, 1, size=(40, 3)) * rot_scale
        e[:, 3:] = rng.uniform(-1, 1, size=(40, 3)) * BIG
        with np.errstate(over="ignore", invalid="ignore"):
            want = ST.from_exp_coords(e).as_matrix()
        got = KT.from_exp_coords(e).as_matrix()
        ok = np.isfinite(want)
        assert np.all(np.isfinite(got[ok])), rot_scale
        np.testing.assert_allclose(got[ok], want[ok], rtol=1e-12, atol=1e-12 * BIG * (rot_scale > 0))
    # by hand: angle 1 about x, v = (M, 0, M): t = v + (1 - cos 1)(n x v) + (1 - sin 1) n x (n x v)
    got = KT.from_exp_coords([1, 0, 0, BIG, 0, BIG]).translation
    np.testing.assert_allclose(got, [BIG, -(1 - np.cos(1)) * BIG, (1 - (1 - np.sin(1))) * BIG], rtol=1e-15)
    # ... and the logarithm of a huge translation is finite and inverts it
    T = KT.from_components([BIG / 2, -BIG / 2, BIG / 3], KR.from_rotvec([0.2, -0.3, 0.1]))
    back = KT.from_exp_coords(T.as_exp_coords())
    np.testing.assert_allclose(back.translation, T.translation, rtol=1e-14)


def test_from_matrix_null_column_rejected_like_scipy():
    for col in range(3):
        m = np.eye(4)
        m[:3, col] = 0.0
        m[:3, 3] = [1.0, 2.0, 3.0]
        _both_raise_matching(ValueError, lambda: KT.from_matrix(m), lambda: ST.from_matrix(m), "Non-positive determinant")
        _both_raise_matching(ValueError, lambda: KT(m), lambda: ST(m), "Non-positive determinant")


def test_mean_zero_weights_raise_like_scipy_without_warning():
    k, s = KT.identity(1), ST.identity(1)
    for w in ([0.0],):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            _both_raise_matching(ZeroDivisionError, lambda: k.mean(weights=w), lambda: s.mean(weights=w),
                        "Weights sum to zero")
    _, _, k3, s3 = make((3,), 65)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _both_raise_matching(ZeroDivisionError, lambda: k3.mean(weights=np.zeros(3)), lambda: s3.mean(weights=np.zeros(3)),
                    "Weights sum to zero")
    assert_tf(k3.mean(weights=[0.0, 1.0, 0.0]), s3.mean(weights=[0.0, 1.0, 0.0]))


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_pickle_every_protocol(shape, protocol):
    _, _, k, _ = make(shape, 66)
    back = pickle.loads(pickle.dumps(k, protocol=protocol))
    assert type(back) is KT and back.shape == k.shape and back.single == k.single
    np.testing.assert_array_equal(back.as_matrix(), k.as_matrix())
    np.testing.assert_array_equal(back.as_dual_quat(), k.as_dual_quat())
    v = random_vectors(shape, 67)
    np.testing.assert_array_equal(back.apply(v), k.apply(v))


def test_identity_bool_and_index_like_scipy():
    for num in (True, False, np.int64(2)):
        assert_tf(KT.identity(num), ST.identity(num), atol=0)
    assert_tf(KT.identity(shape=True), ST.identity(shape=True), atol=0)
    _both_raise_matching(TypeError, lambda: KT.identity(2.5), lambda: ST.identity(2.5), None)


def test_apply_messages_like_scipy():
    k, s = KT.identity(2), ST.identity(2)
    for v in (np.zeros((2, 2)), [1.0, 2.0], np.zeros((2, 4))):
        _both_raise_matching(ValueError, lambda: k.apply(v), lambda: s.apply(v), "Expected vector to have shape")
    e_k, e_s = KT.from_matrix(np.empty((0, 4, 4))), ST.from_matrix(np.empty((0, 4, 4)))
    _both_raise_matching(ValueError, lambda: e_k.apply(np.zeros((2, 3))), lambda: e_s.apply(np.zeros((2, 3))),
                "operands could not be broadcast together")
    assert e_k.apply(np.zeros(3)).shape == e_s.apply(np.zeros(3)).shape == (0, 3)
    k3, s3 = KT.identity(3), ST.identity(3)
    _both_raise_matching(ValueError, lambda: k3.apply(np.zeros((2, 3))), lambda: s3.apply(np.zeros((2, 3))),
                "operands could not be broadcast together")
