"""Time the renders of ``kinemath bvh render`` and the whole ``kinemath demo``.

* ``kinemath demo`` into a temporary directory, as a fresh process (what ``make demo``
  runs after the build), with the time of each step it prints;
* ``kinemath bvh render`` of a 1,000-frame clip to GIF (1,000 frames at 30 fps,
  320x320), to MP4 (when an ffmpeg encoder is installed) and to a PNG contact sheet.
  The clip is the GAMES-105 walk resampled to 30 fps and repeated up to 1,000 frames.

Each command runs once in its own process (start-up and imports included, as a
user sees it), and the sizes of the files written are printed. There is no peer to
compare with: matplotlib's own ``FuncAnimation`` + ``PillowWriter`` on a 3D axes is
printed for scale, on 100 frames.

Run: ``.venv/bin/python bench/render.py``
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import kinemath
from kinemath import Motion


def _kinemath() -> list[str]:
    script = Path(sys.executable).with_name("kinemath")
    return [str(script)] if script.exists() else [sys.executable, "-m", "kinemath.cli"]


def _run(argv: list[str], cwd: str) -> tuple[float, str]:
    start = time.perf_counter()
    done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, check=True)
    return time.perf_counter() - start, done.stdout


def _size(path: Path) -> str:
    return f"{path.stat().st_size / 1024:,.0f} KiB"


def _matplotlib_reference(out: Path, frames: int = 100) -> float:
    """FuncAnimation over a 3D axes, the bones as one Line3DCollection, PillowWriter."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    motion = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
    positions, _ = motion.fk()
    parents = motion.skeleton.parents
    child = [j for j in range(len(parents)) if parents[j] >= 0]
    start = time.perf_counter()
    fig = Figure(figsize=(3.2, 3.2), dpi=100)
    ax = fig.add_subplot(projection="3d")
    lines = Line3DCollection([], linewidths=2)
    ax.add_collection3d(lines, autolim=False)
    ax.set_xlim(-1, 1)
    ax.set_ylim(0, 5)
    ax.set_zlim(0, 2)

    def update(k):
        p = positions[k % len(positions)][:, [0, 2, 1]]
        lines.set_segments([[p[parents[c]], p[c]] for c in child])
        return [lines]

    FuncAnimation(fig, update, frames=frames).save(out, writer=PillowWriter(fps=30))
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        seconds, out = _run([*_kinemath(), "demo", "--out", str(work / "demo")], tmp)
        print(f"kinemath demo: {seconds:.2f} s (process)")
        steps = out[out.index("Time per step"):].splitlines()[1:]
        for line in steps:
            print("   ", line.strip())
        for p in sorted((work / "demo").iterdir()):
            print(f"    {p.name:<36} {_size(p):>10}")
        walk = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")).resample(30)
        clip = Motion.concatenate([walk] * (1000 // len(walk) + 1))[:1000]
        bvh = work / "walk1000.bvh"
        clip.write_bvh(bvh)
        print(f"bvh render of {len(clip)} frames at {clip.fps:g} fps:")
        outputs = ["walk1000.gif", "walk1000.png"]
        from kinemath.plot import mp4_encoder

        if mp4_encoder() is not None:
            outputs.insert(1, "walk1000.mp4")
        else:
            print("    (.mp4 skipped: no ffmpeg encoder; pip install imageio-ffmpeg)")
        for name in outputs:
            seconds, out = _run([*_kinemath(), "bvh", "render", str(bvh), "-o", str(work / name), "-q"], tmp)
            print(f"    {name:<16} {seconds:6.2f} s  {_size(work / name):>10}  ({out.strip()})")
        reference = _matplotlib_reference(work / "mpl.gif")
        print(f"matplotlib FuncAnimation + PillowWriter, 3D axes, 100 frames: {reference:.2f} s "
              f"({reference * 10:.1f} s per 1,000 frames), {_size(work / 'mpl.gif')}")
    print(f"(machine load average now: {', '.join(f'{x:.1f}' for x in os.getloadavg())})")


if __name__ == "__main__":
    main()
