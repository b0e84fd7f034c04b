"""Benchmark motion clips: channel decoding, clip editing, and FK against pinocchio.

1. Channel decoding. The 25-joint GAMES-105 walk (20 joints + 5 end sites) tiled to
   10,000 frames. ``Motion.fk()`` (decode the Euler channels, then forward kinematics)
   against its two parts done separately on the same data: ``Rotation.from_euler`` of
   the rotation channels (gathered into one ``(F * J, 3)`` array beforehand; the clip has
   one rotation order) plus ``forward_kinematics`` on prepared local rotations and
   translations. Also ``local_translations`` (no rotation decoding) and
   ``local_rotations``.

2. Clip editing. ``bvh_anim_parser_sword_attack.bvh`` (36 joints: 29 with channels and
   7 end sites, the bundled clip closest to 30 joints; 598 frames) concatenated to
   20,216 frames (606k joint-frames at 30 joints). Each editing call is reported as a
   multiple of ``Motion.fk()`` on the same clip; the target is at most 3x.
   ``to_bvh`` is the writer: the clip's channel values formatted as BVH text (shortest
   round-trip numbers) and returned as ``str``; ``encode`` is the channel encoding alone
   (``Motion.from_local`` of the clip's own local pose).

3. FK against pinocchio (``pin``), the rigid-body kinematics library: a model built
   from the walk skeleton with a free-flyer root and a spherical joint per other joint
   (placement = the joint's offset), ``pinocchio.forwardKinematics`` per frame. Per
   frame: one call against kinemath's FK of a single pose (from its local rotations and
   translations, and ``Motion.fk(i)`` from the frame's channel values); per clip: a loop over the
   10,000 frames against one ``Motion.fk()`` / ``forward_kinematics`` call. Positions
   are checked to agree before timing.

Timing: ``time.perf_counter``, warmed up, round-robin samples, median (see
``fk_bvh.timeit_group``). By default glibc keeps freed memory mapped (``--malloc warm``,
as in ``bench/compare.py``), so every call's fresh outputs do not pay page faults;
``--malloc cold`` measures them.

Usage::

    python bench/motion.py           # full run
    python bench/motion.py --quick   # smoke run
"""

from __future__ import annotations

import argparse
import os
import platform
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare import configure_malloc  # noqa: E402
from fk_bvh import timeit_group  # noqa: E402

import kinemath  # noqa: E402
from kinemath import Motion, Rotation, forward_kinematics  # noqa: E402

WALK = "GAMES-105_lab1_walk60.bvh"
EDIT = "bvh_anim_parser_sword_attack.bvh"
EDIT_FRAMES = 20_216
EDIT_TARGET = 3.0
FK_TARGET = 1.5


def tiled(name: str, frames: int) -> Motion:
    m = kinemath.read_bvh(kinemath.sample_bvh(name))
    k = -(-frames // len(m))
    return Motion.concatenate([m] * k)[:frames]


def ms(t: float) -> str:
    return f"{t * 1e3:9.3f} ms" if t >= 1e-4 else f"{t * 1e6:9.2f} us"


def row(name: str, t: float, ref: float | None = None, target: float | None = None, ref_name: str = "") -> None:
    extra = ""
    if ref is not None:
        r = t / ref
        extra = f"  {r:6.2f}x {ref_name}"
        if target is not None:
            extra += f"  (target <= {target:g}x: {'ok' if r <= target else 'SHORT'})"
    print(f"  {name:<34} {ms(t)}{extra}")


def rotation_columns(m: Motion):
    """Rotation columns (F * Jr, 3) of the joints with rotation channels, and the one order."""
    sk = m.skeleton
    starts = np.cumsum([0] + [len(c) for c in sk.channels])
    orders = {sk.rotation_order(j) for j in range(len(sk)) if sk.rotation_order(j)}
    if len(orders) != 1:
        raise SystemExit(f"{WALK}: expected one rotation order, got {orders}")
    cols, joints = [], []
    for j, ch in enumerate(sk.channels):
        if any(c.endswith("rotation") for c in ch):
            joints.append(j)
            cols += [starts[j] + k for k, c in enumerate(ch) if c.endswith("rotation")]
    return orders.pop(), np.ascontiguousarray(m.values[:, cols]).reshape(-1, 3), joints


def bench_decode(frames: int, repeats: int) -> float:
    m = tiled(WALK, frames)
    sk = m.skeleton
    order, angles, rot_joints = rotation_columns(m)
    lr, lt = m.local_rotations, m.local_translations
    # the two parts compute what Motion.fk does
    q = np.tile([0.0, 0.0, 0.0, 1.0], (len(m), len(sk), 1))
    q[:, rot_joints] = Rotation.from_euler(order, angles, degrees=True).as_quat().reshape(len(m), -1, 4)
    assert np.allclose(np.abs(np.sum(q * lr.as_quat(), axis=-1)), 1, rtol=0, atol=1e-12)
    pos_ref = forward_kinematics(sk.parents, sk.offsets, lr, lt)[0]
    assert np.allclose(m.fk()[0], pos_ref, rtol=0, atol=1e-9)

    t = timeit_group(
        {
            "fk": m.fk,
            "from_euler": lambda: Rotation.from_euler(order, angles, degrees=True),
            "forward_kinematics": lambda: forward_kinematics(sk.parents, sk.offsets, lr, lt),
            "local_translations": lambda: m.local_translations,
            "local_rotations": lambda: m.local_rotations,
        },
        repeats,
    )
    parts = t["from_euler"] + t["forward_kinematics"]
    print(f"\nChannel decoding: {WALK} tiled to {len(m)} frames x {len(sk)} joints")
    row("Rotation.from_euler", t["from_euler"])
    row("forward_kinematics", t["forward_kinematics"])
    row("Motion.fk()", t["fk"], parts, FK_TARGET, "from_euler + forward_kinematics")
    row("Motion.local_translations", t["local_translations"], t["fk"], None, "Motion.fk()")
    row("Motion.local_rotations", t["local_rotations"], t["fk"], None, "Motion.fk()")
    return t["fk"]


def mirror_pairs(sk) -> dict[str, str]:
    pairs = {}
    for n in sk.names:
        for a, b in (("Left", "Right"), ("left", "right"), ("L", "R"), ("l", "r")):
            if n.startswith(a) and b + n[len(a):] in sk.names:
                pairs[n] = b + n[len(a):]
    return pairs


def bench_edit(frames: int, repeats: int) -> None:
    m = tiled(EDIT, frames)
    sk = m.skeleton
    other = Motion(sk, m.values[::-1], m.frame_time)
    pairs = mirror_pairs(sk)
    lr, lt = m.local_rotations, m.local_translations
    calls = {
        "Motion.fk()": m.fk,
        "resample(30)": lambda: m.resample(30),
        'reorder("ZXY")': lambda: m.reorder("ZXY"),
        "blend(other, 0.5)": lambda: m.blend(other, 0.5),
        f"mirror({len(pairs)} pairs)": lambda: m.mirror(pairs),
        "split_facing()": m.split_facing,
        "concatenate([m, m])": lambda: Motion.concatenate([m, m]),
        "scale(0.01)": lambda: m.scale(0.01),
        "encode (from_local)": lambda: Motion.from_local(sk, lr, lt, m.frame_time),
        "local_rotations": lambda: m.local_rotations,
        "local_translations": lambda: m.local_translations,
        "to_bvh() (writer, str)": m.to_bvh,
    }
    t = timeit_group(calls, repeats)
    n_non_end = sum(not e for e in sk.end_site)
    print(
        f"\nClip editing: {EDIT} ({len(sk)} joints, {n_non_end} with channels) concatenated to {len(m)} frames"
        f" ({len(m) * len(sk) / 1e3:.0f}k joint-frames)"
    )
    fk = t["Motion.fk()"]
    for name, v in t.items():
        if name == "Motion.fk()":
            row(name, v)
        else:
            target = None if name.startswith("local_") else EDIT_TARGET
            row(name, v, fk, target, "Motion.fk()")


def pin_model(sk):
    import pinocchio as pin

    model = pin.Model()
    ids = []
    for j in range(len(sk)):
        p = sk.parents[j]
        parent_id = 0 if p < 0 else ids[p]
        placement = pin.SE3(np.eye(3), np.asarray(sk.offsets[j], dtype=float))
        joint = pin.JointModelFreeFlyer() if p < 0 else pin.JointModelSpherical()
        ids.append(model.addJoint(parent_id, joint, placement, sk.names[j]))
    return model, ids


def bench_pin(frames: int, repeats: int) -> None:
    print(f"\nFK against pinocchio: {WALK} tiled to {frames} frames")
    try:
        import pinocchio as pin
    except ImportError as e:
        print(f"  pinocchio row skipped: `pin` is not installed ({e}); pip install -r requirements-dev.txt")
        return
    m = tiled(WALK, frames)
    sk = m.skeleton
    if any(sk.parents[j] >= 0 and any(c.endswith("position") for c in sk.channels[j]) for j in range(len(sk))):
        print("  pinocchio row skipped: non-root position channels are not a spherical-joint model")
        return
    model, ids = pin_model(sk)
    data = model.createData()
    lr, lt = m.local_rotations, m.local_translations
    quats = lr.as_quat()
    roots = [j for j in range(len(sk)) if sk.parents[j] < 0]
    # q per frame: free flyer [x, y, z, qx, qy, qz, qw], spherical [qx, qy, qz, qw], in joint order
    parts = []
    for j in range(len(sk)):
        parts.append(np.concatenate([lt[:, j], quats[:, j]], axis=1) if j in roots else quats[:, j])
    qs = np.ascontiguousarray(np.concatenate(parts, axis=1))
    assert qs.shape[1] == model.nq, (qs.shape, model.nq)
    pos, _ = m.fk()
    for f in (0, len(m) // 2, len(m) - 1):
        pin.forwardKinematics(model, data, qs[f])
        got = np.array([data.oMi[i].translation for i in ids])
        assert np.allclose(got, pos[f], rtol=0, atol=1e-9), f"frame {f}: pinocchio and kinemath disagree"

    q0 = qs[0]
    lr0, lt0 = lr[0], lt[0]

    def pin_clip():
        for q in qs:
            pin.forwardKinematics(model, data, q)

    t = timeit_group(
        {
            "pin_frame": lambda: pin.forwardKinematics(model, data, q0),
            "km_frame": lambda: forward_kinematics(sk.parents, sk.offsets, lr0, lt0),
            "motion_fk_frame": lambda: m.fk(0),
            "pin_clip": pin_clip,
            "km_fk": lambda: forward_kinematics(sk.parents, sk.offsets, lr, lt),
            "motion_fk": m.fk,
        },
        repeats,
    )
    print(f"  pinocchio {pin.__version__}: free flyer + {len(sk) - len(roots)} spherical joints, nq = {model.nq}")
    row("per frame: pin.forwardKinematics", t["pin_frame"])
    row("per frame: forward_kinematics (J,)", t["km_frame"], t["pin_frame"], None, "pinocchio")
    row("per frame: Motion.fk(i) (with decoding)", t["motion_fk_frame"], t["pin_frame"], None, "pinocchio")
    row(f"per clip: pin loop of {len(m)} frames", t["pin_clip"])
    row("per clip: forward_kinematics", t["km_fk"], t["pin_clip"], None, "pinocchio")
    row("per clip: Motion.fk() (with decoding)", t["motion_fk"], t["pin_clip"], None, "pinocchio")
    print(f"  pinocchio per clip: {t['pin_clip'] / len(m) * 1e6:.2f} us per frame;"
          f" kinemath per clip: {t['km_fk'] / len(m) * 1e6:.3f} us per frame")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller clips and fewer repeats")
    ap.add_argument("--malloc", choices=("warm", "cold", "system"), default="warm",
                    help="glibc allocation strategy (bench/compare.py): warm reuses mapped memory")
    args = ap.parse_args(argv)
    malloc = configure_malloc(args.malloc)
    repeats = 3 if args.quick else 9
    fk_frames = 2_000 if args.quick else 10_000
    edit_frames = 4_000 if args.quick else EDIT_FRAMES
    print(f"kinemath {kinemath.__version__}, numpy {np.__version__}, Python {platform.python_version()},"
          f" {os.cpu_count()} CPUs; malloc {malloc}")
    bench_decode(fk_frames, repeats)
    bench_edit(edit_frames, repeats)
    bench_pin(fk_frames, repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
