"""Benchmark forward kinematics and BVH parsing: kinemath vs the usual Python ways.

Forward kinematics of the 25-joint GAMES-105 walk skeleton (20 joints + 5 end sites)
with its 182-frame motion tiled to 10,000 frames:

* kinemath   ``kinemath.forward_kinematics(parents, offsets, local_rotations, local_translations)``
* scipy      a loop over joints, vectorised over frames, with ``scipy.spatial.transform.Rotation``:
             ``G[j] = G[parent] * R[j]``; ``p[j] = p[parent] + G[parent].apply(t[j])``
* npq        the same loop with numpy-quaternion arrays, rotating vectors element-wise as
             ``q * v * q.conj()`` (``quaternion.rotate_vectors`` is all-pairs, not element-wise)

Each gets the local rotations (kinemath: a Rotation (F, J); scipy: one Rotation (F,)
per joint; npq: one quaternion array (F,) per joint, all prepared outside the timed
region) and the local translations (F, J, 3) and returns global positions and
rotations. A second row ("from channels") also times the decoding of the raw channel
values (Euler angles in degrees -> quaternions): ``Motion.fk()`` vs scipy
``from_euler`` per joint + the loop.

BVH parsing throughput (MB/s of file text) on a large file built by tiling the motion
rows of the same clip (header and row text copied verbatim, CRLF line ends):

* kinemath   ``kinemath.read_bvh(path)`` (raw values + skeleton; a Motion)
* bvh        ``bvh.Bvh(open(path).read())`` (bvh 0.3: its constructor tokenises the
             whole file; the values stay strings, so this is a lower bound on its cost)
* bvhio      ``bvhio.readAsBvh(path)`` (bvhio 1.5.4: values parsed into PyGLM poses)

The two packages are slow, so they parse a smaller file of the same content (the
MB/s are comparable: all three are linear in the file size).

Timing: ``time.perf_counter``; each callable is warmed up, then all are timed
round-robin (see ``timeit_group``) and the median sample is reported; the garbage
collector is off while timing. Results are checked to agree before timing. The
kinemath parsing ratio uses its MB/s on the large file (the lower of its two rates).

Usage::

    python bench/fk_bvh.py           # full run (about a minute)
    python bench/fk_bvh.py --quick   # smoke run, < 30 s
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np
import quaternion  # numpy-quaternion
import scipy
from scipy.spatial.transform import Rotation as SR

import kinemath

CLIP = "GAMES-105_lab1_walk60.bvh"
TARGETS = {
    "fk_vs_scipy": 50.0,
    "fk_vs_npq": 5.0,
    "parse_vs_best_package": 20.0,
}


def timeit_group(fns: dict, repeats: int, min_sample: float = 0.02) -> dict:
    """Median seconds per call of each callable.

    Each callable is warmed up and calibrated (``number`` calls per sample so that a
    sample takes at least ``min_sample`` seconds); then the callables are timed
    round-robin within each of the ``repeats`` rounds, so that a burst of background
    load hits every column alike. The garbage collector is off while timing.
    """
    numbers = {}
    for name, fn in fns.items():
        t0 = time.perf_counter()
        fn()  # warm-up
        dt = max(time.perf_counter() - t0, 1e-6)
        numbers[name] = max(1, int(np.ceil(min_sample / dt)))
    samples = {name: [] for name in fns}
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            for name, fn in fns.items():
                n = numbers[name]
                t0 = time.perf_counter()
                for _ in range(n):
                    fn()
                samples[name].append((time.perf_counter() - t0) / n)
    finally:
        if gc_was:
            gc.enable()
    return {name: statistics.median(v) for name, v in samples.items()}


# ---------------------------------------------------------------------------------------
# Forward kinematics
# ---------------------------------------------------------------------------------------


def scipy_fk(parents, local_rots, trans):
    """local_rots: list of scipy Rotation (F,) per joint; trans: (F, J, 3)."""
    j = len(parents)
    g = [None] * j
    pos = np.empty(trans.shape)
    for i in range(j):
        p = parents[i]
        if p < 0:
            g[i] = local_rots[i]
            pos[:, i] = trans[:, i]
        else:
            gp = g[p]
            g[i] = gp * local_rots[i]
            pos[:, i] = pos[:, p] + gp.apply(trans[:, i])
    return pos, g


def npq_fk(parents, local_q, trans_q, f):
    """local_q: list of quaternion arrays (F,) per joint; trans_q: list of pure
    quaternion arrays (F,) per joint (the translations as vector parts)."""
    j = len(parents)
    g = [None] * j
    pos = np.empty((f, j, 3))
    for i in range(j):
        p = parents[i]
        if p < 0:
            g[i] = local_q[i]
            pos[:, i] = quaternion.as_vector_part(trans_q[i])
        else:
            gp = g[p]
            g[i] = gp * local_q[i]
            pos[:, i] = pos[:, p] + quaternion.as_vector_part(gp * trans_q[i] * np.conjugate(gp))
    return pos, g


def scipy_fk_from_channels(parents, channels, starts, values, trans_base):
    """Decode Euler channels with scipy, then the scipy loop (what a user would write)."""
    f = values.shape[0]
    trans = trans_base.copy()
    rots = []
    for i, ch in enumerate(channels):
        order = "".join(c[0] for c in ch if c.endswith("rotation"))
        cols = [starts[i] + k for k, c in enumerate(ch) if c.endswith("rotation")]
        for k, c in enumerate(ch):
            if c.endswith("position"):
                trans[:, i, "XYZ".index(c[0])] = values[:, starts[i] + k]
        rots.append(SR.from_euler(order, values[:, cols], degrees=True) if order else SR.identity(f))
    return scipy_fk(parents, rots, trans)


def bench_fk(frames: int, repeats: int):
    src = kinemath.read_bvh(kinemath.sample_bvh(CLIP))
    sk = src.skeleton
    values = np.resize(src.values, (frames, src.values.shape[1]))  # tiled motion
    m = kinemath.Motion(sk, values, src.frame_time)
    parents, offsets = sk.parents, sk.offsets
    lr = m.local_rotations
    lt = m.local_translations
    q = lr.as_quat()  # (F, J, 4) xyzw
    s_rots = [SR.from_quat(q[:, i]) for i in range(len(sk))]
    n_rots = [quaternion.from_float_array(np.ascontiguousarray(q[:, i][:, [3, 0, 1, 2]])) for i in range(len(sk))]
    n_trans = [quaternion.from_vector_part(np.ascontiguousarray(lt[:, i])) for i in range(len(sk))]
    plist = parents.tolist()
    starts = np.cumsum([0] + [len(c) for c in sk.channels])

    # agreement check
    kp, kr = kinemath.forward_kinematics(parents, offsets, lr, lt)
    sp, sg = scipy_fk(plist, s_rots, lt)
    npp, ng = npq_fk(plist, n_rots, n_trans, frames)
    err_s = np.abs(kp - sp).max()
    err_n = np.abs(kp - npp).max()
    kq = kr.as_quat()
    rerr_s = max(np.minimum(np.abs(kq[:, i] - sg[i].as_quat()), np.abs(kq[:, i] + sg[i].as_quat())).max()
                 for i in range(len(sk)))
    mp, _ = m.fk()
    cp, _ = scipy_fk_from_channels(plist, sk.channels, starts, values, np.broadcast_to(offsets, lt.shape))
    err_c = np.abs(mp - cp).max()
    assert max(err_s, err_n, err_c) < 1e-9 and rerr_s < 1e-12, (err_s, err_n, err_c, rerr_s)

    def fresh_motion_fk():
        # a new Motion each call so that the decoding is timed too
        return kinemath.Motion(sk, values, src.frame_time).fk()

    t = timeit_group({
        "kinemath": lambda: kinemath.forward_kinematics(parents, offsets, lr, lt),
        "scipy": lambda: scipy_fk(plist, s_rots, lt),
        "npq": lambda: npq_fk(plist, n_rots, n_trans, frames),
        "kinemath_ch": fresh_motion_fk,
        "scipy_ch": lambda: scipy_fk_from_channels(plist, sk.channels, starts, values,
                                                   np.broadcast_to(offsets, lt.shape)),
    }, repeats)
    rows = [("fk (local rotations given)", t["kinemath"], t["scipy"], t["npq"]),
            ("fk from channels (Euler decode + fk)", t["kinemath_ch"], t["scipy_ch"], None)]
    return rows, dict(scipy=err_s, npq=err_n, channels=err_c, rot=rerr_s), len(sk), frames


# ---------------------------------------------------------------------------------------
# Parsing
# ---------------------------------------------------------------------------------------


def tiled_bvh(frames: int) -> bytes:
    """The clip's file with its motion rows repeated to ``frames`` rows (verbatim text)."""
    with open(kinemath.sample_bvh(CLIP), "rb") as f:
        data = f.read()
    head, rest = data.split(b"Frames:", 1)
    _, rest = rest.split(b"\n", 1)  # drop the old count line
    ft_line, rows = rest.split(b"\n", 1)
    rows = [r for r in rows.replace(b"\r\n", b"\n").split(b"\n") if r.strip()]
    reps = -(-frames // len(rows))
    body = b"\r\n".join((rows * reps)[:frames]) + b"\r\n"
    return head + b"Frames: " + str(frames).encode() + b"\r\n" + ft_line + b"\n" + body


def bench_parse(big_frames: int, small_frames: int, repeats: int, tmp: str):
    import bvh as bvh_pkg
    import bvhio

    big = os.path.join(tmp, "big.bvh")
    small = os.path.join(tmp, "small.bvh")
    with open(big, "wb") as f:
        f.write(tiled_bvh(big_frames))
    with open(small, "wb") as f:
        f.write(tiled_bvh(small_frames))
    big_mb = os.path.getsize(big) / 1e6
    small_mb = os.path.getsize(small) / 1e6

    # sanity: all readers see the same numbers on the small file
    m = kinemath.read_bvh(small)
    assert len(m) == small_frames
    with open(small) as f:
        b = bvh_pkg.Bvh(f.read())
    rows = np.array([[float(x) for x in r] for r in b.frames])
    np.testing.assert_array_equal(rows, m.values[: len(rows)])
    bi = bvhio.readAsBvh(small)
    assert bi.FrameCount == small_frames
    assert len(kinemath.read_bvh(big)) == big_frames

    def read_bvh_pkg(path):
        with open(path) as f:
            return bvh_pkg.Bvh(f.read())

    t = timeit_group({
        "kinemath": lambda: kinemath.read_bvh(big),
        "kinemath_small": lambda: kinemath.read_bvh(small),
        "bvh": lambda: read_bvh_pkg(small),
        "bvhio": lambda: bvhio.readAsBvh(small),
    }, repeats, min_sample=0.05)
    t_k, t_k_small, t_b, t_i = t["kinemath"], t["kinemath_small"], t["bvh"], t["bvhio"]
    return dict(
        big_mb=big_mb, small_mb=small_mb, big_frames=big_frames, small_frames=small_frames,
        kinemath=big_mb / t_k, kinemath_small=small_mb / t_k_small, bvh=small_mb / t_b, bvhio=small_mb / t_i,
        t_kinemath=t_k, t_kinemath_small=t_k_small, t_bvh=t_b, t_bvhio=t_i,
    )


# ---------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------


def verdict(ratio: float, target: float) -> str:
    return "MET" if ratio >= target else "NOT MET"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke run (< 30 s)")
    args = ap.parse_args(argv)
    if args.quick:
        fk_frames, fk_rep = 10_000, 5
        big_frames, small_frames, p_rep = 10_000, 500, 3
    else:
        fk_frames, fk_rep = 10_000, 15
        big_frames, small_frames, p_rep = 50_000, 2_000, 7

    import bvh as bvh_pkg  # noqa: F401  (fail early if missing)
    import bvhio  # noqa: F401
    from importlib.metadata import version

    print(f"kinemath {kinemath.__version__}, scipy {scipy.__version__}, numpy {np.__version__}, "
          f"numpy-quaternion {version('numpy-quaternion')}, bvh {version('bvh')}, bvhio {version('bvhio')}")
    print(f"Python {platform.python_version()} on {platform.machine()}, {os.cpu_count()} logical CPUs"
          f"{' (quick)' if args.quick else ''}")
    print()

    rows, errs, nj, nf = bench_fk(fk_frames, fk_rep)
    print(f"Forward kinematics, {nj} joints x {nf:,} frames ({CLIP} tiled); median of {fk_rep} "
          f"round-robin samples")
    print(f"  max |kinemath - scipy| position {errs['scipy']:.1e}, rotation {errs['rot']:.1e}; "
          f"|kinemath - npq| position {errs['npq']:.1e}; from channels {errs['channels']:.1e}")
    hdr = f"  {'operation':<38}{'kinemath':>11}{'scipy':>11}{'npq':>11}{'scipy/km':>10}{'npq/km':>9}"
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    for name, tk, ts, tn in rows:
        rs = ts / tk
        rn = f"{tn / tk:8.1f}x" if tn is not None else f"{'-':>9}"
        tn_s = f"{tn * 1e3:8.2f} ms" if tn is not None else f"{'-':>11}"
        print(f"  {name:<38}{tk * 1e3:8.2f} ms{ts * 1e3:8.2f} ms{tn_s}{rs:9.1f}x{rn}")
    print()

    with tempfile.TemporaryDirectory() as tmp:
        p = bench_parse(big_frames, small_frames, p_rep, tmp)
    print(f"BVH parsing: kinemath on {p['big_frames']:,} frames ({p['big_mb']:.1f} MB); packages on "
          f"{p['small_frames']:,} frames ({p['small_mb']:.2f} MB); median of {p_rep} round-robin samples")
    print(f"  {'reader':<38}{'time':>11}{'MB/s':>10}{'km/this':>10}")
    print("  " + "-" * 69)
    print(f"  {'kinemath.read_bvh (large file)':<38}{p['t_kinemath'] * 1e3:8.1f} ms{p['kinemath']:10.1f}{'':>10}")
    print(f"  {'kinemath.read_bvh (small file)':<38}{p['t_kinemath_small'] * 1e3:8.1f} ms"
          f"{p['kinemath_small']:10.1f}{'':>10}")
    for key, label in (("bvh", "bvh.Bvh (small file)"), ("bvhio", "bvhio.readAsBvh (small file)")):
        print(f"  {label:<38}{p['t_' + key] * 1e3:8.1f} ms{p[key]:10.2f}{p['kinemath'] / p[key]:9.1f}x")
    print()

    fk_s = rows[0][2] / rows[0][1]
    fk_n = rows[0][3] / rows[0][1]
    best = max(p["bvh"], p["bvhio"])
    parse_ratio = p["kinemath"] / best
    print("Targets")
    print(f"  fk >= {TARGETS['fk_vs_scipy']:g}x faster than the scipy loop       {fk_s:8.1f}x  "
          f"{verdict(fk_s, TARGETS['fk_vs_scipy'])}")
    print(f"  fk >= {TARGETS['fk_vs_npq']:g}x faster than numpy-quaternion      {fk_n:8.1f}x  "
          f"{verdict(fk_n, TARGETS['fk_vs_npq'])}")
    print(f"  parsing >= {TARGETS['parse_vs_best_package']:g}x the fastest package (MB/s)   {parse_ratio:8.1f}x  "
          f"{verdict(parse_ratio, TARGETS['parse_vs_best_package'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
