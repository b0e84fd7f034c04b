"""``kinemath.interp`` against scipy, hand-derived values and the methods' defining properties.

References: scipy's ``Slerp`` (``SS``) and ``RigidTransform`` (``ST``) for slerp, sclerp and
decoupled interpolation; the textbook slerp formula ``sin((1-t) phi)/sin(phi) p + sin(t phi)/
sin(phi) q`` (numpy); hand values. Angular speed on fine grids measures constancy; the
measurement itself (``interp.angular_speed``) is checked against hand values.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import RigidTransform as ST
from scipy.spatial.transform import Slerp as SS

import kinemath
from conftest import KR, SR, assert_same_rotation, axis_angle_quat, random_quats, random_vectors, unit_quats
from kinemath import interp

KT = kinemath.RigidTransform
T_GRID = np.linspace(0.0, 1.0, 1001)
DT = T_GRID[1] - T_GRID[0]


def pair(angle, seed=0, axis=None):
    """A generic rotation ``a`` and ``b = a * R(axis, angle)``."""
    a = KR.from_quat(random_quats(1, seed)[0])
    axis = random_vectors(1, seed + 1)[0] if axis is None else axis
    return a, a * KR.from_quat(axis_angle_quat(axis, angle))


def spread(w):
    w = np.asarray(w)
    return (w.max() - w.min()) / w.mean()


def rel_angle(a, r):
    """Angle of ``a^-1 r`` (scipy, independent of kinemath's magnitude)."""
    return SR.from_quat(a.as_quat()).inv().__mul__(SR.from_quat(r.as_quat())).magnitude()


# ---------------------------------------------------------------------------------------
# slerp
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("deg,seed", [(170, 0), (90, 1), (30, 2), (1, 3), (179.9, 4), (120, 5)])
def test_slerp_constant_angular_speed(deg, seed):
    a, b = pair(np.radians(deg), seed)
    r = interp.slerp(a, b, T_GRID)
    w = interp.angular_speed(r, DT)
    assert w.shape == (1000,)
    # 1e-12 relative; for small steps the rounding of the samples themselves (~1e-16
    # each) limits how equal measured steps can be: 2e-15 / step relative
    tol = max(1e-12, 2e-15 / (np.radians(deg) * DT))
    assert spread(w) <= tol, f"speed spread {spread(w)} > {tol}"
    np.testing.assert_allclose(w.mean(), np.radians(deg), rtol=1e-12)


@pytest.mark.parametrize("f", [interp.slerp, interp.nlerp, interp.rotvec_offset])
@pytest.mark.parametrize("deg", [170, 60, 1e-6])
def test_endpoints_exact(f, deg):
    a, b = pair(np.radians(deg), 6)
    np.testing.assert_allclose(f(a, b, 0.0).as_matrix(), a.as_matrix(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(f(a, b, 1.0).as_matrix(), b.as_matrix(), rtol=0, atol=1e-15)
    r = f(a, b, np.array([0.0, 1.0]))
    np.testing.assert_allclose(r.as_matrix(), np.stack([a.as_matrix(), b.as_matrix()]), rtol=0, atol=1e-15)


def test_slerp_endpoints_bitwise():
    a, b = pair(2.0, 7)
    if a.as_quat() @ b.as_quat() < 0:
        b = KR.from_quat(-b.as_quat())
    np.testing.assert_array_equal(interp.slerp(a, b, 0.0).as_quat(), a.as_quat())
    np.testing.assert_array_equal(interp.slerp(a, b, 1.0).as_quat(), b.as_quat())


@pytest.mark.parametrize("seed", range(6))
def test_slerp_takes_the_short_way(seed):
    q = random_quats(2, 10 + seed)
    if q[0] @ q[1] > 0:  # store b in the other hemisphere: shortest must still go the short way
        q[1] = -q[1]
    a, b = KR.from_quat(q[0]), KR.from_quat(q[1])
    full = rel_angle(a, b)
    assert full <= np.pi
    ang = rel_angle(a, interp.slerp(a, b, T_GRID))
    assert np.all(ang <= full + 1e-12)
    np.testing.assert_allclose(ang, T_GRID * full, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_slerp_not_shortest_goes_the_long_way(seed):
    q = random_quats(2, 20 + seed)
    if q[0] @ q[1] > 0:
        q[1] = -q[1]
    phi = np.arccos(q[0] @ q[1])  # 4-vector angle > pi/2: the rotation path is 2 phi > pi
    a, b = KR.from_quat(q[0]), KR.from_quat(q[1])
    r = interp.slerp(a, b, T_GRID, shortest=False)
    ref = (np.sin((1 - T_GRID) * phi)[:, None] * q[0] + np.sin(T_GRID * phi)[:, None] * q[1]) / np.sin(phi)
    assert_same_rotation(r, ref, atol=1e-14)
    w = interp.angular_speed(r, DT)
    np.testing.assert_allclose(w, 2 * phi, rtol=1e-10)
    assert 2 * phi > np.pi
    # the short way is the complementary angle
    w_short = interp.angular_speed(interp.slerp(a, b, T_GRID), DT)
    np.testing.assert_allclose(w_short, 2 * np.pi - 2 * phi, rtol=1e-10)


def test_slerp_not_shortest_same_hemisphere_is_shortest():
    a, b = pair(2.0, 30)
    qb = b.as_quat() if a.as_quat() @ b.as_quat() > 0 else -b.as_quat()
    b = KR.from_quat(qb)
    assert_same_rotation(interp.slerp(a, b, T_GRID, shortest=False), interp.slerp(a, b, T_GRID), atol=1e-15)


@pytest.mark.parametrize("eps", [1e-14, 1e-15, 1e-300, 0.0])
def test_slerp_nearly_equal(eps):
    a = KR.from_quat(random_quats(1, 31)[0])
    n = np.array([0.3, -0.5, 0.81])
    n /= np.linalg.norm(n)
    sa = SR.from_quat(a.as_quat())
    b = KR.from_quat((sa * SR.from_rotvec(eps * n)).as_quat())
    r = interp.slerp(a, b, T_GRID)
    q = r.as_quat()
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=1e-15)
    ref = (sa * SR.from_rotvec(T_GRID[:, None] * eps * n)).as_quat()
    assert_same_rotation(r, ref, atol=5e-16)
    w = interp.angular_speed(r, DT)
    assert np.all(np.isfinite(w)) and np.all(w <= 1e-12)


def test_slerp_identical_is_constant():
    a = KR.from_quat(random_quats(1, 32)[0])
    r = interp.slerp(a, a, T_GRID)
    np.testing.assert_array_equal(r.as_quat(), np.tile(a.as_quat(), (len(T_GRID), 1)))


def test_slerp_exactly_opposite_rotations():
    # rotations pi apart: the quaternions are orthogonal, the path is well defined
    for axis in ([0, 0, 1], [1, 1, 1], [0.3, -0.5, 0.81]):
        a = KR.from_quat(random_quats(1, 33)[0])
        u = np.asarray(axis, float) / np.linalg.norm(axis)
        b = KR.from_quat((SR.from_quat(a.as_quat()) * SR.from_quat(np.append(u, 0.0))).as_quat())
        for shortest in (True, False):
            r = interp.slerp(a, b, T_GRID, shortest=shortest)
            q = r.as_quat()
            assert np.all(np.isfinite(q))
            np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=1e-15)
            np.testing.assert_allclose(rel_angle(a, r), np.pi * T_GRID, rtol=0, atol=1e-9)
            np.testing.assert_allclose(r[-1].as_matrix(), b.as_matrix(), rtol=0, atol=1e-15)


def test_slerp_exactly_opposite_quaternions():
    # q and -q: the same rotation.  shortest: constant.  Not shortest: a full turn (2 pi)
    # along some circle, never NaN, unit quaternions, endpoints exact.
    qa = random_quats(1, 34)[0]
    a, b = KR.from_quat(qa), KR.from_quat(-qa)
    assert np.array_equal(a.as_quat(), -b.as_quat())
    r = interp.slerp(a, b, T_GRID)
    assert_same_rotation(r, np.tile(a.as_quat(), (len(T_GRID), 1)), atol=1e-15)
    for f in (interp.slerp, interp.nlerp):
        r = f(a, b, T_GRID, shortest=False)
        q = r.as_quat()
        assert np.all(np.isfinite(q)), f.__name__
        np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=1e-15)
    r = interp.slerp(a, b, T_GRID, shortest=False)
    np.testing.assert_array_equal(r[0].as_quat(), a.as_quat())
    np.testing.assert_array_equal(r[-1].as_quat(), b.as_quat())
    w = interp.angular_speed(r, DT)
    np.testing.assert_allclose(w, 2 * np.pi, rtol=1e-10)
    # midpoint: 4-vector orthogonal to q, i.e. a rotation by pi relative to a
    np.testing.assert_allclose(r[500].as_quat() @ qa, 0.0, atol=1e-15)


@given(unit_quats(), unit_quats(), st.floats(0.0, 1.0))
def test_slerp_matches_scipy(qa, qb, t):
    a, b = KR.from_quat(qa), KR.from_quat(qb)
    ref = SS([0.0, 1.0], SR.from_quat(np.stack([qa, qb])))(t)
    assert_same_rotation(interp.slerp(a, b, t), ref, atol=1e-13)
    assert_same_rotation(interp.rotvec_offset(a, b, t), ref, atol=1e-13)


@pytest.mark.parametrize("t", [T_GRID, np.linspace(-1.0, 2.0, 31)], ids=["inside", "extrapolated"])
@pytest.mark.parametrize("seed", range(5))
def test_slerp_and_rotvec_offset_follow_the_geodesic(seed, t):
    # scipy's explicit construction a * exp(t log(a^-1 b)); t outside [0, 1] extrapolates
    q = random_quats(2, 35 + seed)
    a, b = KR.from_quat(q[0]), KR.from_quat(q[1])
    sa, sb = SR.from_quat(q[0]), SR.from_quat(q[1])
    ref = sa * SR.from_rotvec(t[:, None] * (sa.inv() * sb).as_rotvec())
    assert_same_rotation(interp.slerp(a, b, t), ref, atol=1e-14)
    assert_same_rotation(interp.rotvec_offset(a, b, t), ref, atol=1e-14)


def test_batched_slerp_vs_scipy_elementwise():
    q1, q2 = random_quats(50, 45), random_quats(50, 46)
    t = np.random.default_rng(47).uniform(0, 1, 50)
    r = interp.slerp(KR.from_quat(q1), KR.from_quat(q2), t)
    for i in range(50):
        ref = SS([0, 1], SR.from_quat([q1[i], q2[i]]))(t[i])
        assert_same_rotation(r[i], ref, atol=1e-14)


# ---------------------------------------------------------------------------------------
# nlerp, rotvec_lerp, matrix_lerp, lerp
# ---------------------------------------------------------------------------------------


def test_nlerp_speed_not_constant():
    a, b = pair(np.radians(170), 50)
    r = interp.nlerp(a, b, T_GRID)
    np.testing.assert_allclose(np.linalg.norm(r.as_quat(), axis=-1), 1.0, rtol=0, atol=1e-15)
    assert spread(interp.angular_speed(r, DT)) > 0.01
    # same path as slerp: equal at 1/2, and every point on the great arc
    assert_same_rotation(interp.nlerp(a, b, 0.5), interp.slerp(a, b, 0.5), atol=1e-15)
    full = rel_angle(a, b)
    assert np.all(rel_angle(a, r) <= full + 1e-12)


def test_nlerp_not_shortest_hand_values():
    # b stored in the other hemisphere: normalize((1 - t) qa + t qb) without flipping
    q = random_quats(2, 51)
    if q[0] @ q[1] > 0:
        q[1] = -q[1]
    t = np.linspace(0, 1, 21)
    raw = (1 - t)[:, None] * q[0] + t[:, None] * q[1]
    ref = raw / np.linalg.norm(raw, axis=-1, keepdims=True)
    got = interp.nlerp(KR.from_quat(q[0]), KR.from_quat(q[1]), t, shortest=False)
    assert_same_rotation(got, ref, atol=1e-15)
    raw = (1 - t)[:, None] * q[0] - t[:, None] * q[1]
    ref = raw / np.linalg.norm(raw, axis=-1, keepdims=True)
    assert_same_rotation(interp.nlerp(KR.from_quat(q[0]), KR.from_quat(q[1]), t), ref, atol=1e-15)


def test_nlerp_hand_values():
    # about z from 0 to 90 degrees: nlerp(t) has angle 2 atan2(t sin 45, (1 - t) + t cos 45)
    a = KR.identity()
    b = KR.from_quat(axis_angle_quat([0, 0, 1], np.pi / 2))
    t = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    s4, c4 = np.sin(np.pi / 4), np.cos(np.pi / 4)
    ang = 2 * np.arctan2(t * s4, (1 - t) + t * c4)
    assert_same_rotation(interp.nlerp(a, b, t), axis_angle_quat([0, 0, 1], ang), atol=1e-15)


@pytest.mark.parametrize("pair_", ["x-y", "generic"])
def test_rotvec_lerp_valid_not_constant(pair_):
    if pair_ == "x-y":
        a, b = KR.from_rotvec([2.5, 0, 0]), KR.from_rotvec([0, 2.5, 0])
    else:
        a = KR.from_rotvec([1.2, -0.4, 0.9])
        b = KR.from_rotvec([-0.8, 1.9, 0.3])
    r = interp.rotvec_lerp(a, b, T_GRID)
    np.testing.assert_allclose(np.linalg.norm(r.as_quat(), axis=-1), 1.0, rtol=0, atol=1e-15)
    assert spread(interp.angular_speed(r, DT)) > 1e-3  # slerp: < 1e-12
    # by definition: exp of the lerped rotation vectors (scipy's conversions)
    ra, rb = SR.from_quat(a.as_quat()).as_rotvec(), SR.from_quat(b.as_quat()).as_rotvec()
    ref = SR.from_rotvec((1 - T_GRID)[:, None] * ra + T_GRID[:, None] * rb)
    assert_same_rotation(r, ref, atol=1e-14)


def test_matrix_lerp_singular_midpoint():
    ry_m, ry_p = (SR.from_euler("y", d, degrees=True).as_matrix() for d in (-90, 90))
    for a, b in ((ry_m, ry_p), (KR.from_matrix(ry_m), KR.from_matrix(ry_p))):
        m = interp.matrix_lerp(a, b, 0.5)
        assert m.shape == (3, 3)
        np.testing.assert_allclose(m, np.diag([0.0, 1.0, 0.0]), rtol=0, atol=1e-15)
    m = interp.matrix_lerp(ry_m, ry_p, np.array([0.0, 0.25, 1.0]))
    assert m.shape == (3, 3, 3)
    np.testing.assert_allclose(m[0], ry_m, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m[1], 0.75 * ry_m + 0.25 * ry_p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m[2], ry_p, rtol=0, atol=1e-15)


def test_lerp_hand_values():
    np.testing.assert_array_equal(interp.lerp([0, 0, 0], [2, 4, 6], 0.25), [0.5, 1.0, 1.5])
    np.testing.assert_array_equal(interp.lerp([1, 2, 3], [1, 2, 3], 0.3), [1, 2, 3])
    np.testing.assert_allclose(interp.lerp([1, 0, 0], [3, 0, -2], 2.0), [5, 0, -4], rtol=0, atol=1e-15)
    np.testing.assert_allclose(interp.lerp([1, 0, 0], [3, 0, -2], -0.5), [0, 0, 1], rtol=0, atol=1e-15)
    a, b = np.array([0.1, -0.7, 1e10]), np.array([1 / 3, 2e-300, -3.3])
    np.testing.assert_array_equal(interp.lerp(a, b, 0.0), a)
    np.testing.assert_array_equal(interp.lerp(a, b, 1.0), b)
    out = interp.lerp(a, b, [0.0, 0.5, 1.0])
    assert out.shape == (3, 3) and out.dtype == np.float64
    np.testing.assert_allclose(out[1], (a + b) / 2, rtol=1e-15)


@pytest.mark.parametrize("ashape,bshape,tshape,out", [
    ((), (), (), ()), ((), (5,), (), (5,)), ((5,), (), (5,), (5,)), ((), (), (7,), (7,)),
    ((5,), (5,), (5,), (5,)), ((5,), (5,), (), (5,)), ((2, 3), (2, 3), (), (2, 3)),
    ((2, 3), (), (2, 3), (2, 3)), ((), (), (2, 3), (2, 3)),
])
@pytest.mark.parametrize("fname", ["slerp", "nlerp", "rotvec_lerp", "rotvec_offset"])
def test_rotation_broadcasting(ashape, bshape, tshape, out, fname):
    f = getattr(interp, fname)
    qa, qb = random_quats(ashape, 60), random_quats(bshape, 61)
    t = np.random.default_rng(62).uniform(0, 1, tshape) if tshape else 0.37
    r = f(KR.from_quat(qa), KR.from_quat(qb), t)
    assert r.shape == out and r.single == (out == ())
    # element-wise equal to the single-element calls
    full = r.as_quat().reshape(-1, 4)
    for i, idx in enumerate(np.ndindex(out)):
        ia = idx if qa.ndim > 1 else ()
        ib = idx if qb.ndim > 1 else ()
        ti = np.asarray(t)[idx] if np.ndim(t) else t
        ref = f(KR.from_quat(qa[ia]), KR.from_quat(qb[ib]), float(ti)).as_quat()
        np.testing.assert_array_equal(full[i], ref)


@pytest.mark.parametrize("ashape,bshape,tshape,out", [((), (), (), ()), ((5,), (), (), (5,)), ((), (), (4,), (4,)),
                                                      ((5,), (5,), (5,), (5,)), ((2, 3), (), (), (2, 3)),
                                                      ((2, 3), (2, 3), (2, 3), (2, 3))])
def test_lerp_broadcasting(ashape, bshape, tshape, out):
    a, b = random_vectors(ashape, 63), random_vectors(bshape, 64)
    t = np.random.default_rng(65).uniform(0, 1, tshape) if tshape else 0.3
    got = interp.lerp(a, b, t)
    assert got.shape == out + (3,)
    ref = (1 - np.asarray(t)[..., None]) * a + np.asarray(t)[..., None] * b
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14)


# ---------------------------------------------------------------------------------------
# Rigid transforms: sclerp, decoupled_lerp
# ---------------------------------------------------------------------------------------


def transforms(n, seed, scale=3.0):
    q = random_quats(n, seed)
    t = random_vectors(n, seed + 1, scale)
    return q, t, KT.from_components(t, KR.from_quat(q)), ST.from_components(t, SR.from_quat(q))


def endpoints(seed):
    """Two single transforms (as ``transforms``) to interpolate between."""
    return transforms((), seed), transforms((), seed + 10)


@pytest.mark.parametrize("seed", range(4))
def test_sclerp_vs_scipy_screw(seed):
    (qa, ta, ka, sa), (qb, tb, kb, sb) = endpoints(70 + seed)
    t = np.linspace(0, 1, 101)
    got = interp.sclerp(ka, kb, t)
    assert got.shape == (101,)
    xi = (sa.inv() * sb).as_exp_coords()
    ref = sa * ST.from_exp_coords(t[:, None] * xi)
    np.testing.assert_allclose(got.as_matrix(), ref.as_matrix(), rtol=0, atol=1e-12)
    # rotation part is the slerp of the rotations
    assert_same_rotation(got.rotation, interp.slerp(KR.from_quat(qa), KR.from_quat(qb), t), atol=1e-14)


@st.composite
def rigid(draw):
    return draw(unit_quats()), draw(hnp.arrays(np.float64, 3, elements=st.floats(-10, 10)))


@given(rigid(), rigid(), st.floats(-0.5, 1.5))
def test_sclerp_matches_scipy_screw(ta, tb, t):
    sa = ST.from_components(ta[1], SR.from_quat(ta[0]))
    sb = ST.from_components(tb[1], SR.from_quat(tb[0]))
    ka = KT.from_components(ta[1], KR.from_quat(ta[0]))
    kb = KT.from_components(tb[1], KR.from_quat(tb[0]))
    rel = sa.inv() * sb
    if rel.rotation.magnitude() > np.pi - 1e-6:
        return  # the screw is not unique at a relative angle of pi
    ref = sa * ST.from_exp_coords(t * rel.as_exp_coords())
    np.testing.assert_allclose(interp.sclerp(ka, kb, t).as_matrix(), ref.as_matrix(), rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", range(3))
def test_sclerp_endpoints(seed):
    (_, _, ka, _), (_, _, kb, _) = endpoints(90 + seed)
    np.testing.assert_allclose(interp.sclerp(ka, kb, 0.0).as_matrix(), ka.as_matrix(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(interp.sclerp(ka, kb, 1.0).as_matrix(), kb.as_matrix(), rtol=0, atol=1e-15)
    assert interp.sclerp(ka, kb, 0.5).single


def test_sclerp_is_a_screw_by_hand():
    # a: identity; b: 90 deg about z through the point c = (1, 0, 0), plus 2 along z.
    # Screw at t: rotate by 90 t about the axis through c, move 2 t along z.
    c = np.array([1.0, 0, 0])
    R = SR.from_euler("z", 90, degrees=True)
    b = KT.from_components(c - R.apply(c) + [0, 0, 2], KR.from_quat(R.as_quat()))
    t = np.linspace(0, 1, 11)
    got = interp.sclerp(KT.identity(), b, t)
    for i, ti in enumerate(t):
        Ri = SR.from_euler("z", 90 * ti, degrees=True)
        ref_t = c - Ri.apply(c) + [0, 0, 2 * ti]
        np.testing.assert_allclose(got[i].translation, ref_t, rtol=0, atol=1e-14)
        np.testing.assert_allclose(got[i].rotation.as_matrix(), Ri.as_matrix(), rtol=0, atol=1e-15)


def test_sclerp_batched_vs_scipy():
    _, _, ka, sa = transforms(6, 100)
    _, _, kb, sb = transforms(6, 101)
    t = np.random.default_rng(102).uniform(0, 1, 6)
    got = interp.sclerp(ka, kb, t)
    ref = sa * ST.from_exp_coords(t[:, None] * (sa.inv() * sb).as_exp_coords())
    np.testing.assert_allclose(got.as_matrix(), ref.as_matrix(), rtol=0, atol=1e-12)
    # a single transform against many
    got = interp.sclerp(ka[0], kb, 0.3)
    ref = sa[0] * ST.from_exp_coords(0.3 * (sa[0].inv() * sb).as_exp_coords())
    assert got.shape == (6,)
    np.testing.assert_allclose(got.as_matrix(), ref.as_matrix(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_decoupled_lerp_vs_scipy(seed):
    (qa, ta, ka, _), (qb, tb, kb, _) = endpoints(110 + seed)
    t = np.linspace(0, 1, 51)
    got = interp.decoupled_lerp(ka, kb, t)
    np.testing.assert_allclose(got.translation, (1 - t)[:, None] * ta + t[:, None] * tb, rtol=0, atol=1e-14)
    assert_same_rotation(got.rotation, SS([0, 1], SR.from_quat([qa, qb]))(t), atol=1e-14)
    np.testing.assert_allclose(got[0].as_matrix(), ka.as_matrix(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[-1].as_matrix(), kb.as_matrix(), rtol=0, atol=1e-15)


def test_decoupled_differs_from_sclerp_off_axis():
    # rotation about an axis not through the origin: the two methods differ mid-way
    c = np.array([1.0, 0, 0])
    R = SR.from_euler("z", 90, degrees=True)
    b = KT.from_components(c - R.apply(c), KR.from_quat(R.as_quat()))
    a = KT.identity()
    d = interp.decoupled_lerp(a, b, 0.5).translation
    s = interp.sclerp(a, b, 0.5).translation
    np.testing.assert_allclose(d, (c - R.apply(c)) / 2, rtol=0, atol=1e-15)
    R2 = SR.from_euler("z", 45, degrees=True)
    np.testing.assert_allclose(s, c - R2.apply(c), rtol=0, atol=1e-15)


# ---------------------------------------------------------------------------------------
# angular_speed
# ---------------------------------------------------------------------------------------


def test_angular_speed_hand_values():
    r = KR.from_euler("z", [[0], [10], [30], [30], [-150]], degrees=True)
    np.testing.assert_allclose(np.degrees(interp.angular_speed(r, 0.5)), [20, 40, 0, 360], rtol=1e-13, atol=1e-12)
    # the step is the rotation between samples (in [0, pi]), not the difference of angles
    r = KR.from_euler("z", [[170], [-170]], degrees=True)
    np.testing.assert_allclose(np.degrees(interp.angular_speed(r, 1.0)), [20], rtol=1e-13)
    # q and -q: no motion
    q = random_quats(1, 130)[0]
    np.testing.assert_allclose(interp.angular_speed(KR.from_quat([q, -q]), 1.0), [0.0], atol=1e-15)
    # tiny step: relative accuracy
    r = KR.from_rotvec([[0, 0, 0], [1e-10, 0, 0]])
    np.testing.assert_allclose(interp.angular_speed(r, 2.0), [5e-11], rtol=1e-14)
    assert interp.angular_speed(KR.from_quat(random_quats(2, 131)), 1.0).shape == (1,)


# ---------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("fname", ["slerp", "nlerp", "rotvec_lerp", "rotvec_offset"])
def test_bad_rotation_inputs(fname):
    f = getattr(interp, fname)
    a = KR.from_quat(random_quats(5, 140))
    with pytest.raises(TypeError, match=r"^`a` must be a Rotation, got ndarray$"):
        f(a.as_quat(), a, 0.5)
    with pytest.raises(TypeError, match=r"^`b` must be a Rotation, got "):
        f(a, SR.from_quat(a.as_quat()), 0.5)
    with pytest.raises(ValueError):
        f(a, KR.from_quat(random_quats(3, 141)), 0.5)
    with pytest.raises(ValueError):
        f(a, a, np.full(4, 0.5))
    with pytest.raises(ValueError):
        f(a, a, "x")


def test_bad_transform_inputs():
    k = KT.identity(5)
    for f in (interp.sclerp, interp.decoupled_lerp):
        with pytest.raises(TypeError, match=r"^`a` must be a RigidTransform, got Rotation$"):
            f(KR.identity(5), k, 0.5)
        with pytest.raises(TypeError, match=r"^`b` must be a RigidTransform, got "):
            f(k, ST.identity(5), 0.5)
        with pytest.raises(ValueError):
            f(k, KT.identity(3), 0.5)
        with pytest.raises(ValueError):
            f(k, k, np.zeros(4))


def test_bad_vector_inputs():
    with pytest.raises(ValueError):
        interp.lerp([0, 0], [1, 1], 0.5)
    with pytest.raises(ValueError):
        interp.lerp(np.zeros((5, 3)), np.zeros((4, 3)), 0.5)
    # documented: each operand has the common leading shape or a single element
    with pytest.raises(ValueError):
        interp.lerp(np.zeros((2, 3, 3)), np.zeros((3, 3)), 0.5)
    with pytest.raises(ValueError):
        interp.matrix_lerp(np.eye(3), np.eye(2), 0.5)


@pytest.mark.parametrize("dt", [0.0, -1.0, np.nan, -np.inf])
def test_angular_speed_bad_dt(dt):
    with pytest.raises(ValueError, match=r"^`dt` must be positive, got "):
        interp.angular_speed(KR.from_quat(random_quats(3, 150)), dt)


def test_angular_speed_bad_rotations():
    with pytest.raises(TypeError):
        interp.angular_speed(random_quats(3, 151), 1.0)
    with pytest.raises(ValueError):
        interp.angular_speed(KR.identity(), 1.0)
    with pytest.raises(ValueError):
        interp.angular_speed(KR.from_quat(random_quats((2, 3), 152)), 1.0)


def test_inputs_not_mutated():
    q1, q2 = random_quats(5, 160), random_quats(5, 161)
    t = np.linspace(0, 1, 5)
    a, b = KR.from_quat(q1), KR.from_quat(q2)
    qa0, qb0, t0 = a.as_quat().copy(), b.as_quat().copy(), t.copy()
    for f in (interp.slerp, interp.nlerp, interp.rotvec_lerp, interp.rotvec_offset):
        f(a, b, t)
    v1, v2 = random_vectors(5, 162), random_vectors(5, 163)
    v10, v20 = v1.copy(), v2.copy()
    interp.lerp(v1, v2, t)
    np.testing.assert_array_equal(a.as_quat(), qa0)
    np.testing.assert_array_equal(b.as_quat(), qb0)
    np.testing.assert_array_equal(t, t0)
    np.testing.assert_array_equal(v1, v10)
    np.testing.assert_array_equal(v2, v20)
