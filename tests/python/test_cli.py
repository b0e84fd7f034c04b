"""The ``kinemath`` command line: every command on the bundled sample clips, checked
against the file text, an independent scipy forward kinematics, and scipy's rotation
conversions; user errors exit with status 2 and a message, never a traceback.
"""

from __future__ import annotations

import csv
import io
import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR

import kinemath
from kinemath import cli

from conftest import assert_same_rotation
from image_checks import assert_not_blank, differ, gif_frames, png_pixels

WALK = kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh")  # y-up, metres, XYZ channels, 60 fps
BVHIO = kinemath.sample_bvh("bvhio_example.bvh")  # ZXY channels, 2 frames
CLIPS = [kinemath.sample_bvh(n) for n in kinemath.sample_bvh_names()]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_FLOAT = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"


def run(capsys, *argv):
    """``(exit status, stdout, stderr)`` of ``kinemath argv``."""
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def numbers(text: str) -> np.ndarray:
    return np.array([float(x) for x in re.findall(_FLOAT, text)])


# ------------------------------------------------------------------------------------
# An independent reading of BVH text and forward kinematics with scipy
# ------------------------------------------------------------------------------------


def parse_bvh_text(path):
    """parents, offsets, channels, frame_time, values straight from the file's tokens."""
    tokens = Path(path).read_text().split()
    parents, offsets, channels, stack = [], [], [], []
    i = 1  # after HIERARCHY
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT", "End"):
            parents.append(stack[-1] if stack else -1)
            channels.append([])
            i += 2
        elif t == "{":
            stack.append(len(parents) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            offsets.append([float(x) for x in tokens[i + 1:i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            channels[-1] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        else:
            raise AssertionError(f"unexpected token {t!r}")
    assert tokens[i + 1] == "Frames:" and tokens[i + 3:i + 5] == ["Frame", "Time:"]
    frames, frame_time = int(tokens[i + 2]), float(tokens[i + 5])
    values = np.array([float(x) for x in tokens[i + 6:]]).reshape(frames, -1)
    return parents, np.array(offsets), channels, frame_time, values


def scipy_fk(path) -> np.ndarray:
    """Global joint positions (F, J, 3) by scipy: intrinsic Euler angles in channel order."""
    parents, offsets, channels, _, values = parse_bvh_text(path)
    f = len(values)
    rot, pos, col = [], [], 0
    for j, chans in enumerate(channels):
        t = np.tile(offsets[j], (f, 1))
        order, angles = "", []
        for c in chans:
            if c.endswith("position"):
                t[:, "XYZ".index(c[0])] = values[:, col]
            else:
                order += c[0]
                angles.append(values[:, col])
            col += 1
        local = SR.from_euler(order, np.stack(angles, axis=1), degrees=True) if order else SR.identity(f)
        p = parents[j]
        if p < 0:
            rot.append(local)
            pos.append(t)
        else:
            rot.append(rot[p] * local)
            pos.append(pos[p] + rot[p].apply(t))
    return np.stack(pos, axis=1)


# ------------------------------------------------------------------------------------
# help
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("argv, expected", [
    (["--help"], ["demo", "convert", "bvh"]),
    (["bvh", "--help"], ["info", "fk", "resample", "reorder", "plot", "render"]),
    (["bvh", "info", "--help"], ["FILE", "--quiet", "bounding box"]),
    (["bvh", "fk", "--help"], ["--output", ".npz", ".csv", "frame,joint,x,y,z"]),
    (["bvh", "resample", "--help"], ["--fps", "--output", "--decimals"]),
    (["bvh", "reorder", "--help"], ["--order", "ZXY", "--output"]),
    (["bvh", "plot", "--help"], ["--frames", "--every", "--up", "--units", "matplotlib"]),
    (["convert", "--help"], ["--from", "--to", "--degrees", "quat:wxyz", "euler:SEQ"]),
    (["bvh", "render", "--help"], ["--output", ".gif", ".mp4", ".png", "--range", "--fps", "--size", "--camera",
                                   "follow", "fixed", "--azim", "--elev", "--labels", "--up", "--tiles"]),
    (["demo", "--help"], ["--out", "out/demo", "motion.gif", "gimbal-lock"]),
])
def test_help(capsys, argv, expected):
    code, out, _ = run(capsys, *argv)
    assert code == 0
    for word in expected:
        assert word in out


# ------------------------------------------------------------------------------------
# bvh info
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", CLIPS, ids=Path)
def test_info_agrees_with_the_file_text(capsys, path):
    text = Path(path).read_text()
    joints = len(re.findall(r"^\s*(?:ROOT|JOINT)\s", text, re.M))
    end_sites = len(re.findall(r"^\s*End\s+Site", text, re.M))
    channels = sum(int(n) for n in re.findall(r"CHANNELS\s+(\d+)", text))
    frames = int(re.search(r"Frames:\s*(\d+)", text).group(1))
    frame_time = float(re.search(r"Frame Time:\s*(\S+)", text).group(1))
    code, out, _ = run(capsys, "bvh", "info", path)
    assert code == 0
    total = joints + end_sites
    assert f"joints:    {joints} + {end_sites} end sites ({total} in the FK arrays), {channels} channels" in out
    assert f"frames:    {frames} at {1 / frame_time:.6g} fps" in out
    assert f"duration {(frames - 1) * frame_time:.6g} s" in out
    for name in re.findall(r"^\s*(?:ROOT|JOINT)\s+(\S+)", text, re.M):
        assert re.search(rf"(?:^|\s){re.escape(name)}  \[", out, re.M), name
    assert out.count("(end site)") == end_sites
    # the bounding box is that of the FK positions over all frames
    positions = scipy_fk(path).reshape(-1, 3)
    box = {k: numbers(re.search(rf"^\s*{k}\s+\[(.*)\]", out, re.M).group(1)) for k in ("min", "max", "size")}
    scale = np.abs(positions).max()
    np.testing.assert_allclose(box["min"], positions.min(axis=0), atol=1e-6 * scale)
    np.testing.assert_allclose(box["max"], positions.max(axis=0), atol=1e-6 * scale)


def test_info_tree_shows_channels_and_orders(capsys):
    code, out, _ = run(capsys, "bvh", "info", BVHIO)
    assert code == 0
    lines = out.splitlines()
    root = next(line for line in lines if "Hips" in line)
    assert "[Xpos Ypos Zpos Zrot Xrot Yrot]  order ZXY" in root
    # children are indented under their parent, with tree glyphs
    hips = lines.index(root)
    indent = root[: len(root) - len(root.lstrip())]
    assert lines[hips + 1].startswith(indent + ("├── " if "├" in out else "|-- "))


# ------------------------------------------------------------------------------------
# bvh fk
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", [WALK, BVHIO], ids=Path)
def test_fk_npz(capsys, tmp_path, path):
    out = tmp_path / "fk.npz"
    code, stdout, _ = run(capsys, "bvh", "fk", path, "-o", out)
    assert code == 0 and str(out) in stdout
    m = kinemath.read_bvh(path)
    positions, rotations = m.fk()
    with np.load(out) as data:  # no pickles needed
        np.testing.assert_array_equal(data["positions"], positions)
        np.testing.assert_array_equal(data["rotations"], rotations.as_quat())
        assert data["names"].tolist() == m.skeleton.names
        np.testing.assert_array_equal(data["parents"], m.skeleton.parents)
        assert float(data["frame_time"]) == m.frame_time
        independent = scipy_fk(path)
        assert data["positions"].shape == independent.shape
        np.testing.assert_allclose(data["positions"], independent, rtol=0, atol=1e-9 * np.abs(independent).max())


def test_fk_csv(capsys, tmp_path):
    out = tmp_path / "fk.csv"
    code, _, _ = run(capsys, "bvh", "fk", WALK, "-o", out)
    assert code == 0
    m = kinemath.read_bvh(WALK)
    positions, _ = m.fk()
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["frame", "joint", "x", "y", "z"]
    body = rows[1:]
    f_count, j_count = positions.shape[:2]
    assert len(body) == f_count * j_count
    assert [int(r[0]) for r in body] == np.repeat(np.arange(f_count), j_count).tolist()
    assert [r[1] for r in body] == m.skeleton.names * f_count
    xyz = np.array([[float(v) for v in r[2:]] for r in body]).reshape(positions.shape)
    np.testing.assert_array_equal(xyz, positions)  # written in round-trip form
    # two joints down the left leg against scipy
    independent = scipy_fk(WALK)
    for name in ("lKnee", "lToeJoint_end"):
        j = m.skeleton.index(name)
        np.testing.assert_allclose(xyz[:, j], independent[:, j], rtol=0, atol=1e-12)


def test_fk_rejects_other_extensions(capsys, tmp_path):
    code, _, err = run(capsys, "bvh", "fk", WALK, "-o", tmp_path / "fk.txt")
    assert code == 2
    assert "kinemath: error:" in err and "'.txt'" in err and ".npz" in err and ".csv" in err
    assert not (tmp_path / "fk.txt").exists()


# ------------------------------------------------------------------------------------
# bvh resample / reorder
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("fps", [30, 24.5, 120])
def test_resample(capsys, tmp_path, fps):
    out = tmp_path / "r.bvh"
    code, stdout, _ = run(capsys, "bvh", "resample", WALK, "--fps", fps, "-o", out)
    assert code == 0
    src = kinemath.read_bvh(WALK)
    got = kinemath.read_bvh(out)
    _, _, _, frame_time, values = parse_bvh_text(WALK)
    duration = (len(values) - 1) * frame_time
    expected_frames = int(np.floor(duration * fps + 1e-9)) + 1
    assert len(got) == expected_frames
    assert got.fps == pytest.approx(fps, rel=1e-12)
    assert f"{expected_frames} frames at {fps:g} fps" in stdout
    assert got.skeleton.names == src.skeleton.names
    # frame 0 is the source's frame 0
    np.testing.assert_allclose(got.fk()[0][0], src.fk()[0][0], atol=1e-9)


def test_resample_decimals(capsys, tmp_path):
    out = tmp_path / "r.bvh"
    assert run(capsys, "bvh", "resample", WALK, "--fps", 30, "--decimals", 3, "-o", out)[0] == 0
    motion_rows = out.read_text().split("Frame Time:")[1].splitlines()[1:]
    assert all(re.fullmatch(r"-?\d+\.\d{3}", v) for v in motion_rows[5].split())


@pytest.mark.parametrize("path, order", [(WALK, "ZXY"), (WALK, "YZX"), (BVHIO, "XYZ")], ids=str)
def test_reorder(capsys, tmp_path, path, order):
    out = tmp_path / "o.bvh"
    code, _, _ = run(capsys, "bvh", "reorder", path, "--order", order, "-o", out)
    assert code == 0
    src, got = kinemath.read_bvh(path), kinemath.read_bvh(out)
    text = out.read_text()
    for j, (before, after) in enumerate(zip(src.skeleton.channels, got.skeleton.channels)):
        if any(c.endswith("rotation") for c in before):
            assert got.skeleton.rotation_order(j) == order
            assert [c for c in after if c.endswith("position")] == [c for c in before if c.endswith("position")]
        else:
            assert after == before
    assert " ".join(a + "rotation" for a in order) in text
    np.testing.assert_allclose(got.fk()[0], src.fk()[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.fk()[0], scipy_fk(out), rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------------
# convert
# ------------------------------------------------------------------------------------

_R = SR.from_euler("ZXY", [10, 20, 30], degrees=True)
# representation, degrees flag, numbers of _R, numbers from a scipy rotation
_REPS = [
    ("quat", False, lambda r: r.as_quat()),
    ("quat:wxyz", False, lambda r: r.as_quat(scalar_first=True)),
    ("matrix", False, lambda r: r.as_matrix().ravel()),
    ("rotvec", False, lambda r: r.as_rotvec()),
    ("rotvec", True, lambda r: r.as_rotvec(degrees=True)),
    ("mrp", False, lambda r: r.as_mrp()),
    ("euler:ZXY", True, lambda r: r.as_euler("ZXY", degrees=True)),
    ("euler:xyz", False, lambda r: r.as_euler("xyz")),
    ("euler:ZXZ", True, lambda r: r.as_euler("ZXZ", degrees=True)),
]


_PAIRS = [(a, b) for a in _REPS for b in _REPS if a[1] == b[1]]  # one --degrees flag covers both sides


@pytest.mark.parametrize("source, target", _PAIRS,
                         ids=[f"{a[0]}-{b[0]}" + ("-deg" if a[1] else "") for a, b in _PAIRS])
def test_convert_matches_scipy(capsys, source, target):
    (src, src_deg, src_numbers), (dst, _, dst_numbers) = source, target
    argv = ["convert", "--from", src, "--to", dst, *(["--degrees"] if src_deg else []), *src_numbers(_R)]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    got, expected = numbers(out), dst_numbers(_R)
    if dst.startswith("quat"):  # q and -q are the same rotation: compare by angle (xyzw)
        xyzw = [1, 2, 3, 0] if dst == "quat:wxyz" else [0, 1, 2, 3]
        assert_same_rotation(got[xyzw], expected[xyzw], atol=4e-6)
    else:
        np.testing.assert_allclose(got, expected, rtol=0, atol=2e-6)


def test_convert_readme_example(capsys):
    code, out, _ = run(capsys, "convert", "--from", "euler:ZXY", "--degrees", 10, 20, 30, "--to", "quat")
    assert code == 0
    q = _R.as_quat()
    np.testing.assert_allclose(numbers(out), q if q[3] > 0 else -q, atol=1e-6)


def test_convert_warns_at_gimbal_lock(capsys):
    code, out, err = run(capsys, "convert", "--from", "euler:XYZ", "--degrees", 20, 90, 35, "--to", "euler:XYZ")
    assert code == 0
    assert "kinemath: warning: Gimbal lock detected" in err
    np.testing.assert_allclose(numbers(out), [55, 90, 0], atol=1e-6)


@pytest.mark.parametrize("argv, message", [
    (["--from", "quat", 1, 2, 3, "--to", "matrix"], "quat: needs 4 numbers, got 3"),
    (["--from", "matrix", 1, 0, 0, "--to", "quat"], "needs 9 numbers"),
    (["--from", "euler:XY", 1, 2, 3, "--to", "quat"], "needs 2 numbers"),
    (["--from", "bogus", 1, 2, 3, "--to", "quat"], "--from bogus: unknown representation"),
    (["--from", "quat", 0, 0, 0, 1, "--to", "bogus"], "--to bogus: unknown representation"),
    (["--from", "euler", 1, 2, 3, "--to", "quat"], "euler needs a sequence"),
    (["--from", "euler:XYQ", 1, 2, 3, "--to", "quat"], "XYQ"),
    (["--from", "euler:XXY", 1, 2, 3, "--to", "quat"], "XXY"),
    (["--from", "quat", 0, 0, 0, 1, "--to", "euler:ZX"], "3 axes"),
    (["--from", "quat:abc", 0, 0, 0, 1, "--to", "quat"], "quaternion order 'abc'"),
    (["--from", "mrp:x", 0, 0, 0, "--to", "quat"], "no ':x' qualifier"),
    (["--from", "quat", 0, 0, 0, 0, "--to", "matrix"], "zero norm"),
    (["--from", "matrix", -1, 0, 0, 0, 1, 0, 0, 0, 1, "--to", "quat"], "determinant"),
    (["--from", "quat", 0, 0, "x", 1, "--to", "quat"], "invalid float value: 'x'"),
    (["--to", "quat", 0, 0, 0, 1], "--from"),
])
def test_convert_errors(capsys, argv, message):
    code, _, err = run(capsys, "convert", *argv)
    assert code == 2
    assert "kinemath: error:" in err and message in err


# ------------------------------------------------------------------------------------
# user errors
# ------------------------------------------------------------------------------------


@pytest.fixture
def bad_bvh(tmp_path):
    text = Path(BVHIO).read_text().splitlines()
    line = next(i for i, t in enumerate(text) if "OFFSET" in t and i > 3)
    text[line] = text[line].replace("OFFSET", "OFFSET oops", 1)
    path = tmp_path / "bad.bvh"
    path.write_text("\n".join(text) + "\n")
    return path, line + 1


@pytest.mark.parametrize("command", [["info"], ["fk", "-o", "x.npz"], ["resample", "--fps", "30", "-o", "x.bvh"],
                                     ["reorder", "--order", "ZXY", "-o", "x.bvh"], ["plot", "-o", "x.png"],
                                     ["render", "-o", "x.gif"]],
                         ids=lambda c: c[0])
def test_missing_file(capsys, tmp_path, command):
    missing = tmp_path / "no_such.bvh"
    argv = ["bvh", command[0], missing, *[tmp_path / a if a.startswith("x.") else a for a in command[1:]]]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert err.startswith("kinemath: error:") and str(missing) in err and "No such file" in err


@pytest.mark.parametrize("command", ["info", "fk", "render"])
def test_malformed_bvh_names_file_line_and_column(capsys, tmp_path, bad_bvh, command):
    path, line = bad_bvh
    extra = {"fk": ["-o", tmp_path / "x.npz"], "render": ["-o", tmp_path / "x.gif"]}.get(command, [])
    code, _, err = run(capsys, "bvh", command, path, *extra)
    assert code == 2
    assert re.search(rf"kinemath: error: {re.escape(str(path))}: line {line}, column \d+: .*oops", err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.bvh"]  # no output, not even a partial one


def test_frame_count_mismatch_option(capsys, tmp_path):
    text = Path(WALK).read_text().replace("Frames: 182", "Frames: 200")
    path = tmp_path / "short.bvh"
    path.write_text(text)
    code, _, err = run(capsys, "bvh", "info", path)
    assert code == 2 and "kinemath: error:" in err and "line" in err
    code, out, _ = run(capsys, "bvh", "info", path, "--accept-frame-count-mismatch")
    assert code == 0 and "frames:    182 at" in out


@pytest.mark.parametrize("argv, message", [
    (["resample", WALK, "--fps", "0", "-o", "x.bvh"], "argument --fps: must be a positive number, got '0'"),
    (["resample", WALK, "--fps", "-5", "-o", "x.bvh"], "argument --fps"),
    (["resample", WALK, "--fps", "nan", "-o", "x.bvh"], "must be a positive number"),
    (["resample", WALK, "--fps", "inf", "-o", "x.bvh"], "must be a positive number"),
    (["resample", WALK, "--fps", "fast", "-o", "x.bvh"], "expected a number, got 'fast'"),
    (["resample", WALK, "-o", "x.bvh"], "--fps"),
    (["resample", WALK, "--fps", "30", "--decimals", "-1", "-o", "x.bvh"], "argument --decimals"),
    (["reorder", WALK, "--order", "ZXX", "-o", "x.bvh"], "argument --order: must be a permutation of XYZ"),
    (["reorder", WALK, "--order", "zxy", "-o", "x.bvh"], "uppercase"),
    (["reorder", WALK, "--order", "ZXYZ", "-o", "x.bvh"], "--order"),
    (["plot", WALK, "-o", "x.png", "--frames", "0,a"], "comma-separated frame numbers"),
    (["plot", WALK, "-o", "x.png", "--frames", "0,1", "--every", "3"], "not allowed with argument"),
    (["plot", WALK, "-o", "x.png", "--every", "0"], "argument --every"),
    (["plot", WALK, "-o", "x.png", "--up", "w"], "argument --up: invalid choice"),
    (["plot", WALK, "-o", "x.png", "--frames", "0,182"], "frame 182 is not an index of a clip of 182 frames"),
    (["plot", WALK, "-o", "x.png", "--frames", "-1"], "frame -1"),
    (["plot", WALK, "-o", "x.nope"], "unsupported output format '.nope'"),
    (["render", WALK, "-o", "x.avi"], "x.avi: unsupported output format '.avi'; use one of .gif, .mp4, .png"),
    (["render", WALK, "-o", "x"], "unsupported output format '(none)'; use one of .gif, .mp4, .png"),
    (["render", WALK, "-o", "x.gif", "--range", "5:3"], "argument --range: expected 0 <= START < STOP, got '5:3'"),
    (["render", WALK, "-o", "x.gif", "--range", "10"], "argument --range: expected START:STOP"),
    (["render", WALK, "-o", "x.gif", "--range", "a:b"], "argument --range"),
    (["render", WALK, "-o", "x.gif", "--range", "100:400"],
     "frame range 100:400 is not a non-empty range of a clip of 182 frames"),
    (["render", WALK, "-o", "x.gif", "--fps", "60"], "a GIF plays at most 50 frames per second"),
    (["render", WALK, "-o", "x.gif", "--fps", "0"], "argument --fps: must be a positive number"),
    (["render", WALK, "-o", "x.gif", "--size", "10x10"],
     "argument --size: `size` must be between 16 and 4096 pixels each way, got 10x10"),
    (["render", WALK, "-o", "x.gif", "--size", "big"], "argument --size: expected WIDTHxHEIGHT"),
    (["render", WALK, "-o", "x.gif", "--camera", "orbit"], "argument --camera: invalid choice"),
    (["render", WALK, "-o", "x.gif", "--azim", "nan"], "argument --azim: must be a finite number"),
    (["render", WALK, "-o", "x.gif", "--elev", "up"], "argument --elev: expected a number"),
    (["render", WALK, "-o", "x.png", "--tiles", "0"], "argument --tiles: must be at least 1"),
    (["render", WALK, "-o", "x.gif", "--up", "w"], "argument --up: invalid choice"),
    ([], "required"),
    (["frobnicate", WALK], "invalid choice"),
])
def test_usage_errors(capsys, tmp_path, argv, message):
    argv = [tmp_path / a if str(a).startswith("x.") else a for a in argv]
    code, _, err = run(capsys, "bvh", *argv)
    assert code == 2
    assert "kinemath: error:" in err and message in err, err
    assert not any(tmp_path.iterdir())  # nothing written


def test_unwritable_output(capsys, tmp_path):
    out = tmp_path / "no_dir" / "x.npz"
    code, _, err = run(capsys, "bvh", "fk", WALK, "-o", out)
    assert code == 2 and "kinemath: error:" in err and str(out) in err


def test_console_script(tmp_path):
    script = Path(sys.executable).with_name("kinemath")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "kinemath.cli"]
    ok = subprocess.run([*command, "bvh", "info", WALK], capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert "frames:    182 at" in ok.stdout and ok.stderr == ""  # no progress bar when not a terminal
    bad = subprocess.run([*command, "bvh", "info", tmp_path / "none.bvh"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert bad.stderr.startswith("kinemath: error:") and "Traceback" not in bad.stderr
    usage = subprocess.run([*command, "bvh", "resample", WALK, "--fps", "x", "-o", tmp_path / "r.bvh"],
                           capture_output=True, text=True, timeout=60)
    assert usage.returncode == 2 and "kinemath: error: argument --fps" in usage.stderr


# ------------------------------------------------------------------------------------
# progress bars
# ------------------------------------------------------------------------------------


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_bar_on_a_terminal_unless_quiet(monkeypatch, tmp_path, quiet):
    pytest.importorskip("tqdm")
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    argv = ["bvh", "resample", WALK, "--fps", "30", "-o", str(tmp_path / "r.bvh")] + (["--quiet"] if quiet else [])
    assert cli.main(argv) == 0
    shown = terminal.getvalue()
    if quiet:
        assert shown == ""
    else:
        for stage in ("read", "resample", "write", "2/3"):
            assert stage in shown


# ------------------------------------------------------------------------------------
# plot and demo
# ------------------------------------------------------------------------------------


def png_size(path) -> tuple[int, int]:
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("options", [[], ["--frames", "0,50,100"], ["--every", "60", "--up", "z", "--units", "ft"]],
                         ids=["default", "frames", "every-up-z"])
def test_plot_writes_a_png(capsys, tmp_path, options):
    pytest.importorskip("matplotlib")
    out = tmp_path / "walk.png"
    code, stdout, _ = run(capsys, "bvh", "plot", WALK, "-o", out, *options)
    assert code == 0 and str(out) in stdout
    width, height = png_size(out)
    assert width >= 800 and height >= 500
    assert out.stat().st_size > 20_000


def test_plot_without_matplotlib(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, _, err = run(capsys, "bvh", "plot", WALK, "-o", tmp_path / "x.png")
    assert code == 2
    assert "kinemath: error:" in err and "pip install" in err and "kinemath[plot]" in err


DEMO_FILES = ["GAMES-105_lab1_walk60.png", "GAMES-105_lab1_walk60_30fps.bvh", "GAMES-105_lab1_walk60_30fps.png",
              "gimbal_lock.png", "interpolation_methods.png", "motion.gif", "viewer.html"]
# figure size (inches) x the demo's 100 dpi; plot_motion stacks its panels for this long walk
DEMO_PNG_SIZES = {"GAMES-105_lab1_walk60.png": (1100, 850), "GAMES-105_lab1_walk60_30fps.png": (1100, 850),
                  "gimbal_lock.png": (1750, 500), "interpolation_methods.png": (1100, 420)}
DEMO_STEPS = ["rotations", "read + FK", "resample", "stills", "interpolation figure", "gimbal lock figure",
              "motion.gif", "viewer.html"]


def test_demo(capsys, monkeypatch, tmp_path):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "demo")  # default --out: out/demo under the current directory
    assert code == 0
    # the rotation part
    assert "One rotation, four representations" in out and "warning: Gimbal lock detected" in out
    assert "same rotation:           True" in out
    # the motion part
    assert "GAMES-105_lab1_walk60.bvh" in out and "frames:    182 at 59.9988 fps" in out
    assert "positions (182, 25, 3)" in out
    assert "Resampled to 30 fps: 91 frames" in out
    demo = tmp_path / "out" / "demo"
    assert sorted(p.name for p in demo.iterdir()) == DEMO_FILES
    for name in DEMO_FILES:
        assert str(Path("out") / "demo" / name) in out
    for name, size in DEMO_PNG_SIZES.items():
        pixels = png_pixels(demo / name)
        assert (pixels.shape[1], pixels.shape[0]) == size, name
        assert_not_blank(pixels)
    # the GIF: every 2nd of the 182 frames, at the clip's rate halved, and it says so
    frames, durations = gif_frames(demo / "motion.gif")
    assert len(frames) == 91 and frames[0].shape == (320, 320, 3)
    assert all(differ(a, b) for a, b in zip(frames, frames[1:]))
    assert sum(durations) == pytest.approx(91 * 2 / 59.9988 * 1000, abs=5)
    assert "91 frames at 30 fps (every 2nd frame of the clip, decimated for size)" in out
    resampled = kinemath.read_bvh(demo / "GAMES-105_lab1_walk60_30fps.bvh")
    assert len(resampled) == 91 and resampled.fps == pytest.approx(30)
    page = (demo / "viewer.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and "GAMES-105_lab1_walk60" in page and "viewer.html: " in out
    # the time of each step, after everything else
    timing = out[out.index("Time per step"):]
    assert out.index("Wrote into") < out.index("Time per step")
    for step in DEMO_STEPS + ["total"]:
        assert re.search(rf"^  {re.escape(step)} +\d+\.\d\d s$", timing, re.M), step


def test_demo_out_option_and_steps(capsys, monkeypatch, tmp_path):
    """--out; and the demo is its list of steps: one more is one more entry."""
    pytest.importorskip("matplotlib")
    out_dir = tmp_path / "a" / "b"
    seen = []

    def extra(demo):
        seen.append(demo.motion.skeleton.names[0])
        with open(demo.file("extra.txt"), "w") as f:
            f.write("x")

    steps = [s for s in cli._DEMO_STEPS if s[0] in ("rotations", "read + FK")] + [("extra", extra)]
    monkeypatch.setattr(cli, "_DEMO_STEPS", steps)
    code, out, _ = run(capsys, "demo", "--out", out_dir)
    assert code == 0
    assert [p.name for p in out_dir.iterdir()] == ["extra.txt"] and str(out_dir / "extra.txt") in out
    assert seen == ["RootJoint"] and re.search(r"^  extra +\d+\.\d\d s$", out, re.M)


def test_demo_without_matplotlib(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, out, _ = run(capsys, "demo", "--out", tmp_path)
    assert code == 0
    # the clip and the browser viewer need no matplotlib
    assert sorted(p.name for p in tmp_path.iterdir()) == ["GAMES-105_lab1_walk60_30fps.bvh", "viewer.html"]
    assert "(no stills: kinemath's plotting needs matplotlib" in out and "(no motion.gif:" in out
    # the listing names what was written, nothing else
    listed = out.split("Wrote into")[1].split("Time per step")[0]
    listed = [line.strip() for line in listed.splitlines()[1:] if line.startswith("  ") and not line.startswith("  (")]
    assert sorted(Path(p).name for p in listed) == ["GAMES-105_lab1_walk60_30fps.bvh", "viewer.html"]


# ------------------------------------------------------------------------------------
# bvh render
# ------------------------------------------------------------------------------------


@pytest.mark.parametrize("options, count, size", [
    ([], 91, (320, 320)),
    (["--range", "30:91", "--fps", "10", "--size", "80x60", "--camera", "fixed", "--azim", "30", "--elev", "40",
      "--labels", "--up", "y"], 11, (80, 60)),
    (["--range", ":20", "--size", "48"], 10, (48, 48)),
    (["--range", "170:", "--fps", "50", "--size", "40x30"], 10, (40, 30)),
], ids=["default", "options", "square", "to-the-end"])
def test_render_gif(capsys, tmp_path, options, count, size):
    pytest.importorskip("matplotlib")
    out = tmp_path / "walk.gif"
    code, stdout, err = run(capsys, "bvh", "render", WALK, "-o", out, *options)
    assert code == 0 and err == ""
    assert stdout.startswith(f"wrote {out}: {count} frames at ")
    frames, _ = gif_frames(out)
    assert len(frames) == count and frames[0].shape == (size[1], size[0], 3)
    assert all(differ(a, b, min_pixels=5) for a, b in zip(frames, frames[1:]))
    assert [p.name for p in tmp_path.iterdir()] == ["walk.gif"]


def test_render_labels_change_the_picture(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    for name, extra in (("plain.gif", []), ("labels.gif", ["--labels"])):
        code, _, _ = run(capsys, "bvh", "render", WALK, "-o", tmp_path / name, "--range", "0:2", "--size", "96", *extra)
        assert code == 0
    plain, labels = gif_frames(tmp_path / "plain.gif")[0][0], gif_frames(tmp_path / "labels.gif")[0][0]
    assert differ(plain, labels, min_pixels=100)


def test_render_contact_sheet(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "sheet.png"
    code, stdout, _ = run(capsys, "bvh", "render", WALK, "-o", out, "--tiles", "4", "--size", "64x48")
    assert code == 0 and "contact sheet of 4 frames, tiles 64x48" in stdout
    pixels = png_pixels(out)
    assert pixels.shape == (2 * 48 + 2, 2 * 64 + 2, 3)
    assert_not_blank(pixels)


def test_render_mp4(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    from kinemath.plot import mp4_encoder

    out = tmp_path / "walk.mp4"
    if mp4_encoder() is None:
        code, _, err = run(capsys, "bvh", "render", WALK, "-o", out)
        assert code == 2 and "pip install imageio-ffmpeg" in err and not out.exists()
        pytest.skip("no ffmpeg encoder (pip install imageio-ffmpeg); checked the message")
    code, stdout, _ = run(capsys, "bvh", "render", WALK, "-o", out, "--range", "0:12", "--fps", "24", "--size", "64")
    assert code == 0 and stdout.startswith(f"wrote {out}: 5 frames at 24 fps, 64x64")
    assert out.read_bytes()[4:8] == b"ftyp"


def test_render_mp4_says_when_the_encoder_is_missing(capsys, monkeypatch, tmp_path):
    pytest.importorskip("matplotlib")
    from kinemath.plot import _animate

    monkeypatch.setattr(_animate, "mp4_encoder", lambda: None)
    code, _, err = run(capsys, "bvh", "render", WALK, "-o", tmp_path / "x.mp4")
    assert code == 2
    assert "kinemath: error: writing .mp4 needs the ffmpeg encoder: pip install imageio-ffmpeg" in err
    assert not any(tmp_path.iterdir())


def test_render_without_matplotlib(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, _, err = run(capsys, "bvh", "render", WALK, "-o", tmp_path / "x.gif")
    assert code == 2 and "kinemath[plot]" in err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("quiet", [False, True])
def test_render_progress_bar_on_a_terminal(monkeypatch, tmp_path, quiet):
    pytest.importorskip("matplotlib")
    pytest.importorskip("tqdm")
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    argv = ["bvh", "render", WALK, "-o", str(tmp_path / "r.gif"), "--range", "0:20", "--size", "32"]
    assert cli.main(argv + (["--quiet"] if quiet else [])) == 0
    shown = terminal.getvalue()
    if quiet:
        assert shown == ""
    else:
        for k in range(1, 11):
            assert re.search(rf"render .* {k}/10 frames", shown), shown
