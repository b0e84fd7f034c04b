#!/usr/bin/env python3
"""Generate ``rotations.json``: golden rotation vectors shared by the Rust and Python tests.

Every value is computed with mpmath at 50 significant digits from a hand-specified
rotation (an axis and an angle, or an Euler sequence with angles), then rounded once to
the nearest float64.  Only mpmath is used: no scipy, no numpy, no kinemath.

Run from anywhere::

    python tests/python/golden/make_golden.py          # rewrites rotations.json next to it
    python tests/python/golden/make_golden.py --check  # exit 1 (with a summary of the
                                                       # differences) if the file is stale

File format: a JSON list of cases, each an object with

``name``        short identifier
``spec``        how the case was specified (human-readable; angles as expressions)
``angle``       rotation angle in [0, pi] (float64 of the exact value)
``axis``        unit rotation axis (x, y, z); [1, 0, 0] when the angle is 0
``quat``        unit quaternion, scalar last (x, y, z, w), with w >= 0
                (when w == 0 exactly, the sign is the one of the specified axis)
``matrix``      3x3 rotation matrix, row-major nested lists
``rotvec``      rotation vector angle * axis (for angle pi, -rotvec is equally valid)
``mrp``         modified Rodrigues parameters axis * tan(angle / 4) (|mrp| <= 1;
                for angle pi, -mrp is equally valid)
``euler``       {seq: [a1, a2, a3]} in radians for all 24 sequences ('xyz' extrinsic,
                'XYZ' intrinsic, ...), following scipy's conventions: first and third
                angles in [-pi, pi), middle angle in [-pi/2, pi/2] (Tait-Bryan) or
                [0, pi] (proper Euler); at gimbal lock the third angle is 0
``gimbal_lock`` the sequences for which the middle angle is within 1e-7 rad of its
                singular value, i.e. where a gimbal-lock warning is expected

The generator checks itself at full precision: the matrix is orthogonal with det 1,
and re-composing every Euler triple reproduces the rotation (by the angle between the
two; to 1e-40 rad, or to 1e-6 rad for sequences at or within 1e-7 rad of gimbal lock, where scipy's convention
sets the third angle to zero).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mpmath as mp

mp.mp.dps = 50
PI = mp.pi

# Hand-specified cases.  Angles are Python expressions over ``pi`` evaluated in mpmath
# (numbers like 1e-9 enter as their exact binary float64 value, which is fine: the case
# is then "that exact angle").  ``pi`` on its own means exactly pi (w = 0 exactly).
AXIS_ANGLE_CASES = [
    ("identity", (1, 0, 0), "0"),
    ("tiny_1e-12", (1, 2, 3), "1e-12"),
    ("small_1e-6", (-0.3, 0.5, 0.8), "1e-6"),
    ("generic_0.7", (0.1, 0.2, -0.9), "0.7"),
    ("generic_2.5", (2, -1, 0.5), "2.5"),
    ("half_turn_minus_1e-9_diag", (1, 1, 1), "pi - 1e-9"),
    ("half_turn_diag", (1, 1, 1), "pi"),
    ("half_turn_x", (1, 0, 0), "pi"),
    ("half_turn_y", (0, 1, 0), "pi"),
    ("half_turn_z", (0, 0, 1), "pi"),
    ("half_turn_xy_mixed_sign", (0.6, -0.8, 0), "pi"),
    ("quarter_turn_y", (0, 1, 0), "pi/2"),        # gimbal lock for xyz, zyx, ...
    ("quarter_turn_minus_z", (0, 0, -1), "pi/2"),  # gimbal lock for yzx, xzy, ...
    ("z_0.9", (0, 0, 1), "0.9"),                 # proper Euler zxz/zyz: middle angle 0
    ("x_2.0", (1, 0, 0), "2.0"),                 # xyx/xzx: middle angle 0
]

# Cases specified by Euler angles (extrinsic lowercase / intrinsic uppercase).
EULER_CASES = [
    ("gimbal_xyz_plus", "xyz", ("0.3", "pi/2", "0.5")),
    ("gimbal_ZYX_minus", "ZYX", ("-1.2", "-pi/2", "0.4")),
    ("gimbal_zxz_pi", "zxz", ("0.7", "pi", "-0.2")),
    ("gimbal_YXY_zero", "YXY", ("0.25", "0", "1.1")),
    ("generic_XZY", "XZY", ("2.9", "-1.3", "-3.0")),
]

GIMBAL_EPS = mp.mpf("1e-7")  # scipy's threshold on the middle angle


def ev(expr: str):
    if expr.strip() == "pi":
        return PI
    return mp.mpf(eval(expr, {"__builtins__": {}}, {"pi": PI}))  # noqa: S307 (trusted literals)


def qmul(p, q):
    """Hamilton product, scalar last."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (
        pw * qx + qw * px + py * qz - pz * qy,
        pw * qy + qw * py + pz * qx - px * qz,
        pw * qz + qw * pz + px * qy - py * qx,
        pw * qw - px * qx - py * qy - pz * qz,
    )


def axis_angle_quat(axis, angle, exact_pi=False):
    n = mp.sqrt(sum(mp.mpf(a) ** 2 for a in axis))
    u = [mp.mpf(a) / n for a in axis]
    if exact_pi:
        s, c = mp.mpf(1), mp.mpf(0)
    else:
        s, c = mp.sin(angle / 2), mp.cos(angle / 2)
    return (u[0] * s, u[1] * s, u[2] * s, c)


def elementary(axis_index, angle):
    q = [mp.mpf(0)] * 3 + [mp.cos(angle / 2)]
    q[axis_index] = mp.sin(angle / 2)
    if angle == PI:
        q[3] = mp.mpf(0)
        q[axis_index] = mp.mpf(1)
    return tuple(q)


def euler_quat(seq, angles):
    """Quaternion of an Euler sequence: extrinsic = R3 R2 R1, intrinsic = R1 R2 R3."""
    intrinsic = seq.isupper()
    axes = ["xyz".index(c) for c in seq.lower()]
    q = (mp.mpf(0), mp.mpf(0), mp.mpf(0), mp.mpf(1))
    for ax, ang in zip(axes, angles):
        e = elementary(ax, ang)
        q = qmul(q, e) if intrinsic else qmul(e, q)
    return q


def canonical(q):
    """Sign choice w > 0 (or, if w == 0, keep the sign of the specified axis)."""
    if q[3] < 0:
        return tuple(-c for c in q)
    return q


def matrix(q):
    x, y, z, w = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def axis_angle(q):
    x, y, z, w = q
    s = mp.sqrt(x * x + y * y + z * z)
    angle = 2 * mp.atan2(s, w)
    if s == 0:
        return angle, (mp.mpf(1), mp.mpf(0), mp.mpf(0))
    return angle, (x / s, y / s, z / s)


def wrap(a):
    """Into [-pi, pi), as scipy does with (a + pi) % (2 pi) - pi."""
    return (a + PI) % (2 * PI) - PI


def euler_angles(q, seq):
    """Euler angles of q for ``seq`` with scipy's conventions (Bernardes & Viollet 2022).

    Returns (angles, gimbal_lock).  The result is verified by re-composition in
    ``check_euler`` so the formulas here need not be trusted.
    """
    extrinsic = seq.islower()
    axes = ["xyz".index(c) for c in seq.lower()]
    if not extrinsic:
        axes = axes[::-1]
    i, j, k = axes
    symmetric = i == k
    if symmetric:
        k = 3 - i - j
    sign = mp.mpf((i - j) * (j - k) * (k - i) // 2)
    if symmetric:
        a, b, c, d = q[3], q[i], q[j], q[k] * sign
    else:
        a, b, c, d = q[3] - q[j], q[i] + q[k] * sign, q[j] + q[3], q[k] * sign - q[i]
    half_sum = mp.atan2(b, a)
    half_diff = mp.atan2(d, c)
    th2 = 2 * mp.atan2(mp.hypot(c, d), mp.hypot(a, b))
    case1 = abs(th2) <= GIMBAL_EPS
    case2 = abs(th2 - PI) <= GIMBAL_EPS
    gimbal = case1 or case2
    if not gimbal:
        first, third = half_sum - half_diff, half_sum + half_diff
        if not extrinsic:
            first, third = third, first
        out = [first, th2, third]
        if not symmetric:
            if extrinsic:
                out[2] *= sign
            else:
                out[0] *= sign
    else:
        first = 2 * half_sum if case1 else 2 * half_diff * (-1 if extrinsic else 1)
        if not symmetric and not extrinsic:
            first *= sign
        out = [first, th2, mp.mpf(0)]
    if not symmetric:
        out[1] -= PI / 2
    return [wrap(out[0]), out[1], wrap(out[2])], gimbal


def rotation_angle(p, q):
    """Angle of the rotation taking ``p`` to ``q`` (xyzw): ``2 atan2(|v|, |w|)`` of ``conj(p) q``."""
    x, y, z, w = qmul([-p[0], -p[1], -p[2], p[3]], q)
    return 2 * mp.atan2(mp.sqrt(x * x + y * y + z * z), abs(w))


def check_case(q, m, euler, gimbal):
    # Orthogonality and det 1 of the matrix.
    for r in range(3):
        for c in range(3):
            dotrc = sum(m[r][t] * m[c][t] for t in range(3))
            assert abs(dotrc - (1 if r == c else 0)) < mp.mpf("1e-45")
    det = mp.det(mp.matrix(m))
    assert abs(det - 1) < mp.mpf("1e-45")
    for seq, angles in euler.items():
        back = euler_quat(seq, angles)
        # At (near-)gimbal lock scipy's convention zeroes the third angle whenever the
        # middle one is within 1e-7 of singular, so re-composition is only that close.
        tol = mp.mpf("1e-6") if seq in gimbal else mp.mpf("1e-40")
        assert rotation_angle(back, q) < tol, (seq, angles)
        mid = angles[1]
        if seq[0].lower() == seq[2].lower():
            assert 0 <= mid <= PI
        else:
            assert -PI / 2 <= mid <= PI / 2


ALL_SEQS = [
    a + b + c
    for a in "xyz" for b in "xyz" for c in "xyz"
    if a != b and b != c
]
ALL_SEQS = ALL_SEQS + [s.upper() for s in ALL_SEQS]


def f(x):
    return float(x)


def make_case(name, spec, q):
    q = canonical(q)
    angle, axis = axis_angle(q)
    m = matrix(q)
    euler, gimbal = {}, []
    for seq in ALL_SEQS:
        angles, g = euler_angles(q, seq)
        euler[seq] = angles
        if g:
            gimbal.append(seq)
    check_case(q, m, euler, gimbal)
    rotvec = [angle * a for a in axis]
    mrp = [mp.tan(angle / 4) * a for a in axis]
    return {
        "name": name,
        "spec": spec,
        "angle": f(angle),
        "axis": [f(a) for a in axis],
        "quat": [f(c) for c in q],
        "matrix": [[f(c) for c in row] for row in m],
        "rotvec": [f(c) for c in rotvec],
        "mrp": [f(c) for c in mrp],
        "euler": {s: [f(a) for a in v] for s, v in euler.items()},
        "gimbal_lock": gimbal,
    }


def dump(cases) -> str:
    """JSON with one field per line and every numeric array on a single line."""
    blocks = []
    for case in cases:
        fields = []
        for key, value in case.items():
            if key == "euler":
                inner = ",\n".join(f"    {json.dumps(s)}: {json.dumps(v)}" for s, v in value.items())
                fields.append(f'  "euler": {{\n{inner}\n  }}')
            else:
                fields.append(f"  {json.dumps(key)}: {json.dumps(value)}")
        blocks.append(" {\n" + ",\n".join(fields) + "\n }")
    return "[\n" + ",\n".join(blocks) + "\n]\n"


def build() -> str:
    """The text of ``rotations.json``, computed from the case lists above."""
    cases = []
    for name, axis, angle_expr in AXIS_ANGLE_CASES:
        angle = ev(angle_expr)
        q = axis_angle_quat(axis, angle, exact_pi=angle_expr.strip() == "pi")
        spec = f"axis {list(axis)} (normalised), angle {angle_expr}"
        cases.append(make_case(name, spec, q))
    for name, seq, angle_exprs in EULER_CASES:
        angles = [ev(a) for a in angle_exprs]
        q = euler_quat(seq, angles)
        spec = f"euler {seq!r} angles [{', '.join(angle_exprs)}]"
        cases.append(make_case(name, spec, q))
    return dump(cases)


def _numbers(value):
    """The numbers of a (nested) JSON value, flattened in order."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)]
    if isinstance(value, list):
        return [x for v in value for x in _numbers(v)]
    if isinstance(value, dict):
        return [x for k in sorted(value) for x in _numbers(value[k])]
    return []


def differences(stored: str, fresh: str) -> list[str]:
    """One line per difference between two versions of the file: cases added or
    removed, and for each changed field its largest numeric change."""
    if stored == fresh:
        return []
    try:
        old = {c["name"]: c for c in json.loads(stored)}
    except (ValueError, TypeError, KeyError) as e:
        return [f"the stored file is not a valid golden file ({e})"]
    new = {c["name"]: c for c in json.loads(fresh)}
    lines = [f"case {n!r} is missing from the stored file" for n in new if n not in old]
    lines += [f"case {n!r} is stored but no longer generated" for n in old if n not in new]
    for name in (n for n in new if n in old):
        for key in sorted(set(old[name]) | set(new[name])):
            a, b = old[name].get(key), new[name].get(key)
            if a == b:
                continue
            na, nb = _numbers(a), _numbers(b)
            if a is not None and b is not None and len(na) == len(nb) and na:
                worst = max(abs(x - y) for x, y in zip(na, nb))
                lines.append(f"case {name!r}, {key}: numbers differ by up to {worst:.3g}")
            else:
                lines.append(f"case {name!r}, {key}: {json.dumps(a)[:60]} -> {json.dumps(b)[:60]}")
    if not lines:  # same content, different layout
        lines.append("same values, different formatting (regenerate to fix)")
    return lines


def main(argv: list[str]) -> int:
    out = Path(__file__).with_name("rotations.json")
    fresh = build()
    if argv == ["--check"]:
        diff = differences(out.read_text() if out.exists() else "", fresh)
        if diff:
            print(f"{out} is out of date ({len(diff)} differences); run {Path(__file__).name}:", file=sys.stderr)
            for line in diff:
                print(f"  {line}", file=sys.stderr)
            return 1
        print(f"{out.name} is up to date ({len(json.loads(fresh))} cases)", file=sys.stderr)
        return 0
    if argv:
        print(f"usage: {Path(__file__).name} [--check]", file=sys.stderr)
        return 2
    out.write_text(fresh)
    print(f"wrote {len(json.loads(fresh))} cases to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
