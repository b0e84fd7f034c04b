"""Single-rotation calls: every ``Rotation`` method on one rotation, kinemath vs scipy.

A user who converts or composes one rotation at a time (an animation loop, an IK
step, a script) pays the per-call overhead, not the kernel: argument handling, the
binding and building a small numpy array. The target is every method at least 10x
faster than scipy's ``Rotation`` on a single rotation (``TARGET``).

Each row times one statement with ``timeit`` (a compiled loop, the garbage
collector off), kinemath and scipy alternately within each repeat (so a burst of
background load hits both): a sample is the mean over ``--number`` calls, the row
shows the best of ``--repeats`` samples (as ``timeit`` advises: the slower ones
measure other processes) and the ratio scipy / kinemath. Inputs are given as a user writes them: numpy arrays
and, in the rows marked ``(list)``, Python lists.

Usage::

    python bench/single.py             # all rows (about a minute)
    python bench/single.py --quick     # fewer calls (a smoke test)
    python bench/single.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import timeit

import numpy as np
import scipy
from scipy.spatial.transform import Rotation as SR

import kinemath
from kinemath import Rotation as KR

TARGET = 10.0  # scipy / kinemath at least this, on every row that is not marked extra


def namespace(R) -> dict:
    """The inputs of every call, made with the class ``R``: numpy arrays and lists."""
    rng = np.random.default_rng(0)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    r = R.from_quat(quat)
    ns = {
        "R": R, "r": r, "r2": R.from_quat(rng.normal(size=4)), "stack": R.from_quat(rng.normal(size=(10, 4))),
        "quat": quat, "matrix": r.as_matrix(), "rotvec": r.as_rotvec(), "mrp": r.as_mrp(),
        "euler": r.as_euler("xyz"), "vector": rng.normal(size=3),
        "group": R.create_group("O"), "axes": np.eye(3), "va": rng.normal(size=(1, 3)), "vb": rng.normal(size=(1, 3)),
        "gen": np.random.default_rng(1),
    }
    ns.update(qlist=quat.tolist(), mlist=ns["matrix"].tolist(), elist=ns["euler"].tolist(), vlist=ns["vector"].tolist())
    return ns


# (row, statement, extra): the same statement runs with kinemath's and scipy's class as R
CASES = [
    ("from_quat", "R.from_quat(quat)", False),
    ("from_quat (list)", "R.from_quat(qlist)", False),
    ("from_quat scalar_first", "R.from_quat(quat, scalar_first=True)", False),
    ("from_matrix", "R.from_matrix(matrix)", False),
    ("from_matrix (list)", "R.from_matrix(mlist)", False),
    ("from_rotvec", "R.from_rotvec(rotvec)", False),
    ("from_rotvec degrees", "R.from_rotvec(rotvec, degrees=True)", False),
    ("from_euler('xyz')", "R.from_euler('xyz', euler)", False),
    ("from_euler('xyz') (list)", "R.from_euler('xyz', elist)", False),
    ("from_euler('z', 90.0)", "R.from_euler('z', 90.0, degrees=True)", False),
    ("from_mrp", "R.from_mrp(mrp)", False),
    ("as_quat", "r.as_quat()", False),
    ("as_quat canonical", "r.as_quat(canonical=True)", False),
    ("as_quat scalar_first", "r.as_quat(scalar_first=True)", False),
    ("as_matrix", "r.as_matrix()", False),
    ("as_rotvec", "r.as_rotvec()", False),
    ("as_rotvec degrees", "r.as_rotvec(degrees=True)", False),
    ("as_euler('xyz')", "r.as_euler('xyz')", False),
    ("as_euler('ZYZ') degrees", "r.as_euler('ZYZ', degrees=True)", False),
    ("as_mrp", "r.as_mrp()", False),
    ("magnitude", "r.magnitude()", False),
    ("inv", "r.inv()", False),
    ("apply", "r.apply(vector)", False),
    ("apply (list)", "r.apply(vlist)", False),
    ("apply inverse", "r.apply(vector, inverse=True)", False),
    ("r1 * r2", "r * r2", False),
    ("approx_equal", "r.approx_equal(r2)", False),
    ("identity", "R.identity()", False),
    ("stack[3]", "stack[3]", False),
    ("r ** 0.5", "r ** 0.5", False),
    ("mean", "r.mean()", False),
    ("reduce(group)", "r.reduce(group)", False),
    ("from_davenport", "R.from_davenport(axes, 'extrinsic', euler)", False),
    ("as_davenport", "r.as_davenport(axes, 'extrinsic')", False),
    ("align_vectors (1 pair)", "R.align_vectors(va, vb)", False),
    ("random(rng=Generator)", "R.random(rng=gen)", False),
    ("mean(weights=[2.0])", "r.mean(weights=[2.0])", False),
    ("concatenate([r, r])", "R.concatenate([r, r])", False),
]


def measure(timers: dict[str, timeit.Timer], number: int, repeats: int) -> dict[str, list[float]]:
    """Seconds per call of each timer's statement: ``repeats`` samples of ``number``
    calls, the timers alternating within each repeat (``timeit`` turns the garbage
    collector off while it times)."""
    for t in timers.values():
        t.timeit(100)
    samples: dict[str, list[float]] = {k: [] for k in timers}
    for _ in range(repeats):
        for k, t in timers.items():
            samples[k].append(t.timeit(number) / number)
    return samples


def fmt(t: float) -> str:
    return f"{t * 1e9:,.0f} ns" if t < 1e-6 else f"{t * 1e6:.2f} us"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer calls per sample (smoke test)")
    p.add_argument("--number", type=int, help="calls per sample (default 20,000; 2,000 with --quick)")
    p.add_argument("--repeats", type=int, default=7, help="samples per row (default 7)")
    p.add_argument("--json", metavar="PATH", help="write the samples and ratios to PATH")
    args = p.parse_args(argv)
    number = args.number or (2_000 if args.quick else 20_000)

    load0 = os.getloadavg()
    print(f"kinemath {kinemath.__version__}, scipy {scipy.__version__}, numpy {np.__version__}, "
          f"python {platform.python_version()}; {os.cpu_count()} CPUs, load average "
          f"{', '.join(f'{x:.2f}' for x in load0)}")
    print(f"best of {args.repeats} samples of {number:,} calls (timeit); kinemath and scipy alternate\n")

    nk, nsp = namespace(KR), namespace(SR)
    rows = []
    for name, stmt, extra in CASES:
        s = measure({"kinemath": timeit.Timer(stmt, globals=nk), "scipy": timeit.Timer(stmt, globals=nsp)},
                    number, args.repeats)
        mk, ms = min(s["kinemath"]), min(s["scipy"])
        rows.append({"op": name, "stmt": stmt, "kinemath": mk, "scipy": ms, "ratio": ms / mk, "extra": extra,
                     "samples": s})
        print(".", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)

    w = max(len(r["op"]) for r in rows)
    print(f"{'call':<{w}} | {'kinemath':>9} | {'scipy':>9} | scipy/kinemath")
    print(f"{'-' * w}-+-{'-' * 9}-+-{'-' * 9}-+-{'-' * 14}")
    for r in rows:
        mark = "" if r["ratio"] >= TARGET else "  < target"
        extra = "  (extra)" if r["extra"] else mark
        print(f"{r['op']:<{w}} | {fmt(r['kinemath']):>9} | {fmt(r['scipy']):>9} | {r['ratio']:>13.1f}x{extra}")
    main_rows = [r for r in rows if not r["extra"]]
    short = [r["op"] for r in main_rows if r["ratio"] < TARGET]
    print(f"\ntarget scipy/kinemath >= {TARGET:g}x: {len(main_rows) - len(short)}/{len(main_rows)} rows met"
          + (f"; not met: {', '.join(short)}" if short else ""))
    load1 = os.getloadavg()
    print(f"load average at the end {', '.join(f'{x:.2f}' for x in load1)}")
    if max(load0[0], load1[0]) > 0.5 * (os.cpu_count() or 1):
        print("WARNING: the machine was busy; both columns slow down alike, but treat ratios as rough.")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"number": number, "repeats": args.repeats, "load": [load0, load1], "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
