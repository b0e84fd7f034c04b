"""Benchmark kinemath against scipy and numpy-quaternion, in one process.

Every operation runs at N = 1 (a *single* rotation: 1-D inputs, as a user writes
``Rotation.from_quat([x, y, z, w])``) and at N = 1,000,000, for

* kinemath      ``kinemath.Rotation``
* scipy         ``scipy.spatial.transform.Rotation``
* npq           numpy-quaternion, where it has the operation (see ``NPQ_NOTES``)
* copy          a numpy copy that moves the same bytes as the operation: the
                memory-bandwidth reference (see ``REFERENCE`` below)

and prints median times, the ratios, and whether each operation meets the
performance targets (``TARGETS``).

Allocation: every call allocates its output, and that counts. How much it costs
depends on the allocator's state: glibc serves a freed block again (no page
faults) or maps fresh pages from the kernel (a page fault per 4 KiB, zeroed),
and by default flips between the two for blocks near its adaptive mmap threshold
(32 MiB, i.e. 1M quaternions), which made identical copies take 2 ms or 6 ms at
random. ``--malloc`` pins the state with ``mallopt`` (glibc only):

* ``warm`` (default): never mmap, never trim; after warm-up every allocation
  reuses memory that is already mapped. The steady state of a loop over batches;
  times are kernel + bandwidth.
* ``cold``: a fixed 1 MiB mmap threshold, so every output of 1 MiB or more is
  fresh from the kernel and pays its page faults (one-shot use).
* ``system``: leave glibc alone.

Timing: ``time.perf_counter``; each callable is warmed up first, then timed
``repeats`` times and the median is reported. At N = 1 one sample is a loop of
``number`` calls divided by ``number``. The libraries are timed round-robin within
each repeat (kinemath, scipy, npq, copy, kinemath, ...) so that a burst of
background load hits every column alike. The garbage collector is off while
timing. Results of every call are dropped at once, so large outputs are freed
before the next call (the steady state of a loop that converts batches).

Usage::

    python bench/compare.py            # N = 1 and 1,000,000 (about two minutes)
    python bench/compare.py --quick    # N = 1 and 100,000, fewer repeats (< 30 s)
    python bench/compare.py --json results.json --ops from_quat,apply
    python bench/compare.py --malloc cold   # include page faults of fresh outputs
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import quaternion  # numpy-quaternion
import scipy
from scipy.spatial.transform import Rotation as SR

import kinemath
from kinemath import Rotation as KR
from kinemath import _core

REFERENCE = (
    "copy ref = buf.copy(), buf a uint8 array of N * (in + out) / 2 bytes: it reads "
    "half and allocates + writes half, so it moves in + out bytes per element (the "
    "op's input read + output written) and, like the op, allocates a fresh output."
)
NPQ_NOTES = (
    "npq stores [w, x, y, z]; its inputs are prepared in that layout. from_quat = "
    "np.normalized(from_float_array(q)) (from_float_array alone is a zero-copy view); "
    "as_quat = as_float_array(q).copy() (a copy, like scipy/kinemath return); "
    "from_matrix uses nonorthogonal=False (Markley; the default Bar-Itzhack path "
    "calls scipy eigh once per matrix in a Python loop); apply = q * v * conj(q) "
    "element-wise (rotate_vectors is all-pairs); magnitude = "
    "rotation_intrinsic_distance(q, 1). npq has Euler angles only as ZYZ "
    "(from_euler_angles / as_euler_angles), so the XYZ / zyx rows have no npq column "
    "and the extra ZYZ rows compare those. r ** 0.3 = q ** 0.3 (npq's exp(0.3 log q))."
)
TARGETS = (
    "at N = big: >= 10x faster than scipy, or, where scipy is already within 10x of "
    "the memory limit (scipy < 10 * copy), <= 1.5x copy; never slower than npq; "
    "memory-bound ops (from_quat, as_quat, as_matrix, inv, r1 * r2, apply) <= 2x copy. "
    "At N = 1: >= 10x faster than scipy."
)


# ------------------------------------------------------------------------ inputs


class Inputs:
    """The arguments of every operation for one N, in each library's own form.

    ``n == 1`` gives single rotations (1-D quaternion, (3, 3) matrix, ...).
    """

    def __init__(self, n: int, seed: int = 0):
        rng = np.random.default_rng(seed)
        lead = () if n == 1 else (n,)
        self.n = n
        self.quat = _unit(rng.normal(size=lead + (4,)))
        self.quat2 = _unit(rng.normal(size=lead + (4,)))
        self.quat_wxyz = np.ascontiguousarray(self.quat[..., [3, 0, 1, 2]])
        self.euler = rng.uniform(-1.5, 1.5, size=lead + (3,))
        self.vectors = rng.normal(size=lead + (3,))
        self.kr, self.kr2 = KR.from_quat(self.quat), KR.from_quat(self.quat2)
        self.sr, self.sr2 = SR.from_quat(self.quat), SR.from_quat(self.quat2)
        self.q = quaternion.from_float_array(self.quat_wxyz)
        self.q2 = quaternion.from_float_array(np.ascontiguousarray(self.quat2[..., [3, 0, 1, 2]]))
        self.matrix = self.sr.as_matrix()
        self.rotvec = self.sr.as_rotvec()
        self._copy_src: dict[int, np.ndarray] = {}

    def copy_src(self, nbytes_per_element: int) -> np.ndarray:
        """A touched uint8 buffer of ``n * nbytes_per_element`` bytes (cached)."""
        if nbytes_per_element not in self._copy_src:
            self._copy_src[nbytes_per_element] = np.ones(self.n * nbytes_per_element, dtype=np.uint8)
        return self._copy_src[nbytes_per_element]


def _unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


# ---------------------------------------------------------------- the operations

Fn = Callable[[Inputs], object]


@dataclass(frozen=True)
class Op:
    name: str
    in_bytes: int  # per element: bytes the operation reads ...
    out_bytes: int  # ... and the bytes of the array it returns
    kinemath: Fn
    scipy: Fn
    npq: Fn | None = None
    memory_bound: bool = False
    extra: bool = False  # not one of the target operations (npq comparison rows)

    @property
    def libs(self) -> dict[str, Fn | None]:
        return {"kinemath": self.kinemath, "scipy": self.scipy, "npq": self.npq}


Q, M, V = 32, 72, 24  # bytes of a quaternion, a 3x3 matrix, a 3-vector / 3 angles
qt = quaternion

OPS = [
    Op("from_quat", Q, Q,
       lambda d: KR.from_quat(d.quat), lambda d: SR.from_quat(d.quat),
       lambda d: np.normalized(qt.from_float_array(d.quat_wxyz)), memory_bound=True),
    Op("as_quat", Q, Q,
       lambda d: d.kr.as_quat(), lambda d: d.sr.as_quat(),
       lambda d: qt.as_float_array(d.q).copy(), memory_bound=True),
    Op("as_matrix", Q, M,
       lambda d: d.kr.as_matrix(), lambda d: d.sr.as_matrix(),
       lambda d: qt.as_rotation_matrix(d.q), memory_bound=True),
    Op("from_matrix", M, Q,
       lambda d: KR.from_matrix(d.matrix), lambda d: SR.from_matrix(d.matrix),
       lambda d: qt.from_rotation_matrix(d.matrix, nonorthogonal=False)),
    Op("from_euler('XYZ')", V, Q,
       lambda d: KR.from_euler("XYZ", d.euler), lambda d: SR.from_euler("XYZ", d.euler)),
    Op("as_euler('XYZ')", Q, V,
       lambda d: d.kr.as_euler("XYZ"), lambda d: d.sr.as_euler("XYZ")),
    Op("from_euler('zyx')", V, Q,
       lambda d: KR.from_euler("zyx", d.euler), lambda d: SR.from_euler("zyx", d.euler)),
    Op("from_rotvec", V, Q,
       lambda d: KR.from_rotvec(d.rotvec), lambda d: SR.from_rotvec(d.rotvec),
       lambda d: qt.from_rotation_vector(d.rotvec)),
    Op("as_rotvec", Q, V,
       lambda d: d.kr.as_rotvec(), lambda d: d.sr.as_rotvec(),
       lambda d: qt.as_rotation_vector(d.q)),
    Op("r1 * r2", 2 * Q, Q,
       lambda d: d.kr * d.kr2, lambda d: d.sr * d.sr2,
       lambda d: d.q * d.q2, memory_bound=True),
    Op("inv", Q, Q,
       lambda d: d.kr.inv(), lambda d: d.sr.inv(),
       lambda d: np.conjugate(d.q), memory_bound=True),
    Op("apply", Q + V, V,
       lambda d: d.kr.apply(d.vectors), lambda d: d.sr.apply(d.vectors),
       lambda d: qt.as_vector_part(d.q * qt.from_vector_part(d.vectors) * np.conjugate(d.q)),
       memory_bound=True),
    Op("magnitude", Q, 8,
       lambda d: d.kr.magnitude(), lambda d: d.sr.magnitude(),
       lambda d: qt.rotation_intrinsic_distance(d.q, qt.one)),
    Op("r ** 0.3", Q, Q,
       lambda d: d.kr ** 0.3, lambda d: d.sr ** 0.3,
       lambda d: d.q ** 0.3, extra=True),
    # numpy-quaternion has Euler angles only in its ZYZ convention: compare those too.
    Op("from_euler('ZYZ')", V, Q,
       lambda d: KR.from_euler("ZYZ", d.euler), lambda d: SR.from_euler("ZYZ", d.euler),
       lambda d: qt.from_euler_angles(d.euler), extra=True),
    Op("as_euler('ZYZ')", Q, V,
       lambda d: d.kr.as_euler("ZYZ"), lambda d: d.sr.as_euler("ZYZ"),
       lambda d: qt.as_euler_angles(d.q), extra=True),
]


def copy_reference(op: Op, d: Inputs) -> Fn:
    """The bandwidth reference of ``op`` at ``d.n`` (see ``REFERENCE``)."""
    src = d.copy_src((op.in_bytes + op.out_bytes) // 2)
    return lambda _d: src.copy()


# ----------------------------------------------------------------------- timing

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD, M_MMAP_MAX = -1, -3, -4  # glibc <malloc.h>


def configure_malloc(mode: str) -> str:
    """Pin glibc's allocation strategy (see the module docstring); returns what was done."""
    if mode == "system":
        return "system (allocator left alone)"
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return "system (mallopt unavailable: not glibc)"
    if mode == "warm":
        ok = mallopt(M_MMAP_MAX, 0) and mallopt(M_TRIM_THRESHOLD, 2**31 - 1)
        what = "warm (mallopt: no mmap, no trim; outputs reuse mapped memory, no page faults)"
    else:
        ok = mallopt(M_MMAP_THRESHOLD, 1 << 20)
        what = "cold (mallopt: mmap threshold 1 MiB; every large output is fresh pages, page faults included)"
    return what if ok else f"system (mallopt for {mode!r} failed)"


def measure(fns: dict[str, Fn], d: Inputs, number: int, repeats: int, warmup: int = 2) -> dict[str, list[float]]:
    """Seconds per call of each ``fns[k](d)``: ``repeats`` samples, each the mean of
    ``number`` calls; the callables are timed round-robin within each repeat."""
    for f in fns.values():
        for _ in range(warmup):
            f(d)
    samples: dict[str, list[float]] = {k: [] for k in fns}
    gc.collect()
    gc_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            for k, f in fns.items():
                loop = range(number)
                t0 = time.perf_counter()
                for _ in loop:
                    f(d)
                samples[k].append((time.perf_counter() - t0) / number)
    finally:
        if gc_enabled:
            gc.enable()
    return samples


def run(ops: list[Op], sizes: list[int], number_single: int, repeats: dict[int, int]) -> list[dict]:
    results = []
    for n in sizes:
        d = Inputs(n)
        for op in ops:
            fns = {k: f for k, f in op.libs.items() if f is not None}
            fns["copy"] = copy_reference(op, d)
            samples = measure(fns, d, number_single if n == 1 else 1, repeats[n])
            results.append({
                "op": op.name, "n": n, "in_bytes": op.in_bytes, "out_bytes": op.out_bytes,
                "samples": samples,
                "median": {k: statistics.median(v) for k, v in samples.items()},
            })
            print(".", end="", file=sys.stderr, flush=True)
        del d
    print(file=sys.stderr)
    return results


# ---------------------------------------------------------------------- report


def fmt_time(t: float | None) -> str:
    if t is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if t >= scale:
            return f"{t / scale:.3g} {unit}"
    return f"{t / 1e-9:.3g} ns"


def ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a / b


def fmt_ratio(r: float | None) -> str:
    return "-" if r is None else f"{r:.3g}x"


def noisy(samples: list[float]) -> bool:
    """Whether the interquartile range exceeds 15% of the median."""
    if len(samples) < 4:
        return False
    q1, _, q3 = statistics.quantiles(samples, n=4)
    return (q3 - q1) > 0.15 * statistics.median(samples)


def print_table(results: list[dict]) -> None:
    header = ["op", "N", "kinemath", "scipy", "numpy-quaternion", "numpy copy ref",
              "scipy/kinemath", "npq/kinemath", "kinemath/copy"]
    rows = []
    for r in results:
        m, s = r["median"], r["samples"]
        km, sp, npq, cp = m["kinemath"], m["scipy"], m.get("npq"), m["copy"]
        cells = [fmt_time(km), fmt_time(sp), fmt_time(npq), fmt_time(cp)]
        for i, k in enumerate(("kinemath", "scipy", "npq", "copy")):
            if k in s and noisy(s[k]):
                cells[i] += "*"
        rows.append([r["op"], f"{r['n']:,}", *cells,
                     fmt_ratio(ratio(sp, km)), fmt_ratio(ratio(npq, km)), fmt_ratio(ratio(km, cp))])
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    line = lambda cells: " | ".join(  # noqa: E731
        c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))
    print(line(header))
    print("-+-".join("-" * w for w in widths))
    last_n = None
    for r, row in zip(results, rows):
        if last_n is not None and r["n"] != last_n:
            print("-+-".join("-" * w for w in widths))
        last_n = r["n"]
        print(line(row))
    print("* interquartile range of the samples > 15% of the median (noisy)")


def check_targets(ops: list[Op], results: list[dict], big: int) -> list[dict]:
    """One verdict per operation and criterion (see ``TARGETS``)."""
    med = {(r["op"], r["n"]): r["median"] for r in results}
    verdicts = []
    for op in ops:
        b, one = med.get((op.name, big)), med.get((op.name, 1))
        checks = []
        if b is not None:
            km, sp, npq, cp = b["kinemath"], b["scipy"], b.get("npq"), b["copy"]
            if sp < 10 * cp:
                checks.append((f"N={big:,} vs copy (scipy near memory limit)", km <= 1.5 * cp,
                               f"kinemath/copy {km / cp:.2f}x, need <= 1.5x"))
            else:
                checks.append((f"N={big:,} vs scipy", sp >= 10 * km,
                               f"scipy/kinemath {sp / km:.1f}x, need >= 10x"))
            if npq is not None:
                checks.append((f"N={big:,} vs npq", km <= npq,
                               f"npq/kinemath {npq / km:.2f}x, need >= 1x"))
            if op.memory_bound:
                checks.append((f"N={big:,} memory-bound", km <= 2 * cp,
                               f"kinemath/copy {km / cp:.2f}x, need <= 2x"))
        if one is not None:
            km, sp = one["kinemath"], one["scipy"]
            checks.append(("N=1 vs scipy", sp >= 10 * km, f"scipy/kinemath {sp / km:.1f}x, need >= 10x"))
        for what, ok, detail in checks:
            verdicts.append({"op": op.name, "extra": op.extra, "check": what, "met": bool(ok), "detail": detail})
    return verdicts


def print_targets(verdicts: list[dict], big: int) -> None:
    print(f"\nTargets ({TARGETS.replace('N = big', f'N = {big:,}')})")
    if big != 1_000_000:
        print(f"NOTE: the targets are specified at N = 1,000,000; N = {big:,} here is indicative only.")
    w_op = max(len(v["op"]) for v in verdicts)
    w_check = max(len(v["check"]) for v in verdicts)
    for v in verdicts:
        mark = "MET    " if v["met"] else "NOT MET"
        extra = "  (extra row)" if v["extra"] else ""
        print(f"  {v['op']:<{w_op}}  {v['check']:<{w_check}}  {mark}  {v['detail']}{extra}")
    main = [v for v in verdicts if not v["extra"]]
    failed = sorted({v["op"] for v in main if not v["met"]}, key=[o.name for o in OPS].index)
    print(f"\n{sum(v['met'] for v in main)}/{len(main)} checks met"
          + (f"; not met: {', '.join(failed)}" if failed else ""))


def environment(args, sizes, repeats, number_single) -> dict:
    return {
        "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
        "numpy-quaternion": getattr(quaternion, "__version__", "?"), "kinemath": kinemath.__version__,
        "kinemath._core": _core.__file__, "PAR_THRESHOLD": _core.PAR_THRESHOLD,
        "cpus": os.cpu_count(), "loadavg": os.getloadavg(), "machine": platform.machine(),
        "quick": args.quick, "sizes": sizes, "repeats": repeats, "number_at_N=1": number_single,
        "reference": REFERENCE, "npq_notes": NPQ_NOTES, "targets": TARGETS,
        "RAYON_NUM_THREADS": os.environ.get("RAYON_NUM_THREADS"),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="N = 1 and 100,000, fewer repeats (smoke test, < 30 s)")
    p.add_argument("--json", metavar="PATH", help="write the raw samples and verdicts to PATH")
    p.add_argument("--ops", help="comma-separated operation names to run (default: all)")
    p.add_argument("--malloc", choices=("warm", "cold", "system"), default="warm",
                   help="allocator state for the outputs (see the module docstring; default warm)")
    args = p.parse_args(argv)
    malloc = configure_malloc(args.malloc)

    ops = OPS
    if args.ops:
        wanted = {s.strip() for s in args.ops.split(",")}
        unknown = wanted - {o.name for o in OPS}
        if unknown:
            p.error(f"unknown ops {sorted(unknown)}; choose from {[o.name for o in OPS]}")
        ops = [o for o in OPS if o.name in wanted]

    big = 100_000 if args.quick else 1_000_000
    sizes = [1, big]
    repeats = {1: 5, big: 5} if args.quick else {1: 7, big: 9}
    number_single = 2_000 if args.quick else 20_000

    env = environment(args, sizes, repeats, number_single)
    env["malloc"] = malloc
    print(f"kinemath {env['kinemath']} ({env['kinemath._core']}), scipy {env['scipy']}, "
          f"numpy-quaternion {env['numpy-quaternion']}, numpy {env['numpy']}, python {env['python']}")
    print(f"{env['cpus']} CPUs, load average {', '.join(f'{x:.2f}' for x in env['loadavg'])}, "
          f"PAR_THRESHOLD {env['PAR_THRESHOLD']:,}, RAYON_NUM_THREADS={env['RAYON_NUM_THREADS']}")
    print(f"median of {repeats[1]} x {number_single:,} calls at N = 1 (single rotation), "
          f"of {repeats[big]} calls at N = {big:,}; warm-up first; libraries timed round-robin")
    print(f"malloc: {malloc}")
    print(REFERENCE)
    print(NPQ_NOTES)
    print(flush=True)

    results = run(ops, sizes, number_single, repeats)
    env["loadavg_end"] = os.getloadavg()
    print_table(results)
    busy = max(env["loadavg"][0], env["loadavg_end"][0])
    if busy > 0.5 * (os.cpu_count() or 1):
        print(f"WARNING: 1-minute load average reached {busy:.2f} on {os.cpu_count()} CPUs: other processes "
              "compete for the cores (and kinemath's parallel kernels suffer most); treat ratios as rough.")
    verdicts = check_targets(ops, results, big)
    print_targets(verdicts, big)

    if args.json:
        with open(args.json, "w") as f:
            json.dump({"environment": env, "results": results, "targets": verdicts}, f, indent=1)
        print(f"\nraw results written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
