"""Inverse kinematics: kinemath's solvers against a per-frame numpy/scipy CCD (as
students write it) and ikpy, on the same targets.

Work: a 10,000-frame clip of the bundled 25-joint walk skeleton (the 182 frames
tiled), the left arm chain (5 joints, clavicle to wrist end) reaching targets that
move with the clip, to 1e-4 m. The Python CCD and ikpy are timed on the first
frames only (they take milliseconds per frame) and scaled to the whole clip; the
printed ratios are per frame.

Run: ``make bench`` (or ``.venv/bin/python bench/ik.py``).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial.transform import Rotation as SR

import kinemath as km
from kinemath import ik

FRAMES = 10_000
TOL = 1e-4
SUBSET = 100  # frames for the slow per-frame peers


def timed(fn, repeat=3):
    best = float("inf")
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def setup():
    m = km.read_bvh(km.sample_bvh("GAMES-105_lab1_walk60.bvh"))
    sk = m.skeleton
    reps = -(-FRAMES // len(m))
    lr = m.local_rotations.as_quat()
    lt = m.local_translations
    lr = np.tile(lr, (reps, 1, 1))[:FRAMES]
    lt = np.tile(lt, (reps, 1, 1))[:FRAMES]
    names = ["lTorso_Clavicle", "lShoulder", "lElbow", "lWrist", "lWrist_end"]
    chain = [sk.index(n) for n in names]
    parents = np.asarray(sk.parents)
    pos, _ = km.forward_kinematics(parents, sk.offsets, km.Rotation.from_quat(lr), lt)
    phase = np.linspace(0, 8 * np.pi, FRAMES)
    # Reachable targets around the shoulder that move with the body.
    shoulder = pos[:, chain[1]]
    targets = shoulder + np.stack([0.15 + 0.1 * np.cos(phase), -0.25 + 0.1 * np.sin(phase), 0.2 + 0.05 * np.cos(2 * phase)], -1)
    return parents, lr, lt, chain, targets


def python_ccd(parents, q, t, chain, target, tol=TOL, max_iter=100):
    """Per-frame CCD the way a course solution writes it: scipy Rotations, one joint
    at a time, forward kinematics of the chain after each update."""
    q = q.copy()
    eff = chain[-1]
    path = chain[:-1]

    def fk():
        n = len(parents)
        g = [None] * n
        p = np.zeros((n, 3))
        for j in range(n):
            r = SR.from_quat(q[j])
            if parents[j] < 0:
                g[j], p[j] = r, t[j]
            else:
                g[j] = g[parents[j]] * r
                p[j] = p[parents[j]] + g[parents[j]].apply(t[j])
        return g, p

    g, p = fk()
    it = 0
    for it in range(1, max_iter + 1):
        for j in reversed(path):
            a = p[eff] - p[j]
            b = target - p[j]
            na, nb = np.linalg.norm(a), np.linalg.norm(b)
            if na < 1e-12 or nb < 1e-12:
                continue
            axis = np.cross(a, b)
            s = np.linalg.norm(axis)
            ang = np.arctan2(s, np.dot(a, b))
            if s < 1e-12:
                continue
            w = SR.from_rotvec(axis / s * ang)
            gpar = g[parents[j]] if parents[j] >= 0 else SR.identity()
            q[j] = (gpar.inv() * w * g[j]).as_quat()
            g, p = fk()
        if np.linalg.norm(p[eff] - target) < tol:
            break
    return q, it, np.linalg.norm(p[eff] - target)


def ikpy_chain(parents, t, chain):
    """An ikpy chain for the arm: three revolute links (x, y, z) per ball joint."""
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    # Plain Python floats: ikpy hands its link parameters to sympy, which (in some
    # versions) cannot parse numpy scalars.
    zero = [0.0, 0.0, 0.0]
    links = [OriginLink()]
    for k, j in enumerate(chain[:-1]):
        origin = [float(x) for x in t[j]] if k > 0 else zero
        for a, axis in enumerate(np.eye(3).tolist()):
            links.append(URDFLink(name=f"j{j}_{a}", origin_translation=origin if a == 0 else zero,
                                  origin_orientation=zero, rotation=axis))
    links.append(URDFLink(name="end", origin_translation=[float(x) for x in t[chain[-1]]], origin_orientation=zero,
                          joint_type="fixed"))
    return Chain(links, active_links_mask=[False] + [True] * (len(links) - 2) + [False])


def main():
    parents, lr, lt, chain, targets = setup()
    n, e = len(parents), chain[-1]
    movable = chain[:-1]
    rot0 = km.Rotation.from_quat(lr)
    print(f"IK: {FRAMES} frames, {n} joints, a {len(chain)}-joint chain, tolerance {TOL:g} m")
    print(f"{'solver':<40} {'time':>10} {'per frame':>12} {'iters (mean)':>13} {'misses':>7}")
    rows = {}
    for method in ("dls", "ccd", "fabrik"):
        dt, (rot, tr, rep) = timed(lambda: ik.solve(parents, rot0, lt, [e], targets[:, None], movable=movable,
                                                    method=method, tolerance=TOL))
        misses = int((~rep.converged).sum())
        rows[method] = dt / FRAMES
        print(f"{'kinemath ' + method:<40} {dt * 1e3:>8.1f} ms {dt / FRAMES * 1e6:>9.2f} us "
              f"{rep.iterations.mean():>13.1f} {misses:>7}")
    # one frame per call from Python: through ik.solve (which builds the problem each
    # time), and through an ik.Problem built once
    one = km.Rotation.from_quat(lr[0])
    problem = ik.Problem(parents, [e], movable=movable, method="dls", tolerance=TOL)
    calls = 2000
    per_call = {}
    for label, call in (
        ("ik.solve", lambda: ik.solve(parents, one, lt[0], [e], targets[0, None], movable=movable, method="dls",
                                      tolerance=TOL)),
        ("ik.Problem.solve", lambda: problem.solve(one, lt[0], targets[0, None])),
    ):
        dt, _ = timed(lambda: [call() for _ in range(calls)])
        per_call[label] = dt / calls
        print(f"{'kinemath dls, one frame: ' + label:<40} {'':>10} {dt / calls * 1e6:>9.2f} us")
    t0 = time.perf_counter()
    its, miss = [], 0
    for f in range(SUBSET):
        _, it, err = python_ccd(parents, lr[f], lt[f], chain, targets[f])
        its.append(it)
        miss += err > TOL
    py_ccd = (time.perf_counter() - t0) / SUBSET
    print(f"{'numpy/scipy CCD (per frame loop)':<40} {py_ccd * FRAMES:>8.1f} s  {py_ccd * 1e6:>9.0f} us "
          f"{np.mean(its):>13.1f} {miss:>7}  (first {SUBSET} frames)")
    ikpy_time = None
    try:
        ch = ikpy_chain(parents, lt[0], chain)
    except Exception as e:  # not installed, or a sympy that cannot take numpy 2 scalars
        print(f"{'ikpy':<40} unavailable: {type(e).__name__}: {str(e)[:60]}")
    else:
        # ikpy works in the chain's base frame: targets relative to the clavicle's parent.
        base = chain[0]
        t0 = time.perf_counter()
        miss = 0
        for f in range(SUBSET):
            p, g = km.forward_kinematics(parents, lt[f], km.Rotation.from_quat(lr[None, f]), lt[None, f])
            par = parents[base]
            frame_rot = g[0, par]
            local_target = frame_rot.apply(targets[f] - p[0, base], inverse=True)
            sol = ch.inverse_kinematics(local_target)
            reached = ch.forward_kinematics(sol)[:3, 3]
            miss += np.linalg.norm(reached - local_target) > TOL
        ikpy_time = (time.perf_counter() - t0) / SUBSET
        print(f"{'ikpy (scipy.optimize, 3 revolute/joint)':<40} {ikpy_time * FRAMES:>8.1f} s  "
              f"{ikpy_time * 1e6:>9.0f} us {'':>13} {miss:>7}  (first {SUBSET} frames)")
    print()
    print(f"kinemath ccd vs the per-frame Python CCD: {py_ccd / rows['ccd']:.0f}x")
    print(f"kinemath dls vs the per-frame Python CCD: {py_ccd / rows['dls']:.0f}x")
    if ikpy_time:
        print(f"kinemath dls vs ikpy: {ikpy_time / rows['dls']:.0f}x")
    print(f"10,000 frames, dls: {rows['dls'] * FRAMES * 1e3:.1f} ms (target <= 100 ms); "
          f"one frame from Python: {per_call['ik.Problem.solve'] * 1e6:.1f} us with an ik.Problem built once "
          f"(target <= 20 us), {per_call['ik.solve'] * 1e6:.1f} us through ik.solve")


if __name__ == "__main__":
    main()
