"""Benchmark keyframe Slerp, pairwise interpolation and RigidTransform batches.

At N = 1,000,000 (``--quick``: 100,000) elements:

* ``Slerp build+eval``   ``Slerp(times, rotations)(query_times)``: N keyframes at
  uneven times, N query times in random order; kinemath vs scipy (target >= 50x).
  ``Slerp build+eval, sorted queries`` is the same with the query times in ascending
  order (target >= 50x). The ``Slerp build`` / ``Slerp eval`` rows split it; ``even
  times`` uses evenly spaced keyframes (times ``0, 1, ..., N-1``) and ``Slerp eval,
  sorted queries`` evaluates ascending query times (extra rows, no target): they
  show how the search cost depends on the data.
* ``slerp pairwise``     ``interp.slerp(a, b, t)`` for N pairs and N parameters vs
  numpy-quaternion's ``np.slerp_vectorized(q1, q2, t)`` (its element-wise ufunc;
  ``quaternion.slerp_evaluate`` takes scalars only, so it has no N-element column)
  (target >= 5x) and scipy's ``a * Rotation.from_rotvec(t * (a.inv() * b).as_rotvec())``
  (no target). The pairs are stored in the same hemisphere, so all columns compute
  the same rotations (checked before timing).
* ``nlerp pairwise``     ``interp.nlerp(a, b, t)`` vs numpy by hand (flip ``b`` to
  ``a``'s hemisphere, lerp, normalise) (no target).
* ``rotvec_lerp pairwise``  ``interp.rotvec_lerp(a, b, t)`` vs scipy's
  ``Rotation.from_rotvec((1 - t) a.as_rotvec() + t b.as_rotvec())``, and
  ``rotvec_offset pairwise``  ``interp.rotvec_offset(a, b, t)`` vs scipy's Slerp
  construction as in ``slerp pairwise`` (no target).
* ``RT from_components``, ``RT a * b``, ``RT inv``, ``RT apply``: ``RigidTransform``
  vs scipy's (target >= 10x each).

Timing reuses ``measure`` from ``bench/compare.py``: each callable is warmed up, then
the libraries are timed round-robin within each repeat, the garbage collector off;
the median of the repeats (>= 7) is reported. The allocator is pinned as in
compare.py (``--malloc warm`` by default: outputs reuse mapped memory).

Usage::

    python bench/interp_rigid.py            # N = 1,000,000 (about a minute or two)
    python bench/interp_rigid.py --quick    # N = 100,000 (< 30 s)
    python bench/interp_rigid.py --only lerp   # the rows whose name contains "lerp"
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import quaternion  # numpy-quaternion (registers np.slerp_vectorized)
import scipy
from scipy.spatial.transform import RigidTransform as ST
from scipy.spatial.transform import Rotation as SR
from scipy.spatial.transform import Slerp as SS

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare import configure_malloc, fmt_ratio, fmt_time, measure, noisy  # noqa: E402

import kinemath  # noqa: E402
from kinemath import RigidTransform as KT  # noqa: E402
from kinemath import Rotation as KR  # noqa: E402
from kinemath import Slerp as KS  # noqa: E402
from kinemath import _core, interp  # noqa: E402

LIBS = ("kinemath", "scipy", "npq", "numpy")


def _unit(q):
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


class Inputs:
    """Every operation's arguments for one N, in each library's own form."""

    def __init__(self, n: int, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.n = n
        # keyframes: uneven times, random rotations; queries in random order
        self.times = np.cumsum(rng.uniform(0.5, 1.5, n))
        self.query = rng.uniform(self.times[0], self.times[-1], n)
        q1 = _unit(rng.normal(size=(n, 4)))
        q2 = _unit(rng.normal(size=(n, 4)))
        q2 *= np.where(np.sum(q1 * q2, axis=-1) < 0, -1.0, 1.0)[:, None]  # same hemisphere
        self.q1, self.q2 = q1, q2
        self.t = rng.uniform(0, 1, n)
        self.kr1, self.kr2 = KR.from_quat(q1), KR.from_quat(q2)
        self.sr1, self.sr2 = SR.from_quat(q1), SR.from_quat(q2)
        self.npq1 = quaternion.from_float_array(np.ascontiguousarray(q1[:, [3, 0, 1, 2]]))
        self.npq2 = quaternion.from_float_array(np.ascontiguousarray(q2[:, [3, 0, 1, 2]]))
        self.trans1 = rng.normal(size=(n, 3))
        self.trans2 = rng.normal(size=(n, 3))
        self.vectors = rng.normal(size=(n, 3))
        self.kt1 = KT.from_components(self.trans1, self.kr1)
        self.kt2 = KT.from_components(self.trans2, self.kr2)
        self.st1 = ST.from_components(self.trans1, self.sr1)
        self.st2 = ST.from_components(self.trans2, self.sr2)
        self.ks = KS(self.times, self.kr1)
        self.ss = SS(self.times, self.sr1)
        self.even = np.arange(n, dtype=float)
        self.query_even = rng.uniform(0, n - 1, n)
        self.query_sorted = np.sort(self.query)


def numpy_nlerp(q1, q2, t):
    d = np.einsum("ij,ij->i", q1, q2)
    q2 = np.where((d < 0)[:, None], -q2, q2)
    r = q1 + t[:, None] * (q2 - q1)
    return r / np.linalg.norm(r, axis=-1, keepdims=True)


def scipy_pairwise_slerp(d: Inputs):
    return d.sr1 * SR.from_rotvec(d.t[:, None] * (d.sr1.inv() * d.sr2).as_rotvec())


def scipy_rotvec_lerp(d: Inputs):
    t = d.t[:, None]
    return SR.from_rotvec((1 - t) * d.sr1.as_rotvec() + t * d.sr2.as_rotvec())


Fn = Callable[[Inputs], object]


@dataclass
class Op:
    name: str
    fns: dict[str, Fn]
    target_peer: str | None = None
    target: float | None = None  # required peer / kinemath time ratio
    extra: bool = False
    check: Callable[[Inputs], None] | None = field(default=None, repr=False)


# ------------------------------------------------------------------- correctness


def _same_rot(qa, qb, atol):
    qa, qb = np.asarray(qa), np.asarray(qb)
    err = np.minimum(np.abs(qa - qb).max(-1), np.abs(qa + qb).max(-1)).max()
    assert err <= atol, f"results differ by {err}"


def _check_slerp_keyframes(d: Inputs):
    _same_rot(KS(d.times, d.kr1)(d.query).as_quat(), SS(d.times, d.sr1)(d.query).as_quat(), 1e-12)


def _check_pairwise(d: Inputs):
    k = interp.slerp(d.kr1, d.kr2, d.t).as_quat()
    _same_rot(k, quaternion.as_float_array(np.slerp_vectorized(d.npq1, d.npq2, d.t))[:, [1, 2, 3, 0]], 1e-12)
    _same_rot(k, scipy_pairwise_slerp(d).as_quat(), 1e-12)


def _check_nlerp(d: Inputs):
    _same_rot(interp.nlerp(d.kr1, d.kr2, d.t).as_quat(), numpy_nlerp(d.q1, d.q2, d.t), 1e-14)


def _check_rotvec_interp(d: Inputs):
    _same_rot(interp.rotvec_lerp(d.kr1, d.kr2, d.t).as_quat(), scipy_rotvec_lerp(d).as_quat(), 1e-12)
    _same_rot(interp.rotvec_offset(d.kr1, d.kr2, d.t).as_quat(), scipy_pairwise_slerp(d).as_quat(), 1e-12)


def _check_rigid(d: Inputs):
    m = lambda x: x.as_matrix()  # noqa: E731
    np.testing.assert_allclose(m(KT.from_components(d.trans1, d.kr1)), m(ST.from_components(d.trans1, d.sr1)), atol=1e-12)
    np.testing.assert_allclose(m(d.kt1 * d.kt2), m(d.st1 * d.st2), atol=1e-12)
    np.testing.assert_allclose(m(d.kt1.inv()), m(d.st1.inv()), atol=1e-12)
    np.testing.assert_allclose(d.kt1.apply(d.vectors), d.st1.apply(d.vectors), atol=1e-12)


OPS = [
    Op("Slerp build+eval", {"kinemath": lambda d: KS(d.times, d.kr1)(d.query),
                            "scipy": lambda d: SS(d.times, d.sr1)(d.query)},
       "scipy", 50.0, check=_check_slerp_keyframes),
    Op("Slerp build+eval, sorted queries", {"kinemath": lambda d: KS(d.times, d.kr1)(d.query_sorted),
                                            "scipy": lambda d: SS(d.times, d.sr1)(d.query_sorted)},
       "scipy", 50.0),
    Op("Slerp build", {"kinemath": lambda d: KS(d.times, d.kr1), "scipy": lambda d: SS(d.times, d.sr1)},
       "scipy", None, extra=True),
    Op("Slerp eval", {"kinemath": lambda d: d.ks(d.query), "scipy": lambda d: d.ss(d.query)},
       "scipy", None, extra=True),
    Op("Slerp build+eval, even times", {"kinemath": lambda d: KS(d.even, d.kr1)(d.query_even),
                                        "scipy": lambda d: SS(d.even, d.sr1)(d.query_even)},
       "scipy", None, extra=True),
    Op("Slerp eval, sorted queries", {"kinemath": lambda d: d.ks(d.query_sorted), "scipy": lambda d: d.ss(d.query_sorted)},
       "scipy", None, extra=True),
    Op("slerp pairwise", {"kinemath": lambda d: interp.slerp(d.kr1, d.kr2, d.t),
                          "scipy": scipy_pairwise_slerp,
                          "npq": lambda d: np.slerp_vectorized(d.npq1, d.npq2, d.t)},
       "npq", 5.0, check=_check_pairwise),
    Op("nlerp pairwise", {"kinemath": lambda d: interp.nlerp(d.kr1, d.kr2, d.t),
                          "numpy": lambda d: numpy_nlerp(d.q1, d.q2, d.t)},
       "numpy", None, check=_check_nlerp),
    Op("rotvec_lerp pairwise", {"kinemath": lambda d: interp.rotvec_lerp(d.kr1, d.kr2, d.t),
                                "scipy": scipy_rotvec_lerp},
       "scipy", None, check=_check_rotvec_interp),
    Op("rotvec_offset pairwise", {"kinemath": lambda d: interp.rotvec_offset(d.kr1, d.kr2, d.t),
                                  "scipy": scipy_pairwise_slerp},
       "scipy", None),
    Op("RT from_components", {"kinemath": lambda d: KT.from_components(d.trans1, d.kr1),
                              "scipy": lambda d: ST.from_components(d.trans1, d.sr1)},
       "scipy", 10.0, check=_check_rigid),
    Op("RT a * b", {"kinemath": lambda d: d.kt1 * d.kt2, "scipy": lambda d: d.st1 * d.st2}, "scipy", 10.0),
    Op("RT inv", {"kinemath": lambda d: d.kt1.inv(), "scipy": lambda d: d.st1.inv()}, "scipy", 10.0),
    Op("RT apply", {"kinemath": lambda d: d.kt1.apply(d.vectors), "scipy": lambda d: d.st1.apply(d.vectors)},
       "scipy", 10.0),
]


# ------------------------------------------------------------------------ report


def run(ops: list[Op], n: int, repeats: int) -> list[dict]:
    d = Inputs(n)
    for op in ops:
        if op.check is not None:
            op.check(d)
    results = []
    for op in ops:
        samples = measure(op.fns, d, 1, repeats)
        results.append({"op": op.name, "samples": samples,
                        "median": {k: statistics.median(v) for k, v in samples.items()}})
        print(".", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    return results


def print_table(ops: list[Op], results: list[dict], n: int) -> int:
    header = ["op", *LIBS, "scipy/km", "npq/km", "numpy/km", "target", "verdict"]
    rows, met, total = [], 0, 0
    for op, r in zip(ops, results):
        med, smp = r["median"], r["samples"]
        cells = []
        for lib in LIBS:
            c = fmt_time(med.get(lib))
            if lib in smp and noisy(smp[lib]):
                c += "*"
            cells.append(c)
        km = med["kinemath"]
        ratios = [fmt_ratio(med[lib] / km) if lib in med else "-" for lib in LIBS[1:]]
        if op.target is None:
            target, verdict = "-", "(info)"
        else:
            ratio = med[op.target_peer] / km
            ok = ratio >= op.target
            target = f"{op.target_peer} >= {op.target:g}x"
            verdict = "MET" if ok else "NOT MET"
            met += ok
            total += 1
        rows.append([op.name + (" (extra)" if op.extra else ""), *cells, *ratios, target, verdict])
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    line = lambda cells: " | ".join(  # noqa: E731
        c.ljust(w) if i in (0, len(cells) - 1) else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))
    print(line(header))
    print("-+-".join("-" * w for w in widths))
    for row in rows:
        print(line(row))
    print("* interquartile range of the samples > 15% of the median (noisy);  x/km = x time / kinemath time")
    print(f"\n{met}/{total} targets met at N = {n:,}"
          + ("" if n == 1_000_000 else " (targets are specified at N = 1,000,000: indicative only)"))
    return met


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="N = 100,000 (smoke test, < 30 s)")
    p.add_argument("--repeats", type=int, default=7, help="timed repeats per operation (default 7)")
    p.add_argument("--malloc", choices=("warm", "cold", "system"), default="warm")
    p.add_argument("--only", metavar="TEXT", help="only the rows whose name contains TEXT (case-insensitive)")
    args = p.parse_args(argv)
    ops = [op for op in OPS if args.only is None or args.only.lower() in op.name.lower()]
    if not ops:
        p.error(f"no row name contains {args.only!r}")
    if args.repeats < 7:
        p.error("--repeats must be >= 7")
    malloc = configure_malloc(args.malloc)
    n = 100_000 if args.quick else 1_000_000
    load = os.getloadavg()
    print(f"kinemath {kinemath.__version__}, scipy {scipy.__version__}, numpy-quaternion {quaternion.__version__}, "
          f"numpy {np.__version__}; {os.cpu_count()} CPUs, load average {load[0]:.2f}, "
          f"PAR_THRESHOLD {_core.PAR_THRESHOLD:,}, RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS')}")
    print(f"N = {n:,}; median of {args.repeats} round-robin repeats after warm-up; malloc: {malloc}\n", flush=True)
    results = run(ops, n, args.repeats)
    print_table(ops, results, n)
    busy = max(load[0], os.getloadavg()[0])
    if busy > 0.5 * (os.cpu_count() or 1):
        print(f"WARNING: 1-minute load average reached {busy:.2f} on {os.cpu_count()} CPUs: other processes "
              "compete for the cores (kinemath's parallel kernels suffer most); treat ratios as rough.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
