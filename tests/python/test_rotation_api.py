"""The ``Rotation`` API against scipy 1.17: shapes, dtypes, single-ness, composition,
group laws, mean / reduce / align_vectors / create_group / random, container protocol,
pickling, copying and repr.
"""

from __future__ import annotations

import copy
import pickle
import warnings

import numpy as np
import pytest
import quaternion as npq
from hypothesis import given
from hypothesis import strategies as st

from conftest import (
    KR,
    SR,
    assert_same_matrix,
    assert_same_rotation,
    random_quats,
    random_vectors,
    rotation_angle,
    unit_quats,
    vectors,
)

LEADING_SHAPES = [(), (5,), (2, 3), (2, 1, 3), (1,), (0,)]

#: Normalising the same input may differ by an ulp between implementations.
ULP = 4.5e-16


def assert_quats_equal(k, s):
    """Same stored quaternions (sign included), to normalisation rounding."""
    k, s = np.asarray(k), np.asarray(s)
    assert k.shape == s.shape, f"shape {k.shape} != {s.shape}"
    np.testing.assert_allclose(k, s, rtol=0, atol=ULP)
SHAPE_IDS = ["single", "N", "2x3", "2x1x3", "1", "empty"]


def _quats(shape, seed=0):
    return random_quats(shape, seed=seed) if shape != () else random_quats(1, seed=seed)[0]


def _inputs(shape, seed=0):
    """Inputs of every kind, derived by scipy from the same random quaternions."""
    q = _quats(shape, seed)
    s = SR.from_quat(q)
    return {
        "quat": q,
        "matrix": s.as_matrix(),
        "rotvec": s.as_rotvec(),
        "mrp": s.as_mrp(),
        "euler": s.as_euler("xyz"),
        "euler_deg": s.as_euler("ZXZ", degrees=True),
    }


CONSTRUCTORS = {
    "from_quat": lambda R, d: R.from_quat(d["quat"]),
    "from_quat_scalar_first": lambda R, d: R.from_quat(np.roll(d["quat"], 1, axis=-1), scalar_first=True),
    "from_matrix": lambda R, d: R.from_matrix(d["matrix"]),
    "from_matrix_assume_valid": lambda R, d: R.from_matrix(d["matrix"], assume_valid=True),
    "from_rotvec": lambda R, d: R.from_rotvec(d["rotvec"]),
    "from_mrp": lambda R, d: R.from_mrp(d["mrp"]),
    "from_euler": lambda R, d: R.from_euler("xyz", d["euler"]),
    "from_euler_deg": lambda R, d: R.from_euler("ZXZ", d["euler_deg"], degrees=True),
    "from_davenport": lambda R, d: R.from_davenport(np.eye(3), "extrinsic", d["euler"]),
}

# Output methods: (call, comparison kind).  "rot" outputs are Rotations compared as such.
OUTPUTS = {
    "as_quat": (lambda r: r.as_quat(canonical=True), "array"),
    "as_quat_sf": (lambda r: r.as_quat(canonical=True, scalar_first=True), "array"),
    "as_matrix": (lambda r: r.as_matrix(), "array"),
    "as_rotvec": (lambda r: r.as_rotvec(), "array"),
    "as_rotvec_deg": (lambda r: r.as_rotvec(degrees=True), "array"),
    "as_mrp": (lambda r: r.as_mrp(), "array"),
    "as_euler": (lambda r: r.as_euler("zyx"), "array"),
    "as_euler_deg": (lambda r: r.as_euler("XZX", degrees=True), "array"),
    "as_davenport": (lambda r: r.as_davenport(np.eye(3)[[2, 0, 1]], "intrinsic"), "array"),
    "magnitude": (lambda r: r.magnitude(), "array"),
    "apply_one": (lambda r: r.apply([1.0, -2.0, 0.5]), "array"),
    "apply_inverse": (lambda r: r.apply([1.0, -2.0, 0.5], inverse=True), "array"),
    "inv": (lambda r: r.inv(), "rot"),
    "pow": (lambda r: r**0.5, "rot"),
    "square": (lambda r: r * r, "rot"),
    "approx_equal": (lambda r: r.approx_equal(r), "array"),
}


def _compare_outputs(k, s, kind, tol=1e-12):
    if kind == "rot":
        assert isinstance(k, KR)
        assert k.shape == s.shape and k.single == s.single
        assert_same_rotation(k, s, atol=tol)
        return
    assert np.shape(k) == np.shape(s), f"shape {np.shape(k)} != scipy {np.shape(s)}"
    assert np.asarray(k).dtype == np.asarray(s).dtype, f"dtype {np.asarray(k).dtype} != scipy {np.asarray(s).dtype}"
    assert np.ndim(k) == np.ndim(s)
    if np.asarray(s).dtype == bool:
        np.testing.assert_array_equal(k, s)
    else:
        np.testing.assert_allclose(k, s, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("shape", LEADING_SHAPES, ids=SHAPE_IDS)
@pytest.mark.parametrize("ctor", list(CONSTRUCTORS), ids=list(CONSTRUCTORS))
def test_constructor_shapes_and_outputs(ctor, shape):
    """Every constructor x every output: shape, single-ness, len, dtype and value vs scipy."""
    d = _inputs(shape)
    k, s = CONSTRUCTORS[ctor](KR, d), CONSTRUCTORS[ctor](SR, d)
    assert isinstance(k, KR)
    assert k.shape == s.shape
    assert k.single == s.single
    if s.single:
        with pytest.raises(TypeError):
            len(k)
    else:
        assert len(k) == len(s)
    for name, (fn, kind) in OUTPUTS.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # possible gimbal-lock warnings
            try:
                _compare_outputs(fn(k), fn(s), kind)
            except AssertionError as e:
                raise AssertionError(f"{name}: {e}") from None


def test_magnitude_single_is_scalar():
    k, s = KR.from_rotvec([0.1, 0.2, 0.3]).magnitude(), SR.from_rotvec([0.1, 0.2, 0.3]).magnitude()
    assert np.ndim(k) == 0 and np.ndim(s) == 0
    assert abs(float(k) - np.sqrt(0.14)) <= 1e-16


def test_approx_equal_shape_matches_scipy():
    """scipy 1.17 returns a (1,) array even for two single rotations."""
    a, b = KR.from_rotvec([0.1, 0, 0]), KR.from_rotvec([0.1, 0, 1e-9])
    s = SR.from_rotvec([0.1, 0, 0]).approx_equal(SR.from_rotvec([0.1, 0, 1e-9]))
    k = a.approx_equal(b)
    assert np.shape(k) == np.shape(s)
    np.testing.assert_array_equal(k, s)


@pytest.mark.parametrize(
    "atol, degrees",
    [(None, False), (1e-3, False), (0.05, True), (1e-9, False), (0.5, True)],
)
def test_approx_equal_vs_scipy(atol, degrees):
    p = random_quats(40, seed=2)
    eps = np.random.default_rng(0).normal(size=(40, 3)) * np.logspace(-12, -1, 40)[:, None]
    q = (SR.from_rotvec(eps) * SR.from_quat(p)).as_quat()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k = KR.from_quat(p).approx_equal(KR.from_quat(q), atol=atol, degrees=degrees)
        s = SR.from_quat(p).approx_equal(SR.from_quat(q), atol=atol, degrees=degrees)
    np.testing.assert_array_equal(k, s)
    assert 0 < s.sum() < 40 or atol is None


def test_approx_equal_ignores_sign():
    q = random_quats(10, seed=3)
    assert np.all(KR.from_quat(q).approx_equal(KR.from_quat(-q)))


# ---------------------------------------------------------------------------------------
# identity / random
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"num": 3}, {"num": 0}, {"num": 1}, {"shape": (2, 3)}, {"shape": 4}, {"shape": ()}, {"shape": (2, 0)}],
    ids=str,
)
def test_identity_vs_scipy(kwargs):
    k, s = KR.identity(**kwargs), SR.identity(**kwargs)
    assert k.shape == s.shape and k.single == s.single
    assert_quats_equal(k.as_quat(), s.as_quat())
    np.testing.assert_array_equal(k.as_matrix(), s.as_matrix())


@pytest.mark.parametrize(
    "call",
    [
        lambda R: R.random(rng=0),
        lambda R: R.random(rng=12345),
        lambda R: R.random(5, rng=1),
        lambda R: R.random(num=5, rng=np.random.default_rng(2)),
        lambda R: R.random(shape=(2, 3), rng=3),
        lambda R: R.random(shape=(4,), rng=np.random.default_rng(4)),
        lambda R: R.random(1, rng=5),
        lambda R: R.random(0, rng=5),
        lambda R: R.random(6, 7),  # positional seed: legacy RandomState semantics
        lambda R: R.random(6, np.random.default_rng(8)),
        lambda R: R.random(None, 9),
        lambda R: R.random(3, random_state=10),
        lambda R: R.random(3, random_state=np.random.RandomState(11)),
        lambda R: R.random(rng=np.random.default_rng(13)),
    ],
    ids=[
        "single_seed0", "single_seed12345", "num_seed", "num_generator", "shape_seed", "shape_generator",
        "num1", "num0", "positional_seed", "positional_generator", "positional_none_num", "random_state",
        "random_state_RandomState", "single_generator",
    ],
)
def test_random_same_as_scipy(call):
    """Same seed / Generator -> the very same quaternions as scipy (sign included)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        k, s = call(KR), call(SR)
    assert k.shape == s.shape and k.single == s.single
    np.testing.assert_allclose(k.as_quat(), s.as_quat(), rtol=0, atol=1e-15)


def test_random_consumes_generator_like_scipy():
    """After drawing, the Generator is in the same state as after scipy's draw."""
    g1, g2 = np.random.default_rng(99), np.random.default_rng(99)
    KR.random(7, rng=g1)
    SR.random(7, rng=g2)
    assert g1.random() == g2.random()
    KR.random(rng=g1)
    SR.random(rng=g2)
    assert g1.random() == g2.random()


BIT_GENERATORS = [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox, np.random.SFC64]


@pytest.mark.parametrize("bit_generator", BIT_GENERATORS, ids=lambda b: b.__name__)
def test_single_random_takes_numpys_standard_normal_draws(bit_generator):
    """One rotation at a time, 5000 times: each is exactly numpy's standard_normal(4) of a
    twin generator, normalised (numpy's ziggurat takes its slower branches in under 1%
    of draws: here still a hundred times or more),
    and the two generators end in the same state; the first 200 also against scipy."""
    g, twin, g_scipy = (np.random.Generator(bit_generator(2026)) for _ in range(3))
    for i in range(5000):
        got = KR.random(rng=g).as_quat()
        np.testing.assert_array_equal(got, KR.from_quat(twin.standard_normal(4)).as_quat())
        if i < 200:
            np.testing.assert_allclose(got, SR.random(rng=g_scipy).as_quat(), rtol=0, atol=1e-15)
    assert g.random() == twin.random()


def test_single_random_from_a_generator_subclass_uses_its_method():
    """A Generator subclass may override standard_normal: its draws are taken then."""

    class Fixed(np.random.Generator):
        def standard_normal(self, size=None, dtype=np.float64, out=None):
            return np.array([0.0, 0.0, 3.0, 4.0])

        def normal(self, loc=0.0, scale=1.0, size=None):
            return np.array([0.0, 0.0, 3.0, 4.0])

    for draw in (KR._random_one, lambda rng: KR.random(rng=rng)):
        np.testing.assert_allclose(draw(Fixed(np.random.PCG64(0))).as_quat(), [0, 0, 0.6, 0.8], rtol=0, atol=2.3e-16)


def test_single_random_shares_the_generator_with_other_threads():
    """numpy draws large blocks without the GIL, under the bit generator's lock. One
    rotation at a time from the main thread while another thread draws blocks from the
    same Generator: if every draw is whole (taken under the lock), the draws are the
    first n of the stream in some order, so the generator ends where a twin does after
    n draws."""
    import threading

    g, twin = np.random.default_rng(7), np.random.default_rng(7)
    blocks, block, singles = 40, 100_000, 3000
    worker = threading.Thread(target=lambda: [g.standard_normal(block) for _ in range(blocks)])
    worker.start()
    for _ in range(singles):
        KR.random(rng=g)
    worker.join()
    twin.standard_normal(blocks * block + 4 * singles)
    assert g.random() == twin.random()


def test_random_is_uniform_enough():
    """Haar measure: w has density (2/pi) sqrt(1 - w^2) on [-1, 1], so E[|w|] = 4 / (3 pi)
    and E[w^2] = 1/4 (hand values; tolerances are ~5 standard errors)."""
    q = KR.random(20000, rng=1).as_quat()
    assert abs(np.abs(q[:, 3]).mean() - 4 / (3 * np.pi)) < 0.01
    assert abs((q[:, 3] ** 2).mean() - 0.25) < 0.01
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-15)


# ---------------------------------------------------------------------------------------
# Composition, power, apply
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "sp, sq",
    [((), ()), ((), (4,)), ((4,), ()), ((4,), (4,)), ((1,), ()), ((), (1,)), ((5, 1), (6,)), ((2, 3), (2, 3)), ((2, 1), (1, 3)), ((1,), (4,))],
    ids=str,
)
def test_composition_broadcasting_vs_scipy(sp, sq):
    p, q = _quats(sp, 1), _quats(sq, 2)
    k = KR.from_quat(p) * KR.from_quat(q)
    s = SR.from_quat(p) * SR.from_quat(q)
    assert k.shape == s.shape and k.single == s.single
    assert_same_rotation(k, s, atol=1e-15 * 4)
    # Double cover: the product's quaternion is the Hamilton product, sign included.
    np.testing.assert_allclose(k.as_quat(), s.as_quat(), rtol=0, atol=1e-15)


def test_composition_is_hamilton_product():
    """(p * q).as_quat() == p q (Hamilton product, numpy-quaternion, wxyz), sign kept."""
    p, q = random_quats(50, seed=3), random_quats(50, seed=4)
    k = (KR.from_quat(p) * KR.from_quat(q)).as_quat()
    ref = npq.as_float_array(npq.as_quat_array(np.roll(p, 1, -1)) * npq.as_quat_array(np.roll(q, 1, -1)))
    np.testing.assert_allclose(k, np.roll(ref, -1, -1), rtol=0, atol=1e-15)


def test_inv_keeps_w_sign():
    """inv() negates the vector part only (double-cover guarantee)."""
    q = random_quats(20, seed=5)
    np.testing.assert_allclose(KR.from_quat(q).inv().as_quat(), q * [-1, -1, -1, 1], rtol=0, atol=4.5e-16)


def test_mul_foreign_operand_returns_notimplemented():
    r = KR.from_rotvec([0.1, 0.2, 0.3])
    with pytest.raises(TypeError):
        r * 3
    with pytest.raises(TypeError):
        3 * r
    with pytest.raises(TypeError):
        r * np.eye(3).tolist()
    assert r.__mul__(3) is NotImplemented
    assert r.__mul__(SR.identity()) is NotImplemented or isinstance(r.__mul__(SR.identity()), KR)


def test_mul_defers_to_rmul():
    class Other:
        def __rmul__(self, other):
            return ("rmul", other)

    r = KR.identity(2)
    out = r * Other()
    assert out[0] == "rmul" and out[1] is r


@pytest.mark.parametrize("n", [0, 1, -1, 2, 3, -2, 0.5, -0.25, 1e-9, 2.5, 7.0])
@pytest.mark.parametrize("shape", [(), (6,), (2, 3)], ids=["single", "N", "2x3"])
def test_pow_vs_scipy(n, shape):
    q = _quats(shape, 6)
    k, s = KR.from_quat(q) ** n, SR.from_quat(q) ** n
    assert k.shape == s.shape and k.single == s.single
    assert_same_rotation(k, s, atol=1e-13)


@pytest.mark.parametrize("n", [2, 3, -1, 0])
def test_integer_pow_is_repeated_product(n):
    r = KR.from_quat(random_quats(8, seed=7))
    expected = SR.identity(8)
    base = SR.from_quat(r.as_quat()) if n >= 0 else SR.from_quat(r.as_quat()).inv()
    for _ in range(abs(n)):
        expected = expected * base
    assert_same_rotation(r**n, expected, atol=1e-14)


@pytest.mark.parametrize(
    "rshape, vshape",
    [((), (3,)), ((), (4, 3)), ((), (2, 5, 3)), ((4,), (3,)), ((4,), (4, 3)), ((1,), (3,)), ((1,), (4, 3)), ((4,), (1, 3)), ((2, 3), (3,)), ((2, 3), (3, 3)), ((2, 3), (2, 1, 3)), ((0,), (3,))],
    ids=str,
)
@pytest.mark.parametrize("inverse", [False, True])
def test_apply_shapes_vs_scipy(rshape, vshape, inverse):
    q = _quats(rshape, 8)
    v = random_vectors(vshape[:-1], seed=9) if vshape != (3,) else np.array([0.3, -1.2, 2.0])
    k = KR.from_quat(q).apply(v, inverse=inverse)
    s = SR.from_quat(q).apply(v, inverse=inverse)
    assert k.shape == s.shape and k.dtype == s.dtype
    np.testing.assert_allclose(k, s, rtol=1e-14, atol=1e-14)


def test_apply_hand_value():
    """90 deg about z maps x to y (hand value); inverse maps y back to x."""
    r = KR.from_quat([0, 0, 1, 1])
    np.testing.assert_allclose(r.apply([1, 0, 0]), [0, 1, 0], atol=4.5e-16)
    np.testing.assert_allclose(r.apply([0, 1, 0], inverse=True), [1, 0, 0], atol=4.5e-16)
    np.testing.assert_allclose(r.apply([[1, 0, 0], [0, 0, 5]]), [[0, 1, 0], [0, 0, 5]], atol=2e-15)


# ---------------------------------------------------------------------------------------
# Group laws (hypothesis)
# ---------------------------------------------------------------------------------------


@given(p=unit_quats(), q=unit_quats(), r=unit_quats())
def test_composition_associative(p, q, r):
    P, Q, R_ = KR.from_quat(p), KR.from_quat(q), KR.from_quat(r)
    assert_same_rotation((P * Q) * R_, P * (Q * R_), atol=1e-15 * 8)


@given(p=unit_quats())
def test_inverse_and_identity(p):
    P = KR.from_quat(p)
    assert_same_rotation(P * P.inv(), SR.identity(), atol=1e-15 * 4)
    assert_same_rotation(P.inv() * P, SR.identity(), atol=1e-15 * 4)
    assert_same_rotation(KR.identity() * P, p, atol=1e-16 * 4)
    assert_same_rotation(P * KR.identity(), p, atol=1e-16 * 4)
    assert abs(P.magnitude() - P.inv().magnitude()) <= 1e-15


@given(p=unit_quats(), q=unit_quats(), v=vectors())
def test_composition_apply(p, q, v):
    """(p * q).apply(v) == p.apply(q.apply(v)) and matches scipy."""
    P, Q = KR.from_quat(p), KR.from_quat(q)
    tol = 1e-14 * max(1.0, np.linalg.norm(v))
    np.testing.assert_allclose((P * Q).apply(v), P.apply(Q.apply(v)), rtol=0, atol=tol)
    np.testing.assert_allclose((P * Q).apply(v), (SR.from_quat(p) * SR.from_quat(q)).apply(v), rtol=0, atol=tol)
    np.testing.assert_allclose(P.apply(P.apply(v), inverse=True), v, rtol=0, atol=tol)
    assert_same_matrix(P * Q, SR.from_quat(p).as_matrix() @ SR.from_quat(q).as_matrix(), atol=1e-14)


@given(p=unit_quats(), t=st.floats(-3, 3, allow_nan=False))
def test_pow_law(p, t):
    """p**t has magnitude |t| * |p| (for |t| |p| <= pi) about the same axis (as scipy)."""
    P = KR.from_quat(p)
    assert_same_rotation(P**t, SR.from_quat(p) ** t, atol=1e-12)


@given(p=unit_quats(), v=vectors())
def test_apply_preserves_norm(p, v):
    out = KR.from_quat(p).apply(v)
    assert abs(np.linalg.norm(out) - np.linalg.norm(v)) <= 1e-14 * max(1, np.linalg.norm(v))


# ---------------------------------------------------------------------------------------
# mean / reduce / align_vectors / create_group
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "shape, weights, axis",
    [
        ((10,), None, None),
        ((10,), np.linspace(0.1, 2, 10), None),
        ((10,), np.array([0, 0, 1, 0, 0, 0, 0, 0, 0, 0.0]), None),
        ((2, 3), None, None),
        ((2, 3), None, 0),
        ((2, 3), None, 1),
        ((2, 3), None, -1),
        ((2, 3), None, (0, 1)),
        ((2, 3), np.array([1.0, 2.0, 3.0]), None),
        ((2, 3), np.array([[1.0, 2.0, 3.0], [0.5, 0.1, 4.0]]), 1),
        ((), None, None),
        ((), np.array([2.5]), None),
        ((), np.array([0.0]), None),
        ((), [2.5], None),
        ((), (3,), None),
        ((), [0.0], None),
        ((), [True], None),
        ((1,), None, None),
    ],
    ids=lambda x: str(x) if not isinstance(x, np.ndarray) else "w",
)
def test_mean_vs_scipy(shape, weights, axis):
    # Clustered rotations so the mean is well conditioned.
    base = SR.from_rotvec([0.3, -0.2, 1.0])
    q = (SR.from_rotvec(0.3 * random_vectors(shape, seed=11) if shape else 0.3 * random_vectors(1, seed=11)[0]) * base).as_quat()
    k = KR.from_quat(q).mean(weights=weights, axis=axis)
    s = SR.from_quat(q).mean(weights=weights, axis=axis)
    assert k.shape == s.shape and k.single == s.single
    assert_same_rotation(k, s, atol=1e-12)


def test_mean_hand_value():
    """The chordal mean of rotations by +-t about one axis is the identity; of one
    rotation repeated is that rotation."""
    r = KR.from_rotvec([[0, 0, 0.4], [0, 0, -0.4]])
    assert_same_rotation(r.mean(), [0, 0, 0, 1], atol=1e-15)
    q = np.tile(random_quats(1, seed=1), (5, 1))
    assert_same_rotation(KR.from_quat(q).mean(), q[0], atol=1e-14)
    assert_same_rotation(KR.from_rotvec([[0, 0, 0.2], [0, 0, 0.6]]).mean(weights=[1, 0]), SR.from_rotvec([0, 0, 0.2]), atol=1e-14)
    # one rotation, with no weight or a positive one: that rotation, bit for bit
    one = KR.from_quat(q[0])
    for w in (None, [3.0], (2,), [np.float64(0.5)], np.array([4.0])):
        m = one.mean(weights=w)
        assert m.single and np.array_equal(m.as_quat(), one.as_quat())
        assert not np.shares_memory(m._quat, one._quat)
    with pytest.raises(ValueError, match="non-negative"):
        one.mean(weights=[-1.0])


@pytest.mark.parametrize("left", [None, "O", "T", "D3"])
@pytest.mark.parametrize("right", [None, "I", "C4"])
@pytest.mark.parametrize("single", [False, True])
def test_reduce_vs_scipy(left, right, single):
    q = random_quats(25, seed=12)
    if single:
        q = q[0]
    lk = KR.from_quat(SR.create_group(left).as_quat()) if left else None
    rk = KR.from_quat(SR.create_group(right).as_quat()) if right else None
    ls = SR.create_group(left) if left else None
    rs = SR.create_group(right) if right else None
    k, kl, kr = KR.from_quat(q).reduce(lk, rk, return_indices=True)
    s, sl, sr = SR.from_quat(q).reduce(ls, rs, return_indices=True)
    assert k.shape == s.shape and k.single == s.single
    for ki, si in [(kl, sl), (kr, sr)]:
        if si is None:
            assert ki is None
        else:
            assert np.shape(ki) == np.shape(si)
    # The reduced magnitude is the same minimum as scipy's.
    np.testing.assert_allclose(k.magnitude(), s.magnitude(), rtol=0, atol=1e-12)
    # The returned indices reproduce the returned rotation: l[i] * p * r[j].
    p = SR.from_quat(q)
    expect = p
    if left:
        expect = SR.from_quat(ls.as_quat()[np.ravel(kl)].reshape(np.shape(q)[:-1] + (4,))) * expect
    if right:
        expect = expect * SR.from_quat(rs.as_quat()[np.ravel(kr)].reshape(np.shape(q)[:-1] + (4,)))
    assert_same_rotation(k, expect, atol=1e-12)
    if left is None or right is None:
        # Generic p: the minimiser is unique, so the result and indices are scipy's.
        # (With both groups, l p r and r' l' p r'' tie whenever r l = r'' r' l', and
        # any minimiser is correct.)
        assert_same_rotation(k, s, atol=1e-12)
        for ki, si in [(kl, sl), (kr, sr)]:
            if si is not None:
                np.testing.assert_array_equal(ki, si)
    # Without indices: the same rotation.
    assert_same_rotation(KR.from_quat(q).reduce(lk, rk), k, atol=1e-14)


def test_reduce_minimises_magnitude():
    """The reduced rotation has the smallest magnitude over l * p * r (brute force)."""
    q = random_quats(10, seed=13)
    group = SR.create_group("O")
    red = KR.from_quat(q).reduce(left=KR.from_quat(group.as_quat()))
    brute = np.min((SR.from_quat(group.as_quat()[:, None]) * SR.from_quat(q[None, :])).magnitude(), axis=0)
    np.testing.assert_allclose(red.magnitude(), brute, rtol=0, atol=1e-13)


def _align_case(n, seed, noise=0.05):
    rng = np.random.default_rng(seed)
    b = rng.normal(size=(n, 3))
    truth = SR.from_quat(random_quats(1, seed=seed)[0])
    a = truth.apply(b) + noise * rng.normal(size=(n, 3))
    return a, b


@pytest.mark.parametrize(
    "n, weights",
    [(5, None), (8, "random"), (3, "inf_first"), (2, "inf_first"), (6, "zeros_some")],
)
def test_align_vectors_vs_scipy(n, weights):
    a, b = _align_case(n, seed=n)
    w = {
        None: lambda: None,
        "random": lambda: np.random.default_rng(1).uniform(0.1, 3, n),
        "inf_first": lambda: np.r_[np.inf, np.ones(n - 1)],
        "zeros_some": lambda: np.r_[0.0, 1.0, 0.0, np.ones(n - 3)],
    }[weights]()
    k, krssd = KR.align_vectors(a, b, weights=w)
    s, srssd = SR.align_vectors(a, b, weights=w)
    assert k.single and k.shape == ()
    assert_same_rotation(k, s, atol=1e-10)
    assert abs(krssd - srssd) <= 1e-10
    assert np.ndim(krssd) == np.ndim(srssd)


def test_align_vectors_sensitivity_vs_scipy():
    a, b = _align_case(6, seed=2)
    k, krssd, ksens = KR.align_vectors(a, b, return_sensitivity=True)
    s, srssd, ssens = SR.align_vectors(a, b, return_sensitivity=True)
    assert_same_rotation(k, s, atol=1e-10)
    assert abs(krssd - srssd) <= 1e-10
    assert ksens.shape == ssens.shape == (3, 3)
    np.testing.assert_allclose(ksens, ssens, rtol=1e-9, atol=1e-12)


def test_align_vectors_scipy_docstring_example():
    """Hand values from scipy's docstring (sensitivity diag(0.2, ...), rssd 0.1414...)."""
    a = [[0, 1, 0], [0, 1, 1], [0, 1, 1]]
    b = [[1, 0, 0], [1, 1.1, 0], [1, 0.9, 0]]
    rot, rssd, sens = KR.align_vectors(a, b, return_sensitivity=True)
    assert_same_matrix(rot, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)
    assert abs(rssd - np.sqrt(0.02)) <= 1e-12
    np.testing.assert_allclose(sens, [[0.2, 0, 0], [0, 1.5, 1], [0, 1, 1]], atol=1e-12)


@pytest.mark.parametrize(
    "a, b",
    [([1, 0, 0], [0, 1, 0]), ([1, 2, 3], [-1, 0.5, 2]), ([1, 0, 0], [-1, 0, 0]), ([0, 0, 2], [0, 0, 5]), ([[1, 0, 0]], [[0, 0, 1]])],
    ids=["orthogonal", "generic", "antiparallel", "parallel", "one_row"],
)
def test_align_vectors_single_pair(a, b):
    """One pair: the minimal rotation taking b to a (like scipy)."""
    k, krssd = KR.align_vectors(a, b)
    s, srssd = SR.align_vectors(a, b)
    ua, ub = np.ravel(a) / np.linalg.norm(a), np.ravel(b) / np.linalg.norm(b)
    np.testing.assert_allclose(k.apply(ub), ua, atol=1e-12)
    angle = np.arctan2(np.linalg.norm(np.cross(ua, ub)), ua @ ub)
    assert abs(k.magnitude() - angle) <= 1e-12
    if angle < 3:  # at pi the axis is arbitrary
        assert_same_rotation(k, s, atol=1e-12)
    assert abs(krssd - srssd) <= 1e-12


def test_align_vectors_infinite_weight_exact_primary():
    """With an infinite weight the primary pair is aligned exactly (hand check)."""
    a = np.array([[0, 1, 0], [0, 1, 1.0], [1, 0, 0.2]])
    b = np.array([[1, 0, 0], [1, 2, 0.0], [0.1, 0, 1]])
    k, _ = KR.align_vectors(a, b, weights=[np.inf, 1, 1])
    np.testing.assert_allclose(k.apply(b[0]), a[0] / np.linalg.norm(a[0]) * np.linalg.norm(b[0]), atol=1e-12)


GROUPS = [("I", 60), ("O", 24), ("T", 12), ("D3", 6), ("D1", 2), ("C4", 4), ("C1", 1), ("C7", 7), ("D6", 12)]


@pytest.mark.parametrize("group, order", GROUPS, ids=[g for g, _ in GROUPS])
@pytest.mark.parametrize("axis", ["X", "Y", "Z", "x", "z"])
def test_create_group_vs_scipy(group, order, axis):
    k, s = KR.create_group(group, axis=axis), SR.create_group(group, axis=axis)
    assert isinstance(k, KR)
    assert len(k) == order and k.shape == s.shape
    kq, sq = k.as_quat(), s.as_quat()
    # Same set of rotations (each element of one is in the other, by angle).
    d = rotation_angle(kq[:, None], sq[None])
    assert np.all(d.min(axis=1) < 1e-12) and np.all(d.min(axis=0) < 1e-12)
    # Closed under composition (group law, independent of scipy).
    prod = (KR.from_quat(kq[:, None]) * KR.from_quat(kq[None, :])).as_quat().reshape(-1, 4)
    dp = rotation_angle(prod[:, None], kq[None])
    assert np.all(dp.min(axis=1) < 1e-12)


@pytest.mark.parametrize("group", ["I", "O", "T", "D3", "C4"])
def test_create_group_same_order_as_scipy(group):
    """Same element order as scipy (so that reduce indices mean the same thing)."""
    assert_same_rotation(KR.create_group(group), SR.create_group(group), atol=1e-12)


@pytest.mark.parametrize("axis", ["X", "Y", "Z"])
def test_cyclic_group_about_axis_hand_value(axis):
    """C4 about an axis: rotations by 0, 90, 180, 270 degrees about it."""
    mags = np.sort(KR.create_group("C4", axis).magnitude())
    np.testing.assert_allclose(mags, [0, np.pi / 2, np.pi / 2, np.pi], atol=1e-15)
    rv = KR.create_group("C4", axis).as_rotvec()
    other = [i for i in range(3) if i != "XYZ".index(axis)]
    np.testing.assert_allclose(rv[:, other], 0, atol=1e-15)


# ---------------------------------------------------------------------------------------
# Container protocol
# ---------------------------------------------------------------------------------------

INDEXERS = [0, -1, 3, slice(1, 4), slice(None, None, -2), slice(5, 2), np.array([4, 0, 0]), [1, 2], np.array([True, False] * 3), np.int64(2), None]


@pytest.mark.parametrize("idx", INDEXERS, ids=lambda i: repr(i).replace(" ", ""))
def test_getitem_vs_scipy(idx):
    q = random_quats(6, seed=14)
    k, s = KR.from_quat(q)[idx], SR.from_quat(q)[idx]
    assert isinstance(k, KR)
    assert k.shape == s.shape and k.single == s.single
    assert_quats_equal(k.as_quat(), s.as_quat())


@pytest.mark.parametrize("idx", [0, 1, -1, slice(0, 1), np.array([1, 0])], ids=repr)
def test_getitem_nd_vs_scipy(idx):
    q = random_quats((2, 3), seed=15)
    k, s = KR.from_quat(q)[idx], SR.from_quat(q)[idx]
    assert k.shape == s.shape and k.single == s.single
    assert_quats_equal(k.as_quat(), s.as_quat())


def test_getitem_single_and_bounds():
    with pytest.raises(TypeError):
        KR.identity()[0]
    with pytest.raises(IndexError):
        KR.identity(3)[3]
    with pytest.raises(IndexError):
        KR.identity(3)[-4]


@pytest.mark.parametrize(
    "idx, nvalues",
    [(0, None), (-1, None), (slice(1, 3), 2), (np.array([0, 2]), 2), (np.array([True, False, False, True, False]), 2), (slice(0, 5), 1)],
    ids=["int", "neg", "slice", "intarray", "mask", "broadcast_one"],
)
def test_setitem_vs_scipy(idx, nvalues):
    q = random_quats(5, seed=16)
    v = random_quats(1, seed=17)[0] if nvalues is None else random_quats(nvalues, seed=17)
    k, s = KR.from_quat(q), SR.from_quat(q)
    k[idx] = KR.from_quat(v)
    s[idx] = SR.from_quat(v)
    assert_quats_equal(k.as_quat(), s.as_quat())
    assert k.shape == s.shape


def test_setitem_errors():
    with pytest.raises(TypeError):
        r = KR.identity()
        r[0] = KR.identity()
    r = KR.identity(3)
    with pytest.raises(TypeError):
        r[0] = np.array([0, 0, 0, 1.0])
    with pytest.raises(ValueError):
        r[0:2] = KR.identity(3)


@pytest.mark.parametrize("shape", [(4,), (2, 3), (0,)], ids=str)
def test_iteration_and_len(shape):
    q = random_quats(shape, seed=18)
    k, s = KR.from_quat(q), SR.from_quat(q)
    assert len(k) == len(s) == shape[0]
    items_k, items_s = list(k), list(s)
    assert len(items_k) == len(items_s)
    for a, b in zip(items_k, items_s):
        assert isinstance(a, KR) and a.shape == b.shape and a.single == b.single
        assert_quats_equal(a.as_quat(), b.as_quat())


def test_single_not_iterable_no_len():
    r = KR.from_rotvec([0.1, 0, 0])
    with pytest.raises(TypeError):
        len(r)
    with pytest.raises(TypeError):
        list(r)
    assert r.single and r.shape == ()
    assert not KR.from_rotvec([[0.1, 0, 0]]).single


@pytest.mark.parametrize("r", [KR.identity(), KR.identity(0), KR.identity(3), KR.identity(shape=(0, 2))], ids=["single", "empty", "three", "empty2d"])
def test_bool_always_true(r):
    assert bool(r) is True


def test_concatenate_vs_scipy():
    qs = [random_quats(1, seed=19)[0], random_quats(3, seed=20), random_quats(1, seed=21)]
    k = KR.concatenate([KR.from_quat(q) for q in qs])
    s = SR.concatenate([SR.from_quat(q) for q in qs])
    assert k.shape == s.shape == (5,)
    assert_quats_equal(k.as_quat(), s.as_quat())
    # A single Rotation argument: a copy of it.
    r = KR.from_quat(qs[1])
    c = KR.concatenate(r)
    np.testing.assert_array_equal(c.as_quat(), r.as_quat())
    before = r.as_quat().copy()
    c[0] = KR.identity()
    np.testing.assert_array_equal(r.as_quat(), before)
    # Iterating and concatenating recovers the original.
    assert_quats_equal(KR.concatenate(list(r)).as_quat(), r.as_quat())
    # N-d pieces.
    nd = [random_quats((2, 3), seed=22), random_quats((1, 3), seed=23)]
    k = KR.concatenate([KR.from_quat(q) for q in nd])
    s = SR.concatenate([SR.from_quat(q) for q in nd])
    assert k.shape == s.shape
    assert_quats_equal(k.as_quat(), s.as_quat())
    # A tuple, empty batches among the pieces; the result is new memory.
    pieces = (KR.from_quat(qs[0]), KR.random(0, rng=1), KR.from_quat(qs[1]))
    k = KR.concatenate(pieces)
    s = SR.concatenate([SR.from_quat(qs[0]), SR.random(0, rng=1), SR.from_quat(qs[1])])
    assert k.shape == s.shape == (4,)
    assert_quats_equal(k.as_quat(), s.as_quat())
    assert not any(np.shares_memory(k._quat, p._quat) for p in pieces)
    assert KR.concatenate([KR.random(0, rng=1)]).shape == SR.concatenate([SR.random(0, rng=1)]).shape == (0,)
    with pytest.raises(TypeError, match=r"^input must contain Rotation objects only$"):
        KR.concatenate([KR.from_quat(qs[0]), 3])
    with pytest.raises(ValueError):
        KR.concatenate([])


# ---------------------------------------------------------------------------------------
# Pickle, copy, repr
# ---------------------------------------------------------------------------------------

PICKLE_CASES = {
    "single": lambda: KR.from_quat([0.1, -0.2, 0.3, -0.9]),
    "stack1": lambda: KR.from_quat([[0.1, -0.2, 0.3, -0.9]]),
    "N": lambda: KR.from_quat(random_quats(7, seed=24)),
    "2x3": lambda: KR.from_quat(random_quats((2, 3), seed=25)),
    "empty": lambda: KR.identity(0),
}


@pytest.mark.parametrize("make", list(PICKLE_CASES.values()), ids=list(PICKLE_CASES))
@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_pickle_roundtrip(make, protocol):
    r = make()
    r2 = pickle.loads(pickle.dumps(r, protocol=protocol))
    assert type(r2) is type(r)
    assert r2.shape == r.shape and r2.single == r.single
    np.testing.assert_array_equal(r2.as_quat(), r.as_quat())  # sign included


@pytest.mark.parametrize("make", list(PICKLE_CASES.values()), ids=list(PICKLE_CASES))
def test_copy_and_deepcopy(make):
    r = make()
    for c in (copy.copy(r), copy.deepcopy(r)):
        assert type(c) is type(r) and c is not r
        assert c.shape == r.shape and c.single == r.single
        np.testing.assert_array_equal(c.as_quat(), r.as_quat())
    if not r.single and len(r):
        before = r.as_quat().copy()
        d = copy.deepcopy(r)
        d[0] = KR.from_rotvec([1.0, 0, 0])
        np.testing.assert_array_equal(r.as_quat(), before)


def test_compiled_base_class():
    """The state lives in the compiled base ``_core.RotationBase``: subclasses, weak
    references and an instance without state behave as for a Python class."""
    import weakref

    class Sub(KR):
        pass

    s = Sub([0.0, 0.0, 1.0, 1.0])
    assert type(s) is Sub and isinstance(s, KR)
    np.testing.assert_allclose(s.as_rotvec(), [0.0, 0.0, np.pi / 2], rtol=0, atol=1e-15)
    assert type(copy.copy(s)) is Sub
    s.note = "a subclass has a __dict__"
    assert weakref.ref(s)() is s
    r = KR.identity()
    assert weakref.ref(r)() is r
    with pytest.raises(AttributeError):
        KR.__new__(KR).as_quat()
    with pytest.raises(TypeError, match="Expected `seq` to be a string, got int"):
        r.as_euler(3)


def test_gimbal_warning_points_at_the_caller():
    r = KR.from_euler("xyz", [0.1, np.pi / 2, 0.2])
    with pytest.warns(UserWarning, match="Gimbal lock detected") as caught:
        r.as_euler("xyz")
    assert caught[0].filename == __file__
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning):
            r.as_euler("xyz")
        r.as_euler("xyz", suppress_warnings=True)


def test_compiled_methods_examples():
    """The numpydoc examples of the conversions written in Rust (not collected by
    ``--doctest-modules``, which reads Python files) run and give their output."""
    import doctest

    from kinemath import _core

    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(_core.RotationBase, "RotationBase", module=False) if t.examples]
    assert {t.name.rsplit(".", 1)[-1] for t in tests} >= {
        "as_quat", "as_matrix", "as_rotvec", "as_mrp", "as_euler", "magnitude"
    }
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    assert runner.failures == 0 and runner.tries >= 6


def test_as_quat_returns_copy():
    single = KR.identity().as_quat()
    single[:] = 5.0  # the single identities share one read-only array; this is a copy
    np.testing.assert_array_equal(KR.identity().as_quat(), [0.0, 0.0, 0.0, 1.0])
    r = KR.from_quat(random_quats(3, seed=26))
    before = r.as_quat().copy()
    out = r.as_quat()
    out[:] = 7.0
    np.testing.assert_array_equal(r.as_quat(), before)
    m = r.as_matrix()
    m[:] = 0
    np.testing.assert_allclose(r.as_quat(), before)


def _expected_repr(matrix):
    """scipy's repr format: ``Rotation.from_matrix(<repr(matrix)>)`` with a 21-space
    continuation indent."""
    lines = repr(matrix).splitlines()
    lines[1:] = [" " * 21 + line for line in lines[1:]]
    return "Rotation.from_matrix(" + "\n".join(lines) + ")"


@pytest.mark.parametrize(
    "make",
    [
        lambda R: R.identity(),
        lambda R: R.identity(2),
        lambda R: R.identity(0),
        lambda R: R.from_rotvec([1.0, 2.0, 3.0]),
        lambda R: R.from_quat(random_quats(3, seed=27)),
        lambda R: R.from_quat(random_quats((2, 2), seed=28)),
    ],
    ids=["identity", "identity2", "empty", "rotvec", "N", "2x2"],
)
def test_repr_same_text_as_scipy(make):
    k, s = make(KR), make(SR)
    assert repr(k) == _expected_repr(k.as_matrix())
    assert repr(k) == repr(s)


def test_repr_hand_text():
    assert repr(KR.identity()) == (
        "Rotation.from_matrix(array([[1., 0., 0.],\n"
        "                            [0., 1., 0.],\n"
        "                            [0., 0., 1.]]))"
    )


# ---------------------------------------------------------------------------------------
# One rotation given as a user writes it: lists, tuples, Python and numpy numbers
# ---------------------------------------------------------------------------------------

_Q = [0.1, -0.2, 0.3, 0.9]
_M = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]

SINGLE_INPUTS = {
    "quat list": lambda R: R.from_quat(_Q),
    "quat tuple": lambda R: R.from_quat(tuple(_Q)),
    "quat ints": lambda R: R.from_quat([0, 0, 1, 1]),
    "quat mixed": lambda R: R.from_quat([0, 0.5, True, 1]),
    "quat numpy floats": lambda R: R.from_quat([np.float64(x) for x in _Q]),
    "quat float32 elements": lambda R: R.from_quat([np.float32(x) for x in _Q]),
    "quat int64 elements": lambda R: R.from_quat([np.int64(x) for x in (0, 0, 1, 1)]),
    "quat scalar_first list": lambda R: R.from_quat(_Q, scalar_first=True),
    "quat (1, 4) list": lambda R: R.from_quat([_Q]),
    "quat float32 array": lambda R: R.from_quat(np.array(_Q, dtype=np.float32)),
    "quat strided": lambda R: R.from_quat(np.array(_Q * 2)[::2]),
    "matrix lists": lambda R: R.from_matrix(_M),
    "matrix tuples": lambda R: R.from_matrix(tuple(tuple(r) for r in _M)),
    "matrix ints": lambda R: R.from_matrix([[0, -1, 0], [1, 0, 0], [0, 0, 1]]),
    "matrix Fortran": lambda R: R.from_matrix(np.asfortranarray(SR.from_rotvec([0.1, 0.2, 0.3]).as_matrix())),
    "rotvec list": lambda R: R.from_rotvec([0.1, 0.2, -0.3]),
    "rotvec degrees": lambda R: R.from_rotvec([10, 20, 30], degrees=True),
    "mrp tuple": lambda R: R.from_mrp((0.1, 0.2, -0.3)),
    "euler list": lambda R: R.from_euler("xyz", [0.1, 0.2, 0.3]),
    "euler ints degrees": lambda R: R.from_euler("ZXZ", [10, 20, 30], degrees=True),
    "euler two axes": lambda R: R.from_euler("xy", (0.5, 1)),
    "euler one float": lambda R: R.from_euler("z", 90.0, degrees=True),
    "euler one int": lambda R: R.from_euler("x", 1),
    "euler one numpy float": lambda R: R.from_euler("y", np.float64(0.5)),
    "euler one 0-d array": lambda R: R.from_euler("y", np.array(0.5)),
    "euler one in a list": lambda R: R.from_euler("z", [0.5]),
    "euler one bool": lambda R: R.from_euler("z", True),
}


@pytest.mark.parametrize("name", list(SINGLE_INPUTS))
def test_single_inputs_vs_scipy(name):
    make = SINGLE_INPUTS[name]
    k, s = make(KR), make(SR)
    assert k.single == s.single and k.shape == s.shape
    assert_quats_equal(k.as_quat(), s.as_quat())


@pytest.mark.parametrize(
    "call, same_message",
    [
        (lambda R: R.from_quat([0.0, 0.0, 1.0]), False),
        (lambda R: R.from_quat([0.0, 0.0, 1j, 1.0]), False),
        (lambda R: R.from_quat([0, 0, 0, 0]), True),
        (lambda R: R.from_matrix([[1.0, 0, 0], [0, 1.0, 0]]), False),
        (lambda R: R.from_matrix([[1.0, 0, 0], [0, 1.0, 0], [0, 0]]), False),
        (lambda R: R.from_matrix([[-1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]), False),
        (lambda R: R.from_rotvec([1.0, 2.0]), False),
        (lambda R: R.from_euler("xyz", [1.0, 2.0]), True),
        (lambda R: R.from_euler("xy", 1.0), True),
        (lambda R: R.identity().apply([1.0, 2.0]), True),
    ],
)
def test_single_bad_inputs_raise_as_scipy(call, same_message):
    # a ValueError from both; where the message is shared with scipy, the same text
    with pytest.raises(ValueError) as theirs:
        call(SR)
    with pytest.raises(ValueError) as ours:
        call(KR)
    if same_message:
        assert str(ours.value) == str(theirs.value)


@pytest.mark.parametrize("inverse", [False, True])
@pytest.mark.parametrize("v", [[1, 2, 3], (0.5, -1.0, 2.0), [np.float32(1), 2, 3], [[1.0, 2.0, 3.0]]], ids=repr)
def test_single_apply_inputs_vs_scipy(v, inverse):
    k, s = KR.from_quat(_Q).apply(v, inverse=inverse), SR.from_quat(_Q).apply(v, inverse=inverse)
    assert k.shape == s.shape
    np.testing.assert_allclose(k, s, rtol=0, atol=1e-15)


def test_single_magnitude_and_approx_equal_types_as_scipy():
    k, s = KR.from_quat(_Q), SR.from_quat(_Q)
    assert type(k.magnitude()) is type(s.magnitude()) is np.float64
    assert abs(k.magnitude() - s.magnitude()) <= 1e-15
    for other in ([0.1, -0.2, 0.3, 0.9 + 1e-12], [0, 0, 0, 1]):
        a, b = k.approx_equal(KR.from_quat(other)), s.approx_equal(SR.from_quat(other))
        assert a.dtype == b.dtype and a.shape == b.shape and (a == b).all()


def test_single_results_are_new_arrays():
    a, b = KR.identity(), KR.identity()
    a.as_quat()[:] = 7.0  # a copy
    with pytest.raises(ValueError, match="read-only"):  # single identities share a read-only state
        a._quat[:] = [1.0, 0.0, 0.0, 0.0]
    np.testing.assert_array_equal(b.as_quat(), [0, 0, 0, 1.0])
    np.testing.assert_array_equal(KR.identity().as_quat(), [0, 0, 0, 1.0])
    stack = KR.from_quat(random_quats(3, seed=40))
    before = stack.as_quat().copy()
    one = stack[1]
    one._quat[:] = [0.0, 0.0, 0.0, 1.0]
    np.testing.assert_array_equal(stack.as_quat(), before)
    assert one._quat.flags.c_contiguous and one._quat.flags.owndata


def test_single_input_not_modified():
    q = np.array(_Q)
    m = np.array(_M)
    before_q, before_m = q.copy(), m.copy()
    KR.from_quat(q)
    KR.from_matrix(m)
    KR.from_euler("xyzx"[:3], q[:3])
    np.testing.assert_array_equal(q, before_q)
    np.testing.assert_array_equal(m, before_m)
