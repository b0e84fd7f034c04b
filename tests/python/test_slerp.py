"""``kinemath.Slerp`` and ``kinemath.RotationSpline`` against scipy's and hand references.

References: scipy 1.17's ``Slerp`` / ``RotationSpline`` (``SS`` / ``SRS``) on the same
keyframes; a clamped ``scipy.interpolate.CubicSpline`` of the angle for keyframes about a
common axis (where the rotation spline reduces to a scalar C2 cubic with chord-rate end
slopes); closed-form slerp for two keyframes.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import RotationSpline as SRS
from scipy.spatial.transform import Slerp as SS

import kinemath
from conftest import KR, SR, assert_same_rotation, axis_angle_quat, random_quats

KS = kinemath.Slerp
KRS = kinemath.RotationSpline


def keyframes(n, seed=0):
    """``n`` random unit quaternions and uneven strictly increasing times."""
    rng = np.random.default_rng(seed + 1000)
    times = np.cumsum(np.concatenate([[rng.uniform(-2, 2)], rng.uniform(0.05, 2.0, n - 1)]))
    return times, random_quats(n, seed)


def queries(times, m=200, seed=0):
    rng = np.random.default_rng(seed + 2000)
    return np.concatenate([rng.uniform(times[0], times[-1], m), times, [times[0], times[-1]]])


def walk(n, step, seed):
    """Keyframes of a random walk: uneven times, each rotation ``step`` rad from the last."""
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.1, 1.5, n - 1)])
    steps = rng.normal(size=(n - 1, 3))
    steps *= step / np.linalg.norm(steps, axis=1, keepdims=True)
    r = [SR.from_quat(random_quats(1, seed)[0])]
    for s_ in steps:
        r.append(r[-1] * SR.from_rotvec(s_))
    return times, SR.concatenate(r).as_quat()


def both(cls_k, cls_s, times, q):
    return cls_k(times, KR.from_quat(q)), cls_s(times, SR.from_quat(q))


def assert_rate_close(k, s, rtol=1e-10, floor=1e-13):
    """Angular rates / accelerations agree to ``rtol`` relative to the largest magnitude
    (``floor`` absolute for values that are zero up to rounding, e.g. the acceleration
    of a two-keyframe spline)."""
    k, s = np.asarray(k), np.asarray(s)
    assert k.shape == s.shape, (k.shape, s.shape)
    scale = np.abs(s).max(initial=0.0)
    np.testing.assert_allclose(k, s, rtol=0, atol=rtol * scale + floor)


# ---------------------------------------------------------------------------------------
# Slerp vs scipy
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("n,seed", [(2, 0), (3, 1), (10, 2), (57, 3)])
def test_slerp_random_vs_scipy(n, seed):
    times, q = keyframes(n, seed)
    k, s = both(KS, SS, times, q)
    tq = queries(times, seed=seed)
    rk, rs = k(tq), s(tq)
    assert isinstance(rk, KR) and rk.shape == rs.shape == tq.shape
    assert_same_rotation(rk, rs, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(rk.as_quat(), axis=-1), 1.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("n,seed", [(2, 4), (6, 5)])
def test_slerp_at_keyframes_and_ends(n, seed):
    times, q = keyframes(n, seed)
    k = KS(times, KR.from_quat(q))
    s = SS(times, SR.from_quat(q))
    assert_same_rotation(k(times), q, atol=1e-15)
    assert_same_rotation(k(times), s(times), atol=1e-15)
    assert_same_rotation(k(times[0]), q[0], atol=1e-15)
    assert_same_rotation(k(times[-1]), q[-1], atol=1e-15)
    # exactly at an interior knot from the first segment's side and the next
    for i in range(1, n - 1):
        tl, tr = np.nextafter(times[i], -np.inf), np.nextafter(times[i], np.inf)
        assert_same_rotation(k([tl, times[i], tr]), s([tl, times[i], tr]), atol=1e-14)


@pytest.mark.parametrize("n,m,order", [(20000, 50000, "random"), (20000, 30000, "descending"), (100, 60000, "random"),
                                       (30000, 10, "random"), (5, 40000, "ascending"), (40000, 40000, "ascending"),
                                       (300000, 100000, "random")])
def test_slerp_large_vs_scipy(n, m, order):
    # above the parallel threshold, uneven (heavy-tailed) spacing, times offset by 1e6,
    # queries in random, ascending and descending order; 300,000 keyframes make a table
    # of more than 16 MiB, which the build writes with streaming stores
    rng = np.random.default_rng(n + m)
    times = np.cumsum(rng.exponential(1.0, n) ** 3 + 0.01) + 1e6
    q = random_quats(n, 50)
    tq = rng.uniform(times[0], times[-1], m)
    tq[:5] = times[[0, -1, 1, n // 2, n - 2]]
    if order == "ascending":
        tq = np.sort(tq)
    elif order == "descending":
        tq = np.sort(tq)[::-1]
    k, s = both(KS, SS, times, q)
    assert_same_rotation(k(tq), s(tq), atol=2e-15)
    if n >= 300000:
        np.testing.assert_allclose(k.rotvecs, s.rotvecs, rtol=0, atol=1e-13)
        np.testing.assert_array_equal(k.times, s.times)


def test_spline_large_vs_scipy():
    times, q = walk(5000, 0.3, 51)
    k, s = both(KRS, SRS, times, q)
    tq = np.random.default_rng(52).uniform(times[0] - 1, times[-1] + 1, 60000)
    assert_same_rotation(k(tq), s(tq), atol=1e-14)
    for order in (1, 2):
        assert_rate_close(k(tq, order), s(tq, order), rtol=1e-10)


@pytest.mark.parametrize("n", [2, 3, 1000])
def test_slerp_table_rows_are_cache_lines(n):
    """Each keyframe record of the table starts on a 64-byte boundary (one cache line
    per record), whatever the allocator returned, and the table reads back the
    keyframes given."""
    rng = np.random.default_rng(n)
    times = np.cumsum(rng.uniform(0.5, 1.5, n))
    q = random_quats(n, n)
    for _ in range(4):  # several allocations, at different offsets
        table = kinemath._core.SlerpTable(times, q).table
        assert table.shape == (n, 8) and table.flags.c_contiguous and not table.flags.writeable
        assert table.ctypes.data % 64 == 0
        np.testing.assert_array_equal(table[:, 7], times)
        np.testing.assert_array_equal(table[:, :4], q)


@pytest.mark.parametrize(
    "times, rates",
    [
        ([0.0, 0.25, 1.0, 2.5], True),
        ([0.0, 5e-324, 1.0, 2.0], False),  # a subnormal gap: its rate would overflow
        ([-1e300, 0.0, 1e-300, 1e300], False),  # gaps of 1e300 and 1e-300
    ],
)
def test_slerp_rates_and_plain_tables_match_scipy(times, rates):
    """A table holds rates (rotation vector per unit time) when every gap allows it,
    else scipy's rotation vectors; either way ``Slerp`` gives scipy's rotations and
    ``rotvecs``, at the keyframes, between them and one ulp either side."""
    times = np.array(times)
    q = random_quats(len(times), 11)
    k, s = KS(times, KR.from_quat(q)), SS(times, SR.from_quat(q))
    assert k._table.has_rates is rates
    np.testing.assert_allclose(k.rotvecs, s.rotvecs, rtol=0, atol=1e-15)
    mids = [0.5 * (a + b) for a, b in zip(times[:-1], times[1:]) if 0.5 * (a + b) not in (a, b)]
    near = [np.nextafter(x, y) for x, y in zip(times[1:-1], times[:-2])]
    near += [np.nextafter(x, y) for x, y in zip(times[1:-1], times[2:])]
    query = np.array([*times, *mids, *near])
    assert_same_rotation(k(query).as_quat(), s(query).as_quat(), atol=5e-15)


def test_slerp_two_keyframes_closed_form():
    # q(t) = sin((1-a) phi)/sin(phi) q0 + sin(a phi)/sin(phi) q1, a = (t - t0)/(t1 - t0)
    q = random_quats(2, 6)
    if q[0] @ q[1] < 0:
        q[1] = -q[1]
    phi = np.arccos(q[0] @ q[1])
    t0, t1 = -0.7, 2.3
    t = np.linspace(t0, t1, 31)
    a = (t - t0) / (t1 - t0)
    ref = (np.sin((1 - a) * phi)[:, None] * q[0] + np.sin(a * phi)[:, None] * q[1]) / np.sin(phi)
    assert_same_rotation(KS([t0, t1], KR.from_quat(q))(t), ref, atol=1e-14)


def _hard_sequences():
    c = np.sqrt(0.5)
    q = random_quats(1, 7)[0]
    r = SR.from_quat(q)
    tiny = [(r * SR.from_rotvec(v)).as_quat() for v in ([0, 0, 0], [1e-12, 0, 0], [1e-12, 1e-12, 0], [1e-12, 1e-12, -1e-12])]
    return {
        "identical": [q, q, q, q],
        "identical run": [q, q, random_quats(1, 8)[0], random_quats(1, 8)[0]],
        "180 about z (w = 0)": [[0, 0, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]],
        "180 about -z (w = 0)": [[0, 0, 0, 1], [0, 0, -1, 0], [0, 0, 0, -1]],
        "180 about -x": [[0, 0, 0, 1], [-1, 0, 0, 0]],
        "180 generic": [[c, 0, 0, c], [0, c, 0, -c], [0.5, 0.5, 0.5, 0.5]],
        "q then -q": [q, -q, q, -q],
        "tiny 1e-12": tiny,
        "tiny stored with both signs": [tiny[0], -tiny[1], tiny[2], -tiny[3]],
    }


HARD = _hard_sequences()


@pytest.mark.parametrize("name", list(HARD))
def test_slerp_hard_keyframes_vs_scipy(name):
    q = np.asarray(HARD[name], dtype=float)
    times = np.cumsum(np.r_[0.0, np.linspace(0.5, 1.5, len(q) - 1)])
    k, s = both(KS, SS, times, q)
    tq = queries(times, 101)
    rk = k(tq)
    assert np.all(np.isfinite(rk.as_quat()))
    np.testing.assert_allclose(np.linalg.norm(rk.as_quat(), axis=-1), 1.0, rtol=0, atol=1e-15)
    assert_same_rotation(rk, s(tq), atol=1e-14)


def test_slerp_q_and_minus_q_is_constant():
    q = random_quats(1, 9)[0]
    k = KS([0, 1, 2], KR.from_quat([q, -q, q]))
    assert_same_rotation(k(np.linspace(0, 2, 21)), np.tile(q, (21, 1)), atol=1e-15)


def test_slerp_180_midpoint_by_hand():
    # from identity to 180 about z: at a = 1/2 the rotation is 90 about z; the sense of
    # rotation is not determined (+z and -z are equally short), so either is right, and
    # it must be scipy's choice and the same for every query
    for end in ([0, 0, 1, 0], [0, 0, -1, 0]):
        k = KS([0, 1], KR.from_quat([[0, 0, 0, 1], end]))
        s = SS([0, 1], SR.from_quat([[0, 0, 0, 1], end]))
        mid = k(0.5)
        plus, minus = axis_angle_quat([0, 0, 1], np.pi / 2), axis_angle_quat([0, 0, -1], np.pi / 2)
        err = min(np.abs(mid.as_quat() - plus).max(), np.abs(mid.as_quat() - minus).max(),
                  np.abs(mid.as_quat() + plus).max(), np.abs(mid.as_quat() + minus).max())
        assert err <= 1e-15
        assert_same_rotation(mid, s(0.5), atol=1e-15)
        assert_same_rotation(k([0.5, 0.5]), s([0.5, 0.5]), atol=1e-15)
        assert_same_rotation(k(np.linspace(0, 1, 41)), s(np.linspace(0, 1, 41)), atol=1e-15)


@pytest.mark.parametrize("tq,single,shape", [(0.5, True, ()), (np.float64(0.5), True, ()), (np.array(0.5), True, ()),
                                             ([0.5], False, (1,)), (np.array([0.5, 1.0, 0.0]), False, (3,)),
                                             ([], False, (0,)), (1, True, ()), ([0, 1], False, (2,))])
def test_slerp_query_shapes(tq, single, shape):
    times, q = keyframes(3, 10)
    times = np.array([0.0, 0.4, 1.0])
    k, s = both(KS, SS, times, q)
    rk, rs = k(tq), s(tq)
    assert rs.single == single and rs.shape == shape  # the scipy reference itself
    assert rk.single == single, f"single {rk.single}, scipy {rs.single}"
    assert rk.shape == shape, f"shape {rk.shape}, scipy {rs.shape}"
    assert rk.as_quat().shape == rs.as_quat().shape
    if rk.as_quat().size:
        assert_same_rotation(rk, rs, atol=1e-15)


def test_slerp_attributes_vs_scipy():
    times, q = keyframes(9, 11)
    k, s = both(KS, SS, times, q)
    np.testing.assert_array_equal(k.times, s.times)
    np.testing.assert_array_equal(k.timedelta, s.timedelta)
    assert k.times.shape == (9,) and k.timedelta.shape == (8,)
    assert isinstance(k.rotations, KR) and k.rotations.shape == s.rotations.shape == (8,)
    np.testing.assert_allclose(k.rotations.as_quat(), s.rotations.as_quat(), rtol=0, atol=1e-15)
    assert k.rotvecs.shape == s.rotvecs.shape == (8, 3)
    np.testing.assert_allclose(k.rotvecs, s.rotvecs, rtol=0, atol=1e-14)
    # integer times are stored as float like scipy
    k2, s2 = both(KS, SS, [0, 1, 3], q[:3])
    assert k2.times.dtype == s2.times.dtype == np.float64
    np.testing.assert_array_equal(k2.timedelta, s2.timedelta)


def test_slerp_does_not_alias_inputs():
    times, q = keyframes(4, 12)
    t0, q0 = times.copy(), q.copy()
    r = KR.from_quat(q)
    k = KS(times, r)
    k(np.linspace(times[0], times[-1], 7))
    np.testing.assert_array_equal(times, t0)
    np.testing.assert_array_equal(q, q0)
    before = k(times[1:3]).as_quat()
    times[:] = np.arange(4) * 100.0
    np.testing.assert_array_equal(k(k.times[1:3]).as_quat(), before)


# ---------------------------------------------------------------------------------------
# RotationSpline vs scipy
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("n,seed", [(2, 20), (3, 21), (5, 22), (12, 23), (40, 24)])
def test_spline_random_vs_scipy(n, seed):
    times, q = keyframes(n, seed)
    k, s = both(KRS, SRS, times, q)
    tq = queries(times, seed=seed)
    assert_same_rotation(k(tq), s(tq), atol=1e-12)
    for order in (1, 2):
        assert_rate_close(k(tq, order), s(tq, order), rtol=1e-10)


def test_spline_small_steps_vs_scipy():
    # dense, smooth keyframes (the typical motion-capture case)
    times = np.linspace(0, 2, 61) + 0.003 * np.sin(np.arange(61))
    rv = np.stack([np.sin(times), 0.5 * np.cos(2 * times), 0.3 * times], -1)
    q = SR.from_rotvec(rv).as_quat()
    k, s = both(KRS, SRS, times, q)
    tq = queries(times, 300, seed=1)
    assert_same_rotation(k(tq), s(tq), atol=1e-12)
    for order in (1, 2):
        assert_rate_close(k(tq, order), s(tq, order), rtol=1e-10)


@pytest.mark.parametrize("name", [n for n in HARD if "tiny" not in n])
def test_spline_hard_keyframes_vs_scipy(name):
    q = np.asarray(HARD[name], dtype=float)
    times = np.cumsum(np.r_[0.0, np.linspace(0.5, 1.5, len(q) - 1)])
    k, s = both(KRS, SRS, times, q)
    tq = queries(times, 101)
    assert np.all(np.isfinite(k(tq).as_quat()))
    assert_same_rotation(k(tq), s(tq), atol=1e-12)
    for order in (1, 2):
        assert_rate_close(k(tq, order), s(tq, order), rtol=1e-10)


@pytest.mark.parametrize("scale", [1e-12, 1e-6, 1e-2, 1.0])
@pytest.mark.parametrize("axis", [[0, 0, 1], [1, 1, 1]])
def test_spline_coaxial_equals_clamped_cubic(scale, axis):
    # rotations about one fixed axis commute: theta(t) is the C2 cubic spline through the
    # keyframe angles with end slopes equal to the chord rates; the angular rate is
    # theta'(t) n and the acceleration theta''(t) n.
    rng = np.random.default_rng(25)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.2, 1.5, 7)])
    theta = scale * rng.uniform(-1, 1, 8)
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    q = axis_angle_quat(n, theta)
    cs = CubicSpline(times, theta, bc_type=((1, (theta[1] - theta[0]) / (times[1] - times[0])),
                                            (1, (theta[-1] - theta[-2]) / (times[-1] - times[-2]))))
    k = KRS(times, KR.from_quat(q))
    tq = np.linspace(times[0], times[-1], 97)
    assert_same_rotation(k(tq), axis_angle_quat(n, cs(tq)), atol=1e-15 + 1e-12 * scale)
    ref1 = cs(tq, 1)[:, None] * n
    ref2 = cs(tq, 2)[:, None] * n
    assert_rate_close(k(tq, 1), ref1, rtol=1e-9)
    assert_rate_close(k(tq, 2), ref2, rtol=1e-9)


def test_spline_tiny_angles_vs_scipy_loosely():
    # scipy's closed-form Jacobians lose digits at tiny angles; agreement only to 1e-4
    q = np.asarray(HARD["tiny 1e-12"], dtype=float)
    times = np.array([0.0, 0.7, 1.2, 2.0])
    k, s = both(KRS, SRS, times, q)
    tq = queries(times, 51)
    assert_same_rotation(k(tq), s(tq), atol=1e-15)
    for order in (1, 2):
        assert_rate_close(k(tq, order), s(tq, order), rtol=1e-4)


def test_spline_passes_through_keyframes():
    times, q = keyframes(8, 26)
    k = KRS(times, KR.from_quat(q))
    assert_same_rotation(k(times), q, atol=1e-15)


def test_spline_extrapolates_like_scipy():
    times, q = keyframes(5, 27)
    k, s = both(KRS, SRS, times, q)
    tq = np.array([times[0] - 0.5, times[0] - 1e-3, times[-1] + 1e-3, times[-1] + 0.7])
    assert_same_rotation(k(tq), s(tq), atol=1e-12)
    for order in (1, 2):
        assert_rate_close(k(tq, order), s(tq, order), rtol=1e-10)


def test_spline_nan_query_gives_nan():
    times, q = keyframes(4, 28)
    k, s = both(KRS, SRS, times, q)
    tq = np.array([times[1], np.nan, times[2]])
    # order 0: scipy raises (a NaN rotation vector becomes a "zero norm" quaternion);
    # kinemath propagates NaN as its conventions and RotationSplineTable document
    rk = k(tq).as_quat()
    assert np.all(np.isnan(rk[1])) and np.all(np.isfinite(rk[[0, 2]]))
    assert_same_rotation(rk[[0, 2]], s(tq[[0, 2]]), atol=1e-12)
    for order in (1, 2):
        out, ref = k(tq, order), s(tq, order)
        assert np.all(np.isnan(ref[1]))  # the scipy reference
        assert np.all(np.isnan(out[1])) and np.all(np.isfinite(out[[0, 2]]))
        assert_rate_close(out[[0, 2]], ref[[0, 2]])


@pytest.mark.parametrize("tq,shape", [(0.5, ()), (np.array(0.5), ()), ([0.5], (1,)), ([0.1, 0.5, 0.9], (3,)), ([], (0,))])
def test_spline_query_shapes(tq, shape):
    _, q = keyframes(3, 29)
    times = [0.0, 0.4, 1.0]
    k, s = both(KRS, SRS, times, q)
    rk, rs = k(tq), s(tq)
    assert rk.single == rs.single == (shape == ())
    assert rk.shape == rs.shape == shape
    for order in (1, 2):
        a, b = k(tq, order), s(tq, order)
        assert isinstance(a, np.ndarray)
        assert a.shape == b.shape == shape + (3,), (a.shape, b.shape)


def test_spline_attributes_vs_scipy():
    times, q = keyframes(6, 30)
    k, s = both(KRS, SRS, times, q)
    np.testing.assert_array_equal(k.times, s.times)
    assert isinstance(k.rotations, KR) and k.rotations.shape == s.rotations.shape == (6,)
    assert_same_rotation(k.rotations, s.rotations, atol=1e-15)


# (Per-segment angles near 2.5 rad and more: scipy's 10 fixed-point iterations do not
# converge and the acceleration jumps at some knots, identically in kinemath; that case
# is covered by the differential tests, not here.)
@pytest.mark.parametrize("n,step,seed", [(4, 0.5, 31), (10, 0.3, 32), (10, 0.8, 33), (10, 1.5, 34), (25, 1.0, 35)])
def test_spline_continuity_at_knots(n, step, seed):
    times, q = walk(n, step, seed)
    k = KRS(times, KR.from_quat(q))
    dt = np.diff(times).min()
    h = 1e-9 * dt
    interior = times[1:-1]
    left, right = interior - h, interior + h
    rate_scale = np.abs(k(np.linspace(times[0], times[-1], 200), 1)).max()
    acc_scale = np.abs(k(np.linspace(times[0], times[-1], 200), 2)).max()
    jump_rate = np.abs(k(left, 1) - k(right, 1)).max()
    jump_acc = np.abs(k(left, 2) - k(right, 2)).max()
    assert jump_rate <= 1e-7 * rate_scale, f"angular rate jumps by {jump_rate} (scale {rate_scale})"
    assert jump_acc <= 1e-7 * acc_scale, f"angular acceleration jumps by {jump_acc} (scale {acc_scale})"
    # and at the knot itself the value is the common limit
    np.testing.assert_allclose(k(interior, 1), k(left, 1), rtol=0, atol=1e-7 * rate_scale)
    np.testing.assert_allclose(k(interior, 2), k(right, 2), rtol=0, atol=1e-7 * acc_scale)
    # contrast: Slerp's finite-difference rate does jump at the knots
    sl = KS(times, KR.from_quat(q))
    d = 1e-6 * dt
    lrate = (sl(interior - d).inv() * sl(interior)).as_rotvec() / d
    rrate = (sl(interior).inv() * sl(interior + d)).as_rotvec() / d
    assert np.abs(lrate - rrate).max() > 1e-3 * np.abs(lrate).max()


# ---------------------------------------------------------------------------------------
# Validation vs scipy
# ---------------------------------------------------------------------------------------


def _errors(fk, fs):
    """The exceptions raised by the kinemath and the scipy call (None if no error)."""
    out = []
    for f in (fk, fs):
        try:
            f()
        except Exception as e:  # noqa: BLE001
            out.append(e)
        else:
            out.append(None)
    return out


Q3 = random_quats(3, 40)
Q2D = random_quats((2, 3), 41)

CONSTRUCTION_CASES = {
    # name: (times, quats (array -> Rotation) or a non-Rotation object, message keyword)
    "times equal": ([0, 1, 1], Q3, "increasing"),
    "times decreasing": ([0, 2, 1], Q3, "increasing"),
    "times reversed": ([3, 2, 1], Q3, "increasing"),
    "too few times": ([0, 1], Q3, "timestamps|number"),
    "too many times": ([0, 1, 2, 3], Q3, "timestamps|number"),
    "single rotation": ([0], Q3[0], "sequence|single|at least"),
    "one rotation": ([0], Q3[:1], "at least|2"),
    "2-D times": ([[0, 1, 2]], Q3, "dimension"),
    "scalar times": (0.0, Q3, "dimension"),
    "2-D rotations": ([0, 1], Q2D, "leading dimension"),
}


@pytest.mark.parametrize("cls", ["slerp", "spline"])
@pytest.mark.parametrize("name", list(CONSTRUCTION_CASES))
def test_construction_errors_vs_scipy(cls, name):
    times, q, keyword = CONSTRUCTION_CASES[name]
    ck, cs = (KS, SS) if cls == "slerp" else (KRS, SRS)
    ek, es = _errors(lambda: ck(times, KR.from_quat(q)), lambda: cs(times, SR.from_quat(q)))
    assert es is not None, "scipy accepts this: bad test case"
    assert ek is not None, f"kinemath accepted it; scipy raised {type(es).__name__}: {es}"
    assert type(ek) is type(es) or isinstance(ek, type(es)), f"{type(ek).__name__}: {ek} vs scipy {type(es).__name__}: {es}"
    assert re.search(keyword, str(ek), flags=re.I), f"message {str(ek)!r} lacks {keyword!r}"


@pytest.mark.parametrize("bad", [Q3, Q3.tolist(), None, "abc"])
def test_non_rotation_slerp(bad):
    ek, es = _errors(lambda: KS([0, 1, 2], bad), lambda: SS([0, 1, 2], bad))
    assert isinstance(es, TypeError)
    assert isinstance(ek, TypeError), repr(ek)
    assert "Rotation" in str(ek)


@pytest.mark.parametrize("bad", [Q3, None])
def test_non_rotation_spline(bad):
    # scipy fails by accident (AttributeError on `.single`); a TypeError is the clean answer
    ek, es = _errors(lambda: KRS([0, 1, 2], bad), lambda: SRS([0, 1, 2], bad))
    assert es is not None
    assert isinstance(ek, (TypeError, AttributeError)), repr(ek)


@pytest.mark.parametrize("tq", [-0.1, 2.0 + 1e-12, [0.5, 3.0], [np.nextafter(0.0, -1.0)], np.nan, [0.2, np.nan],
                                np.inf, -np.inf])
def test_slerp_out_of_range_query(tq):
    k, s = both(KS, SS, [0.0, 1.0, 2.0], Q3)
    ek, es = _errors(lambda: k(tq), lambda: s(tq))
    assert isinstance(es, ValueError)
    assert isinstance(ek, ValueError), repr(ek)
    assert "range" in str(ek)


@pytest.mark.parametrize("cls", ["slerp", "spline"])
def test_query_2d_times(cls):
    ck, cs = (KS, SS) if cls == "slerp" else (KRS, SRS)
    k, s = both(ck, cs, [0.0, 1.0, 2.0], Q3)
    ek, es = _errors(lambda: k([[0.5, 1.0]]), lambda: s([[0.5, 1.0]]))
    assert isinstance(es, ValueError) and isinstance(ek, ValueError), (ek, es)
    assert "dimension" in str(ek)


@pytest.mark.parametrize("order", [3, -1, 0.5, "1"])
def test_spline_bad_order(order):
    k, s = both(KRS, SRS, [0.0, 1.0, 2.0], Q3)
    ek, es = _errors(lambda: k(0.5, order), lambda: s(0.5, order))
    assert isinstance(es, ValueError) and isinstance(ek, ValueError), (ek, es)
    assert "order" in str(ek)


@pytest.mark.parametrize("cls", ["slerp", "spline"])
@pytest.mark.parametrize("times", [[0, np.nan, 2], [np.nan, 1, 2], [0, 1, np.inf]])
def test_nan_keyframe_times_rejected(cls, times):
    # scipy accepts these (NaN <= 0 is False) and interpolates garbage; kinemath checks
    # that the keyframe times are finite and increasing (documented in interpolation.rs).
    ck = KS if cls == "slerp" else KRS
    message = {  # the first time that is not finite or not after the one before it
        "[0, nan, 2]": r"^Times must be in strictly increasing order \(times\[0\] = 0\.0, times\[1\] = NaN\)\.$",
        "[nan, 1, 2]": r"^Times must be finite, got NaN at index 0\.$",
        "[0, 1, inf]": r"^Times must be finite, got inf at index 2\.$",
    }[str(times)]
    with pytest.raises(ValueError, match=message):
        ck(times, KR.from_quat(Q3))


def test_complex_times_rejected():
    with pytest.raises((ValueError, TypeError)):
        KS(np.array([0, 1, 2], dtype=complex), KR.from_quat(Q3))


# ------------------------------------------- drop-in fidelity: attributes, pickling, copies

import copy  # noqa: E402
import pickle  # noqa: E402

from scipy.interpolate import PPoly  # noqa: E402


def _keyframes(n=6, seed=70):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.2, 1.5, n))
    q = random_quats((n,), seed)
    return times, q


def test_slerp_attributes_vs_scipy_and_not_aliased():
    times, q = _keyframes()
    k, s = KS(times, KR.from_quat(q)), SS(times, SR.from_quat(q))
    np.testing.assert_array_equal(k.times, s.times)
    np.testing.assert_allclose(k.timedelta, s.timedelta, rtol=1e-15)
    np.testing.assert_allclose(k.rotvecs, s.rotvecs, rtol=0, atol=1e-14)
    assert_same_rotation(k.rotations, s.rotations, atol=1e-15)
    assert k.rotvecs.shape == s.rotvecs.shape and len(k.rotations) == len(s.rotations) == len(times) - 1
    query = np.linspace(times[0], times[-1], 37)
    before = k(query).as_quat()
    for a in (k.times, k.timedelta, k.rotvecs):
        a[...] = 0.0
    r = k.rotations
    r[0] = KR.identity()
    np.testing.assert_array_equal(k(query).as_quat(), before)
    np.testing.assert_array_equal(k.times, s.times)


@pytest.mark.parametrize("name", ["times", "timedelta", "rotvecs", "rotations"])
def test_slerp_attribute_assignment_has_scipys_effect(name):
    times, q = _keyframes(seed=71)
    k, s = KS(times, KR.from_quat(q)), SS(times, SR.from_quat(q))
    rng = np.random.default_rng(72)
    if name == "times":
        new_k = new_s = times + 0.5
    elif name == "timedelta":
        new_k = new_s = np.diff(times) * 2.0
    elif name == "rotvecs":
        new_k = new_s = s.rotvecs * 0.5
    else:
        rq = random_quats((len(times) - 1,), 73)
        new_k, new_s = KR.from_quat(rq), SR.from_quat(rq)
    setattr(k, name, new_k)
    setattr(s, name, new_s)
    lo, hi = s.times[0], s.times[-1]
    query = np.concatenate([[lo, hi], rng.uniform(lo, hi, 30)])
    assert_same_rotation(k(query), s(query), atol=1e-13)
    assert_same_rotation(k(query[3]), s(query[3]), atol=1e-13)
    assert k(query[3]).single
    if name == "rotations":
        assert_same_rotation(k.rotations, s.rotations, atol=1e-15)
    else:
        np.testing.assert_array_equal(getattr(k, name), getattr(s, name))
    with pytest.raises(ValueError, match="Interpolation times must be within the range"):
        s(hi + 1.0)
    with pytest.raises(ValueError, match="Interpolation times must be within the range"):
        k(hi + 1.0)


def test_slerp_assignment_on_a_copy_leaves_the_original():
    times, q = _keyframes(seed=74)
    k = KS(times, KR.from_quat(q))
    c = copy.copy(k)
    c.times = times + 1.0
    np.testing.assert_array_equal(k.times, times)
    np.testing.assert_array_equal(c.times, times + 1.0)


def _spline_and_slerp(seed=75):
    times, q = _keyframes(seed=seed)
    return times, KS(times, KR.from_quat(q)), KRS(times, KR.from_quat(q))


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_slerp_and_spline_pickle_every_protocol(protocol):
    times, sl, sp = _spline_and_slerp()
    query = np.linspace(times[0], times[-1], 41)
    for obj in (sl, sp):
        back = pickle.loads(pickle.dumps(obj, protocol=protocol))
        assert type(back) is type(obj)
        np.testing.assert_array_equal(back(query).as_quat(), obj(query).as_quat())
        np.testing.assert_array_equal(back.times, obj.times)
    back = pickle.loads(pickle.dumps(sp, protocol=protocol))
    for order in (1, 2):
        np.testing.assert_array_equal(back(query, order), sp(query, order))
    # the tables themselves pickle too
    for table in (sl._table, sp._table):
        t2 = pickle.loads(pickle.dumps(table, protocol=protocol))
        assert type(t2) is type(table) and len(t2) == len(table)
    # a Slerp with assigned attributes keeps them
    sl.rotvecs = sl.rotvecs * 0.5
    back = pickle.loads(pickle.dumps(sl, protocol=protocol))
    np.testing.assert_array_equal(back(query).as_quat(), sl(query).as_quat())


def test_slerp_and_spline_copy_and_deepcopy():
    times, sl, sp = _spline_and_slerp(76)
    query = np.linspace(times[0], times[-1], 23)
    for obj in (sl, sp):
        for c in (copy.copy(obj), copy.deepcopy(obj)):
            np.testing.assert_array_equal(c(query).as_quat(), obj(query).as_quat())


def test_rotation_spline_attributes_vs_scipy():
    times, q = _keyframes(seed=77)
    k, s = KRS(times, KR.from_quat(q)), SRS(times, SR.from_quat(q))
    np.testing.assert_array_equal(k.times, s.times)
    assert_same_rotation(k.rotations, s.rotations, atol=0)
    assert len(k.rotations) == len(times)
    ki, si = k.interpolator, s.interpolator
    assert isinstance(si, PPoly)
    assert ki.c.shape == si.c.shape == (4, len(times) - 1, 3)
    np.testing.assert_allclose(ki.c, si.c, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(ki.x, si.x)
    query = np.concatenate([[times[0] - 1.0, times[-1] + 1.0], times, np.linspace(times[0], times[-1], 31)])
    for nu in (0, 1, 2, 3):
        np.testing.assert_allclose(ki(query, nu), si(query, nu), rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(ki.derivative(nu)(query), si.derivative(nu)(query), rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(ki(query[5]), si(query[5]), rtol=1e-9, atol=1e-12)
    # returned objects are new: changing them does not change the spline
    before = k(query).as_quat()
    k.times[...] = 0.0
    k.interpolator.c[...] = 0.0
    r = k.rotations
    r[0] = KR.identity()
    np.testing.assert_array_equal(k(query).as_quat(), before)


def test_rotation_spline_interpolator_by_hand():
    # two keyframes about z: the spline is the slerp, r(t) = (0, 0, angle * t / T)
    k = KRS([0.0, 2.0], KR.from_rotvec([[0, 0, 0], [0, 0, 1.0]]))
    np.testing.assert_allclose(k.interpolator([0.0, 1.0, 2.0]), [[0, 0, 0], [0, 0, 0.5], [0, 0, 1.0]], atol=1e-16)
    np.testing.assert_allclose(k.interpolator(1.0, 1), [0, 0, 0.5], atol=1e-16)


def test_rotation_spline_float_order_like_scipy():
    times, q = _keyframes(seed=78)
    k, s = KRS(times, KR.from_quat(q)), SRS(times, SR.from_quat(q))
    query = np.linspace(times[0], times[-1], 9)
    for order in (0.0, 1.0, 2.0, np.int64(1), np.float64(2.0), True):
        kk, ss = k(query, order), s(query, order)
        if isinstance(kk, KR):
            assert_same_rotation(kk, ss, atol=1e-13)
        else:
            np.testing.assert_allclose(kk, ss, rtol=1e-9, atol=1e-11)
    for bad in (1.5, 3, -1):
        with pytest.raises(ValueError, match="`order` must be 0, 1 or 2."):
            s(query, bad)
        with pytest.raises(ValueError, match="`order` must be 0, 1 or 2."):
            k(query, bad)


def test_rotation_spline_constant_attitude_is_exactly_zero_rate():
    # hand-derived: equal keyframes give the zero rotation vector on every segment
    k = KRS(np.arange(10), KR.from_rotvec(np.ones((10, 3))))
    query = np.linspace(-1, 11)
    np.testing.assert_array_equal(k(query, 1), 0.0)
    np.testing.assert_array_equal(k(query, 2), 0.0)
    np.testing.assert_array_equal(k.interpolator.c, 0.0)
    np.testing.assert_allclose(k(query).as_rotvec(), 1.0, rtol=1e-15)
    # Slerp between equal keyframes too
    s = KS(np.arange(3), KR.from_rotvec(np.ones((3, 3))))
    np.testing.assert_array_equal(s.rotvecs, 0.0)


def test_two_keyframe_slerp_attributes_are_writable_copies():
    # one segment: the table slices are contiguous, the attributes must still be copies
    k = KS([0.0, 1.0], KR.from_rotvec([[0, 0, 0], [0, 0, 1.0]]))
    r, v = k.rotations, k.rotvecs
    assert r.as_quat().flags.writeable and v.flags.writeable
    v[...] = 5.0
    r[0] = KR.from_rotvec([1.0, 0, 0])
    np.testing.assert_allclose(k(0.5).as_rotvec(), [0, 0, 0.5], atol=1e-16)
    np.testing.assert_allclose(k.rotvecs, [[0, 0, 1.0]], rtol=0, atol=4.5e-16)  # atan2 within 2 ulp
