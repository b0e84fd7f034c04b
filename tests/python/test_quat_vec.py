"""kinemath.quat (general quaternion algebra, xyzw by default, wxyz with scalar_first=True)
and kinemath.vec (skew / vee / rotation_between / rodrigues), against numpy-quaternion
(which is wxyz), mpmath, scipy and hand-derived values.
"""

from __future__ import annotations

import re

import mpmath as mp
import numpy as np
import pytest
import quaternion as npq
from hypothesis import given
from hypothesis import strategies as st

from kinemath import quat, vec
from conftest import (
    KR,
    SR,
    assert_same_rotation,
    general_quats,
    nonzero_vectors,
    random_vectors,
    unit,
    vectors,
)


def general(n, seed=0, scale=2.0):
    """Random general (non-unit) quaternions, xyzw."""
    return scale * np.random.default_rng(seed).normal(size=(n, 4))


def to_npq(q_xyzw):
    return npq.as_quat_array(np.roll(np.asarray(q_xyzw, dtype=float), 1, axis=-1))


def from_npq(a):
    return np.roll(npq.as_float_array(a), -1, axis=-1)


def xyzw_to_wxyz(q):
    return np.roll(q, 1, axis=-1)


def wxyz_to_xyzw(q):
    return np.roll(q, -1, axis=-1)


def mp_quat(q):
    """xyzw float array -> mpmath tuple (w, x, y, z) at 50 digits."""
    with mp.workdps(50):
        return tuple(mp.mpf(float(c)) for c in (q[3], q[0], q[1], q[2]))


def mp_exp(q):
    with mp.workdps(50):
        w, x, y, z = mp_quat(q)
        t = mp.sqrt(x * x + y * y + z * z)
        e = mp.exp(w)
        s = mp.sin(t) / t if t != 0 else mp.mpf(1)
        return np.array([float(e * s * x), float(e * s * y), float(e * s * z), float(e * mp.cos(t))])


def mp_log(q):
    with mp.workdps(50):
        w, x, y, z = mp_quat(q)
        vn = mp.sqrt(x * x + y * y + z * z)
        n = mp.sqrt(w * w + vn * vn)
        f = mp.atan2(vn, w) / vn
        return np.array([float(f * x), float(f * y), float(f * z), float(mp.log(n))])


# ---------------------------------------------------------------------------------------
# kinemath.quat vs numpy-quaternion
# ---------------------------------------------------------------------------------------

P, Q = general(200, seed=1), general(200, seed=2)


def _assert_close(a, b, rtol=1e-14, atol=1e-14):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    np.testing.assert_allclose(a, b, rtol=rtol, atol=atol)


UNARY = {
    # name: (kinemath call on xyzw, reference on xyzw)
    "conj": (quat.conj, lambda q: from_npq(np.conjugate(to_npq(q)))),
    "inv": (quat.inv, lambda q: from_npq(1 / to_npq(q))),
    "normalize": (quat.normalize, lambda q: from_npq(to_npq(q) / np.abs(to_npq(q)))),
    "exp": (quat.exp, lambda q: from_npq(np.exp(to_npq(q)))),
    "log": (quat.log, lambda q: from_npq(np.log(to_npq(q)))),
}


@pytest.mark.parametrize("name", list(UNARY))
def test_unary_vs_numpy_quaternion(name):
    fn, ref = UNARY[name]
    _assert_close(fn(P), ref(P), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("name", list(UNARY))
def test_unary_scalar_first(name):
    """scalar_first=True takes and returns wxyz: the same function in the other layout."""
    fn, ref = UNARY[name]
    _assert_close(fn(xyzw_to_wxyz(P), scalar_first=True), xyzw_to_wxyz(ref(P)), rtol=1e-13, atol=1e-13)


def test_mul_vs_numpy_quaternion():
    _assert_close(quat.mul(P, Q), from_npq(to_npq(P) * to_npq(Q)))
    _assert_close(quat.mul(xyzw_to_wxyz(P), xyzw_to_wxyz(Q), scalar_first=True), npq.as_float_array(to_npq(P) * to_npq(Q)))


def test_mul_hand_values():
    """i j = k, j i = -k, i i = -1 (xyzw)."""
    i, j, k, one = np.eye(4)
    _assert_close(quat.mul(i, j), k, atol=0)
    _assert_close(quat.mul(j, i), -k, atol=0)
    _assert_close(quat.mul(i, i), -one, atol=0)
    _assert_close(quat.mul(k, one), k, atol=0)


@pytest.mark.parametrize(
    "sp, sq",
    [((4,), (4,)), ((4,), (7, 4)), ((7, 4), (4,)), ((2, 3, 4), (2, 3, 4)), ((2, 1, 4), (3, 4)), ((1, 4), (5, 4))],
    ids=str,
)
def test_mul_broadcasting(sp, sq):
    rng = np.random.default_rng(3)
    p, q = rng.normal(size=sp), rng.normal(size=sq)
    out = quat.mul(p, q)
    expected = from_npq(to_npq(p) * to_npq(q))
    _assert_close(out, expected)


@pytest.mark.parametrize("shape", [(4,), (3, 4), (2, 3, 4)], ids=str)
def test_norm_dot_shapes(shape):
    p, q = np.random.default_rng(4).normal(size=(2,) + shape)
    n, d = quat.norm(p), quat.dot(p, q)
    assert np.shape(n) == shape[:-1] and np.shape(d) == shape[:-1]
    _assert_close(n, np.abs(to_npq(p)))
    _assert_close(d, np.sum(p * q, axis=-1))


@pytest.mark.parametrize("scale", [1e-200, 1e-160, 1.0, 1e160, 1e200, 1e300])
def test_norm_no_overflow_underflow(scale):
    """|q| is exact to rounding even where the squares over/underflow (vs mpmath)."""
    q = np.array([3.0, -4.0, 12.0, 84.0]) * scale  # |(3,4,12,84)| = 85
    with mp.workdps(50):
        exact = float(mp.sqrt(sum(mp.mpf(float(c)) ** 2 for c in q)))
    assert abs(quat.norm(q) - exact) <= 4e-16 * exact
    np.testing.assert_allclose(quat.normalize(q), np.array([3.0, -4.0, 12.0, 84.0]) / 85, rtol=4e-16, atol=0)


@pytest.mark.parametrize("fn", [quat.normalize, quat.inv, quat.log], ids=["normalize", "inv", "log"])
def test_zero_quaternion_raises(fn):
    with pytest.raises(ValueError):
        fn([0.0, 0, 0, 0])
    with pytest.raises(ValueError):
        fn([[0.0, 0, 0, 1], [0, 0, 0, 0]])


@pytest.mark.parametrize(
    "fn",
    [quat.conj, quat.inv, quat.norm, quat.normalize, quat.exp, quat.log],
    ids=["conj", "inv", "norm", "normalize", "exp", "log"],
)
@pytest.mark.parametrize("bad", [[1.0, 2, 3], np.ones((2, 5)), 1.0], ids=["3", "2x5", "scalar"])
def test_bad_shape_raises(fn, bad):
    with pytest.raises(ValueError, match=rf"^Expected `q` to have shape \(\.\.\., 4\), got {re.escape(str(np.shape(bad)))}\.$"):
        fn(bad)


def test_binary_bad_shapes():
    with pytest.raises(ValueError):
        quat.mul(np.ones(4), np.ones(3))
    with pytest.raises(ValueError):
        quat.mul(np.ones((2, 4)), np.ones((3, 4)))
    with pytest.raises(ValueError):
        quat.rotate(np.ones(4), np.ones(4))


@pytest.mark.parametrize("eps", [0.0, 1e-300, 1e-20, 1e-10, 1e-5, 1e-3, 0.1])
def test_exp_small_vector_part(eps):
    """exp near v = 0 is exact to rounding (series for sin|v|/|v|), vs mpmath."""
    q = np.array([eps, -2 * eps, 0.5 * eps, 0.3])
    expected = mp_exp(q)
    out = quat.exp(q)
    np.testing.assert_allclose(out[:3], expected[:3], rtol=4e-16, atol=0)
    np.testing.assert_allclose(out[3], expected[3], rtol=4e-16)


@pytest.mark.parametrize("q", [[1e-9, 0, 0, 1], [0.3, -0.4, 1e-3, -2.0], [1e-300, 0, 0, 5.0], [3, 4, 0, 1e-12], [0, 2, 0, -1e-9]], ids=str)
def test_log_vs_mpmath(q):
    """Vector part to relative rounding; ln|q| to absolute rounding (it is ~0 at |q| ~ 1)."""
    q = np.asarray(q, dtype=float)
    out, ref = quat.log(q), mp_log(q)
    np.testing.assert_allclose(out[:3], ref[:3], rtol=1e-15, atol=1e-300)
    np.testing.assert_allclose(out[3], ref[3], rtol=1e-15, atol=2.3e-16)


def test_log_negative_real_uses_x_axis():
    """log(-2) = (pi, 0, 0, ln 2) (documented axis choice; numpy-quaternion agrees)."""
    np.testing.assert_allclose(quat.log([0.0, 0, 0, -2.0]), [np.pi, 0, 0, np.log(2)], rtol=1e-15)
    np.testing.assert_allclose(quat.log([0.0, 0, 0, -2.0]), from_npq(np.log(to_npq([0.0, 0, 0, -2.0]))), rtol=1e-15)
    np.testing.assert_allclose(quat.log([-2.0, 0, 0, 0], scalar_first=True), [np.log(2), np.pi, 0, 0], rtol=1e-15)


def test_log_of_unit_is_half_rotvec():
    """For unit q with w >= 0, 2 log(q) is the rotation vector (vs scipy)."""
    q = general(50, seed=5)
    q[:, 3] = np.abs(q[:, 3])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(2 * quat.log(q)[:, :3], SR.from_quat(q).as_rotvec(), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(quat.log(q)[:, 3], 0, atol=1e-15)


@pytest.mark.parametrize("t", [0.0, 1.0, -1.0, 2.0, 0.5, -0.3, 3.7])
def test_pow_vs_numpy_quaternion(t):
    _assert_close(quat.pow(P, t), from_npq(to_npq(P) ** t), rtol=1e-12, atol=1e-12)
    _assert_close(quat.pow(xyzw_to_wxyz(P), t, scalar_first=True), npq.as_float_array(to_npq(P) ** t), rtol=1e-12, atol=1e-12)


def test_pow_special_exponents():
    """q^0 = 1, q^1 = q, q^-1 = inv(q), q^2 = q q (hand identities, checked with numpy-quaternion)."""
    _assert_close(quat.pow(P, 0.0), np.tile([0, 0, 0, 1.0], (len(P), 1)), atol=1e-15)
    _assert_close(quat.pow(P, 1.0), P, rtol=1e-14)
    _assert_close(quat.pow(P, -1.0), from_npq(1 / to_npq(P)), rtol=1e-13)
    _assert_close(quat.pow(P, 2.0), from_npq(to_npq(P) * to_npq(P)), rtol=1e-13, atol=1e-13)


def test_pow_broadcasts_exponent():
    t = np.linspace(-1, 2, len(P))
    out = quat.pow(P, t)
    assert out.shape == P.shape
    expected = np.array([from_npq(to_npq(p) ** tt) for p, tt in zip(P, t)])
    _assert_close(out, expected, rtol=1e-12, atol=1e-12)


def test_pow_unit_matches_rotation_power():
    """For unit q with w > 0, q^t is the rotation by t times the angle (scipy r ** t)."""
    q = general(30, seed=6)
    q[:, 3] = np.abs(q[:, 3])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for t in (0.25, -1.5, 2.0):
        assert_same_rotation(quat.pow(q, t), SR.from_quat(q) ** t, atol=1e-13)


def test_rotate_vs_scipy_and_numpy_quaternion():
    """rotate(q, v) = q v q^-1 = rotation of v by q / |q|."""
    v = random_vectors(len(P), seed=7)
    out = quat.rotate(P, v)
    _assert_close(out, SR.from_quat(P).apply(v), rtol=1e-13, atol=1e-13)
    per_pair = np.array([npq.rotate_vectors(a, b) for a, b in zip(to_npq(P), v)])
    _assert_close(out, per_pair, rtol=1e-13, atol=1e-13)
    sandwich = from_npq(to_npq(P) * npq.from_vector_part(v) * (1 / to_npq(P)))[:, :3]
    _assert_close(out, sandwich, rtol=1e-13, atol=1e-13)
    _assert_close(quat.rotate(xyzw_to_wxyz(P), v, scalar_first=True), out, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("qs, vs", [((4,), (3,)), ((4,), (6, 3)), ((6, 4), (3,)), ((2, 3, 4), (2, 3, 3)), ((2, 1, 4), (5, 3))], ids=str)
def test_rotate_broadcasting(qs, vs):
    rng = np.random.default_rng(8)
    q, v = rng.normal(size=qs), rng.normal(size=vs)
    out = quat.rotate(q, v)
    shape = np.broadcast_shapes(qs[:-1], vs[:-1]) + (3,)
    assert out.shape == shape
    qb = np.broadcast_to(q, shape[:-1] + (4,)).reshape(-1, 4).copy()
    vb = np.broadcast_to(v, shape).reshape(-1, 3).copy()
    _assert_close(out.reshape(-1, 3), SR.from_quat(qb).apply(vb), rtol=1e-13, atol=1e-13)


def test_rotate_zero_quaternion_raises():
    with pytest.raises(ValueError):
        quat.rotate([0.0, 0, 0, 0], [1.0, 0, 0])


def test_inputs_not_modified_and_layouts():
    p = P[::2].copy()
    fortran = np.asfortranarray(p)
    ro = p.copy()
    ro.setflags(write=False)
    saved = p.copy()
    for arg in (p, fortran, ro, P[::2], p.tolist(), p.astype(np.float32)):
        _assert_close(quat.mul(arg, arg), from_npq(to_npq(np.asarray(arg, float)) ** 2), rtol=1e-13, atol=1e-13)
        _assert_close(quat.normalize(arg), np.asarray(arg, float) / np.linalg.norm(np.asarray(arg, float), axis=-1, keepdims=True), rtol=1e-15)
    np.testing.assert_array_equal(p, saved)
    _assert_close(quat.conj(np.array([1, 2, 3, 4])), [-1.0, -2, -3, 4], atol=0)


# Laws (hypothesis) ----------------------------------------------------------------------


@given(p=general_quats(), q=general_quats(), r=general_quats())
def test_mul_associative(p, q, r):
    lhs = quat.mul(quat.mul(p, q), r)
    rhs = quat.mul(p, quat.mul(q, r))
    scale = np.linalg.norm(p) * np.linalg.norm(q) * np.linalg.norm(r)
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-14 * scale)


@given(p=general_quats(), q=general_quats())
def test_norm_multiplicative_and_conj_antihomomorphic(p, q):
    pq = quat.mul(p, q)
    assert abs(quat.norm(pq) - quat.norm(p) * quat.norm(q)) <= 1e-14 * quat.norm(p) * quat.norm(q)
    np.testing.assert_allclose(quat.conj(pq), quat.mul(quat.conj(q), quat.conj(p)), rtol=0, atol=1e-14 * np.linalg.norm(p) * np.linalg.norm(q))
    np.testing.assert_allclose(quat.mul(p, quat.inv(p)), [0, 0, 0, 1], atol=1e-14)


@given(q=general_quats(lo=-2, hi=2))
def test_exp_log_inverse(q):
    """exp(log(q)) == q for every non-zero q."""
    np.testing.assert_allclose(quat.exp(quat.log(q)), q, rtol=0, atol=1e-14 * np.linalg.norm(q))


@given(q=general_quats(lo=-1, hi=1).filter(lambda q: np.linalg.norm(q[:3]) < 3.0))
def test_log_exp_inverse(q):
    """log(exp(q)) == q when |v| < pi (principal branch)."""
    np.testing.assert_allclose(quat.log(quat.exp(q)), q, rtol=0, atol=1e-13)


@given(q=general_quats(), s=st.floats(-1.5, 1.5), t=st.floats(-1.5, 1.5))
def test_pow_adds_exponents(q, s, t):
    """q^s q^t == q^(s+t) (powers of one quaternion commute)."""
    lhs = quat.mul(quat.pow(q, s), quat.pow(q, t))
    rhs = quat.pow(q, s + t)
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-12 * max(1.0, np.linalg.norm(rhs)))


# ---------------------------------------------------------------------------------------
# kinemath.vec
# ---------------------------------------------------------------------------------------


def test_skew_hand_value():
    np.testing.assert_array_equal(vec.skew([1.0, 2, 3]), [[0, -3, 2], [3, 0, -1], [-2, 1, 0]])


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)], ids=str)
def test_skew_vee_shapes_and_cross(shape):
    a, b = random_vectors(shape if shape else 1, seed=9), random_vectors(shape if shape else 1, seed=10)
    if not shape:
        a, b = a[0], b[0]
    s = vec.skew(a)
    assert s.shape == a.shape + (3,)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", s, b), np.cross(a, b), rtol=1e-15, atol=1e-15)
    np.testing.assert_array_equal(np.swapaxes(s, -1, -2), -s)
    np.testing.assert_array_equal(vec.vee(s), a)
    assert vec.vee(s).shape == a.shape


def test_vee_of_general_matrix_is_skew_part():
    m = np.random.default_rng(11).normal(size=(4, 3, 3))
    skew_part = (m - np.swapaxes(m, -1, -2)) / 2
    expected = np.stack([skew_part[:, 2, 1], skew_part[:, 0, 2], skew_part[:, 1, 0]], axis=-1)
    np.testing.assert_allclose(vec.vee(m), expected, rtol=1e-15, atol=1e-16)


@pytest.mark.parametrize("call, bad", [(vec.skew, np.ones(4)), (vec.skew, np.ones((2, 2))), (vec.vee, np.ones((3, 4))), (vec.vee, np.ones(3))], ids=["skew4", "skew2x2", "vee3x4", "vee3"])
def test_skew_vee_bad_shapes(call, bad):
    with pytest.raises(ValueError):
        call(bad)


def _angle_between(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


@given(a=nonzero_vectors(), b=nonzero_vectors())
def test_rotation_between_property(a, b):
    """Maps a/|a| to b/|b|, by the angle between them, about +-(a x b)."""
    r = vec.rotation_between(a, b)
    assert isinstance(r, KR) and r.single
    ua, ub = unit(a), unit(b)
    np.testing.assert_allclose(r.apply(ua), ub, rtol=0, atol=1e-12)
    angle = _angle_between(ua, ub)
    assert abs(r.magnitude() - angle) <= 1e-12
    c = np.cross(ua, ub)
    if np.linalg.norm(c) > 1e-6:
        rv = r.as_rotvec()
        np.testing.assert_allclose(rv, angle * unit(c), rtol=0, atol=1e-10)


def test_rotation_between_vs_align_vectors():
    """Same minimal rotation as scipy's align_vectors on one pair (which maps b to a)."""
    a, b = random_vectors(20, seed=12), random_vectors(20, seed=13)
    for x, y in zip(a, b):
        r = vec.rotation_between(x, y)
        s, _ = SR.align_vectors(y, x)
        assert_same_rotation(r, s, atol=1e-12)


@pytest.mark.parametrize(
    "a, b",
    [([1, 0, 0], [-1, 0, 0]), ([0, 0, 3], [0, 0, -0.5]), ([1, 2, 3], [-2, -4, -6]), ([1, 1e-9, 0], [-1, 0, 0]), ([1e-8, 1, 1e-8], [0, -1, 0])],
    ids=["x", "z_scaled", "generic", "nearly_x", "nearly_y"],
)
def test_rotation_between_antiparallel(a, b):
    r = vec.rotation_between(a, b)
    ua, ub = unit(a), unit(b)
    np.testing.assert_allclose(r.apply(ua), ub, rtol=0, atol=1e-12)
    assert abs(r.magnitude() - _angle_between(ua, ub)) <= 1e-9
    # Axis perpendicular to a (a rotation by pi about it maps a to -a).
    axis = unit(r.as_rotvec())
    assert abs(axis @ ua) <= 1e-8


@pytest.mark.parametrize("a, b", [([1.0, 2, 3], [2.0, 4, 6]), ([0, 0, 1e-200], [0, 0, 5.0]), ([1e200, 0, 0], [1e-200, 0, 0])], ids=["parallel", "tiny", "huge_tiny"])
def test_rotation_between_parallel_is_identity(a, b):
    r = vec.rotation_between(a, b)
    assert_same_rotation(r, [0, 0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("a, b", [([0.0, 0, 0], [1.0, 0, 0]), ([1.0, 0, 0], [0.0, 0, 0]), (np.zeros((2, 3)), np.ones((2, 3)))], ids=["a", "b", "batch"])
def test_rotation_between_zero_vector_raises(a, b):
    with pytest.raises(ValueError):
        vec.rotation_between(a, b)


@pytest.mark.parametrize("sa, sb", [((5,), (5,)), ((5,), ()), ((), (5,)), ((2, 3), (2, 3))], ids=str)
def test_rotation_between_broadcasting(sa, sb):
    a = random_vectors(sa, seed=14) if sa else np.array([0.3, -1.0, 2.0])
    b = random_vectors(sb, seed=15) if sb else np.array([1.0, 0.5, -0.2])
    r = vec.rotation_between(a, b)
    shape = np.broadcast_shapes(sa, sb)
    assert r.shape == shape
    ua = np.broadcast_to(unit(a), shape + (3,)).copy()
    ub = np.broadcast_to(unit(b), shape + (3,)).copy()
    np.testing.assert_allclose(r.apply(ua), ub, rtol=0, atol=1e-12)


def _rodrigues_hand(k, t, v):
    k = unit(k)
    t = np.asarray(t, float)[..., None]
    return v * np.cos(t) + np.cross(k, v) * np.sin(t) + k * np.sum(k * v, -1, keepdims=True) * (1 - np.cos(t))


@given(axis=nonzero_vectors(), t=st.floats(-10, 10, allow_nan=False), v=vectors())
def test_rodrigues_property(axis, t, v):
    out = vec.rodrigues(axis, t, v)
    k = unit(axis)
    tol = 1e-13 * max(1.0, np.linalg.norm(v))
    np.testing.assert_allclose(out, SR.from_rotvec(k * t).apply(v), rtol=0, atol=tol)
    np.testing.assert_allclose(out, _rodrigues_hand(axis, t, v), rtol=0, atol=tol)


def test_rodrigues_hand_values():
    """90 deg about z takes x to y; about a non-unit axis it is normalised."""
    np.testing.assert_allclose(vec.rodrigues([0, 0, 1.0], np.pi / 2, [1.0, 0, 0]), [0, 1, 0], atol=1e-16)
    np.testing.assert_allclose(vec.rodrigues([0, 0, 7.0], np.pi / 2, [1.0, 0, 0]), [0, 1, 0], atol=1e-16)
    np.testing.assert_allclose(vec.rodrigues([1.0, 1, 1], 2 * np.pi / 3, [1.0, 0, 0]), [0, 1, 0], atol=1e-15)


def test_rodrigues_batch():
    axes, v = random_vectors(10, seed=16), random_vectors(10, seed=17)
    t = np.linspace(-3, 3, 10)
    out = vec.rodrigues(axes, t, v)
    assert out.shape == (10, 3)
    np.testing.assert_allclose(out, SR.from_rotvec(unit(axes) * t[:, None]).apply(v), rtol=0, atol=1e-13)
    # One axis and angle for many vectors.
    out1 = vec.rodrigues(axes[0], 0.7, v)
    np.testing.assert_allclose(out1, SR.from_rotvec(unit(axes[0]) * 0.7).apply(v), rtol=0, atol=1e-13)


def test_rodrigues_zero_axis_raises():
    with pytest.raises(ValueError):
        vec.rodrigues([0.0, 0, 0], 1.0, [1.0, 0, 0])
