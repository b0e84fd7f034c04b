"""Time per element of a few batch kernels against N, to choose the parallel threshold.

The Rust core runs a kernel serially below ``kinemath._core.PAR_THRESHOLD``
elements and on rayon's pool from it on. This script can only observe the current
build: it prints the time per element of each kernel at N from 256 to 256k
(including N = PAR_THRESHOLD - 1 and PAR_THRESHOLD, the last serial and first
parallel size), so the cost of switching shows up as a jump or a dip in the
column at the threshold. The kernels are called through ``kinemath._core``
directly (no Python wrapper), and the time of a one-element call is printed
as the fixed per-call overhead; ``net`` columns subtract it.

With ``--threads`` (default on) the same sizes are also measured in a child process
with ``RAYON_NUM_THREADS=1``: below the threshold both runs take the same serial
path; above it the one-thread run pays the pool's dispatch cost with no parallel
gain, so ``speedup`` = (1-thread time) / (default time) is what parallelism buys
at that N. The threshold should sit where ``speedup`` first exceeds 1 comfortably.
The default and one-thread runs alternate for ``--rounds`` rounds and the fastest
time of each is kept, so a burst of background load does not fake a jump.

Usage::

    python bench/threshold.py [--sizes 256,1024,...] [--rounds 2] [--no-threads] [--json PATH]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

from kinemath import Rotation, _core

PAR = _core.PAR_THRESHOLD
DEFAULT_SIZES = sorted({256, 1024, 4096, 8192, PAR - 1, PAR, 32768, 65536, 262144})

# name -> callable(q, q2) running one kernel on (N, 4) unit quaternions
KERNELS = {
    "from_quat (normalize)": lambda q, q2: _core.rotation_from_quat(q, False),
    "as_matrix": lambda q, q2: Rotation._wrap(q).as_matrix(),
    "r1 * r2 (compose)": lambda q, q2: _core.rotation_compose(q, q2),
    "as_euler('XYZ')": lambda q, q2: Rotation._wrap(q).as_euler("XYZ"),
}


def unit_quats(n: int, rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def seconds_per_call(f, q, q2, repeats: int, min_sample: float) -> float:
    """Median over ``repeats`` samples of the mean time of a loop of calls, the loop
    length chosen so that one sample takes at least ``min_sample`` seconds."""
    f(q, q2)
    t0 = time.perf_counter()
    f(q, q2)
    one = max(time.perf_counter() - t0, 1e-7)
    number = max(1, int(min_sample / one))
    samples = []
    gc.disable()
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(number):
                f(q, q2)
            samples.append((time.perf_counter() - t0) / number)
    finally:
        gc.enable()
    return statistics.median(samples)


def measure(sizes: list[int], repeats: int, min_sample: float) -> dict:
    """{kernel: {N: seconds per call}} including N = 1 (the call overhead)."""
    rng = np.random.default_rng(0)
    out: dict = {k: {} for k in KERNELS}
    for n in [1] + sizes:
        q, q2 = unit_quats(n, rng), unit_quats(n, rng)
        for name, f in KERNELS.items():
            out[name][n] = seconds_per_call(f, q, q2, repeats, min_sample)
    return out


def print_table(sizes: list[int], t: dict, t1: dict | None) -> None:
    names = list(KERNELS)
    print("fixed cost of a 1-element call: "
          + ", ".join(f"{k} {t[k][1] * 1e6:.2f} us" for k in names))
    print("ns/elem = time per call / N; net = (time - 1-element time) / N"
          + ("; speedup = RAYON_NUM_THREADS=1 time / this time" if t1 else ""))
    print()
    sub = ["ns/elem", "net"] + (["speedup"] if t1 else [])
    w = 8
    group = len(sub) * (w + 1) - 1
    print(f"{'':>8} {'':>4} | " + " | ".join(f"{k:^{group}}"[:group] for k in names))
    print(f"{'N':>8} {'path':>4} | " + " | ".join(" ".join(f"{s:>{w}}" for s in sub) for _ in names))
    print("-" * (15 + len(names) * (group + 3)))
    for n in sizes:
        path = "par" if n >= PAR else "ser"
        cells = []
        for k in names:
            per = t[k][n] / n * 1e9
            net = (t[k][n] - t[k][1]) / n * 1e9
            c = [f"{per:{w}.2f}", f"{net:{w}.2f}"]
            if t1:
                c.append(f"{t1[k][n] / t[k][n]:{w - 1}.2f}x")
            cells.append(" ".join(c))
        marker = "  <- PAR_THRESHOLD" if n == PAR else ""
        print(f"{n:>8} {path:>4} | " + " | ".join(cells) + marker)


def best_of(runs: list[dict]) -> dict:
    """Per kernel and N, the fastest of several runs (robust to background load)."""
    return {k: {n: min(r[k][n] for r in runs) for n in runs[0][k]} for k in runs[0]}


def child_run(sizes: list[int], repeats: int, min_sample: float) -> dict:
    """:func:`measure` in a child process with ``RAYON_NUM_THREADS=1``."""
    cmd = [sys.executable, __file__, "--json", "-", "--sizes", ",".join(map(str, sizes)),
           "--repeats", str(repeats), "--min-sample", str(min_sample)]
    res = subprocess.run(cmd, env={**os.environ, "RAYON_NUM_THREADS": "1"},
                         capture_output=True, text=True, check=True)
    return {k: {int(n): v for n, v in d.items()} for k, d in json.loads(res.stdout).items()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", help="comma-separated N (default: %s)" % ",".join(map(str, DEFAULT_SIZES)))
    p.add_argument("--repeats", type=int, default=7, help="samples per measurement (median; default 7)")
    p.add_argument("--min-sample", type=float, default=0.02, help="seconds per timed sample (default 0.02)")
    p.add_argument("--rounds", type=int, default=2,
                   help="alternating rounds of default / 1-thread runs; the fastest is kept (default 2)")
    p.add_argument("--no-threads", action="store_true", help="skip the RAYON_NUM_THREADS=1 comparison run")
    p.add_argument("--json", metavar="PATH", help="write the raw times to PATH ('-': child mode, stdout)")
    args = p.parse_args(argv)
    sizes = sorted({int(s) for s in args.sizes.split(",")}) if args.sizes else DEFAULT_SIZES
    as_json = lambda t: {k: {str(n): v for n, v in d.items()} for k, d in t.items()}  # noqa: E731

    if args.json == "-":  # child mode: one measurement, raw results on stdout
        json.dump(as_json(measure(sizes, args.repeats, args.min_sample)), sys.stdout)
        return 0

    runs, runs1 = [], []
    for _ in range(max(1, args.rounds)):
        runs.append(measure(sizes, args.repeats, args.min_sample))
        if not args.no_threads:
            runs1.append(child_run(sizes, args.repeats, args.min_sample))
    t = best_of(runs)
    t1 = best_of(runs1) if runs1 else None

    print(f"PAR_THRESHOLD = {PAR:,} (parallel from N >= PAR_THRESHOLD), {os.cpu_count()} CPUs, "
          f"load average {', '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS')}; "
          f"best of {len(runs)} round(s), each the median of {args.repeats} samples")
    print_table(sizes, t, t1)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"par_threshold": PAR, "sizes": sizes, "default": as_json(t),
                       "rayon_1_thread": t1 and as_json(t1)}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
