"""Benchmark BVH reading and writing: kinemath vs the Python BVH packages.

Reading (MB/s of file text, the file read from the page cache included):

* every BVH file shipped in ``kinemath/data/bvh`` (several exporters: GAMES-105,
  bvh-anim-parser, bvhio, deep-motion-editing, fairmotion, pybvh);
* the clips in ``$KINEMATH_BVH_DIR`` (default ``/work/shared/data/bvh``) when that
  folder exists -- optional, the benchmark runs without it;
* tiled files written by the script: the header of a shipped clip and its motion rows
  repeated verbatim to about ``--tile-mb`` MB (the row text and line ends untouched),
  one per exporter style (CRLF and LF, few and many digits). The tiled-file target
  (>= 700 MB/s) is on the walk clip's, the file ``bench/fk_bvh.py`` tiles; the others
  show the rate on other exporters' row text (shorter numbers: more of them per MB);
* a generated file of random values in the shortest round-trip form (17 significant
  digits at most), as ``kinemath.format_bvh_bytes`` writes them.

The readers: ``kinemath.read_bvh(path)``; ``bvh.Bvh(open(path).read())`` (bvh 0.3; its
values stay strings, so this is a lower bound on its cost); ``bvhio.readAsBvh(path)``
(bvhio 1.5.4). The packages read the files up to 1 MB and a 1 MB tiled file only
(they take seconds per MB); the ratio is kinemath's MB/s over theirs on the same file.

Writing (MB/s of output): ``kinemath.bvh.format_bvh_bytes(motion)`` (shortest round-trip
numbers) and with ``decimals=6``, vs ``bvhio.writeBvh(path, container, 6)``. The
output is read back and compared bit for bit before timing.

Timing: ``fk_bvh.timeit_group`` (``time.perf_counter``, each callable warmed up, then
timed round-robin with the median sample reported, the garbage collector off); beside
the wall-clock MB/s, kinemath's MB per CPU-second (``time.process_time``, all threads),
which other load on the machine disturbs less.

Usage::

    python bench/bvh_io.py            # full run (about a minute)
    python bench/bvh_io.py --quick    # smoke run
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import kinemath
from kinemath.bvh import format_bvh_bytes

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fk_bvh import timeit_group  # noqa: E402

DATA = Path(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")).parent
EXTRA = Path(os.environ.get("KINEMATH_BVH_DIR", "/work/shared/data/bvh"))
TILE_SOURCES = [
    "GAMES-105_lab1_walk60.bvh",
    "bvh_anim_parser_sword_attack.bvh",
    "deep-motion-editing_example.bvh",
    "pybvh_humanik_test3.bvh",
]
TARGETS = {"read_real_over_1mb_median": 500.0, "read_tiled": 700.0, "write": 300.0}
PEER_MAX_MB = 1.05


def timeit_cpu(fns: dict, repeats: int, min_sample: float = 0.05) -> tuple[dict, dict]:
    """``fk_bvh.timeit_group`` (median wall seconds per call, round-robin), and the
    process CPU seconds per call (all threads summed), a figure less sensitive to
    other load on the machine than the wall time."""
    used = {name: [0.0, 0] for name in fns}

    def counted(name, fn):
        def run():
            c0 = time.process_time()
            fn()
            used[name][0] += time.process_time() - c0
            used[name][1] += 1
        return run

    wall = timeit_group({name: counted(name, fn) for name, fn in fns.items()}, repeats, min_sample)
    return wall, {name: total / max(calls, 1) for name, (total, calls) in used.items()}


def tiled(src: Path, mb: float) -> bytes:
    """``src`` with its motion rows repeated (verbatim) to about ``mb`` MB."""
    data = src.read_bytes()
    head, rest = data.split(b"Frames:", 1)
    count_line, rest = rest.split(b"\n", 1)
    ft_line, rows = rest.split(b"\n", 1)
    eol = b"\r\n" if count_line.endswith(b"\r") else b"\n"
    rows = [r for r in rows.replace(b"\r\n", b"\n").split(b"\n") if r.strip()]
    size = sum(len(r) + len(eol) for r in rows)
    frames = max(len(rows), int(mb * 1e6 * len(rows) / size))
    reps = -(-frames // len(rows))
    body = eol.join((rows * reps)[:frames]) + eol
    return head + b"Frames: " + str(frames).encode() + eol + ft_line + b"\n" + body


def generated(mb: float, seed: int = 0) -> bytes:
    """A 30-channel file of random values in the shortest round-trip form."""
    rng = np.random.default_rng(seed)
    frames = int(mb * 1e6 / (30 * 19))
    sk = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")).skeleton
    c = sum(len(ch) for ch in sk.channels)
    values = rng.normal(0.0, 60.0, (frames, c)) * rng.choice([1.0, 1e-3, 1e3], (frames, c))
    return format_bvh_bytes(kinemath.Motion(sk, values, 1 / 60))


def peers():
    out = {}
    try:
        import bvh as bvh_pkg

        def read_bvh_pkg(path):
            with open(path) as f:
                return bvh_pkg.Bvh(f.read())

        out["bvh"] = read_bvh_pkg
    except ImportError:
        pass
    try:
        import bvhio

        out["bvhio"] = bvhio.readAsBvh
    except ImportError:
        pass
    return out


def bench_read(files: list[tuple[str, str, Path]], repeats: int) -> list[dict]:
    readers = peers()
    rows = []
    for kind, label, path in files:
        mb = path.stat().st_size / 1e6
        fns = {"kinemath": (lambda p=path: kinemath.read_bvh(p))}
        if mb <= PEER_MAX_MB:
            for name, fn in readers.items():
                try:
                    fn(str(path))
                except Exception:  # a peer that cannot read this file gets no column
                    continue
                fns[name] = lambda p=str(path), fn=fn: fn(p)
        t, cpu = timeit_cpu(fns, repeats if mb > 0.2 else max(3, repeats // 2))
        rows.append(dict(kind=kind, label=label, mb=mb, cpu=mb / cpu["kinemath"], **{k: mb / v for k, v in t.items()}))
    return rows


def bench_write(repeats: int, tmp: Path, mb: float) -> list[dict]:
    src = Path(tmp) / "write_src.bvh"
    src.write_bytes(tiled(DATA / "GAMES-105_lab1_walk60.bvh", mb))
    m = kinemath.read_bvh(src)
    exact = format_bvh_bytes(m)
    back = kinemath.parse_bvh(exact)
    assert np.array_equal(back.values.view(np.uint64), m.values.view(np.uint64)), "round trip"
    gen = kinemath.parse_bvh(generated(mb))
    gen_bytes = format_bvh_bytes(gen)
    assert np.array_equal(kinemath.parse_bvh(gen_bytes).values.view(np.uint64), gen.values.view(np.uint64))
    six = format_bvh_bytes(m, decimals=6)
    fns = {
        "exact": lambda: format_bvh_bytes(m),
        "exact_random": lambda: format_bvh_bytes(gen),
        "decimals6": lambda: format_bvh_bytes(m, decimals=6),
    }
    rows = []
    t, cpu = timeit_cpu(fns, repeats)
    for key, label, n in (("exact", "tiled walk60, shortest", len(exact)),
                          ("exact_random", "random values, shortest", len(gen_bytes)),
                          ("decimals6", "tiled walk60, decimals=6", len(six))):
        rows.append(dict(label=f"{label} ({n / 1e6:.1f} MB)", mb_s=n / 1e6 / t[key], cpu=n / 1e6 / cpu[key]))
    try:
        import bvhio
    except ImportError:
        return rows
    small = Path(tmp) / "write_small.bvh"
    small.write_bytes(tiled(DATA / "GAMES-105_lab1_walk60.bvh", 1.0))
    container = bvhio.readAsBvh(str(small))
    ms = kinemath.read_bvh(small)
    out = Path(tmp) / "bvhio_out.bvh"
    t = timeit_group({
        "kinemath": lambda: format_bvh_bytes(ms, decimals=6),
        "bvhio": lambda: bvhio.writeBvh(str(out), container, 6),
    }, max(3, repeats // 2), min_sample=0.05)
    n_k = len(format_bvh_bytes(ms, decimals=6)) / 1e6
    n_b = out.stat().st_size / 1e6
    rows.append(dict(label="1 MB clip, 6 decimals: kinemath", mb_s=n_k / t["kinemath"]))
    rows.append(dict(label="1 MB clip, 6 decimals: bvhio.writeBvh", mb_s=n_b / t["bvhio"],
                     ratio=(n_k / t["kinemath"]) / (n_b / t["bvhio"])))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke run")
    ap.add_argument("--tile-mb", type=float, default=None, help="size of the tiled files (MB)")
    args = ap.parse_args(argv)
    repeats = 3 if args.quick else 7
    tile_mb = args.tile_mb or (8.0 if args.quick else 40.0)
    print(f"kinemath {kinemath.__version__}, {os.cpu_count()} logical CPUs{' (quick)' if args.quick else ''}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        files = [("shipped", p.name, p) for p in sorted(DATA.glob("*.bvh"))]
        shipped = {p.name for p in DATA.glob("*.bvh")}
        if EXTRA.is_dir():
            files += [("real", p.name, p) for p in sorted(EXTRA.glob("*.bvh")) if p.name not in shipped]
        for name in TILE_SOURCES:
            p = tmp / f"tiled_{name}"
            p.write_bytes(tiled(DATA / name, tile_mb))
            files.append(("tiled", p.name, p))
        p = tmp / "tiled_1mb.bvh"
        p.write_bytes(tiled(DATA / TILE_SOURCES[0], 1.0))
        files.append(("tiled", p.name, p))
        p = tmp / "generated_shortest.bvh"
        p.write_bytes(generated(tile_mb / 2))
        files.append(("generated", p.name, p))

        rows = bench_read(files, repeats)
        names = [n for n in ("bvh", "bvhio") if any(n in r for r in rows)]
        print()
        print(f"BVH reading, MB/s (median of {repeats} round-robin samples); km/x = kinemath MB/s over x's")
        print("  (km CPU: kinemath's MB per CPU-second, all threads summed)")
        hdr = f"  {'kind':<10}{'file':<44}{'MB':>7}{'kinemath':>10}{'km CPU':>8}" + "".join(
            f"{n:>9}{'km/' + n:>10}" for n in names)
        print(hdr)
        print("  " + "-" * (len(hdr) - 2))
        for r in rows:
            line = f"  {r['kind']:<10}{r['label'][:43]:<44}{r['mb']:7.2f}{r['kinemath']:10.0f}{r['cpu']:8.0f}"
            for n in names:
                line += f"{r[n]:9.2f}{r['kinemath'] / r[n]:9.0f}x" if n in r else f"{'-':>9}{'-':>10}"
            print(line)
        real_big = [r["kinemath"] for r in rows if r["kind"] in ("shipped", "real") and r["mb"] > 1.0]
        tiled_big = {r["label"]: r["kinemath"] for r in rows if r["kind"] == "tiled" and r["mb"] > 2.0}
        print()
        print("BVH writing, MB/s of output")
        wrows = bench_write(repeats, tmp, tile_mb / 2)
        for r in wrows:
            extra = f"   kinemath/bvhio {r['ratio']:.0f}x" if "ratio" in r else ""
            extra += f"   ({r['cpu']:.0f} MB per CPU-second)" if "cpu" in r else ""
            print(f"  {r['label']:<52}{r['mb_s']:10.0f}{extra}")
    print()
    print("Targets")
    if real_big:
        med = statistics.median(real_big)
        print(f"  read, real files over 1 MB, median >= {TARGETS['read_real_over_1mb_median']:g} MB/s"
              f"   {med:8.0f}  ({len(real_big)} files)  {'MET' if med >= TARGETS['read_real_over_1mb_median'] else 'NOT MET'}")
    else:
        print("  read, real files over 1 MB: none present (set KINEMATH_BVH_DIR)")
    # the target's file is the benchmark file of bench/fk_bvh.py: the walk clip tiled
    walk = tiled_big[f"tiled_{TILE_SOURCES[0]}"]
    print(f"  read, tiled walk clip (fk_bvh.py's file) >= {TARGETS['read_tiled']:g} MB/s {walk:8.0f}  "
          f"{'MET' if walk >= TARGETS['read_tiled'] else 'NOT MET'}")
    others = [v for k, v in tiled_big.items() if k != f"tiled_{TILE_SOURCES[0]}"]
    print(f"  read, the other tiled files (shorter numbers), median     {statistics.median(others):8.0f}  (no target)")
    w = wrows[0]["mb_s"]
    print(f"  write, shortest round-trip, >= {TARGETS['write']:g} MB/s          {w:8.0f}  "
          f"{'MET' if w >= TARGETS['write'] else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
