"""The ``kinemath`` command line.

``kinemath demo`` shows one rotation in every representation; ``kinemath convert``
converts one rotation between representations, for example::

    kinemath convert --from euler:ZXY --degrees 10 20 30 --to quat
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from kinemath import Rotation

_REPRESENTATIONS = "quat, quat:wxyz, matrix, rotvec, mrp, euler:SEQ (e.g. euler:XYZ, euler:zyx)"


def _fmt(a) -> str:
    return np.array2string(np.asarray(a, dtype=float), precision=6, suppress_small=True, floatmode="fixed", sign=" ")


def _demo(_args) -> int:
    r = Rotation.from_euler("ZYX", [30, 45, 60], degrees=True)
    print("One rotation, four representations")
    print("  intrinsic Euler ZYX (deg):", _fmt([30, 45, 60]))
    print("  quaternion [x y z w]:     ", _fmt(r.as_quat()))
    print("  rotation vector (rad):    ", _fmt(r.as_rotvec()))
    print("  angle (deg):              ", _fmt(np.degrees(r.magnitude())))
    print("  rotation matrix:")
    for row in r.as_matrix():
        print("     ", _fmt(row))
    print()
    print("The same rotation in other Euler conventions (deg)")
    for seq in ("XYZ", "ZXY", "ZYX", "xyz", "zyx", "ZXZ", "yxy"):
        kind = "intrinsic" if seq.isupper() else "extrinsic"
        print(f"  {seq} ({kind}): {_fmt(r.as_euler(seq, degrees=True))}")
    print()
    print("Gimbal lock: middle angle of XYZ at 90 deg")
    locked = Rotation.from_euler("XYZ", [20, 90, 35], degrees=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        angles = locked.as_euler("XYZ", degrees=True)
    for w in caught:
        print("  warning:", w.message)
    print("  input angles (deg):     ", _fmt([20, 90, 35]))
    print("  recovered angles (deg): ", _fmt(angles))
    same = Rotation.from_euler("XYZ", angles, degrees=True).approx_equal(locked, atol=1e-12)
    print("  same rotation:          ", bool(np.all(same)))
    return 0


def _parse_rotation(kind: str, values: list[float], degrees: bool) -> Rotation:
    name, _, arg = kind.partition(":")
    v = np.asarray(values, dtype=float)
    if name == "quat":
        return Rotation.from_quat(v, scalar_first=(arg == "wxyz"))
    if name == "matrix":
        if v.size != 9:
            raise ValueError(f"matrix needs 9 numbers (row-major), got {v.size}")
        return Rotation.from_matrix(v.reshape(3, 3))
    if name == "rotvec":
        return Rotation.from_rotvec(v, degrees=degrees)
    if name == "mrp":
        return Rotation.from_mrp(v)
    if name == "euler":
        if not arg:
            raise ValueError("euler needs a sequence, e.g. euler:XYZ")
        return Rotation.from_euler(arg, v, degrees=degrees)
    raise ValueError(f"unknown representation {kind!r}; expected one of {_REPRESENTATIONS}")


def _format_rotation(r: Rotation, kind: str, degrees: bool) -> np.ndarray:
    name, _, arg = kind.partition(":")
    if name == "quat":
        return r.as_quat(scalar_first=(arg == "wxyz"))
    if name == "matrix":
        return r.as_matrix()
    if name == "rotvec":
        return r.as_rotvec(degrees=degrees)
    if name == "mrp":
        return r.as_mrp()
    if name == "euler":
        return r.as_euler(arg, degrees=degrees)
    raise ValueError(f"unknown representation {kind!r}; expected one of {_REPRESENTATIONS}")


def _convert(args) -> int:
    r = _parse_rotation(args.source, args.values, args.degrees)
    out = _format_rotation(r, args.target, args.degrees)
    print(_fmt(out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="kinemath", description="Rotations, rigid transforms and motion.")
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="show one rotation in every representation")
    d.set_defaults(func=_demo)
    c = sub.add_parser(
        "convert",
        help="convert one rotation between representations",
        description=f"Representations: {_REPRESENTATIONS}. Angles in radians unless --degrees.",
    )
    c.add_argument("--from", dest="source", required=True, help="input representation")
    c.add_argument("--to", dest="target", required=True, help="output representation")
    c.add_argument("--degrees", action="store_true", help="angles in degrees (euler, rotvec)")
    c.add_argument("values", nargs="+", type=float, help="the numbers of the input rotation")
    c.set_defaults(func=_convert)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:
        print(f"kinemath: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
