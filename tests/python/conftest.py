"""Shared hypothesis strategies, data sets and comparison helpers for the kinemath tests.

The class under test is ``kinemath.Rotation`` (imported here as ``KR``); the reference is
scipy's ``Rotation`` (``SR``), mpmath, numpy-quaternion or hand-derived values.  Rotations
are compared by the angle of the rotation between them (``rotation_angle``,
``assert_same_rotation``), never by ``|q1 . q2|`` or component-wise up to sign.

Test modules import the helpers directly (``from conftest import ...``); pytest puts this
directory on ``sys.path``.
"""

from __future__ import annotations

import contextlib
import warnings

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import Rotation as SR

import kinemath

KR = kinemath.Rotation

# Deterministic (derandomize) and stateless (no example database on disk), so that
# `make test` is reproducible; raise max_examples locally to search harder.
settings.register_profile(
    "kinemath",
    deadline=None,
    max_examples=60,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile("kinemath")

# ---------------------------------------------------------------------------------------
# Sequences
# ---------------------------------------------------------------------------------------

_EXTRINSIC = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
#: All 24 three-axis Euler sequences: 12 extrinsic (lowercase) + 12 intrinsic (uppercase).
ALL_SEQS = _EXTRINSIC + [s.upper() for s in _EXTRINSIC]
TAIT_BRYAN = [s for s in ALL_SEQS if s[0].lower() != s[2].lower()]
PROPER_EULER = [s for s in ALL_SEQS if s[0].lower() == s[2].lower()]


def is_proper(seq: str) -> bool:
    return seq[0].lower() == seq[-1].lower()


# ---------------------------------------------------------------------------------------
# Deterministic data
# ---------------------------------------------------------------------------------------


def random_quats(n, seed=0) -> np.ndarray:
    """``n`` unit quaternions (xyzw), Haar-uniform, from a seeded numpy Generator.

    ``n`` may be a shape tuple.  Independent of both scipy and kinemath.
    """
    shape = (n,) if np.isscalar(n) else tuple(n)
    q = np.random.default_rng(seed).normal(size=shape + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def random_vectors(n, seed=1, scale=1.0) -> np.ndarray:
    shape = (n,) if np.isscalar(n) else tuple(n)
    return scale * np.random.default_rng(seed).normal(size=shape + (3,))


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def axis_angle_quat(axis, angle) -> np.ndarray:
    """Quaternion (xyzw) of a rotation by ``angle`` about ``axis`` (normalised here)."""
    u = unit(axis)
    angle = np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([u * np.sin(angle / 2), np.cos(angle / 2)], axis=-1)


_HARD_AXES = unit([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0.3, -0.5, 0.81], [-2, 1e-3, 0.5], [1, -1, 0]])


def _hard_quats():
    rows, names = [], []
    for angle, label in [(0.0, "0"), (1e-12, "1e-12"), (1e-6, "1e-6"), (np.pi - 1e-9, "pi-1e-9")]:
        for i, ax in enumerate(_HARD_AXES):
            rows.append(axis_angle_quat(ax, angle))
            names.append(f"angle {label} axis{i}")
    # Exactly pi: w is exactly 0 (np.cos(pi/2) is 6e-17, so build it by hand).
    for i, ax in enumerate(_HARD_AXES):
        rows.append(np.append(ax, 0.0))
        names.append(f"angle pi axis{i}")
        rows.append(np.append(-ax, 0.0))
        names.append(f"angle pi -axis{i}")
    # Quaternions near -1 (small rotations stored with the "other" sign).
    for eps in [0.0, 1e-300, 1e-12, 1e-9, 1e-6]:
        for i, ax in enumerate(_HARD_AXES[3:5]):
            q = np.append(eps * ax, -1.0)
            rows.append(q / np.linalg.norm(q))
            names.append(f"near -1 eps {eps:g} axis{i}")
    return np.array(rows), names


#: A (K, 4) array of awkward unit quaternions and a name for each.
HARD_QUATS, HARD_NAMES = _hard_quats()


# ---------------------------------------------------------------------------------------
# Hypothesis strategies
# ---------------------------------------------------------------------------------------

_finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def unit_quats(draw) -> np.ndarray:
    """A unit quaternion (xyzw) drawn from the 4-cube, away from zero norm."""
    q = draw(hnp.arrays(np.float64, 4, elements=st.floats(-1, 1, **_finite)).filter(lambda q: np.linalg.norm(q) > 1e-3))
    return q / np.linalg.norm(q)


def general_quats(lo=-3.0, hi=3.0):
    """Non-zero, not necessarily unit quaternions."""
    return hnp.arrays(np.float64, 4, elements=st.floats(lo, hi, **_finite)).filter(lambda q: np.linalg.norm(q) > 1e-3)


def rotvecs(max_abs=4.0):
    """Rotation vectors with components in [-max_abs, max_abs] (angles up to ~2 pi)."""
    return hnp.arrays(np.float64, 3, elements=st.floats(-max_abs, max_abs, **_finite))


def vectors(max_abs=10.0):
    return hnp.arrays(np.float64, 3, elements=st.floats(-max_abs, max_abs, **_finite))


def nonzero_vectors(max_abs=10.0):
    return vectors(max_abs).filter(lambda v: np.linalg.norm(v) > 1e-3)


def euler_angles():
    """Three angles in (-pi, pi] each (not restricted to the canonical ranges)."""
    return hnp.arrays(np.float64, 3, elements=st.floats(-np.pi, np.pi, **_finite))


# ---------------------------------------------------------------------------------------
# Comparison helpers
# ---------------------------------------------------------------------------------------


def as_quat_array(x) -> np.ndarray:
    """Quaternions (xyzw) of a Rotation-like object or an array."""
    if hasattr(x, "as_quat"):
        return np.asarray(x.as_quat(), dtype=float)
    return np.asarray(x, dtype=float)


def as_matrix_array(x) -> np.ndarray:
    if hasattr(x, "as_matrix"):
        return np.asarray(x.as_matrix(), dtype=float)
    return np.asarray(x, dtype=float)


def rotation_angle(q1, q2) -> np.ndarray:
    """Angle in ``[0, pi]`` of the rotation taking ``q1`` to ``q2`` (xyzw, broadcast).

    ``2 atan2(|v|, |w|)`` of ``conj(q1) q2``: the same for ``q`` and ``-q``, and accurate
    down to the smallest angles (unlike ``2 acos(|q1 . q2|)``, which cannot resolve
    angles below about 1e-8 rad).  Independent of scipy and kinemath.
    """
    p, q = np.broadcast_arrays(np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))
    px, py, pz, pw = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qx, qy, qz, qw = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # conj(p) q = (pw qv - qw pv - pv x qv, pw qw + pv . qv), paired so that q = +-p
    # gives exactly zero (each bracket is a b - b a).
    x = (pw * qx - qw * px) - (py * qz - pz * qy)
    y = (pw * qy - qw * py) - (pz * qx - px * qz)
    z = (pw * qz - qw * pz) - (px * qy - py * qx)
    w = pw * qw + px * qx + py * qy + pz * qz
    return 2.0 * np.arctan2(np.sqrt(x * x + y * y + z * z), np.abs(w))


def assert_same_rotation(q1, q2, atol=1e-12):
    """Assert that two (stacks of) rotations agree to ``atol`` radians.

    ``q1`` / ``q2`` may be Rotation objects (scipy or kinemath) or xyzw arrays of the same
    shape.  For each pair, the angle of the rotation between them (``rotation_angle``, so
    ``q`` and ``-q`` are the same rotation) must be at most ``atol``, and the two norms
    must agree to ``atol`` (plus an ulp each), so a wrongly scaled quaternion fails too.
    NaN anywhere fails.
    """
    a, b = as_quat_array(q1), as_quat_array(q2)
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    err = rotation_angle(a, b)
    norm_err = np.abs(np.linalg.norm(a, axis=-1) - np.linalg.norm(b, axis=-1))
    bad = ~((err <= atol) & (norm_err <= atol + 2.3e-16))  # NaN counts as bad
    if np.any(bad):
        idx = np.argwhere(np.atleast_1d(bad))[:5]
        first = tuple(idx[0]) if a.ndim > 1 else ()
        raise AssertionError(
            f"rotations differ by up to {np.nanmax(err) if err.size else err} rad (norms by up to "
            f"{np.nanmax(norm_err) if norm_err.size else norm_err}), tolerance {atol}, "
            f"at {idx.tolist()}:\n{a[first]}\nvs\n{b[first]}"
        )


def assert_same_matrix(m1, m2, atol=1e-12):
    """Assert two (stacks of) rotation matrices agree element-wise to ``atol``."""
    a, b = as_matrix_array(m1), as_matrix_array(m2)
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    np.testing.assert_allclose(a, b, rtol=0, atol=atol)


def angle_diff(a, b) -> np.ndarray:
    """Element-wise difference of angles (radians) modulo 2 pi, in [-pi, pi)."""
    return (np.asarray(a, dtype=float) - np.asarray(b, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def assert_angles_close(a, b, atol):
    """Angles equal modulo 2 pi (so pi and -pi are the same angle)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    d = np.abs(angle_diff(a, b))
    assert np.all(d <= atol), f"angles differ by up to {d.max()} > {atol}:\n{a}\nvs\n{b}"


def assert_rotvec_close(k, g, rtol=1e-12, atol=0.0):
    """Rotation vectors agree (norm-wise relative); at angle pi, ``-g`` is equally valid."""
    k, g = np.atleast_2d(np.asarray(k, dtype=float)), np.atleast_2d(np.asarray(g, dtype=float))
    assert k.shape == g.shape
    for kk, gg in zip(k.reshape(-1, 3), g.reshape(-1, 3)):
        ng = np.linalg.norm(gg)
        tol = rtol * ng + atol
        err = np.linalg.norm(kk - gg)
        if abs(ng - np.pi) < 1e-6:
            err = min(err, np.linalg.norm(kk + gg))
        assert err <= tol, f"rotvec {kk} vs {gg}: error {err} > {tol}"


@contextlib.contextmanager
def no_warnings():
    """Context manager turning every warning into an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def scipy_fk(parents, local_quats, translations):
    """Forward kinematics by scipy, the textbook loop over joints vectorised over
    frames: ``G_j = G_parent * L_j`` and ``p_j = p_parent + G_parent.apply(t_j)``.

    ``local_quats`` ``(F, J, 4)`` (or ``(J, 4)``), ``translations`` ``(F, J, 3)`` (or
    ``(J, 3)``, or broadcastable); returns positions ``(F, J, 3)`` and global
    quaternions ``(F, J, 4)``.
    """
    j = len(parents)
    q = np.asarray(local_quats, dtype=float).reshape(-1, j, 4)
    f = q.shape[0]
    t = np.array(np.broadcast_to(np.asarray(translations, dtype=float).reshape(-1, j, 3), (f, j, 3)))
    glob = [None] * j
    pos = np.zeros((f, j, 3))
    for i, p in enumerate(parents):
        r = SR.from_quat(q[:, i])
        if p < 0:
            glob[i] = r
            pos[:, i] = t[:, i]
        else:
            glob[i] = glob[p] * r
            pos[:, i] = pos[:, p] + glob[p].apply(t[:, i])
    quats = np.stack([g.as_quat() for g in glob], axis=1) if j else np.zeros((f, 0, 4))
    return pos, quats
