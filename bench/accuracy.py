"""Accuracy of kinemath and scipy against 50-digit mpmath references; writes docs/accuracy.md.

Every conversion, round trip and operation of ``Rotation``, ``Slerp``,
``kinemath.interp.slerp``, ``kinemath.vec.rotation_between``, ``align_vectors`` and
``RigidTransform`` is run on the same float64 inputs by kinemath and by scipy. Each
float64 input is taken as exact; the reference result of that exact input is computed
in mpmath at 50 significant digits with formulas written out below (axis-angle
quaternions, the quaternion product, elementary rotations, polar decomposition ...),
never with kinemath or scipy.

Errors
------
- ``angle``: rotation outputs; the angle (rad) of the rotation between result and
  reference. Quaternion results are compared as quaternions (either sign); matrix
  results as ``2 asin(|R - R_ref|_F / (2 sqrt 2))``, which is the rotation angle
  for an orthogonal ``R`` and also counts a loss of orthogonality.
- ``abs rad``: angle and rotation-vector outputs; the Euclidean norm of the
  difference, in radians (where the output is not unique, e.g. a rotation vector at
  angle pi, the nearest valid reference).
- ``rel``: vector outputs (``apply``); ``|v - v_ref| / |v_ref|``.
- ``angle+rel``: rigid transforms; the larger of the rotation angle and the relative
  translation error. ``abs+rel`` (exponential coordinates): the larger of the
  rotation-vector error (rad) and the relative error of the translation part.

A result with a NaN or infinity, or an exception, is counted as ``bad`` and left out
of the max and RMS. One ulp is 2**-52 = 2.2e-16 (rad at angle scale). A row is
"ulp-level" when kinemath's largest error is at most ``FEW_ULP`` ulp times the
condition number of the sample (1 for well-conditioned problems; where a row has a
condition number it is named in the note).

Usage::

    python bench/accuracy.py [--out docs/accuracy.md] [--rows KEY,KEY,...] [--list]

Inputs come from numpy Generators seeded by the row key, so the table is reproducible
and any row can be recomputed on its own (``tests/python/test_accuracy_table.py``
does that to keep the table from going stale).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from mpmath import mp, mpf
from scipy.spatial.transform import RigidTransform as SRT
from scipy.spatial.transform import Rotation as SR
from scipy.spatial.transform import Slerp as SSlerp

import kinemath
from kinemath import RigidTransform as KRT
from kinemath import Rotation as KR
from kinemath import Slerp as KSlerp

mp.dps = 50

ULP = 2.0**-52
#: "A few ulp": the bound of the ulp-level verdict, in ulp (times the condition number).
FEW_ULP = 8
PI = mp.pi
LOCK_BAND = 1e-7  # CONVENTIONS.md: gimbal lock tolerance of as_euler / as_davenport

# =======================================================================================
# mpmath reference formulas (vectors and quaternions are lists of mpf; quaternions xyzw)
# =======================================================================================


def mv(a) -> list:
    """The float64 values of ``a`` as exact mpf numbers (flattened)."""
    return [mpf(float(x)) for x in np.ravel(a)]


def dot(a, b):
    return mp.fsum(x * y for x, y in zip(a, b))


def norm(a):
    return mp.sqrt(mp.fsum(x * x for x in a))


def scale(a, s):
    return [x * s for x in a]


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def add(a, b):
    return [x + y for x, y in zip(a, b)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def unit(a):
    return scale(a, 1 / norm(a))


def qmul(p, q):
    """Hamilton product ``p q`` (xyzw)."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return [
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    ]


def qconj(q):
    return [-q[0], -q[1], -q[2], q[3]]


def q_axis_angle(axis, angle):
    """``(sin(angle/2) n, cos(angle/2))`` with ``n = axis / |axis|``."""
    s, c = mp.sin(angle / 2), mp.cos(angle / 2)
    return scale(unit(axis), s) + [c]


def q_rotvec(rv):
    th = norm(rv)
    return [mpf(0), mpf(0), mpf(0), mpf(1)] if th == 0 else q_axis_angle(rv, th)


def q_elem(i: int, angle):
    """Elementary rotation about coordinate axis ``i``."""
    e = [mpf(0)] * 3
    e[i] = mpf(1)
    return q_axis_angle(e, angle)


def q_canonical(q):
    """Unit quaternion with ``w >= 0`` (ties: first non-zero of x, y, z positive)."""
    q = unit(q)
    for c in (q[3], q[0], q[1], q[2]):
        if c != 0:
            return q if c > 0 else scale(q, -1)
    return q


def q_angle(q):
    """Rotation angle in [0, pi] of a (not necessarily unit) quaternion."""
    return 2 * mp.atan2(norm(q[:3]), abs(q[3]))


def q_dist(ref, q):
    """Angle of the rotation between quaternions ``ref`` and ``q`` (any norms, signs)."""
    return q_angle(qmul(qconj(ref), q))


def rotate(q, v):
    """``q (v, 0) q* / |q|^2``."""
    r = qmul(qmul(q, list(v) + [mpf(0)]), qconj(q))
    return scale(r[:3], 1 / dot(q, q))


def q_to_mat(q):
    x, y, z, w = unit(q)
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def mat_to_q(r):
    """Quaternion of an (exactly) orthogonal mpf matrix, from its largest diagonal term."""
    tr = r[0][0] + r[1][1] + r[2][2]
    k = max(range(4), key=lambda i: tr if i == 3 else r[i][i])
    if k == 3:
        w = mp.sqrt(1 + tr) / 2
        return [(r[2][1] - r[1][2]) / (4 * w), (r[0][2] - r[2][0]) / (4 * w), (r[1][0] - r[0][1]) / (4 * w), w]
    i, j, l = k, (k + 1) % 3, (k + 2) % 3
    q = [mpf(0)] * 4
    q[i] = mp.sqrt(1 + r[i][i] - r[j][j] - r[l][l]) / 2
    q[j] = (r[j][i] + r[i][j]) / (4 * q[i])
    q[l] = (r[l][i] + r[i][l]) / (4 * q[i])
    q[3] = (r[l][j] - r[j][l]) / (4 * q[i])
    return q


def mmul(a, b):
    return [[mp.fsum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mtrans(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def mdet(a):
    return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))


def minv_t(a):
    """``inv(a).T`` (cofactor matrix over the determinant)."""
    d = mdet(a)
    c = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            r0, r1 = [x for x in range(3) if x != i]
            c0, c1 = [x for x in range(3) if x != j]
            c[i][j] = (-1) ** (i + j) * (a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]) / d
    return c


def polar(a):
    """Orthogonal polar factor of a non-singular mpf 3x3 matrix with ``det > 0`` (the
    nearest rotation in the Frobenius norm), by Newton's iteration ``(X + X^-T) / 2``."""
    d = mdet(a)
    x = [[e / mp.cbrt(d) for e in row] for row in a]
    for _ in range(100):
        y = minv_t(x)
        nxt = [[(x[i][j] + y[i][j]) / 2 for j in range(3)] for i in range(3)]
        change = max(abs(nxt[i][j] - x[i][j]) for i in range(3) for j in range(3))
        x = nxt
        if change < mpf(10) ** (-45):
            break
    return x


def mat_angle(r, ref):
    """``2 asin(|R - R_ref|_F / (2 sqrt 2))``: the rotation angle for orthogonal ``R``."""
    f = mp.sqrt(mp.fsum((r[i][j] - ref[i][j]) ** 2 for i in range(3) for j in range(3)))
    return 2 * mp.asin(min(mpf(1), f / (2 * mp.sqrt(2))))


def as_mat(a):
    return [mv(row) for row in np.asarray(a, dtype=float).reshape(3, 3)]


AXIS = {"x": 0, "y": 1, "z": 2}


def euler_quat(seq: str, angles):
    """``R_A(a) R_B(b) R_C(c)`` for intrinsic ``"ABC"``; ``R_C(c) R_B(b) R_A(a)`` for
    extrinsic ``"abc"``."""
    qs = [q_elem(AXIS[s.lower()], a) for s, a in zip(seq, angles)]
    if seq.islower():
        qs = qs[::-1]
    return qmul(qmul(qs[0], qs[1]), qs[2])


def davenport_quat(axes, extrinsic: bool, angles):
    qs = [q_axis_angle(e, a) for e, a in zip(axes, angles)]
    if extrinsic:
        qs = qs[::-1]
    return qmul(qmul(qs[0], qs[1]), qs[2])


def euler_angles(r, seq: str):
    """Euler angles of an orthogonal mpf matrix in the ranges of CONVENTIONS.md."""
    if seq.islower():  # extrinsic "abc" (a, b, c) == intrinsic "CBA" (c, b, a)
        return euler_angles(r, seq[::-1].upper())[::-1]
    i, j, k = (AXIS[s.lower()] for s in seq)
    s = 1 if (j - i) % 3 == 1 else -1
    if i != k:  # Tait-Bryan
        b = mp.atan2(s * r[i][k], mp.sqrt(r[i][i] ** 2 + r[i][j] ** 2))
        a = mp.atan2(-s * r[j][k], r[k][k])
        c = mp.atan2(-s * r[i][j], r[i][i])
    else:  # proper Euler, the third axis index l
        l = 3 - i - j
        b = mp.atan2(mp.sqrt(r[i][j] ** 2 + r[i][l] ** 2), r[i][i])
        c = mp.atan2(r[i][j], s * r[i][l])
        a = mp.atan2(r[j][i], -s * r[l][i])
    return [a, b, c]


def middle_offset(seq: str, b):
    """Distance of the middle angle ``b`` from its gimbal-lock value."""
    if seq[0].lower() == seq[2].lower():
        return min(abs(b), abs(PI - b))
    return abs(PI / 2 - abs(b))


def wrap(x):
    """``x`` reduced to [-pi, pi)."""
    return x - 2 * PI * mp.floor((x + PI) / (2 * PI))


def left_jacobian(w):
    """``J(w) = I + (1 - cos t)/t^2 [w]x + (t - sin t)/t^3 [w]x^2`` (series below 1e-8)."""
    t = norm(w)
    if t < mpf("1e-8"):
        a = mpf(1) / 2 - t**2 / 24 + t**4 / 720
        b = mpf(1) / 6 - t**2 / 120 + t**4 / 5040
    else:
        a = (1 - mp.cos(t)) / t**2
        b = (t - mp.sin(t)) / t**3
    return a, b


def exp_translation(w, v):
    a, b = left_jacobian(w)
    wv = cross(w, v)
    return add(add(v, scale(wv, a)), scale(cross(w, wv), b))


def log_translation(w, t):
    """``J(w)^-1 t = t - [w]x t / 2 + c [w]x^2 t``, ``c = (1 - (th/2) cot(th/2)) / th^2``."""
    th = norm(w)
    if th < mpf("1e-8"):
        c = mpf(1) / 12 + th**2 / 720 + th**4 / 30240
    else:
        c = (1 - th / 2 * mp.cot(th / 2)) / th**2
    wt = cross(w, t)
    return add(sub(t, scale(wt, mpf(1) / 2)), scale(cross(w, wt), c))


def rotvec_candidates(q):
    """Rotation vectors (angle in [0, pi]) of a quaternion: two at angle pi, else one."""
    q = q_canonical(q)
    v = q[:3]
    nv = norm(v)
    if nv == 0:
        return [[mpf(0)] * 3]
    th = 2 * mp.atan2(nv, q[3])
    rv = scale(v, th / nv)
    return [rv, scale(rv, -1)] if q[3] == 0 else [rv]


# =======================================================================================
# Error measures (results are numpy arrays of one sample; references are mpf)
# =======================================================================================


def err_quat(out, ref):
    return q_dist(ref, mv(out))


def err_quat_any(out, refs):
    return min(q_dist(r, mv(out)) for r in refs)


def err_matrix(out, ref):
    return mat_angle(as_mat(out), ref)


def err_abs(out, refs):
    o = mv(out)
    return min(norm(sub(o, r)) for r in refs)


def err_rel(out, ref):
    return norm(sub(mv(out), ref)) / norm(ref)


def err_rot(out, ref_q):
    """A rotation part given as a quaternion (4,) or a matrix (3, 3)."""
    out = np.asarray(out)
    return err_quat(out, ref_q) if out.shape == (4,) else err_matrix(out, q_to_mat(ref_q))


def err_rel_scaled(out, ref):
    """``|v - v_ref| / scale`` for ``ref = (v_ref, scale)``."""
    v, sc = ref
    return norm(sub(mv(out), v)) / sc


def err_rigid(out, ref):
    """Rotation angle and translation error relative to ``|t_ref|`` or, for
    ``ref = (q, t, scale)``, to the magnitude of the terms that make up ``t``."""
    rot, t = out
    ref_q, ref_t = ref[:2]
    sc = ref[2] if len(ref) > 2 else norm(ref_t)
    return max(err_rot(rot, ref_q), norm(sub(mv(t), ref_t)) / sc)


# =======================================================================================
# Inputs
# =======================================================================================


def rand_unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def rand_quat(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def quat_aa(axes, angles):
    h = np.asarray(angles)[:, None] / 2
    return np.hstack([axes * np.sin(h), np.cos(h)])


def small_angles(rng, n):
    a = 10.0 ** rng.uniform(-15, -3, n)
    a[:3] = [0.0, 1e-15, 1e-3]
    return a


def near_pi_offsets(rng, n):
    d = 10.0 ** rng.uniform(-12, -3, n)
    d[:2] = [1e-12, 1e-3]
    return d


def qset_random(rng, n):
    return rand_quat(rng, n)


def qset_small(rng, n):
    return quat_aa(rand_unit(rng, n), small_angles(rng, n))


def qset_near_pi(rng, n):
    d = near_pi_offsets(rng, n)
    return np.hstack([rand_unit(rng, n) * np.cos(d / 2)[:, None], np.sin(d / 2)[:, None]])


def qset_pi(rng, n):
    return np.hstack([rand_unit(rng, n), np.zeros((n, 1))])


def qset_near_minus_one(rng, n):
    e = 10.0 ** rng.uniform(-16, -3, n)
    e[0] = 0.0
    q = np.hstack([rand_unit(rng, n) * e[:, None], -np.ones((n, 1))])
    return q / np.linalg.norm(q, axis=1, keepdims=True)


QSETS = {
    "random": (qset_random, "random unit quaternions"),
    "small": (qset_small, "angle 0, 1e-15 .. 1e-3"),
    "near_pi": (qset_near_pi, "angle pi - (1e-12 .. 1e-3)"),
    "pi": (qset_pi, "angle exactly pi (w = 0), random axes"),
    "near_minus_one": (qset_near_minus_one, "near -1: (eps n, -1), eps 0, 1e-16 .. 1e-3"),
}


def float_matrices(q):
    """Rotation matrices of the float quaternions ``q``, correctly rounded from mpmath."""
    return np.array([[[float(e) for e in row] for row in q_to_mat(mv(x))] for x in q])


def seed_of(key: str) -> int:
    return zlib.crc32(key.encode())


# =======================================================================================
# Rows
# =======================================================================================

Arrays = dict  # name -> array with the samples along axis 0


@dataclass
class Row:
    key: str
    section: str
    op: str
    inputs: str
    metric: str
    n: int
    make: Callable[[np.random.Generator, int], Arrays]
    ref: Callable[[dict], object]
    km: Callable[[Arrays], object]
    sp: Callable[[Arrays], object]
    err: Callable[[object, object], object]
    cond: Callable[[dict, object], float] | None = None
    cond_note: str = ""


ROWS: list[Row] = []


def row(**kw) -> None:
    r = Row(**kw)
    assert all(r.key != x.key for x in ROWS), r.key
    ROWS.append(r)


def rigid_km(tf):
    return (tf.rotation.as_quat(), tf.translation)


def rigid_sp(tf):
    m = tf.as_matrix()
    return (m[..., :3, :3], m[..., :3, 3])


# --- quaternions -------------------------------------------------------------------------

for name, (gen, desc) in QSETS.items():
    row(key=f"from_quat/{name}", section="Quaternions", op="from_quat", inputs=desc + ", scaled by U(0.5, 2)",
        metric="angle", n=400, make=lambda rng, n, g=gen: {"q": g(rng, n) * rng.uniform(0.5, 2, (n, 1))},
        ref=lambda s: mv(s["q"]), km=lambda a: KR.from_quat(a["q"]).as_quat(),
        sp=lambda a: SR.from_quat(a["q"]).as_quat(), err=err_quat)
for sc in (1e300, 1e-310):
    row(key=f"from_quat/scale_{sc:g}", section="Quaternions", op="from_quat",
        inputs=f"random quaternions scaled by {sc:g}", metric="angle", n=400,
        make=lambda rng, n, sc=sc: {"q": rand_quat(rng, n) * sc}, ref=lambda s: mv(s["q"]),
        km=lambda a: KR.from_quat(a["q"]).as_quat(), sp=lambda a: SR.from_quat(a["q"]).as_quat(), err=err_quat)
for name in ("random", "pi", "near_minus_one"):
    gen, desc = QSETS[name]
    row(key=f"as_quat_canonical/{name}", section="Quaternions", op="as_quat(canonical=True)", inputs=desc,
        metric="abs", n=400, make=lambda rng, n, g=gen: {"q": g(rng, n)},
        ref=lambda s: [q_canonical(mv(s["q"]))], km=lambda a: KR.from_quat(a["q"]).as_quat(canonical=True),
        sp=lambda a: SR.from_quat(a["q"]).as_quat(canonical=True), err=err_abs)

# --- matrices ----------------------------------------------------------------------------


def mset(qname):
    return lambda rng, n: {"m": float_matrices(QSETS[qname][0](rng, n))}


def mset_near_orthogonal(rng, n):
    return {"m": float_matrices(rand_quat(rng, n)) + 1e-8 * rng.normal(size=(n, 3, 3))}


def mset_scaled(sc):
    return lambda rng, n: {"m": float_matrices(rand_quat(rng, n)) * sc}


MSETS = {
    "random": (mset("random"), "random rotation matrices (rounded)"),
    "small": (mset("small"), "angle 0, 1e-15 .. 1e-3 (rounded)"),
    "near_pi": (mset("near_pi"), "angle pi - (1e-12 .. 1e-3) (rounded)"),
    "pi": (mset("pi"), "angle pi, random axes (rounded)"),
    "near_orthogonal": (mset_near_orthogonal, "random rotation + 1e-8 N(0,1) per entry"),
    "scale_1e+300": (mset_scaled(1e300), "random rotation matrices x 1e300"),
    "scale_1e-310": (mset_scaled(1e-310), "random rotation matrices x 1e-310"),
}

for name, (gen, desc) in MSETS.items():
    row(key=f"from_matrix/{name}", section="Matrices", op="from_matrix", inputs=desc, metric="angle",
        n=300, make=gen, ref=lambda s: mat_to_q(polar(as_mat(s["m"]))),
        km=lambda a: KR.from_matrix(a["m"]).as_quat(), sp=lambda a: SR.from_matrix(a["m"]).as_quat(),
        err=err_quat)
for name, (gen, desc) in QSETS.items():
    row(key=f"as_matrix/{name}", section="Matrices", op="as_matrix", inputs=desc, metric="angle", n=400,
        make=lambda rng, n, g=gen: {"q": g(rng, n)}, ref=lambda s: q_to_mat(mv(s["q"])),
        km=lambda a: KR.from_quat(a["q"]).as_matrix(), sp=lambda a: SR.from_quat(a["q"]).as_matrix(),
        err=err_matrix)

# --- rotation vectors and MRPs -----------------------------------------------------------


def rvset(kind):
    def make(rng, n):
        u = rand_unit(rng, n)
        if kind == "random":
            th = rng.uniform(0, 2 * np.pi, n)
        elif kind == "small":
            th = small_angles(rng, n)
        elif kind == "near_pi":
            th = np.pi - near_pi_offsets(rng, n)
        elif kind == "pi":
            th = np.full(n, np.pi)
        else:  # large
            th = 10.0 ** rng.uniform(1, 3, n)
        return {"rv": u * th[:, None]}
    return make


RVSETS = {
    "random": "angle uniform in [0, 2 pi)",
    "small": "angle 0, 1e-15 .. 1e-3",
    "near_pi": "angle pi - (1e-12 .. 1e-3)",
    "pi": "angle float(pi), random axes",
    "large": "angle 10 .. 1000 rad",
}
for name, desc in RVSETS.items():
    row(key=f"from_rotvec/{name}", section="Rotation vectors and MRPs", op="from_rotvec", inputs=desc,
        metric="angle", n=400, make=rvset(name), ref=lambda s: q_rotvec(mv(s["rv"])),
        km=lambda a: KR.from_rotvec(a["rv"]).as_quat(), sp=lambda a: SR.from_rotvec(a["rv"]).as_quat(),
        err=err_quat, cond=lambda s, ref: max(1.0, float(np.linalg.norm(s["rv"]))),
        cond_note="condition max(1, |rotvec|): the angle is known to a relative ulp")
for name, (gen, desc) in QSETS.items():
    row(key=f"as_rotvec/{name}", section="Rotation vectors and MRPs", op="as_rotvec", inputs=desc,
        metric="abs rad", n=400, make=lambda rng, n, g=gen: {"q": g(rng, n)},
        ref=lambda s: rotvec_candidates(mv(s["q"])), km=lambda a: KR.from_quat(a["q"]).as_rotvec(),
        sp=lambda a: SR.from_quat(a["q"]).as_rotvec(), err=err_abs)


def q_mrp(p):
    p2 = dot(p, p)
    return scale(p, 2 / (1 + p2)) + [(1 - p2) / (1 + p2)]


def mrp_candidates(q):
    q = q_canonical(q)
    p = scale(q[:3], 1 / (1 + q[3]))
    return [p, scale(p, -1)] if q[3] == 0 else [p]


def mrpset(kind):
    def make(rng, n):
        u = rand_unit(rng, n)
        if kind == "random":
            m = rng.uniform(0, 1.5, n)
        elif kind == "small":
            m = np.tan(small_angles(rng, n) / 4)
        elif kind == "near_one":
            m = 1 - near_pi_offsets(rng, n) / 4
        else:  # large
            m = 10.0 ** rng.uniform(3, 8, n)
        return {"p": u * m[:, None]}
    return make


MRPSETS = {"random": "|p| uniform in [0, 1.5]", "small": "angle 0, 1e-15 .. 1e-3",
           "near_one": "|p| = 1 - (2.5e-13 .. 2.5e-4) (angle near pi)", "large": "|p| 1e3 .. 1e8 (shadow set)"}
for name, desc in MRPSETS.items():
    row(key=f"from_mrp/{name}", section="Rotation vectors and MRPs", op="from_mrp", inputs=desc,
        metric="angle", n=400, make=mrpset(name), ref=lambda s: q_mrp(mv(s["p"])),
        km=lambda a: KR.from_mrp(a["p"]).as_quat(), sp=lambda a: SR.from_mrp(a["p"]).as_quat(), err=err_quat)
for name, (gen, desc) in QSETS.items():
    row(key=f"as_mrp/{name}", section="Rotation vectors and MRPs", op="as_mrp", inputs=desc, metric="abs",
        n=400, make=lambda rng, n, g=gen: {"q": g(rng, n)}, ref=lambda s: mrp_candidates(mv(s["q"])),
        km=lambda a: KR.from_quat(a["q"]).as_mrp(), sp=lambda a: SR.from_quat(a["q"]).as_mrp(), err=err_abs)

# --- Euler angles ------------------------------------------------------------------------

_EXT = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
SEQS = _EXT + [s.upper() for s in _EXT]


def is_proper(seq):
    return seq[0].lower() == seq[2].lower()


def lock_middles(seq, rng, n):
    """Middle angles at the singular value and within 1e-9 .. 1e-6 of it (either side)."""
    lo, hi = (0.0, np.pi) if is_proper(seq) else (-np.pi / 2, np.pi / 2)
    locks = np.where(rng.random(n) < 0.5, lo, hi)
    d = 10.0 ** rng.uniform(-9, -6, n) * rng.choice([-1.0, 1.0], n)
    d[: n // 5] = 0.0
    b = locks + d
    if is_proper(seq):  # keep the middle angle inside [0, pi]
        b = np.where(b < 0, -b, b)
        b = np.where(b > np.pi, 2 * np.pi - b, b)
    return b


def euler_from_set(seq):
    def make(rng, n):
        ang = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 3))
        half = n // 2
        ang[half:, 1] = lock_middles(seq, rng, n - half)
        return {"ang": ang}
    return make


def euler_random_quats(rng, n):
    return {"q": rand_quat(rng, n)}


def euler_lock_quats(seq):
    def make(rng, n):
        ang = rng.uniform(-np.pi, np.pi, (n, 3))
        ang[:, 1] = lock_middles(seq, rng, n)
        q = np.array([[float(x) for x in euler_quat(seq, mv(a))] for a in ang])
        return {"q": q}
    return make


def euler_ref_angles(seq):
    def ref(s):
        r = q_to_mat(mv(s["q"]))
        return euler_angles(r, seq)
    return ref


def err_euler_angles(out, ref):
    o = mv(out)
    return mp.sqrt(mp.fsum(wrap(x - y) ** 2 for x, y in zip(o, ref)))


def euler_angle_cond(seq):
    def cond(s, ref):
        b = ref[1]
        return float(1 / max(abs(mp.sin(b)) if is_proper(seq) else abs(mp.cos(b)), mpf(1e-300)))
    return cond


def euler_reconstruct_err(seq):
    def err(out, ref):
        return q_dist(ref, euler_quat(seq, mv(out)))
    return err


def lock_cond(offset_of):
    """Inside the lock band the third angle is set to 0 by convention: the returned
    angles reproduce the rotation to within about twice the middle angle's offset."""
    def cond(s, ref):
        d = float(offset_of(s))
        return max(1.0, 2 * d / ULP) if d < LOCK_BAND * 1.01 else 1.0
    return cond


def angle_cond(s, ref):
    """An input angle known to a relative ulp is a rotation known to ``ulp |angle|``."""
    return max(1.0, float(np.max(np.abs(s["ang"]))))


ANGLE_NOTE = "condition max(1, max |angle|): the angles are known to a relative ulp"

LOCK_NOTE = ("inside the 1e-7 gimbal-lock band the third angle is 0 by convention (CONVENTIONS.md); "
             "error up to 2x the middle angle's offset is expected")

for seq in SEQS:
    kind = "proper" if is_proper(seq) else "Tait-Bryan"
    row(key=f"from_euler/{seq}", section="Euler angles", op=f"from_euler('{seq}')",
        inputs="angles in [-2 pi, 2 pi]; half with the middle angle at / within 1e-9..1e-6 of lock",
        metric="angle", n=150, make=euler_from_set(seq), ref=lambda s, seq=seq: euler_quat(seq, mv(s["ang"])),
        km=lambda a, seq=seq: KR.from_euler(seq, a["ang"]).as_quat(),
        sp=lambda a, seq=seq: SR.from_euler(seq, a["ang"]).as_quat(), err=err_quat, cond=angle_cond,
        cond_note=ANGLE_NOTE)
    row(key=f"as_euler/{seq}", section="Euler angles", op=f"as_euler('{seq}')",
        inputs="random rotations; angles vs reference", metric="abs rad", n=150, make=euler_random_quats,
        ref=euler_ref_angles(seq), km=lambda a, seq=seq: KR.from_quat(a["q"]).as_euler(seq),
        sp=lambda a, seq=seq: SR.from_quat(a["q"]).as_euler(seq), err=err_euler_angles,
        cond=euler_angle_cond(seq),
        cond_note=f"condition 1/|{'sin' if kind == 'proper' else 'cos'}(middle angle)| (near-lock samples)")

    def _lock_offset(s, seq=seq):
        b = euler_angles(q_to_mat(mv(s["q"])), seq)[1]
        return middle_offset(seq, b)

    row(key=f"as_euler_lock/{seq}", section="Euler angles", op=f"as_euler('{seq}')",
        inputs="gimbal lock: middle angle at / within 1e-9..1e-6 of lock; rotation reproduced",
        metric="angle", n=150, make=euler_lock_quats(seq), ref=lambda s: mv(s["q"]),
        km=lambda a, seq=seq: KR.from_quat(a["q"]).as_euler(seq, suppress_warnings=True),
        sp=lambda a, seq=seq: SR.from_quat(a["q"]).as_euler(seq, suppress_warnings=True),
        err=euler_reconstruct_err(seq), cond=lock_cond(_lock_offset), cond_note=LOCK_NOTE)

# --- Davenport angles --------------------------------------------------------------------


def davenport_axes(seed):
    """Three unit axes with e1 _|_ e2 and e2 _|_ e3 (e1, e3 at a random angle)."""
    rng = np.random.default_rng(seed)
    e2 = rand_unit(rng, 1)[0]
    e1 = np.cross(e2, rand_unit(rng, 1)[0])
    e3 = np.cross(e2, rand_unit(rng, 1)[0])
    return np.array([e1 / np.linalg.norm(e1), e2, e3 / np.linalg.norm(e3)])


DAV_AXES = davenport_axes(7)


def dav_axes_mp():
    return [mv(e) for e in DAV_AXES]


def dav_lock_offset(q, extrinsic: bool):
    """Distance of the middle angle from lock, exactly: ``e1 . R e3 = e1 . R_e2(b) e3``
    (intrinsic; ``e3 . R e1`` extrinsic) is +-1 at lock, both vectors being _|_ e2."""
    e1, _, e3 = (unit(e) for e in dav_axes_mp())
    first, last = (e3, e1) if extrinsic else (e1, e3)
    r = rotate(q, last)
    return mp.atan2(norm(cross(first, r)), abs(dot(first, r)))


def dav_lock_angle():
    """Middle angle at which R_e2(b) e3 = e1 (then e1 and the rotated e3 coincide)."""
    e1, e2, e3 = DAV_AXES
    return math.atan2(np.dot(e2, np.cross(e3, e1)), np.dot(e3, e1))


for ext in (False, True):
    order = "e" if ext else "i"
    oname = "extrinsic" if ext else "intrinsic"
    row(key=f"from_davenport/{oname}", section="Davenport angles", op=f"from_davenport('{order}')",
        inputs="fixed axes e1 _|_ e2 _|_ e3 (e1.e3 != 0); angles in [-2 pi, 2 pi]", metric="angle", n=300,
        make=lambda rng, n: {"ang": rng.uniform(-2 * np.pi, 2 * np.pi, (n, 3))},
        ref=lambda s, ext=ext: davenport_quat(dav_axes_mp(), ext, mv(s["ang"])),
        km=lambda a, order=order: KR.from_davenport(DAV_AXES, order, a["ang"]).as_quat(),
        sp=lambda a, order=order: SR.from_davenport(DAV_AXES, order, a["ang"]).as_quat(), err=err_quat,
        cond=angle_cond, cond_note=ANGLE_NOTE)

    def _dav_err(out, ref, ext=ext):
        return q_dist(ref, davenport_quat(dav_axes_mp(), ext, mv(out)))

    row(key=f"as_davenport/{oname}", section="Davenport angles", op=f"as_davenport('{order}')",
        inputs="random rotations; rotation reproduced", metric="angle", n=300, make=euler_random_quats,
        ref=lambda s: mv(s["q"]), km=lambda a, order=order: KR.from_quat(a["q"]).as_davenport(DAV_AXES, order),
        sp=lambda a, order=order: SR.from_quat(a["q"]).as_davenport(DAV_AXES, order), err=_dav_err)

    def _dav_lock(rng, n, ext=ext):
        ang = rng.uniform(-np.pi, np.pi, (n, 3))
        d = 10.0 ** rng.uniform(-9, -6, n) * rng.choice([-1.0, 1.0], n)
        d[: n // 5] = 0.0
        # intrinsic: locked when R_e2(b) e3 = +-e1; extrinsic: when R_e2(b) e1 = +-e3
        base = (-1.0 if ext else 1.0) * dav_lock_angle() + np.where(rng.random(n) < 0.5, 0.0, np.pi)
        ang[:, 1] = base + d
        ax = dav_axes_mp()
        q = np.array([[float(x) for x in davenport_quat(ax, ext, mv(a))] for a in ang])
        return {"q": q}

    row(key=f"as_davenport_lock/{oname}", section="Davenport angles", op=f"as_davenport('{order}')",
        inputs="middle angle at / within 1e-9..1e-6 of lock; rotation reproduced", metric="angle", n=300,
        make=_dav_lock, ref=lambda s: mv(s["q"]),
        km=lambda a, order=order: KR.from_quat(a["q"]).as_davenport(DAV_AXES, order, suppress_warnings=True),
        sp=lambda a, order=order: SR.from_quat(a["q"]).as_davenport(DAV_AXES, order, suppress_warnings=True),
        err=_dav_err, cond=lock_cond(lambda s, ext=ext: dav_lock_offset(mv(s["q"]), ext)), cond_note=LOCK_NOTE)

# --- interpolation -----------------------------------------------------------------------


def pair_set(kind):
    """Pairs of unit quaternions (q0, q1) and times t in [0, 1]."""
    def make(rng, n):
        q0 = rand_quat(rng, n)
        u = rand_unit(rng, n)
        if kind == "random":
            q1 = rand_quat(rng, n)
        else:
            if kind == "near_equal":
                rel = quat_aa(u, small_angles(rng, n))
            elif kind == "near_opposite":
                d = near_pi_offsets(rng, n)
                rel = np.hstack([u * np.cos(d / 2)[:, None], np.sin(d / 2)[:, None]])
            elif kind == "opposite":
                rel = np.hstack([u, np.zeros((n, 1))])
            else:  # sign: q1 = -(q0 rel) with a small rel
                rel = -quat_aa(u, small_angles(rng, n))
            q1 = np.array([[float(x) for x in qmul(mv(a), mv(b))] for a, b in zip(q0, rel)])
        t = rng.uniform(0, 1, n)
        t[:2] = [0.0, 1.0]
        # the Slerp rows query keyframe pair i at time 2 i + t: keep t exact there
        k = 2.0 * np.arange(n)
        return {"q0": q0, "q1": q1, "t": (k + t) - k}
    return make


PAIRSETS = {
    "random": "random pairs",
    "near_equal": "q1 = q0 rel, rel angle 0, 1e-15 .. 1e-3",
    "sign": "q1 = -(q0 rel), rel angle 0, 1e-15 .. 1e-3 (same rotation, other sign)",
    "near_opposite": "rel angle pi - (1e-12 .. 1e-3)",
    "opposite": "rel angle pi (rounded; either path accepted when the rel. w is within 16 ulp of 0)",
}


#: Relative rotations within this many radians/2 of angle pi accept either path.
SLERP_TIE = 16 * ULP


def slerp_ref(s):
    q0, q1 = unit(mv(s["q0"])), unit(mv(s["q1"]))
    t = mpf(float(s["t"]))
    rel = q_canonical(qmul(qconj(q0), q1))
    cands = rotvec_candidates(rel)
    if abs(rel[3]) <= SLERP_TIE:  # the shorter path is decided below rounding level
        cands = [cands[0], scale(cands[0], -1)]
    return [qmul(q0, q_rotvec(scale(rv, t))) for rv in cands]


def slerp_class(cls, rot):
    def run(a):
        n = len(a["t"])
        quats = np.empty((2 * n, 4))
        quats[0::2], quats[1::2] = a["q0"], a["q1"]
        s = cls(np.arange(2.0 * n), rot.from_quat(quats))
        return s(2.0 * np.arange(n) + np.minimum(a["t"], 1.0)).as_quat()
    return run


def interp_slerp(a):
    return kinemath.interp.slerp(KR.from_quat(a["q0"]), KR.from_quat(a["q1"]), a["t"]).as_quat()


for name, desc in PAIRSETS.items():
    row(key=f"Slerp/{name}", section="Interpolation", op="Slerp", inputs=desc, metric="angle", n=400,
        make=pair_set(name), ref=slerp_ref, km=slerp_class(KSlerp, KR), sp=slerp_class(SSlerp, SR),
        err=err_quat_any)
    row(key=f"interp.slerp/{name}", section="Interpolation", op="interp.slerp (scipy: Slerp)", inputs=desc,
        metric="angle", n=400, make=pair_set(name), ref=slerp_ref, km=interp_slerp, sp=slerp_class(SSlerp, SR),
        err=err_quat_any)

# --- vectors: rotation_between and align_vectors -----------------------------------------


def vec_pair_set(kind):
    """Pairs (a, b) of vectors; b at a chosen angle from a."""
    def make(rng, n):
        a = rand_unit(rng, n) * 10.0 ** rng.uniform(-1, 1, (n, 1))
        perp = np.cross(a, rand_unit(rng, n))
        perp /= np.linalg.norm(perp, axis=1, keepdims=True)
        if kind in ("random", "scale_1e+300", "scale_1e-310", "mixed_scale"):
            b = rand_unit(rng, n) * 10.0 ** rng.uniform(-1, 1, (n, 1))
        else:
            if kind == "near_parallel":
                th = small_angles(rng, n)
            elif kind == "near_antiparallel":
                th = np.pi - near_pi_offsets(rng, n)
            else:
                th = np.full(n, np.pi)
            ua = a / np.linalg.norm(a, axis=1, keepdims=True)
            b = (ua * np.cos(th)[:, None] + perp * np.sin(th)[:, None]) * 10.0 ** rng.uniform(-1, 1, (n, 1))
            if kind == "antiparallel":
                b = -a * 10.0 ** rng.uniform(-1, 1, (n, 1))
        if kind == "scale_1e+300":
            a, b = a * 1e300, b * 1e300
        elif kind == "scale_1e-310":
            a, b = a * 1e-310, b * 1e-310
        elif kind == "mixed_scale":
            a, b = a * 1e300, b * 1e-300
        return {"a": a, "b": b}
    return make


VPAIRS = {
    "random": "random directions, norms 0.1 .. 10",
    "near_parallel": "angle 0, 1e-15 .. 1e-3",
    "near_antiparallel": "angle pi - (1e-12 .. 1e-3)",
    "antiparallel": "b = -c a (exactly antiparallel)",
    "scale_1e+300": "random, both x 1e300",
    "scale_1e-310": "random, both x 1e-310",
    "mixed_scale": "random, a x 1e300, b x 1e-300",
}


def between_ref(s):
    """Minimal rotation taking a to b; None when antiparallel (the axis is then free)."""
    a, b = unit(mv(s["a"])), unit(mv(s["b"]))
    c = cross(a, b)
    if norm(c) == 0 and dot(a, b) < 0:
        return (None, a, b)
    return (q_axis_angle(c, mp.atan2(norm(c), dot(a, b))) if norm(c) else [mpf(0)] * 3 + [mpf(1)], a, b)


def err_between(out, ref):
    q_ref, a, b = ref
    q = mv(out)
    if q_ref is not None:
        return q_dist(q_ref, q)
    # antiparallel: any rotation by pi about an axis perpendicular to a is minimal
    ra = unit(rotate(q, a))
    return max(2 * mp.asin(min(mpf(1), norm(sub(ra, b)) / 2)), abs(PI - q_angle(q)))


def between_cond(s, ref):
    """Sensitivity of the half-way vector: 1 / cos(theta / 2)."""
    _, a, b = ref
    h = norm(add(a, b)) / 2
    return float(1 / max(h, mpf(1e-300))) if ref[0] is not None else 1.0


BETWEEN_NOTE = "condition 1/cos(theta/2) (the half-way vector; ~2/(pi - theta) near antiparallel)"


def sp_single_pair(a):
    out = []
    for x, y in zip(a["a"], a["b"]):
        out.append(SR.align_vectors(y[None], x[None])[0].as_quat())
    return np.array(out)


def km_single_pair(a):
    out = []
    for x, y in zip(a["a"], a["b"]):
        out.append(KR.align_vectors(y[None], x[None])[0].as_quat())
    return np.array(out)


for name, desc in VPAIRS.items():
    row(key=f"rotation_between/{name}", section="Vectors", op="vec.rotation_between(a, b) "
        "(scipy: align_vectors([b], [a]))", inputs=desc, metric="angle", n=400, make=vec_pair_set(name),
        ref=between_ref, km=lambda a: kinemath.vec.rotation_between(a["a"], a["b"]).as_quat(),
        sp=sp_single_pair, err=err_between, cond=between_cond, cond_note=BETWEEN_NOTE)
    row(key=f"align_vectors_pair/{name}", section="Vectors", op="align_vectors([b], [a]) (one pair)",
        inputs=desc, metric="angle", n=400, make=vec_pair_set(name), ref=between_ref, km=km_single_pair,
        sp=sp_single_pair, err=err_between, cond=between_cond, cond_note=BETWEEN_NOTE)


def wahba_set(kind, k=6):
    def make(rng, n):
        q = rand_quat(rng, n)
        b = rand_unit(rng, n * k).reshape(n, k, 3) * rng.uniform(0.5, 2, (n, k, 1))
        a = np.array([rotate_rounded(qi, bi) for qi, bi in zip(q, b)])
        if kind != "exact":
            a = a + 1e-2 * rng.normal(size=a.shape)
        if kind == "scale_1e+300":
            a, b = a * 1e300, b * 1e300
        elif kind == "scale_1e-310":
            a, b = a * 1e-310, b * 1e-310
        return {"a": a, "b": b}
    return make


def rotate_rounded(q, vs):
    """Rotate float vectors by a float quaternion (mpmath, rounded)."""
    qm = mv(q)
    return [[float(x) for x in rotate(qm, mv(v))] for v in vs]


def wahba_ref(s):
    """Optimal rotation of Wahba's problem: the polar factor of B = sum a_i b_i^T."""
    a, b = s["a"], s["b"]
    bm = [[mp.fsum(mpf(float(x[i])) * mpf(float(y[j])) for x, y in zip(a, b)) for j in range(3)] for i in range(3)]
    return mat_to_q(polar(bm))


def wahba_call(cls):
    def run(a):
        return np.array([cls.align_vectors(x, y)[0].as_quat() for x, y in zip(a["a"], a["b"])])
    return run


WAHBA = {"exact": "6 pairs a = R b (rounded)", "noisy": "6 pairs a = R b + 1e-2 noise",
         "scale_1e+300": "6 noisy pairs, all x 1e300", "scale_1e-310": "6 noisy pairs, all x 1e-310"}
for name, desc in WAHBA.items():
    row(key=f"align_vectors/{name}", section="Vectors", op="align_vectors(a, b)", inputs=desc, metric="angle",
        n=200, make=wahba_set(name), ref=wahba_ref, km=wahba_call(KR), sp=wahba_call(SR), err=err_quat)

# --- rotation operations -----------------------------------------------------------------


def apply_set(sc):
    def make(rng, n):
        if sc > 1e307:  # |v| up to 1.7e308: every rotated vector is representable
            v = rand_unit(rng, n) * rng.uniform(0.5, 1.7, (n, 1)) * sc
        else:
            v = rng.normal(size=(n, 3)) * sc
        return {"q": rand_quat(rng, n), "v": v}
    return make


TINY = 2.0**-1074


def subnormal_cond(s, ref):
    """Results near the subnormal range are rounded to a multiple of 2^-1074."""
    return max(1.0, float(mpf(TINY) / (ULP * norm(ref))))


for sc, desc in [(1.0, "random vectors N(0,1)"), (1e300, "vectors x 1e300"),
                 (1e308, "|v| = (0.5 .. 1.7) x 1e308 (near the largest float)"),
                 (1e-310, "vectors x 1e-310 (subnormal)")]:
    row(key=f"apply/scale_{sc:g}", section="Rotation operations", op="apply", inputs="random rotations, " + desc,
        metric="rel", n=400, make=apply_set(sc), ref=lambda s: rotate(mv(s["q"]), mv(s["v"])),
        km=lambda a: KR.from_quat(a["q"]).apply(a["v"]), sp=lambda a: SR.from_quat(a["q"]).apply(a["v"]),
        err=err_rel, cond=subnormal_cond if sc < 1e-300 else None,
        cond_note="condition max(1, 2^-1074 / (ulp |v|)): subnormal outputs are rounded to multiples of 2^-1074")


def compose_set(kind):
    def make(rng, n):
        p = rand_quat(rng, n)
        if kind == "random":
            q = rand_quat(rng, n)
        elif kind == "near_identity":
            p = quat_aa(rand_unit(rng, n), small_angles(rng, n))
            q = quat_aa(rand_unit(rng, n), small_angles(rng, n))
        else:  # q = p^-1 rel
            rel = quat_aa(rand_unit(rng, n), small_angles(rng, n))
            q = np.array([[float(x) for x in qmul(qconj(mv(a)), mv(b))] for a, b in zip(p, rel)])
        return {"p": p, "q": q}
    return make


for name, desc in [("random", "random pairs"), ("near_identity", "both angles 0, 1e-15 .. 1e-3"),
                   ("near_inverse", "q = p^-1 rel, rel angle 0, 1e-15 .. 1e-3")]:
    row(key=f"compose/{name}", section="Rotation operations", op="p * q", inputs=desc, metric="angle", n=400,
        make=compose_set(name), ref=lambda s: qmul(unit(mv(s["p"])), unit(mv(s["q"]))),
        km=lambda a: (KR.from_quat(a["p"]) * KR.from_quat(a["q"])).as_quat(),
        sp=lambda a: (SR.from_quat(a["p"]) * SR.from_quat(a["q"])).as_quat(), err=err_quat)

for name in ("random", "near_minus_one"):
    gen, desc = QSETS[name]
    row(key=f"inv/{name}", section="Rotation operations", op="inv", inputs=desc, metric="angle", n=400,
        make=lambda rng, n, g=gen: {"q": g(rng, n)}, ref=lambda s: qconj(mv(s["q"])),
        km=lambda a: KR.from_quat(a["q"]).inv().as_quat(), sp=lambda a: SR.from_quat(a["q"]).inv().as_quat(),
        err=err_quat)

for name, (gen, desc) in QSETS.items():
    row(key=f"magnitude/{name}", section="Rotation operations", op="magnitude", inputs=desc, metric="abs rad",
        n=400, make=lambda rng, n, g=gen: {"q": g(rng, n)}, ref=lambda s: [[q_angle(mv(s["q"]))]],
        km=lambda a: KR.from_quat(a["q"]).magnitude()[:, None],
        sp=lambda a: SR.from_quat(a["q"]).magnitude()[:, None], err=err_abs)


def power_set(qname, exps):
    def make(rng, n):
        q = QSETS[qname][0](rng, n)
        p = rng.uniform(-3, 3, n) if exps is None else rng.choice(exps, n)
        return {"q": q, "p": p}
    return make


def power_ref(s):
    p = mpf(float(s["p"]))
    return [q_rotvec(scale(rv, p)) for rv in rotvec_candidates(mv(s["q"]))]


def power_call(cls):
    def run(a):
        return np.array([(cls.from_quat(q) ** float(p)).as_quat() for q, p in zip(a["q"], a["p"])])
    return run


for name, qname, exps, desc in [
    ("random", "random", None, "random rotations, p uniform in [-3, 3]"),
    ("small", "small", None, "angle 0, 1e-15 .. 1e-3, p in [-3, 3]"),
    ("near_pi", "near_pi", None, "angle pi - (1e-12 .. 1e-3), p in [-3, 3]"),
    ("pi_half", "pi", [0.5, -0.5, 1.5], "angle exactly pi, p = +-0.5, 1.5 (either axis sign)"),
    ("integer", "near_pi", [2.0, 3.0, -2.0], "angle pi - (1e-12 .. 1e-3), p = 2, 3, -2"),
]:
    row(key=f"power/{name}", section="Rotation operations", op="r ** p", inputs=desc, metric="angle", n=300,
        make=power_set(qname, exps), ref=power_ref, km=power_call(KR), sp=power_call(SR), err=err_quat_any,
        cond=lambda s, ref: max(1.0, abs(float(s["p"]))), cond_note="condition max(1, |p|)")

# --- rigid transforms --------------------------------------------------------------------


def exp_set(kind):
    def make(rng, n):
        u = rand_unit(rng, n)
        th = {"random": lambda: rng.uniform(0, np.pi, n), "small": lambda: small_angles(rng, n),
              "near_pi": lambda: np.pi - near_pi_offsets(rng, n)}[kind]()
        return {"x": np.hstack([u * th[:, None], rng.normal(size=(n, 3))])}
    return make


def exp_ref(s):
    w, v = mv(s["x"][:3]), mv(s["x"][3:])
    return (q_rotvec(w), exp_translation(w, v))


EXPSETS = {"random": "rotation angle in [0, pi), v ~ N(0,1)", "small": "angle 0, 1e-15 .. 1e-3, v ~ N(0,1)",
           "near_pi": "angle pi - (1e-12 .. 1e-3), v ~ N(0,1)"}
for name, desc in EXPSETS.items():
    row(key=f"from_exp_coords/{name}", section="Rigid transforms", op="RigidTransform.from_exp_coords",
        inputs=desc, metric="angle+rel", n=300, make=exp_set(name), ref=exp_ref,
        km=lambda a: rigid_km(KRT.from_exp_coords(a["x"])), sp=lambda a: rigid_sp(SRT.from_exp_coords(a["x"])),
        err=err_rigid)


def tf_set(qname):
    def make(rng, n):
        return {"q": QSETS[qname][0](rng, n), "t": rng.normal(size=(n, 3))}
    return make


def log_ref(s):
    q, t = mv(s["q"]), mv(s["t"])
    return [(w, log_translation(w, t)) for w in rotvec_candidates(q)]


def err_exp_coords(out, refs):
    o = mv(out)
    return min(max(norm(sub(o[:3], w)), norm(sub(o[3:], v)) / norm(v)) for w, v in refs)


def tf_from(cls, rot, a):
    return cls.from_components(a["t"], rot.from_quat(a["q"]))


for name in ("random", "small", "near_pi", "pi"):
    desc = QSETS[name][1] + ", t ~ N(0,1)"
    row(key=f"as_exp_coords/{name}", section="Rigid transforms", op="RigidTransform.as_exp_coords",
        inputs=desc, metric="abs+rel", n=300, make=tf_set(name), ref=log_ref,
        km=lambda a: tf_from(KRT, KR, a).as_exp_coords(), sp=lambda a: tf_from(SRT, SR, a).as_exp_coords(),
        err=err_exp_coords)


def dq_set(qname):
    def make(rng, n):
        q = QSETS[qname][0](rng, n)
        t = rng.normal(size=(n, 3))
        d = np.array([[float(x) for x in scale(qmul(mv(ti) + [mpf(0)], mv(qi)), mpf(1) / 2)] for qi, ti in zip(q, t)])
        return {"dq": np.hstack([q, d])}
    return make


def dq_decode(dq):
    """(real, translation) of a dual quaternion [real, dual] (xyzw each)."""
    r, d = dq[:4], dq[4:]
    return (r, scale(qmul(d, qconj(r))[:3], 2 / dot(r, r)))


for name in ("random", "small", "near_pi"):
    desc = QSETS[name][1] + ", t ~ N(0,1) (unit dual quaternions, rounded)"
    row(key=f"from_dual_quat/{name}", section="Rigid transforms", op="RigidTransform.from_dual_quat",
        inputs=desc, metric="angle+rel", n=300, make=dq_set(name), ref=lambda s: dq_decode(mv(s["dq"])),
        km=lambda a: rigid_km(KRT.from_dual_quat(a["dq"])), sp=lambda a: rigid_sp(SRT.from_dual_quat(a["dq"])),
        err=err_rigid)


def err_dual_out(out, ref):
    r, t = dq_decode(mv(out))
    return max(q_dist(ref[0], r), norm(sub(t, ref[1])) / norm(ref[1]))


for name in ("random", "small", "near_pi"):
    desc = QSETS[name][1] + ", t ~ N(0,1)"
    row(key=f"as_dual_quat/{name}", section="Rigid transforms", op="RigidTransform.as_dual_quat",
        inputs=desc + "; the transform it represents", metric="angle+rel", n=300, make=tf_set(name),
        ref=lambda s: (mv(s["q"]), mv(s["t"])), km=lambda a: tf_from(KRT, KR, a).as_dual_quat(),
        sp=lambda a: tf_from(SRT, SR, a).as_dual_quat(), err=err_dual_out)


def tf_apply_set(rng, n):
    return {"q": rand_quat(rng, n), "t": rng.normal(size=(n, 3)), "v": rng.normal(size=(n, 3))}


row(key="rigid_apply/random", section="Rigid transforms", op="RigidTransform.apply",
    inputs="random rotations, t, v ~ N(0,1)", metric="rel (to |v| + |t|)", n=400, make=tf_apply_set,
    ref=lambda s: (add(rotate(mv(s["q"]), mv(s["v"])), mv(s["t"])), norm(mv(s["v"])) + norm(mv(s["t"]))),
    km=lambda a: tf_from(KRT, KR, a).apply(a["v"]), sp=lambda a: tf_from(SRT, SR, a).apply(a["v"]),
    err=err_rel_scaled)


def tf_pair_set(rng, n):
    return {"q": rand_quat(rng, n), "t": rng.normal(size=(n, 3)), "q2": rand_quat(rng, n),
            "t2": rng.normal(size=(n, 3))}


def tf_compose_ref(s):
    q1, t1, q2, t2 = unit(mv(s["q"])), mv(s["t"]), unit(mv(s["q2"])), mv(s["t2"])
    return (qmul(q1, q2), add(rotate(q1, t2), t1), norm(t1) + norm(t2))


def tf_compose(cls, rot, a):
    b = cls.from_components(a["t2"], rot.from_quat(a["q2"]))
    return tf_from(cls, rot, a) * b


row(key="rigid_compose/random", section="Rigid transforms", op="RigidTransform * RigidTransform",
    inputs="random rotations, t ~ N(0,1)", metric="angle+rel (to |t1| + |t2|)", n=400, make=tf_pair_set,
    ref=tf_compose_ref,
    km=lambda a: rigid_km(tf_compose(KRT, KR, a)), sp=lambda a: rigid_sp(tf_compose(SRT, SR, a)), err=err_rigid)


def tf_inv_ref(s):
    qi = qconj(unit(mv(s["q"])))
    return (qi, scale(rotate(qi, mv(s["t"])), -1))


row(key="rigid_inv/random", section="Rigid transforms", op="RigidTransform.inv",
    inputs="random rotations, t ~ N(0,1)", metric="angle+rel", n=400, make=tf_set("random"), ref=tf_inv_ref,
    km=lambda a: rigid_km(tf_from(KRT, KR, a).inv()), sp=lambda a: rigid_sp(tf_from(SRT, SR, a).inv()),
    err=err_rigid)

# --- round trips (the input rotation must come back) -------------------------------------


def mixed_quats(rng, n):
    """A mix of all quaternion sets, one fifth each."""
    parts = [g(rng, n // len(QSETS) + 1) for g, _ in QSETS.values()]
    return {"q": np.vstack(parts)[:n]}


def mixed_quats_seq(rng, n):
    d = mixed_quats(rng, n)
    d["seq"] = np.arange(n) % len(SEQS)
    return d


def by_seq(rot, fn):
    def run(a):
        out = np.empty((len(a["q"]), 4))
        for i in np.unique(a["seq"]):
            m = a["seq"] == i
            out[m] = fn(rot, SEQS[i], a["q"][m])
        return out
    return run


def euler_round(rot, seq, q):
    return rot.from_euler(seq, rot.from_quat(q).as_euler(seq, suppress_warnings=True)).as_quat()


MIXED = "mix of all quaternion sets above (random, small, near pi, pi, near -1)"
ROUND = [
    ("matrix", "from_matrix(as_matrix())", lambda rot, a: rot.from_matrix(rot.from_quat(a["q"]).as_matrix())),
    ("rotvec", "from_rotvec(as_rotvec())", lambda rot, a: rot.from_rotvec(rot.from_quat(a["q"]).as_rotvec())),
    ("mrp", "from_mrp(as_mrp())", lambda rot, a: rot.from_mrp(rot.from_quat(a["q"]).as_mrp())),
    ("davenport", "from_davenport(as_davenport()) intrinsic",
     lambda rot, a: rot.from_davenport(DAV_AXES, "i", rot.from_quat(a["q"]).as_davenport(DAV_AXES, "i"))),
]
for name, op, fn in ROUND:
    row(key=f"round_trip/{name}", section="Round trips", op=op, inputs=MIXED, metric="angle", n=400,
        make=mixed_quats, ref=lambda s: mv(s["q"]), km=lambda a, fn=fn: fn(KR, a).as_quat(),
        sp=lambda a, fn=fn: fn(SR, a).as_quat(), err=err_quat)


def _seq_lock_offset(s):
    seq = SEQS[int(s["seq"])]
    return middle_offset(seq, euler_angles(q_to_mat(mv(s["q"])), seq)[1])


row(key="round_trip/euler", section="Round trips", op="from_euler(as_euler()), all 24 sequences", inputs=MIXED,
    metric="angle", n=480, make=mixed_quats_seq, ref=lambda s: mv(s["q"]), km=by_seq(KR, euler_round),
    sp=by_seq(SR, euler_round), err=err_quat, cond=lock_cond(_seq_lock_offset), cond_note=LOCK_NOTE)


def tf_round_set(rng, n):
    d = mixed_quats(rng, n)
    d["t"] = rng.normal(size=(n, 3))
    return d


for name, op, fn in [
    ("exp_coords", "RigidTransform.from_exp_coords(as_exp_coords())",
     lambda cls, rot, a: cls.from_exp_coords(tf_from(cls, rot, a).as_exp_coords())),
    ("dual_quat", "RigidTransform.from_dual_quat(as_dual_quat())",
     lambda cls, rot, a: cls.from_dual_quat(tf_from(cls, rot, a).as_dual_quat())),
]:
    row(key=f"round_trip/{name}", section="Round trips", op=op, inputs=MIXED + ", t ~ N(0,1)",
        metric="angle+rel", n=300, make=tf_round_set, ref=lambda s: (mv(s["q"]), mv(s["t"])),
        km=lambda a, fn=fn: rigid_km(fn(KRT, KR, a)), sp=lambda a, fn=fn: rigid_sp(fn(SRT, SR, a)), err=err_rigid)


# =======================================================================================
# Evaluation
# =======================================================================================


@dataclass
class LibResult:
    max: float
    rms: float
    bad: int
    exc: int
    max_ulps: float  # max of err / (ULP * cond)
    worst: int  # index of the sample with the largest err / cond, else of the first bad one


@dataclass
class RowResult:
    row: Row
    km: LibResult
    sp: LibResult
    max_cond: float
    describe_worst: str


def _split(out, n):
    if isinstance(out, tuple):
        return [tuple(np.asarray(o)[i] for o in out) for i in range(n)]
    out = np.asarray(out)
    return [out[i] for i in range(n)]


def run_lib(fn, arrays, n):
    """Per-sample outputs (None for an exception); the batch first, sample by sample
    if the batch raises."""
    try:
        return _split(fn(arrays), n)
    except Exception:  # noqa: BLE001 - counted per sample below
        pass
    outs = []
    for i in range(n):
        one = {k: v[i:i + 1] for k, v in arrays.items()}
        try:
            outs.append(_split(fn(one), 1)[0])
        except Exception:  # noqa: BLE001 - an exception is an outcome we count
            outs.append(None)
    return outs


def finite(out) -> bool:
    if isinstance(out, tuple):
        return all(np.all(np.isfinite(o)) for o in out)
    return bool(np.all(np.isfinite(out)))


def summarize(row, outs, refs, conds) -> LibResult:
    errs, ulps, idx = [], [], []
    bad = exc = 0
    first_bad = -1
    for i, (o, r) in enumerate(zip(outs, refs)):
        if o is None or not finite(o):
            first_bad = i if first_bad < 0 else first_bad
            exc += o is None
            bad += o is not None
            continue
        e = float(row.err(o, r))
        errs.append(e)
        ulps.append(e / (ULP * conds[i]))
        idx.append(i)
    if not errs:
        return LibResult(math.nan, math.nan, bad, exc, math.nan, first_bad)
    e = np.array(errs)
    k = int(np.argmax(ulps))
    return LibResult(float(e.max()), float(np.sqrt(np.mean(e**2))), bad, exc, float(ulps[k]), idx[k])


def _fmt_sample(s: dict) -> str:
    parts = []
    for k, v in s.items():
        v = np.asarray(v)
        shape = f" (shape {v.shape}, row-major)" if v.ndim > 1 else ""
        text = np.array2string(v.ravel() if v.ndim > 1 else v, precision=17, separator=", ", max_line_width=10**6)
        parts.append(f"{k}={text}{shape}")
    return "; ".join(parts)


def evaluate(row: Row) -> RowResult:
    rng = np.random.default_rng(seed_of(row.key))
    arrays = row.make(rng, row.n)
    n = len(next(iter(arrays.values())))
    samples = [{k: v[i] for k, v in arrays.items()} for i in range(n)]
    refs = [row.ref(s) for s in samples]
    conds = [row.cond(s, r) if row.cond else 1.0 for s, r in zip(samples, refs)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        km = summarize(row, run_lib(row.km, arrays, n), refs, conds)
        sp = summarize(row, run_lib(row.sp, arrays, n), refs, conds)
    worst = ""
    if km.worst >= 0:
        worst = _fmt_sample(samples[km.worst])
    return RowResult(row, km, sp, float(max(conds)), worst)


def verdict(res: RowResult) -> tuple[bool, bool]:
    """(kinemath max <= scipy max and no more bad outcomes, kinemath ulp-level)."""
    km, sp = res.km, res.sp
    km_bad, sp_bad = km.bad + km.exc, sp.bad + sp.exc
    not_worse = km_bad <= sp_bad and (math.isnan(sp.max) or (not math.isnan(km.max) and km.max <= sp.max))
    ulp_level = km_bad == 0 and not math.isnan(km.max_ulps) and km.max_ulps <= FEW_ULP
    return not_worse, ulp_level


#: Why kinemath's max is above scipy's, by row-key prefix, where the cause is known.
NORMALISE_REASON = ("from_quat normalises with one reciprocal and four products (q * (1/|q|), "
                    "two roundings per component; scipy divides, one rounding)")
REASONS = {
    "from_quat/": NORMALISE_REASON,
    "as_quat_canonical/": NORMALISE_REASON + "; the output is the stored quaternion",
    "inv/": NORMALISE_REASON + "; the conjugate itself is exact",
    "as_rotvec/pi": ("at w = 0 the axis v / |v| adds the rounding of |v| and a division to the stored v "
                     "(scipy's factor angle / sin(angle / 2) is exactly float(pi) there); elsewhere the "
                     "axis form halves the error"),
}


def reason(res: RowResult) -> str:
    """The known cause for a row above scipy at rounding level, else what the RMS says."""
    key = res.row.key
    for prefix, text in REASONS.items():
        if key.startswith(prefix):
            return text
    km, sp = res.km, res.sp
    if km.rms <= sp.rms:
        return (f"RMS {km.rms:.3g} <= scipy's {sp.rms:.3g}: only the single worst sample of "
                f"{res.row.n} is larger")
    return f"RMS {km.rms:.3g} vs scipy's {sp.rms:.3g} ({km.rms / sp.rms:.2f}x)"


def note(res: RowResult) -> str:
    not_worse, ulp_level = verdict(res)
    km, sp = res.km, res.sp
    parts = []
    if km.bad + km.exc:
        parts.append(f"defect: {km.bad} nan/inf, {km.exc} exceptions (scipy {sp.bad}, {sp.exc})")
    if not not_worse and km.bad + km.exc <= sp.bad + sp.exc:
        if ulp_level:
            parts.append(f"both at rounding level (kinemath {km.max_ulps:.2g}, scipy {sp.max_ulps:.2g} ulp"
                         f"{' / cond' if res.row.cond else ''}); {reason(res)}")
        else:
            parts.append(f"kinemath {km.max / sp.max:.3g}x scipy's max")
    if not ulp_level and not (km.bad + km.exc) and not math.isnan(km.max_ulps):
        parts.append(f"defect: {km.max_ulps:.3g} ulp{' / cond' if res.row.cond else ''}")
    if math.isnan(sp.max) and not math.isnan(km.max):
        parts.append("scipy: no finite result")
    if res.row.cond and (not ulp_level or km.max > FEW_ULP * ULP):
        parts.append(res.row.cond_note)
    return "; ".join(parts)


# =======================================================================================
# The table
# =======================================================================================

HEADER = ("| key | operation | inputs | n | metric | max cond | kinemath max | kinemath RMS | scipy max "
          "| scipy RMS | kinemath bad | scipy bad | kinemath ulps | verdict | note |")
SEP = "|" + "---|" * 15


def fmt(x: float) -> str:
    if math.isnan(x):
        return "-"
    return "0" if x == 0 else f"{x:.2e}"


def fmt_bad(r: LibResult) -> str:
    return f"{r.bad + r.exc}" if r.exc == 0 else f"{r.bad + r.exc} ({r.exc} exc)"


def table_line(res: RowResult) -> str:
    r = res.row
    not_worse, ulp_level = verdict(res)
    v = f"{'<= scipy' if not_worse else '> scipy'}, {'ulp-level' if ulp_level else 'NOT ulp-level'}"
    cells = [f"`{r.key}`", r.op, r.inputs, str(r.n), r.metric, fmt(res.max_cond) if r.cond else "1",
             fmt(res.km.max), fmt(res.km.rms), fmt(res.sp.max), fmt(res.sp.rms), fmt_bad(res.km), fmt_bad(res.sp),
             fmt(res.km.max_ulps), v, note(res)]
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


INTRO = """# Accuracy

Generated by `make accuracy` (`bench/accuracy.py`); do not edit by hand.
`tests/python/test_accuracy_table.py` recomputes a few rows and fails when this table is stale.

kinemath {km_version} and scipy {sp_version} run the same float64 inputs. Each input is taken
as exact and its reference result is computed in mpmath at 50 digits from formulas written in
the script (axis-angle quaternions, the quaternion product, elementary rotations, the polar
decomposition for the nearest rotation of a matrix, ...), never with either library.
Inputs are drawn from numpy generators seeded by the row key (reproducible).

**Errors.** `angle`: rotation outputs, the angle in radians of the rotation between result and
reference (quaternions of either sign; a matrix result as `2 asin(|R - R_ref|_F / (2 sqrt 2))`,
which also counts a loss of orthogonality). `abs rad` / `abs`: angles, rotation vectors, MRPs
and canonical quaternions, the Euclidean norm of the difference (where the output is not
unique, e.g. a rotation vector at angle pi, the nearest valid value). `rel`: vectors,
`|v - v_ref| / |v_ref|`. `angle+rel`: rigid transforms, the larger of the rotation angle and
the relative translation error; `abs+rel` for exponential coordinates (rotation vector in rad,
translation part relative).

**Columns.** *max cond*: the largest condition number among the row's samples, where the row
has one (its note says which; 1 = well conditioned): how much an error of one ulp in the inputs
or in one rounding can grow, e.g. `1/cos(theta/2)` for nearly antiparallel vectors, `max(1, |angle|)`
for angles known to a relative ulp; inside the gimbal-lock band it is the error that the
convention itself allows, in ulp. max and RMS over the finite results; *bad* = results with a
NaN or infinity, or an exception (`exc`). *kinemath ulps* = the largest over the samples of
kinemath's error in ulp (1 ulp = 2^-52 = 2.2e-16, rad at angle scale) divided by the sample's
condition number. *Verdict*: `<= scipy` when kinemath's max is not larger than scipy's
and it has no more bad outcomes; `ulp-level` when kinemath has no bad outcome and its
*ulps* is at most {few}. A note explains every row that is `> scipy` or `NOT ulp-level`.

Summary: {n_rows} rows; kinemath `<= scipy` in {n_not_worse}, `ulp-level` in {n_ulp}.
"""


def render(results: list[RowResult]) -> str:
    n_not_worse = sum(verdict(r)[0] for r in results)
    n_ulp = sum(verdict(r)[1] for r in results)
    out = [INTRO.format(km_version=kinemath.__version__, sp_version=__import__("scipy").__version__, few=FEW_ULP,
                        n_rows=len(results), n_not_worse=n_not_worse, n_ulp=n_ulp)]
    section = None
    for res in results:
        if res.row.section != section:
            section = res.row.section
            out += ["", f"## {section}", "", HEADER, SEP]
        out.append(table_line(res))
    flagged = [r for r in results if not all(verdict(r))]
    if flagged:
        out += ["", "## Worst inputs of the flagged rows", "",
                "For every row that is `> scipy` or `NOT ulp-level`: the kinemath sample with the largest "
                "error divided by its condition number (or, when no result is finite, the first bad one).", ""]
        for r in flagged:
            out.append(f"- `{r.row.key}` ({fmt(r.km.max)}): `{r.describe_worst}`")
    return "\n".join(out) + "\n"


def parse_table(text: str) -> dict[str, dict[str, str]]:
    """``key -> {column: cell}`` of a rendered table."""
    cols = [c.strip() for c in HEADER.strip("|").split("|")]
    rows = {}
    for line in text.splitlines():
        if line.startswith("| `"):
            cells = [c.strip() for c in line.strip().strip("|").replace("\\|", "\x00").split("|")]
            cells = [c.replace("\x00", "|") for c in cells]
            d = dict(zip(cols, cells))
            rows[d["key"].strip("`")] = d
    return rows


def select(keys: list[str] | None) -> list[Row]:
    if not keys:
        return list(ROWS)
    by_key = {r.key: r for r in ROWS}
    missing = [k for k in keys if k not in by_key]
    if missing:
        raise KeyError(f"unknown rows: {missing}")
    return [by_key[k] for k in keys]


def compute(subset: list[str] | None = None, progress: bool = False) -> list[RowResult]:
    results = []
    t0 = time.perf_counter()
    for r in select(subset):
        t = time.perf_counter()
        results.append(evaluate(r))
        if progress:
            print(f"{time.perf_counter() - t0:7.1f}s {time.perf_counter() - t:6.2f}s {r.key}", file=sys.stderr)
    return results


def _self_check() -> None:
    """The Euler-angle reference inverts the Euler product for all 24 sequences."""
    rng = np.random.default_rng(0)
    for seq in SEQS:
        q = mv(rand_quat(rng, 1)[0])
        ang = euler_angles(q_to_mat(q), seq)
        assert q_dist(q, euler_quat(seq, ang)) < mpf(10) ** -40, seq
    r = q_to_mat(mv(rand_quat(rng, 1)[0]))
    assert mat_angle(polar([[x * 3 for x in row] for row in r]), r) < mpf(10) ** -40


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" / "accuracy.md"))
    ap.add_argument("--rows", default="", help="comma-separated row keys (default: all); prints, does not write")
    ap.add_argument("--list", action="store_true", help="list the row keys")
    args = ap.parse_args(argv)
    if args.list:
        print("\n".join(r.key for r in ROWS))
        return 0
    _self_check()
    keys = [k for k in args.rows.split(",") if k]
    results = compute(keys or None, progress=True)
    text = render(results)
    if keys:
        print(text)
    else:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
