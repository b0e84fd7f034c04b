"""Conversions between rotation representations.

* golden values (mpmath, 50 digits; see golden/make_golden.py) to ~1e-15,
* round trips through every representation and all 24 Euler conventions, on random
  rotations and on hard sets (angle 0, 1e-12, 1e-6, pi - 1e-9, exactly pi, quaternions
  near -1, gimbal lock),
* differential tests against scipy on identical inputs.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import (
    ALL_SEQS,
    HARD_QUATS,
    KR,
    PROPER_EULER,
    SR,
    TAIT_BRYAN,
    angle_diff,
    assert_angles_close,
    assert_rotvec_close,
    assert_same_matrix,
    assert_same_rotation,
    euler_angles,
    is_proper,
    no_warnings,
    random_quats,
    rotvecs,
    unit,
    unit_quats,
)

GOLDEN = json.loads((Path(__file__).parent / "golden" / "rotations.json").read_text())
GOLDEN_IDS = [c["name"] for c in GOLDEN]
GIMBAL_MSG = "Gimbal lock detected"

# Golden tolerance: the golden values are correctly rounded, so a good float64
# implementation is within a few ulps.
GOLD_ATOL = 2e-15


def _norm_rel_err(k, g):
    """Norm-wise relative error ||k - g|| / ||g|| (absolute when g == 0)."""
    k, g = np.asarray(k, float), np.asarray(g, float)
    ng = np.linalg.norm(g)
    return np.linalg.norm(k - g) / (ng if ng > 0 else 1.0)


def _quat_err_up_to_sign(k, g):
    """Max-norm error of quaternion k against g, allowing q ~ -q."""
    k, g = np.asarray(k, float), np.asarray(g, float)
    return min(np.abs(k - g).max(), np.abs(k + g).max())


def _half_turn(case) -> bool:
    return abs(case["angle"] - np.pi) < 1e-12


# ---------------------------------------------------------------------------------------
# Golden values
# ---------------------------------------------------------------------------------------


@pytest.fixture(params=GOLDEN, ids=GOLDEN_IDS)
def case(request):
    return request.param


def test_golden_file_is_complete():
    """The golden file covers the hard cases the Rust and Python suites rely on."""
    names = set(GOLDEN_IDS)
    for required in ["identity", "tiny_1e-12", "small_1e-6", "half_turn_minus_1e-9_diag", "half_turn_diag", "half_turn_x"]:
        assert required in names
    assert any(c["gimbal_lock"] for c in GOLDEN)
    for c in GOLDEN:
        assert set(c["euler"]) == set(ALL_SEQS)
        assert np.isclose(np.linalg.norm(c["quat"]), 1.0, rtol=0, atol=4e-16)


def test_golden_quat_to_matrix(case):
    m = KR.from_quat(case["quat"]).as_matrix()
    np.testing.assert_allclose(m, case["matrix"], rtol=0, atol=GOLD_ATOL)


@pytest.mark.parametrize("form", ["rotvec", "mrp"])
def test_golden_quat_to_rotvec_and_mrp(case, form):
    """``as_rotvec`` / ``as_mrp`` against the golden values (at a half turn either sign)."""
    got = getattr(KR.from_quat(case["quat"]), "as_" + form)()
    g = np.asarray(case[form])
    err = _norm_rel_err(got, g)
    if _half_turn(case):
        err = min(err, _norm_rel_err(got, -g))
    assert err <= GOLD_ATOL, f"{form} {got} vs golden {g}"


def test_golden_magnitude(case):
    mag = KR.from_quat(case["quat"]).magnitude()
    assert abs(mag - case["angle"]) <= GOLD_ATOL * max(case["angle"], 1e-300) + 1e-300


def test_golden_quat_roundtrip_exact_sign(case):
    """as_quat(from_quat(q)) == q / |q| with the same sign (scipy's double-cover rule)."""
    q = np.asarray(case["quat"])
    np.testing.assert_allclose(KR.from_quat(q).as_quat(), q / np.linalg.norm(q), rtol=0, atol=4.5e-16)
    # scalar-first input gives the same rotation.
    np.testing.assert_allclose(KR.from_quat(np.roll(q, 1), scalar_first=True).as_quat(), q / np.linalg.norm(q), rtol=0, atol=4.5e-16)


def test_golden_matrix_to_quat(case):
    """From the (rounded) golden matrix; absolute error only, the input is rounded."""
    k = KR.from_matrix(case["matrix"]).as_quat()
    assert _quat_err_up_to_sign(k, case["quat"]) <= GOLD_ATOL, f"{k} vs {case['quat']}"


def test_golden_matrix_to_rotvec(case):
    k = KR.from_matrix(case["matrix"]).as_rotvec()
    g = np.asarray(case["rotvec"])
    err = np.linalg.norm(k - g)
    if _half_turn(case):
        err = min(err, np.linalg.norm(k + g))
    # pi - 1e-9: the axis is recovered from matrix entries of size ~1e-9, so the
    # absolute error is a few 1e-16 / 1e-9 * ... ; keep 1e-15 scaled by pi.
    assert err <= np.pi * GOLD_ATOL, f"{k} vs {g}"


def test_golden_rotvec_to_quat(case):
    k = KR.from_rotvec(case["rotvec"]).as_quat()
    g = np.asarray(case["quat"])
    # Vector part relative (matters at 1e-12), w absolute.
    if _quat_err_up_to_sign(k, g) == np.abs(k + g).max():
        k = -k
    assert _norm_rel_err(k[:3], g[:3]) <= GOLD_ATOL or np.linalg.norm(k[:3] - g[:3]) <= 1e-300
    assert abs(k[3] - g[3]) <= GOLD_ATOL


def test_golden_mrp_to_quat(case):
    k = KR.from_mrp(case["mrp"]).as_quat()
    assert _quat_err_up_to_sign(k, case["quat"]) <= GOLD_ATOL


def test_golden_as_euler(case):
    r = KR.from_quat(case["quat"])
    for seq in ALL_SEQS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            k = r.as_euler(seq)
        g = np.asarray(case["euler"][seq])
        # Outer angles modulo 2 pi (pi == -pi); the middle angle has a closed range
        # ([0, pi] or [-pi/2, pi/2]) and is compared directly.
        assert np.abs(angle_diff(k[[0, 2]], g[[0, 2]])).max() <= GOLD_ATOL, f"{seq}: {k} vs golden {g}"
        assert abs(k[1] - g[1]) <= GOLD_ATOL, f"{seq}: middle angle {k[1]} vs golden {g[1]}"


def test_golden_gimbal_warning_iff_flagged(case):
    """as_euler warns exactly for the sequences the golden file marks as gimbal-locked."""
    r = KR.from_quat(case["quat"])
    for seq in ALL_SEQS:
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            r.as_euler(seq)
        warned = any(GIMBAL_MSG in str(x.message) and issubclass(x.category, UserWarning) for x in w)
        assert warned == (seq in case["gimbal_lock"]), f"{seq}: warned={warned}"


def test_golden_from_euler(case):
    """Euler angles -> quaternion; skipped for gimbal-locked sequences (approximate there)."""
    for seq in ALL_SEQS:
        if seq in case["gimbal_lock"]:
            continue
        k = KR.from_euler(seq, case["euler"][seq]).as_quat()
        assert _quat_err_up_to_sign(k, case["quat"]) <= 2 * GOLD_ATOL, f"{seq}: {k} vs {case['quat']}"


def test_golden_degrees(case):
    """degrees=True paths agree with radians * 180/pi."""
    r = KR.from_quat(case["quat"])
    g = np.asarray(case["rotvec"])
    kd = r.as_rotvec(degrees=True)
    err = np.linalg.norm(kd - np.rad2deg(g))
    if _half_turn(case):
        err = min(err, np.linalg.norm(kd + np.rad2deg(g)))
    assert err <= 180 * GOLD_ATOL
    assert _quat_err_up_to_sign(KR.from_rotvec(np.rad2deg(g), degrees=True).as_quat(), case["quat"]) <= 2 * GOLD_ATOL


# ---------------------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------------------

ROUNDTRIP_SETS = {
    "random": random_quats(200, seed=11),
    "hard": HARD_QUATS,
}


@pytest.fixture(params=list(ROUNDTRIP_SETS), ids=list(ROUNDTRIP_SETS))
def quats(request):
    return ROUNDTRIP_SETS[request.param]


@pytest.mark.parametrize(
    "to_repr, from_repr",
    [
        (lambda r: r.as_matrix(), KR.from_matrix),
        (lambda r: r.as_rotvec(), KR.from_rotvec),
        (lambda r: r.as_rotvec(degrees=True), lambda x: KR.from_rotvec(x, degrees=True)),
        (lambda r: r.as_mrp(), KR.from_mrp),
        (lambda r: r.as_quat(canonical=True), KR.from_quat),
        (lambda r: r.as_quat(scalar_first=True), lambda x: KR.from_quat(x, scalar_first=True)),
        (lambda r: r.inv().inv().as_quat(), KR.from_quat),
    ],
    ids=["matrix", "rotvec", "rotvec_deg", "mrp", "quat_canonical", "quat_scalar_first", "inv_inv"],
)
def test_roundtrip(quats, to_repr, from_repr):
    r = KR.from_quat(quats)
    back = from_repr(to_repr(r))
    assert_same_rotation(back, quats, atol=2e-15 * 4)
    assert_same_matrix(back.as_matrix(), SR.from_quat(quats).as_matrix(), atol=1e-14)


def _euler_roundtrip_tolerance(angles, seq):
    """Allowed matrix error after an Euler round trip.

    Exact (1e-14) away from gimbal lock.  When the middle angle is within 1e-7 of its
    singular value, the convention zeroes the third angle, which perturbs the rotation
    by at most about the distance d of the middle angle to the singularity.
    """
    mid = angles[..., 1]
    if is_proper(seq):
        d = np.minimum(np.abs(mid), np.abs(np.pi - np.abs(mid)))
    else:
        d = np.abs(np.pi / 2 - np.abs(mid))
    return np.where(d <= 1e-7, 1e-14 + 2 * d, 1e-14)


@pytest.mark.parametrize("seq", ALL_SEQS)
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
def test_euler_roundtrip_all_sequences(quats, seq, degrees):
    r = KR.from_quat(quats)
    angles = r.as_euler(seq, degrees=degrees, suppress_warnings=True)
    assert angles.shape == (len(quats), 3)
    back = KR.from_euler(seq, angles, degrees=degrees)
    rad = np.deg2rad(angles) if degrees else angles
    tol = _euler_roundtrip_tolerance(rad, seq)
    err = np.abs(back.as_matrix() - SR.from_quat(quats).as_matrix()).max(axis=(1, 2))
    bad = err > tol
    assert not bad.any(), f"{seq}: worst {err[bad].max()} at {np.flatnonzero(bad)[:5]}"


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_euler_angle_ranges(quats, seq):
    """First/third angles in [-pi, pi], middle in [-pi/2, pi/2] or [0, pi]."""
    a = KR.from_quat(quats).as_euler(seq, suppress_warnings=True)
    eps = 1e-15
    assert np.all(np.abs(a[:, [0, 2]]) <= np.pi + eps)
    if is_proper(seq):
        assert np.all((a[:, 1] >= -eps) & (a[:, 1] <= np.pi + eps))
    else:
        assert np.all(np.abs(a[:, 1]) <= np.pi / 2 + eps)


DAVENPORT_AXES = {
    "xyz": np.eye(3),
    "zxz": np.array([[0, 0, 1], [1, 0, 0], [0, 0, 1.0]]),
    "oblique": np.array([unit([1, 1, 0]), [0, 0, 1], unit([2, 1, 0])]),
    "skew_first": np.array([unit([1, 2, 0]), [0, 0, 1], unit([1, 0.5, 0])]),
}


@pytest.mark.parametrize("axes", list(DAVENPORT_AXES.values()), ids=list(DAVENPORT_AXES))
@pytest.mark.parametrize("order", ["extrinsic", "intrinsic", "e", "i"])
def test_davenport_roundtrip(quats, axes, order):
    r = KR.from_quat(quats)
    angles = r.as_davenport(axes, order, suppress_warnings=True)
    back = KR.from_davenport(axes, order, angles)
    err = np.abs(back.as_matrix() - SR.from_quat(quats).as_matrix()).max(axis=(1, 2))
    # Near-gimbal elements (scipy-compatible 1e-7 threshold) are only approximately
    # recovered; compare with scipy's own round-trip error there.
    s = SR.from_quat(quats)
    s_err = np.abs(SR.from_davenport(axes, order, s.as_davenport(axes, order, suppress_warnings=True)).as_matrix() - s.as_matrix()).max(axis=(1, 2))
    assert np.all(err <= np.maximum(1e-13, 4 * s_err)), f"worst {err.max()}"


@given(rv=rotvecs(max_abs=3.0))
def test_rotvec_roundtrip_property(rv):
    """For |rv| < pi, as_rotvec(from_rotvec(rv)) == rv."""
    if np.linalg.norm(rv) >= np.pi - 1e-6:
        rv = rv * (np.pi - 1e-3) / np.linalg.norm(rv)
    assert_rotvec_close(KR.from_rotvec(rv).as_rotvec(), rv, rtol=1e-14, atol=1e-300)


@given(q=unit_quats(), seq=st.sampled_from(ALL_SEQS))
def test_euler_roundtrip_property(q, seq):
    r = KR.from_quat(q)
    a = r.as_euler(seq, suppress_warnings=True)
    tol = _euler_roundtrip_tolerance(a, seq)
    assert_same_matrix(KR.from_euler(seq, a), SR.from_quat(q), atol=float(tol))


# ---------------------------------------------------------------------------------------
# Gimbal lock
# ---------------------------------------------------------------------------------------


def _gimbal_angle_sets(seq):
    """Angle triples with the middle angle exactly at its singular value(s)."""
    mids = [0.0, np.pi] if is_proper(seq) else [np.pi / 2, -np.pi / 2]
    outer = [(0.3, 0.5), (-2.0, 1.1), (0.0, 0.0), (3.0, -3.0)]
    return np.array([[a, m, c] for m in mids for a, c in outer])


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_gimbal_lock_matches_scipy_and_warns(seq):
    angles = _gimbal_angle_sets(seq)
    quats = SR.from_euler(seq, angles).as_quat()
    r = KR.from_quat(quats)
    with pytest.warns(UserWarning, match=GIMBAL_MSG):
        k = r.as_euler(seq)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = SR.from_quat(quats).as_euler(seq)
    # Angles: the third is set to zero like scipy, the rest equal scipy's.
    assert np.all(np.abs(k[:, 2]) <= 1e-15), k
    assert_angles_close(k, s, atol=1e-12)
    np.testing.assert_allclose(k[:, 1], s[:, 1], rtol=0, atol=1e-12)  # middle: no wrap
    # Matrices: compare matrices, not angles, for the round trip.
    assert_same_matrix(KR.from_euler(seq, k), SR.from_quat(quats), atol=1e-12)


@pytest.mark.parametrize("seq", ["xyz", "ZYX", "zxz", "YXY"])
def test_gimbal_lock_single_rotation_warns(seq):
    a = _gimbal_angle_sets(seq)[0]
    r = KR.from_quat(SR.from_euler(seq, a).as_quat())
    with pytest.warns(UserWarning, match=GIMBAL_MSG):
        k = r.as_euler(seq, degrees=True)
    assert k.shape == (3,)
    assert abs(k[2]) <= 1e-13


@pytest.mark.parametrize("seq", ["xyz", "ZYX", "zxz", "YXY", "xzy", "ZXZ"])
def test_gimbal_lock_suppressed(seq):
    angles = _gimbal_angle_sets(seq)
    r = KR.from_quat(SR.from_euler(seq, angles).as_quat())
    with no_warnings():
        k = r.as_euler(seq, suppress_warnings=True)
        k1 = r[0].as_euler(seq, suppress_warnings=True)
    assert np.all(np.abs(k[:, 2]) <= 1e-15)
    assert k1.shape == (3,)


@pytest.mark.parametrize("seq", ["xyz", "zxz", "XZY", "YZY"])
def test_no_warning_away_from_gimbal_lock(seq):
    angles = np.array([[0.3, 0.4 if not is_proper(seq) else 1.0, -0.2], [2.0, -0.8 if not is_proper(seq) else 2.5, 1.0]])
    r = KR.from_euler(seq, angles)
    with no_warnings():
        k = r.as_euler(seq)
    assert_angles_close(k, angles, atol=1e-13)


def test_gimbal_lock_warns_for_one_element_in_batch():
    angles = np.array([[0.1, 0.2, 0.3], [0.4, np.pi / 2, 0.0], [0.5, -0.6, 0.7]])
    r = KR.from_quat(SR.from_euler("xyz", angles).as_quat())
    with pytest.warns(UserWarning, match=GIMBAL_MSG):
        k = r.as_euler("xyz")
    assert_angles_close(k[[0, 2]], angles[[0, 2]], atol=1e-13)
    assert abs(k[1, 2]) <= 1e-15


@pytest.mark.parametrize("order", ["extrinsic", "intrinsic"])
def test_davenport_gimbal_lock(order):
    axes = np.eye(3)
    angles = np.array([[0.3, np.pi / 2, 0.5], [-1.0, -np.pi / 2, 0.2]])
    quats = SR.from_davenport(axes, order, angles).as_quat()
    r = KR.from_quat(quats)
    with pytest.warns(UserWarning, match=GIMBAL_MSG):
        k = r.as_davenport(axes, order)
    with no_warnings():
        k2 = r.as_davenport(axes, order, suppress_warnings=True)
    s = SR.from_quat(quats).as_davenport(axes, order, suppress_warnings=True)
    assert_angles_close(k, s, atol=1e-12)
    np.testing.assert_array_equal(k, k2)
    assert_same_matrix(KR.from_davenport(axes, order, k), SR.from_quat(quats), atol=1e-12)


# ---------------------------------------------------------------------------------------
# Differential tests against scipy (same inputs)
# ---------------------------------------------------------------------------------------

DIFF_QUATS = random_quats(300, seed=5)


def _well_conditioned(angles, seq, margin=1e-3):
    mid = angles[:, 1]
    d = np.minimum(np.abs(mid), np.abs(np.pi - mid)) if is_proper(seq) else np.abs(np.pi / 2 - np.abs(mid))
    return d > margin


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_as_euler_matches_scipy(seq):
    s = SR.from_quat(DIFF_QUATS).as_euler(seq)
    k = KR.from_quat(DIFF_QUATS).as_euler(seq)
    ok = _well_conditioned(s, seq)
    assert ok.sum() > 250
    assert_angles_close(k[ok], s[ok], atol=1e-12)
    np.testing.assert_allclose(k[ok, 1], s[ok, 1], rtol=0, atol=1e-12)  # middle: no wrap
    sd = SR.from_quat(DIFF_QUATS).as_euler(seq, degrees=True)
    kd = KR.from_quat(DIFF_QUATS).as_euler(seq, degrees=True)
    assert np.all(np.abs((kd[ok] - sd[ok] + 180) % 360 - 180) <= 1e-10)


@pytest.mark.parametrize("seq", ALL_SEQS + ["x", "Y", "xy", "ZX", "zy", "YZ"])
def test_from_euler_matches_scipy(seq):
    n = len(seq)
    angles = np.random.default_rng(3).uniform(-4, 4, size=(50, n))
    assert_same_rotation(KR.from_euler(seq, angles), SR.from_euler(seq, angles), atol=1e-15 * 4)
    deg = np.rad2deg(angles)
    assert_same_rotation(KR.from_euler(seq, deg, degrees=True), SR.from_euler(seq, deg, degrees=True), atol=1e-14)


@pytest.mark.parametrize(
    "name, fn, kind",
    [
        ("as_matrix", lambda R, q: R.from_quat(q).as_matrix(), "array"),
        ("as_rotvec", lambda R, q: R.from_quat(q).as_rotvec(), "rotvec"),
        ("as_rotvec_deg", lambda R, q: R.from_quat(q).as_rotvec(degrees=True), "rotvec"),
        ("as_mrp", lambda R, q: R.from_quat(q).as_mrp(), "rotvec"),
        ("magnitude", lambda R, q: R.from_quat(q).magnitude(), "array"),
        ("as_quat", lambda R, q: R.from_quat(q).as_quat(), "exact_quat"),
        ("as_quat_canonical", lambda R, q: R.from_quat(q).as_quat(canonical=True), "exact_quat"),
        ("as_quat_canonical_sf", lambda R, q: R.from_quat(q).as_quat(canonical=True, scalar_first=True), "exact_quat"),
        ("from_matrix", lambda R, q: R.from_matrix(SR.from_quat(q).as_matrix()).as_quat(), "quat"),
        ("from_rotvec", lambda R, q: R.from_rotvec(SR.from_quat(q).as_rotvec()).as_quat(), "quat"),
        ("from_mrp", lambda R, q: R.from_mrp(SR.from_quat(q).as_mrp()).as_quat(), "quat"),
        ("inv", lambda R, q: R.from_quat(q).inv().as_quat(), "exact_quat"),
    ],
    ids=lambda x: x if isinstance(x, str) else "",
)
@pytest.mark.parametrize("quats", [DIFF_QUATS, HARD_QUATS], ids=["random", "hard"])
def test_matches_scipy(name, fn, kind, quats):
    k, s = fn(KR, quats), fn(SR, quats)
    assert np.shape(k) == np.shape(s)
    if kind == "array":
        np.testing.assert_allclose(k, s, rtol=1e-13, atol=1e-15)
    elif kind == "rotvec":
        scale = 180 / np.pi if name.endswith("deg") else 1.0
        assert_rotvec_close(k / scale, s / scale, rtol=1e-13, atol=1e-300)
    elif kind == "quat":
        assert_same_rotation(k, s, atol=1e-14)
    else:  # as_quat: same sign as scipy, not just the same rotation
        np.testing.assert_allclose(k, s, rtol=0, atol=1e-15)


def test_as_quat_canonical_ties():
    """canonical=True: w > 0, and for w == 0 the first non-zero of x, y, z is positive."""
    q = np.array([[0, -1, 1, 0], [0, 0, -1, 0], [-1, 0, 0, 0], [0.6, -0.8, 0, 0], [1, 2, 3, -4], [0, 0, 0, -1]], dtype=float)
    k = KR.from_quat(q).as_quat(canonical=True)
    s = SR.from_quat(q).as_quat(canonical=True)
    np.testing.assert_array_equal(np.sign(k), np.sign(s))
    np.testing.assert_allclose(k, s, rtol=0, atol=1e-16)
    expected_first_nonzero_positive = [[0, 1, -1, 0], [0, 0, 1, 0], [1, 0, 0, 0], [0.6, -0.8, 0, 0]]
    np.testing.assert_allclose(k[:4], unit(expected_first_nonzero_positive), atol=1e-16)


@pytest.mark.parametrize("angle", [0.0, 1e-300, 1e-12, 1e-6, 1.0, np.pi - 1e-9, np.pi, 4.0, 2 * np.pi - 1e-9])
def test_rotvec_magnitude_beyond_pi(angle):
    """from_rotvec accepts any length; the rotation is by |rv| about rv/|rv|."""
    axis = unit([0.3, -0.4, 0.8])
    rv = angle * axis
    k = KR.from_rotvec(rv)
    assert_same_rotation(k, SR.from_rotvec(rv), atol=1e-15 * 2)
    # Hand value: q = (sin(t/2) n, cos(t/2)); the angle of rv is `angle` to about an ulp.
    hand_tol = max(2 * np.spacing(angle), 8e-16)
    assert_same_rotation(k, np.append(np.sin(angle / 2) * axis, np.cos(angle / 2)), atol=hand_tol)
    # |rv| is only known to ~1 ulp of `angle` (the components of rv are rounded), and
    # 2 pi is computed in mpmath so that the expected magnitude is exact.
    expected_mag = angle if angle <= np.pi else float(2 * mp.pi - mp.mpf(angle))
    assert abs(k.magnitude() - expected_mag) <= 4e-16 * angle + 1e-300


@pytest.mark.parametrize("eps", [1e-300, 1e-12, 1e-9, 1e-6])
def test_quaternion_near_minus_one(eps):
    """q = (eps n, -1): a rotation by 2 atan(eps) about -n (hand derived)."""
    n = unit([1, 2, -2])
    q = np.append(eps * n, -1.0)
    r = KR.from_quat(q)
    expected = -2 * np.arctan(eps) * n
    assert_rotvec_close(r.as_rotvec(), expected, rtol=1e-15, atol=1e-320)
    # Both are within about 1 ulp of the exact matrix, not always on the same side
    # (eps = 1e-6, diagonal: kinemath +0.8, scipy -1.2 in units of 2^-53, the ulp below 1).
    assert_same_matrix(r.as_matrix(), SR.from_quat(q).as_matrix(), atol=2.3e-16)
    np.testing.assert_allclose(r.as_quat(canonical=True), -q / np.linalg.norm(q), rtol=0, atol=4.5e-16)


@pytest.mark.parametrize("eps", [1e-300, 1e-12, 1e-9, 1e-6, 0.3])
def test_magnitude_small_angle_relative_accuracy(eps):
    """magnitude() of (eps n, +-1) is 2 atan(eps) to relative rounding, even at 1e-300.

    (scipy returns 0 for eps = 1e-300; kinemath promises relative accuracy.)
    """
    n = unit([1, 2, -2])
    for w in (1.0, -1.0):
        q = np.append(eps * n, w)
        mag = KR.from_quat(q).magnitude()
        exact = float(2 * mp.atan(mp.mpf(eps) * mp.sqrt(sum(mp.mpf(c) ** 2 for c in n))))
        assert abs(mag - exact) <= 4e-16 * exact


@pytest.mark.parametrize("axis", [[1, 0, 0], [0, -1, 0], [1, 1, 1], [0.3, -0.5, 0.81], [-1, 1e-8, 0]])
def test_matrix_of_exact_half_turn(axis):
    """Angle pi: R = 2 n n^T - I (hand derived); from_matrix recovers +-n."""
    n = unit(axis)
    m = 2 * np.outer(n, n) - np.eye(3)
    r = KR.from_matrix(m)
    assert abs(r.magnitude() - np.pi) <= 1e-15
    assert_rotvec_close(r.as_rotvec(), np.pi * n, rtol=1e-15)
    assert_same_matrix(r.as_matrix(), m, atol=1e-15)
    assert_same_matrix(KR.from_quat(np.append(n, 0.0)).as_matrix(), m, atol=1e-15)


def test_from_matrix_not_orthogonal_matches_scipy():
    """A slightly non-orthogonal matrix maps to the nearest rotation (like scipy)."""
    rng = np.random.default_rng(4)
    m = SR.from_quat(random_quats(20, seed=9)).as_matrix() + 1e-3 * rng.normal(size=(20, 3, 3))
    assert_same_rotation(KR.from_matrix(m), SR.from_matrix(m), atol=1e-12)
    # assume_valid=True on valid matrices gives the same rotation.
    valid = SR.from_quat(random_quats(20, seed=10)).as_matrix()
    assert_same_rotation(KR.from_matrix(valid, assume_valid=True), SR.from_matrix(valid), atol=1e-15 * 4)


@pytest.mark.parametrize("axes", list(DAVENPORT_AXES.values()), ids=list(DAVENPORT_AXES))
@pytest.mark.parametrize("order", ["extrinsic", "intrinsic"])
def test_davenport_matches_scipy(axes, order):
    s = SR.from_quat(DIFF_QUATS).as_davenport(axes, order, suppress_warnings=True)
    k = KR.from_quat(DIFF_QUATS).as_davenport(axes, order, suppress_warnings=True)
    # Away from the (axis-dependent) singularity the angles are well conditioned;
    # compare on elements where scipy's round trip is exact.
    sr = SR.from_quat(DIFF_QUATS)
    back_err = np.abs(SR.from_davenport(axes, order, s).as_matrix() - sr.as_matrix()).max(axis=(1, 2))
    ok = back_err < 1e-12
    assert ok.sum() > 250
    assert_angles_close(k[ok], s[ok], atol=1e-10)
    angles = np.random.default_rng(1).uniform(-3, 3, size=(40, 3))
    assert_same_rotation(KR.from_davenport(axes, order, angles), SR.from_davenport(axes, order, angles), atol=1e-14)
    assert_same_rotation(
        KR.from_davenport(axes, order, np.rad2deg(angles), degrees=True),
        SR.from_davenport(axes, order, np.rad2deg(angles), degrees=True),
        atol=1e-14,
    )


def test_davenport_equals_euler_for_basis_axes():
    """Davenport with basis axes is Euler: compare with scipy's from_euler (hand mapping)."""
    angles = np.random.default_rng(2).uniform(-3, 3, size=(30, 3))
    assert_same_rotation(KR.from_davenport(np.eye(3), "extrinsic", angles), SR.from_euler("xyz", angles), atol=1e-14)
    assert_same_rotation(KR.from_davenport(np.eye(3)[[2, 0, 2]], "intrinsic", angles), SR.from_euler("ZXZ", angles), atol=1e-14)


@pytest.mark.parametrize("seq", ["x", "y", "z", "X", "Y", "Z"])
def test_single_axis_euler_hand_value(seq):
    """A one-axis sequence is a rotation about that basis axis (hand value)."""
    t = 0.7
    axis = np.eye(3)["xyz".index(seq.lower())]
    expected = np.append(np.sin(t / 2) * axis, np.cos(t / 2))
    assert_same_rotation(KR.from_euler(seq, t), expected, atol=2e-16 * 2)
    assert_same_rotation(KR.from_euler(seq, 40.10737, degrees=True), SR.from_euler(seq, 40.10737, degrees=True), atol=1e-15)


def test_extrinsic_vs_intrinsic_hand_value():
    """'xyz' extrinsic = Rz Ry Rx; 'XYZ' intrinsic = Rx Ry Rz (matrix products by hand)."""
    a, b, c = 0.3, -0.7, 1.9

    def rx(t):
        return np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])

    def ry(t):
        return np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])

    def rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])

    assert_same_matrix(KR.from_euler("xyz", [a, b, c]), rz(c) @ ry(b) @ rx(a), atol=1e-15)
    assert_same_matrix(KR.from_euler("XYZ", [a, b, c]), rx(a) @ ry(b) @ rz(c), atol=1e-15)
    assert_same_matrix(KR.from_euler("zxz", [a, b, c]), rz(c) @ rx(b) @ rz(a), atol=1e-15)


@given(angles=euler_angles(), seq=st.sampled_from(TAIT_BRYAN + PROPER_EULER))
def test_from_euler_property_vs_scipy(angles, seq):
    assert_same_rotation(KR.from_euler(seq, angles), SR.from_euler(seq, angles), atol=1e-15 * 4)


# ---------------------------------------------------------------------------------------
# Error bounds against mpmath (the formulas of as_matrix, apply and as_rotvec)
# ---------------------------------------------------------------------------------------

ULP = 2.0**-52


def _mp_matrix(q):
    """R(q / |q|) at 40 digits, from the exact float64 components."""
    with mp.workdps(40):
        x, y, z, w = (mp.mpf(float(t)) for t in q)
        n2 = x * x + y * y + z * z + w * w
        return [
            [(w * w + x * x - y * y - z * z) / n2, 2 * (x * y - z * w) / n2, 2 * (x * z + y * w) / n2],
            [2 * (x * y + z * w) / n2, (w * w - x * x + y * y - z * z) / n2, 2 * (y * z - x * w) / n2],
            [2 * (x * z - y * w) / n2, 2 * (y * z + x * w) / n2, (w * w - x * x - y * y + z * z) / n2],
        ]


def _bound_quats():
    rng = np.random.default_rng(20261216)
    q = rng.normal(size=(300, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    return q


def test_as_matrix_and_apply_within_two_ulp_of_mpmath():
    """Both go through the matrix divided by |q|^2: Frobenius error of the matrix and
    relative error of R v within 2.5 ulp (the cross-product form of apply reached 5.8)."""
    q = _bound_quats()
    v = np.random.default_rng(7).normal(size=(len(q), 3))
    r = KR.from_quat(q)
    mats, out = r.as_matrix(), r.apply(v)
    stored = r.as_quat()
    worst_m = worst_v = 0.0
    with mp.workdps(40):
        for i in range(len(q)):
            ref = _mp_matrix(stored[i])
            em = mp.sqrt(sum((mp.mpf(float(mats[i][a][b])) - ref[a][b]) ** 2 for a in range(3) for b in range(3)))
            rv = [sum(ref[a][b] * mp.mpf(float(v[i][b])) for b in range(3)) for a in range(3)]
            ev = mp.sqrt(sum((mp.mpf(float(out[i][a])) - rv[a]) ** 2 for a in range(3))) / mp.sqrt(
                sum(t * t for t in rv)
            )
            worst_m, worst_v = max(worst_m, float(em) / ULP), max(worst_v, float(ev) / ULP)
    assert worst_m <= 2.5, worst_m
    assert worst_v <= 2.5, worst_v


def test_as_rotvec_within_four_ulp_of_mpmath():
    """The unit axis times 2 atan2(|v|, w): absolute error within 4 ulp at angle scale
    (the angle / sin(angle / 2) factor form reached 6.1), at random and near-pi angles."""
    q = _bound_quats()
    rng = np.random.default_rng(11)
    ax = unit(rng.normal(size=(150, 3)))
    ang = np.pi - 10.0 ** rng.uniform(-12, -3, 150)
    q = np.concatenate([q, np.hstack([ax * np.sin(ang / 2)[:, None], np.cos(ang / 2)[:, None]])])
    stored = KR.from_quat(q).as_quat()
    got = KR.from_quat(q).as_rotvec()
    worst = 0.0
    with mp.workdps(40):
        for i in range(len(q)):
            x, y, z, w = (mp.mpf(float(t)) for t in stored[i])
            if w < 0:
                x, y, z, w = -x, -y, -z, -w
            vn = mp.sqrt(x * x + y * y + z * z)
            f = 2 * mp.atan2(vn, w) / vn
            e = mp.sqrt(sum((mp.mpf(float(got[i][a])) - c * f) ** 2 for a, c in enumerate((x, y, z))))
            worst = max(worst, float(e) / ULP)
    assert worst <= 4.0, worst
