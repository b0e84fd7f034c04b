"""Peak memory of kinemath on large inputs, each step in a fresh subprocess.

(a) 1e8 rotations: ``Rotation.from_quat`` of an ``(N, 4)`` array, then ``r * r``, then
``r.as_matrix()``. Target: each step's peak resident memory (above the interpreter's
own, input included) at most 1.2x the bytes of its input plus its output.
(b) Reading a ~100 MB BVH file (the frames of a sample clip repeated): target peak at
most 1.5x the file size plus the bytes of the motion values array (the row's budget
is that sum, its target ratio 1).

The peak is the kernel's high-water mark (``VmHWM``) minus the resident size of the
interpreter with numpy and kinemath loaded, the mark reset just after the input is
made by writing 5 to ``/proc/self/clear_refs``, so that temporaries of making the
input are not counted (where the reset is not allowed the table says so). Run one measurement at a time: 1e8 quaternions are 3.2 GB.

    python bench/memory.py [--n 100000000] [--bvh-mb 100]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

GB = 1e9


def _status(field: str) -> int:
    """A ``/proc/self/status`` field in bytes."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"{field} not in /proc/self/status")


def _reset_peak() -> bool:
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def _measure(step, base: int, inputs_bytes: int, output_bytes, run) -> dict:
    """Runs ``run()`` and reports the peak above ``base`` (the resident size before
    the input was made)."""
    reset = _reset_peak()
    result = run()
    peak = _status("VmHWM") - base
    return {"step": step, "peak": peak, "budget_bytes": inputs_bytes + output_bytes(result), "reset": reset}


def child(kind: str, n: int, path: str | None) -> dict:
    import numpy as np

    import kinemath
    from kinemath import Rotation

    base = _status("VmRSS")
    if kind == "bvh":
        size = os.path.getsize(path)
        out = _measure("read_bvh", base, int(1.5 * size), lambda m: m.values.nbytes, lambda: kinemath.read_bvh(path))
        out["ratio_target"] = 1.0
        return out
    quats = np.random.default_rng(0).random((n, 4), dtype=np.float64)
    quats += 0.1
    if kind == "from_quat":
        out = _measure("from_quat", base, quats.nbytes, lambda r: r.as_quat().nbytes, lambda: Rotation.from_quat(quats))
    else:
        r = Rotation.from_quat(quats)
        del quats
        qbytes = 32 * n
        if kind == "mul":
            out = _measure("r * r", base, qbytes, lambda p: 32 * n, lambda: r * r)
        else:
            out = _measure("as_matrix", base, qbytes, lambda m: m.nbytes, lambda: r.as_matrix())
    out["ratio_target"] = 1.2
    return out


def make_bvh(megabytes: float, directory: str) -> tuple[str, int]:
    """A BVH file of about ``megabytes`` MB: a sample clip's frames repeated."""
    import kinemath

    text = Path(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")).read_text()
    head, motion = text.split("MOTION", 1)
    lines = [ln for ln in motion.splitlines() if ln.strip()]
    frame_time = next(ln for ln in lines if ln.lower().startswith("frame time"))
    rows = lines[lines.index(frame_time) + 1 :]
    block = "\n".join(rows) + "\n"
    reps = max(1, int(megabytes * 1e6 / len(block)) + 1)
    path = os.path.join(directory, "tiled.bvh")
    with open(path, "w") as f:
        f.write(head + f"MOTION\nFrames: {reps * len(rows)}\n{frame_time}\n")
        for _ in range(reps):
            f.write(block)
    return path, reps * len(rows)


def _spawn(kind: str, n: int, path: str | None = None) -> dict:
    cmd = [sys.executable, __file__, "--child", kind, "--n", str(n)] + (["--path", path] if path else [])
    done = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=100_000_000)
    p.add_argument("--bvh-mb", type=float, default=100.0)
    p.add_argument("--child")
    p.add_argument("--path")
    a = p.parse_args()
    if a.child:
        print(json.dumps(child(a.child, a.n, a.path)))
        return
    rows = [_spawn(k, a.n) for k in ("from_quat", "mul", "as_matrix")]
    with tempfile.TemporaryDirectory() as d:
        path, frames = make_bvh(a.bvh_mb, d)
        bvh = _spawn("bvh", 0, path)
        bvh["step"] = f"read_bvh ({os.path.getsize(path) / 1e6:.0f} MB, {frames} frames)"
        rows.append(bvh)
    print(f"\nPeak memory (N = {a.n:,} rotations; input included, the interpreter's own excluded)")
    print(f"| {'step':<38} | {'peak GB':>8} | {'budget GB':>9} | {'ratio':>6} | {'target':>6} | result  |")
    print(f"|{'-' * 40}|{'-' * 10}|{'-' * 11}|{'-' * 8}|{'-' * 8}|---------|")
    for r in rows:
        ratio = r["peak"] / r["budget_bytes"]
        met = "MET" if ratio <= r["ratio_target"] else "NOT MET"
        print(f"| {r['step']:<38} | {r['peak'] / GB:8.2f} | {r['budget_bytes'] / GB:9.2f} | {ratio:6.2f} | "
              f"{r['ratio_target']:6.1f} | {met:<7} |")
    if not all(r["reset"] for r in rows):
        print("(peak not resettable here: the peaks include making the input)")


if __name__ == "__main__":
    main()
