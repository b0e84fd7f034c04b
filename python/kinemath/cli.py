"""The ``kinemath`` command line.

::

    kinemath demo [--out DIR]                      rotations, then the sample walk clip
    kinemath convert --from euler:ZXY --degrees 10 20 30 --to quat
    kinemath bvh info FILE                         hierarchy, frames, fps, bounding box
    kinemath bvh fk FILE -o OUT.npz|OUT.csv        global joint positions
    kinemath bvh resample FILE --fps 30 -o OUT.bvh
    kinemath bvh reorder FILE --order ZXY -o OUT.bvh
    kinemath bvh plot FILE -o OUT.png [--frames 0,50,100 | --every N] [--up y]
    kinemath bvh render FILE -o OUT.gif|OUT.mp4|OUT.png [--range 0:500] [--fps 30] [--size 320x240]
                                   [--camera follow|fixed] [--azim -60] [--elev 15] [--labels]
    kinemath bvh view FILE [FILE...] -o OUT.html [--layout overlay|side] [--serve [--port N]]

Errors in the input (a missing or malformed file, a bad option value) print
``kinemath: error: ...`` to stderr and exit with status 2; ``main`` returns the exit
status instead of raising.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
import warnings

import numpy as np

from kinemath import Rotation
from kinemath._files import check_suffix
from kinemath.bvh import BvhError, read_bvh, sample_bvh
from kinemath.plot import guess_units
from kinemath.plot._animate import frame_size
from kinemath.plot._base import _matplotlib

_REPRESENTATIONS = ("quat (x y z w), quat:wxyz, matrix (9 numbers, row-major), rotvec, mrp, "
                    "euler:SEQ (e.g. euler:XYZ, euler:zyx)")
_DEMO_CLIP = "GAMES-105_lab1_walk60.bvh"
_FK_FORMATS = (".npz", ".csv")
_DPI = 100
USAGE_ERROR = 2


class _Parser(argparse.ArgumentParser):
    """argparse with the ``kinemath: error:`` prefix used by every error message."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(USAGE_ERROR, f"kinemath: error: {message}\n(see '{self.prog} --help')\n")


def _fmt(a) -> str:
    return np.array2string(np.asarray(a, dtype=float), precision=6, suppress_small=True, floatmode="fixed", sign=" ")


# --------------------------------------------------------------------- helpers


def _progress_bar(args, total: int | None, unit: str, bar_format: str, **options):
    """A tqdm bar on stderr, or ``None`` with ``--quiet``, when stderr is not a
    terminal, or when tqdm is not installed."""
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, file=sys.stderr, leave=False, unit=unit, bar_format=bar_format, **options)


class _Stages:
    """A progress bar over the stages of a command (see :func:`_progress_bar`).

    ``with _Stages(args, 3) as step: step("read"); ...; step("write"); ...``
    """

    def __init__(self, args, total: int):
        self._started = False
        self._bar = _progress_bar(args, total, "step", "{desc:<10} {bar} {n_fmt}/{total_fmt} [{elapsed}]")

    def __enter__(self):
        return self.step

    def step(self, name: str) -> None:
        if self._bar is not None:
            if self._started:
                self._bar.update(1)
            self._bar.set_description_str(name)
            self._started = True

    def __exit__(self, exc_type, *_):
        if self._bar is not None:
            if exc_type is None:
                self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()


def _read(args):
    return read_bvh(args.file, accept_frame_count_mismatch=args.accept_frame_count_mismatch)


def _write_bvh(motion, args) -> None:
    motion.write_bvh(args.output, decimals=args.decimals)
    print(f"wrote {args.output}: {len(motion)} frames at {motion.fps:.6g} fps")


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _positive_float(text: str) -> float:
    value = _number(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def _integer(minimum: int):
    """An argparse type: a whole number at least ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {text!r}")
        return value

    return parse


def _euler_order(text: str) -> str:
    if sorted(text) != ["X", "Y", "Z"]:
        raise argparse.ArgumentTypeError(
            f"must be a permutation of XYZ such as ZXY (uppercase: BVH rotation channels are intrinsic), got {text!r}"
        )
    return text


def _finite_float(text: str) -> float:
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _frame_range(text: str) -> tuple[int, int | None]:
    """``START:STOP`` (either may be left out) as ``(start, stop or None)``."""
    first, colon, last = text.partition(":")
    try:
        if not colon:
            raise ValueError
        start = int(first) if first.strip() else 0
        stop = int(last) if last.strip() else None
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected START:STOP frame numbers like 100:400, 100: or :400 (STOP excluded), got {text!r}") from None
    if start < 0 or (stop is not None and stop <= start):
        raise argparse.ArgumentTypeError(f"expected 0 <= START < STOP, got {text!r}")
    return start, stop


def _frame_size(text: str) -> tuple[int, int]:
    """``WxH`` or ``W`` (a square) in pixels."""
    w, _, h = text.lower().partition("x")
    try:
        size = (int(w), int(h or w))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels like 320x240, got {text!r}") from None
    try:
        return frame_size(size)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _frame_list(text: str) -> list[int]:
    try:
        frames = [int(f) for f in text.split(",") if f.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated frame numbers like 0,50,100, got {text!r}") from None
    if not frames:
        raise argparse.ArgumentTypeError("expected at least one frame number")
    return frames


# ------------------------------------------------------------------ bvh info


def _tree_glyphs() -> tuple[str, str, str, str]:
    """(branch, last branch, continuation, blank), in Unicode when stdout can show it."""
    glyphs = ("├── ", "└── ", "│   ", "    ")
    try:
        "".join(glyphs).encode(sys.stdout.encoding or "ascii")
    except (UnicodeEncodeError, LookupError):
        glyphs = ("|-- ", "`-- ", "|   ", "    ")
    return glyphs


def _joint_label(skeleton, j: int) -> str:
    if skeleton.end_site[j]:
        return f"{skeleton.names[j]}  (end site)"
    channels = skeleton.channels[j]
    if not channels:
        return f"{skeleton.names[j]}  [no channels]"
    short = " ".join(c[0] + c[1:4] for c in channels)  # Xposition -> Xpos, Zrotation -> Zrot
    order = skeleton.rotation_order(j)
    return f"{skeleton.names[j]}  [{short}]" + (f"  order {order}" if order else "")


def _hierarchy_lines(skeleton) -> list[str]:
    """The joint tree, one joint per line."""
    branch, last, more, blank = _tree_glyphs()
    children = [[] for _ in range(len(skeleton))]
    for j, p in enumerate(skeleton.parents):
        if p >= 0:
            children[p].append(j)
    lines = []
    # (joint, text before its name, indentation of its children's lines)
    stack = [(int(r), "", "") for r in reversed(np.flatnonzero(skeleton.parents < 0))]
    while stack:
        j, lead, indent = stack.pop()
        lines.append(lead + _joint_label(skeleton, j))
        kids = children[j]
        for n in reversed(range(len(kids))):
            final = n == len(kids) - 1
            stack.append((kids[n], indent + (last if final else branch), indent + (blank if final else more)))
    return lines


def _info_lines(path: str, motion, positions) -> list[str]:
    sk = motion.skeleton
    n_end = int(sk.end_site.sum())
    n_channels = sum(len(c) for c in sk.channels)
    flat = positions.reshape(-1, 3)
    lo, hi = np.nanmin(flat, axis=0), np.nanmax(flat, axis=0)
    return [
        f"file:      {path}",
        f"joints:    {len(sk) - n_end} + {n_end} end sites ({len(sk)} in the FK arrays), {n_channels} channels",
        f"frames:    {len(motion)} at {motion.fps:.6g} fps (frame time {motion.frame_time:.6g} s), "
        f"duration {motion.duration:.6g} s",
        "bounding box of the FK positions over the clip (x, y, z):",
        f"  min   {_fmt(lo)}",
        f"  max   {_fmt(hi)}",
        f"  size  {_fmt(hi - lo)}",
        "hierarchy:",
        *("  " + line for line in _hierarchy_lines(sk)),
    ]


def _bvh_info(args) -> int:
    with _Stages(args, 2) as step:
        step("read")
        motion = _read(args)
        step("fk")
        positions, _ = motion.fk()
    print("\n".join(_info_lines(args.file, motion, positions)))
    return 0


# ------------------------------------------------------------ bvh fk / edits


def _write_fk_csv(path: str, names, positions) -> None:
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["frame", "joint", "x", "y", "z"])
        for frame, pose in enumerate(positions):
            out.writerows([frame, name, *p] for name, p in zip(names, pose.tolist()))


def _bvh_fk(args) -> int:
    ext = check_suffix(args.output, _FK_FORMATS)
    with _Stages(args, 3) as step:
        step("read")
        motion = _read(args)
        step("fk")
        positions, rotations = motion.fk()
        step("write")
        sk = motion.skeleton
        if ext == ".npz":
            np.savez(args.output, positions=positions, rotations=rotations.as_quat(), names=np.array(sk.names),
                     parents=sk.parents, frame_time=np.float64(motion.frame_time))
        else:
            _write_fk_csv(args.output, sk.names, positions)
    print(f"wrote {args.output}: positions of {len(sk)} joints over {len(motion)} frames")
    return 0


def _bvh_edit(args, stage: str, edit) -> int:
    """Read, edit (``edit(motion) -> Motion``), write: the shape of every BVH-to-BVH command."""
    with _Stages(args, 3) as step:
        step("read")
        motion = _read(args)
        step(stage)
        out = edit(motion)
        step("write")
        _write_bvh(out, args)
    return 0


def _bvh_resample(args) -> int:
    return _bvh_edit(args, "resample", lambda m: m.resample(args.fps))


def _bvh_reorder(args) -> int:
    return _bvh_edit(args, "reorder", lambda m: m.reorder(args.order))


# ------------------------------------------------------------------ bvh plot


def _figure(motion, title: str, frames=None, up: str = "y", units: str | None = None):
    from kinemath.plot import plot_motion

    return plot_motion(motion, frames=frames, up=up, units=units, title=f"{title}: {motion!r}")


def _plot_format(path: str) -> None:
    _matplotlib()
    from matplotlib.backend_bases import FigureCanvasBase

    check_suffix(path, ["." + e for e in FigureCanvasBase.get_supported_filetypes()])


def _bvh_plot(args) -> int:
    _plot_format(args.output)
    with _Stages(args, 3) as step:
        step("read")
        motion = _read(args)
        frames = args.frames if args.every is None else list(range(0, len(motion), args.every))
        step("draw")
        fig = _figure(motion, os.path.basename(args.file), frames=frames, up=args.up, units=args.units)
        step("save")
        fig.savefig(args.output, dpi=_DPI)
    print(f"wrote {args.output}")
    return 0


# ---------------------------------------------------------------- bvh render


def _bvh_render(args) -> int:
    from kinemath.plot import RENDER_FORMATS, mp4_encoder, render
    from kinemath.plot._animate import MP4_HINT

    ext = check_suffix(args.output, RENDER_FORMATS)
    _matplotlib()
    if ext == ".mp4" and mp4_encoder() is None:
        raise ImportError(MP4_HINT)
    motion = _read(args)
    # every frame redraws the bar (a frame takes milliseconds, the bar microseconds)
    bar = _progress_bar(args, None, "frame", "render {bar} {n_fmt}/{total_fmt} frames [{elapsed}<{remaining}]",
                        mininterval=0, miniters=1)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.total = total
            bar.update(done - bar.n)

    start, stop = args.range
    try:
        info = render(motion, args.output, start=start, stop=stop, fps=args.fps, size=args.size, camera=args.camera,
                      azim=args.azim, elev=args.elev, labels=args.labels, up=args.up, tiles=args.tiles,
                      progress=progress)
    finally:
        if bar is not None:
            bar.close()
    print(f"wrote {info.describe()}")
    return 0


# ------------------------------------------------------------------ bvh view


def _bvh_view(args) -> int:
    """Read every FILE, make the viewer page, write it (atomically) and/or serve it."""
    from kinemath import viewer

    if args.output is None and not args.serve:
        raise ValueError("bvh view: give -o OUT.html, --serve, or both")
    if args.output is not None:
        viewer.check_suffix(args.output)
    with _Stages(args, 3) as step:
        step("read")
        motions = [read_bvh(f, accept_frame_count_mismatch=args.accept_frame_count_mismatch) for f in args.files]
        step("fk")
        view = viewer.View(motions, labels=[os.path.basename(f) for f in args.files], layout=args.layout,
                           title=args.title, up=args.up, step=args.step)
        step("write")
        if args.output is not None:
            view.save(args.output)
    if args.output is not None:
        frames = ", ".join(str(len(m)) for m in motions)
        print(f"wrote {args.output}: {len(motions)} clip(s) of {frames} frames, {len(view.html) / 1e6:.2f} MB")
    if args.serve:
        viewer.serve(view.html, port=args.port, announce=lambda line: print(line, flush=True))
    return 0


# ----------------------------------------------------------------- convert


# name -> (how many numbers, or None for an Euler sequence's length; reader; writer)
_CODECS = {
    "quat": (4, lambda v, wxyz, deg: Rotation.from_quat(v, scalar_first=wxyz),
             lambda r, wxyz, deg: r.as_quat(scalar_first=wxyz)),
    "matrix": (9, lambda v, _, deg: Rotation.from_matrix(v.reshape(3, 3)), lambda r, _, deg: r.as_matrix()),
    "rotvec": (3, lambda v, _, deg: Rotation.from_rotvec(v, degrees=deg), lambda r, _, deg: r.as_rotvec(degrees=deg)),
    "mrp": (3, lambda v, _, deg: Rotation.from_mrp(v), lambda r, _, deg: r.as_mrp()),
    "euler": (None, lambda v, seq, deg: Rotation.from_euler(seq, v, degrees=deg),
              lambda r, seq, deg: r.as_euler(seq, degrees=deg)),
}


def _representation(kind: str, output: bool = False):
    """``(name, argument, count)`` of a representation such as ``euler:ZXY`` or ``quat:wxyz``."""
    name, _, arg = kind.partition(":")
    if name not in _CODECS:
        raise ValueError(f"unknown representation {kind!r}; expected one of {_REPRESENTATIONS}")
    if name == "quat":
        if arg not in ("", "xyzw", "wxyz"):
            raise ValueError(f"unknown quaternion order {arg!r} in {kind!r}; use quat (x y z w) or quat:wxyz")
        return name, arg == "wxyz", 4
    if name == "euler":
        if not arg:
            raise ValueError("euler needs a sequence, e.g. euler:XYZ (intrinsic) or euler:xyz (extrinsic)")
        Rotation.from_euler(arg, np.zeros(len(arg)))  # checks the sequence
        if output and len(arg) != 3:
            raise ValueError(f"euler output needs a sequence of 3 axes, got {arg!r}")
        return name, arg, len(arg)
    if arg:
        raise ValueError(f"{name} takes no ':{arg}' qualifier")
    return name, None, _CODECS[name][0]


def _read_rotation(kind: str, numbers: list[float], degrees: bool) -> Rotation:
    name, arg, count = _representation(kind)
    values = np.asarray(numbers, dtype=float)
    if values.size != count:
        raise ValueError(f"needs {count} numbers, got {values.size}")
    return _CODECS[name][1](values, arg, degrees)


def _convert(args) -> int:
    try:
        r = _read_rotation(args.source, args.values, args.degrees)
    except ValueError as e:
        raise ValueError(f"--from {args.source}: {e}") from None
    try:
        name, arg, _ = _representation(args.target, output=True)
    except ValueError as e:
        raise ValueError(f"--to {args.target}: {e}") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = _CODECS[name][2](r, arg, args.degrees)
    for w in caught:
        print(f"kinemath: warning: {w.message}", file=sys.stderr)
    print(_fmt(out))
    return 0


# -------------------------------------------------------------------- demo


class _Demo:
    """What the demo's steps share: the output directory, the clip and what was written."""

    def __init__(self, out_dir: str):
        self.out = out_dir
        self.path = sample_bvh(_DEMO_CLIP)
        self.stem = os.path.splitext(_DEMO_CLIP)[0]
        self.motion = self.resampled = None
        self.written: list[str] = []
        self.pending: list[str] = []  # the files of the step that runs
        self.notes: list[str] = []

    def file(self, name: str) -> str:
        """A path in the output directory (created on first use); listed at the end
        when the step that asked for it succeeds."""
        os.makedirs(self.out, exist_ok=True)
        path = os.path.join(self.out, name)
        self.pending.append(path)
        return path


def _demo_rotations(_: _Demo) -> None:
    r = Rotation.from_euler("ZYX", [30, 45, 60], degrees=True)
    print("One rotation, four representations")
    print("  intrinsic Euler ZYX (deg):", _fmt([30, 45, 60]))
    print("  quaternion [x y z w]:     ", _fmt(r.as_quat()))
    print("  rotation vector (rad):    ", _fmt(r.as_rotvec()))
    print("  angle (deg):              ", _fmt(np.degrees(r.magnitude())))
    print("  rotation matrix:")
    for row in r.as_matrix():
        print("     ", _fmt(row))
    print()
    print("The same rotation in other Euler conventions (deg)")
    for seq in ("XYZ", "ZXY", "ZYX", "xyz", "zyx", "ZXZ", "yxy"):
        kind = "intrinsic" if seq.isupper() else "extrinsic"
        print(f"  {seq} ({kind}): {_fmt(r.as_euler(seq, degrees=True))}")
    print()
    print("Gimbal lock: middle angle of XYZ at 90 deg")
    locked = Rotation.from_euler("XYZ", [20, 90, 35], degrees=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        angles = locked.as_euler("XYZ", degrees=True)
    for w in caught:
        print("  warning:", w.message)
    print("  input angles (deg):     ", _fmt([20, 90, 35]))
    print("  recovered angles (deg): ", _fmt(angles))
    same = Rotation.from_euler("XYZ", angles, degrees=True).approx_equal(locked, atol=1e-12)
    print("  same rotation:          ", bool(np.all(same)))
    print()


def _demo_clip(demo: _Demo) -> None:
    motion = demo.motion = read_bvh(demo.path)
    positions, rotations = motion.fk()
    print(f"The sample clip {_DEMO_CLIP} (kinemath bvh info)")
    print("\n".join("  " + line for line in _info_lines(demo.path, motion, positions)))
    print()
    root = positions[:, 0]
    travelled = np.linalg.norm(np.diff(root[:, [0, 2]], axis=0), axis=1).sum()  # the clip is y-up
    units = guess_units(motion.skeleton)
    print("Forward kinematics")
    print(f"  positions {positions.shape} (frames, joints, xyz), rotations {rotations.shape}")
    print(f"  root from {_fmt(root[0])} to {_fmt(root[-1])}: {travelled:.3f} {units} along the floor, "
          f"{travelled / motion.duration:.3f} {units}/s")
    print()


def _demo_resample(demo: _Demo) -> None:
    motion = demo.motion
    resampled = demo.resampled = motion.resample(30)
    print(f"Resampled to 30 fps: {len(resampled)} frames (from {len(motion)}), duration {resampled.duration:.6g} s")
    print()
    resampled.write_bvh(demo.file(f"{demo.stem}_30fps.bvh"), decimals=6)


def _demo_stills(demo: _Demo) -> None:
    for m, name in ((demo.motion, demo.stem), (demo.resampled, f"{demo.stem}_30fps")):
        fig = _figure(m, name)
        fig.savefig(demo.file(f"{name}.png"), dpi=_DPI)


def _demo_interpolation(demo: _Demo) -> None:
    from kinemath.plot import plot_interpolation_comparison

    plot_interpolation_comparison().savefig(demo.file("interpolation_methods.png"), dpi=_DPI)


def _demo_gimbal(demo: _Demo) -> None:
    from kinemath.plot import plot_gimbal_lock

    plot_gimbal_lock("XYZ").savefig(demo.file("gimbal_lock.png"), dpi=_DPI)


def _demo_gif(demo: _Demo) -> None:
    from kinemath.plot import render

    info = render(demo.motion, demo.file("motion.gif"))
    demo.notes.append(info.describe())


def _demo_viewer(demo: _Demo) -> None:
    from kinemath import viewer

    view = viewer.View([demo.motion], labels=[demo.stem])
    view.save(demo.file("viewer.html"))
    demo.notes.append(f"viewer.html: {len(view.html) / 1e6:.2f} MB, opens offline in a browser")


# The demo, step by step: (name, function of the shared _Demo). Each step's time is
# printed at the end; a step that writes a file names it with demo.file(...).
_DEMO_STEPS = (
    ("rotations", _demo_rotations),
    ("read + FK", _demo_clip),
    ("resample", _demo_resample),
    ("stills", _demo_stills),
    ("interpolation figure", _demo_interpolation),
    ("gimbal lock figure", _demo_gimbal),
    ("motion.gif", _demo_gif),
    ("viewer.html", _demo_viewer),
)


def _demo(args) -> int:
    demo = _Demo(args.out)
    times = []
    for name, run in _DEMO_STEPS:
        start = time.perf_counter()
        try:
            run(demo)
            demo.written += demo.pending
        except ImportError as e:  # matplotlib (or Pillow) missing: the pictures are left out
            print(f"  (no {name}: {e})")
        demo.pending = []
        times.append((name, time.perf_counter() - start))
    print(f"Wrote into {demo.out}:")
    for p in demo.written:
        print(f"  {p}")
    for note in demo.notes:
        print(f"  ({note})")
    print()
    print("Time per step")
    width = max(len(name) for name, _ in times)
    for name, seconds in times:
        print(f"  {name:<{width}}  {seconds:6.2f} s")
    print(f"  {'total':<{width}}  {sum(s for _, s in times):6.2f} s")
    return 0


# ------------------------------------------------------------------ parser


def _bvh_parsers(sub) -> None:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("file", metavar="FILE", help="a BVH motion file")
    common.add_argument("--accept-frame-count-mismatch", action="store_true",
                        help="read the frame rows present even when they disagree with 'Frames:'")
    common.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    output = argparse.ArgumentParser(add_help=False)
    output.add_argument("--decimals", type=_integer(0), default=None, metavar="N",
                        help="write numbers with N decimals (default: exact, shortest round-trip form)")

    def command(name, func, help, description, parents=(common,)):
        p = sub.add_parser(name, help=help, description=description, parents=list(parents))
        p.set_defaults(func=func)
        return p

    command("info", _bvh_info, "joint hierarchy, frames, fps, duration, bounding box",
            "Print the joint tree with each joint's channels and rotation order, the frame count, "
            "fps and duration, and the bounding box of the forward-kinematics positions over the clip.")
    p = command("fk", _bvh_fk, "global joint positions by forward kinematics (.npz or .csv)",
                "Write the global position of every joint (end sites included) in every frame. "
                ".npz: arrays positions (F, J, 3), rotations (F, J, 4 quaternions x y z w), names, "
                "parents, frame_time. .csv: one row per frame and joint with the header frame,joint,x,y,z.")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output file, .npz or .csv")
    p = command("resample", _bvh_resample, "change the frame rate (slerp rotations, lerp positions)",
                "Resample the clip at a new frame rate over the same duration: rotations by slerp, "
                "positions by linear interpolation.", parents=(common, output))
    p.add_argument("--fps", type=_positive_float, required=True, help="the new frame rate, e.g. 30")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output BVH file")
    p = command("reorder", _bvh_reorder, "rewrite every rotation in another Euler order",
                "Rewrite every joint's rotation channels in one intrinsic Euler order; the poses are "
                "unchanged.", parents=(common, output))
    p.add_argument("--order", type=_euler_order, required=True, help="the new rotation order, e.g. ZXY")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output BVH file")
    p = command("plot", _bvh_plot, "picture of the skeleton at several frames and the root trajectory",
                "Draw the skeleton as a stick figure at several frames (coloured by time) in 3D, and the "
                "root trajectory seen from above. Needs matplotlib (pip install 'kinemath[plot]').")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="picture file, e.g. .png, .svg, .pdf")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--frames", type=_frame_list, metavar="F,F,...",
                       help="frame numbers to draw, e.g. 0,50,100 (default: six evenly spaced)")
    which.add_argument("--every", type=_integer(1), metavar="N", help="draw every N-th frame from frame 0")
    p.add_argument("--up", choices=("x", "y", "z"), default="y", help="the vertical axis (default: y)")
    p.add_argument("--units", default=None, help="length unit for the axis labels (default: guessed from the size)")
    p = command("render", _bvh_render, "animate the skeleton in 3D: .gif, .mp4 or a .png contact sheet",
                "Draw the skeleton in 3D on a ground grid, the up axis upright, frame by frame, and write an "
                "animated GIF, an MP4 video (needs ffmpeg: pip install imageio-ffmpeg) or a PNG contact sheet "
                "of --tiles frames. Needs matplotlib (pip install 'kinemath[plot]').")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output file: .gif, .mp4 or .png")
    p.add_argument("--range", type=_frame_range, default=(0, None), metavar="START:STOP",
                   help="clip frames START to STOP, STOP excluded (default: all)")
    p.add_argument("--fps", type=_positive_float, default=None,
                   help="frame rate of the GIF or MP4 (default: the clip's; for a GIF decimated to at most 50)")
    p.add_argument("--size", type=_frame_size, default=(320, 320), metavar="WxH",
                   help="frame (contact sheet: tile) size in pixels (default: 320x320)")
    p.add_argument("--camera", choices=("follow", "fixed"), default="follow",
                   help="follow the character (default) or stay fixed on its whole path")
    p.add_argument("--azim", type=_finite_float, default=-60.0, help="camera azimuth in degrees (default: -60)")
    p.add_argument("--elev", type=_finite_float, default=15.0, help="camera elevation in degrees (default: 15)")
    p.add_argument("--labels", action="store_true", help="write the joint names")
    p.add_argument("--up", choices=("x", "y", "z"), default=None,
                   help="the vertical axis (default: guessed, the axis along which the body is longest)")
    p.add_argument("--tiles", type=_integer(1), default=12, metavar="N",
                   help="frames on a .png contact sheet, spread over the range (default: 12)")
    p = command("view", _bvh_view, "a web page that plays the clips (three.js, no network needed)",
                "Write a self-contained HTML page that plays the clips in a browser: play/pause, frame "
                "slider, speed, loop, orbit/pan/zoom camera, ground grid, joint names on hover. Several "
                "FILEs play together, overlaid in different colours or side by side. --serve serves the "
                "page on this machine (http://127.0.0.1:PORT/) until Ctrl-C.", parents=())
    p.add_argument("files", nargs="+", metavar="FILE", help="one or more BVH motion files")
    p.add_argument("-o", "--output", metavar="OUT.html", help="the page to write (.html or .htm)")
    p.add_argument("--layout", choices=("overlay", "side"), default="overlay",
                   help="several clips in one place or side by side (default: overlay)")
    p.add_argument("--up", choices=("x", "y", "z"), default="y", help="the vertical axis (default: y)")
    p.add_argument("--title", default=None, help="the page title (default: the file names)")
    p.add_argument("--step", type=_integer(1), default=1, metavar="N", help="keep every N-th frame (default: 1)")
    p.add_argument("--serve", action="store_true", help="serve the page on localhost until Ctrl-C")
    p.add_argument("--port", type=_integer(0), default=8000, help="port for --serve (default: 8000; 0: any free)")
    p.add_argument("--accept-frame-count-mismatch", action="store_true",
                   help="read the frame rows present even when they disagree with 'Frames:'")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="kinemath", description="Rotations, rigid transforms and motion for character animation.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    d = sub.add_parser("demo", help="a tour: rotations, then the bundled sample walk clip",
                       description="Show one rotation in every representation, then read the bundled "
                       f"sample clip {_DEMO_CLIP}, print its summary, run forward kinematics, resample it "
                       "to 30 fps, and write into --out the resampled BVH, pictures of the clip, the "
                       "interpolation and gimbal-lock figures, the animated motion.gif and the browser viewer "
                       "viewer.html; then print the "
                       "time each step took.")
    d.add_argument("--out", default=os.path.join("out", "demo"), metavar="DIR",
                   help="output directory, created if needed (default: out/demo)")
    d.set_defaults(func=_demo)
    c = sub.add_parser("convert", help="convert one rotation between representations",
                       description=f"Representations: {_REPRESENTATIONS}. Angles in radians unless "
                       "--degrees. Example: kinemath convert --from euler:ZXY --degrees 10 20 30 --to quat")
    c.add_argument("--from", dest="source", required=True, metavar="REPR", help="input representation")
    c.add_argument("--to", dest="target", required=True, metavar="REPR", help="output representation")
    c.add_argument("--degrees", action="store_true", help="angles in degrees (euler, rotvec; input and output)")
    c.add_argument("values", nargs="+", type=float, help="the numbers of the input rotation")
    c.set_defaults(func=_convert)
    b = sub.add_parser("bvh", help="inspect, convert, edit and plot BVH motion files",
                       description="Work with BVH motion files. Run 'kinemath bvh COMMAND --help' for one command.")
    _bvh_parsers(b.add_subparsers(dest="bvh_command", required=True, metavar="COMMAND"))
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0, or 2 for bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, or a usage error already reported
        return e.code if isinstance(e.code, int) else 0
    try:
        return args.func(args)
    except BrokenPipeError:  # e.g. `kinemath bvh info FILE | head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as e:
        name = e.filename if e.filename is not None else ""
        _error(f"{name}: {e.strerror or e}" if name else str(e))
    except (BvhError, ValueError) as e:
        _error(str(e))
    except ImportError as e:  # an optional dependency (matplotlib)
        _error(str(e))
    except KeyboardInterrupt:
        return 130
    return USAGE_ERROR


def _error(message: str) -> None:
    print(f"kinemath: error: {message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
