"""BVH reading and writing.

References: facts about the sample clips verified by hand from their text (grep), the
independent reader and scipy forward kinematics of ``test_fk`` (``ref_parse_bvh``,
``ref_local``, ``ref_fk_homogeneous``), hand-made files with hand-derived contents, and
the PyPI readers ``bvh`` (0.3) and ``bvhio`` (1.5.4).

BVH semantics under test (crates/kinemath/src/bvh.rs module doc): whitespace-separated
tokens (spaces, tabs, CRLF, CR, blank lines, trailing spaces; braces are tokens even
without spaces; a leading BOM is skipped); joint names run to the end of their line or
the first brace (inner spaces kept), ``End Site <name>`` keeps its name, names that are
not UTF-8 are Latin-1 and written back byte for byte, duplicate names are kept (an
ambiguous ``Skeleton.index`` is a ValueError); ``CHANNELS n`` with n in 0..6,
labels in any order, exactly n of them; each joint its own rotation order; the local
rotation is the intrinsic product of the channel rotations in channel order (degrees);
position channels on any joint replace that joint's OFFSET components; End Site ->
channel-less joint ``<parent>_end`` (``_2``, ... when taken) flagged in ``end_site``;
several ROOTs; ``Frames: N``
and ``Frames:N``; exact ``Frame Time:``; one frame per non-blank line; a frame count that
disagrees with the rows is an error unless ``accept_frame_count_mismatch=True``; every
error is a ``BvhError`` (ValueError) with ``line`` / ``column``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR

import kinemath
from conftest import assert_same_rotation
from kinemath import BvhError
from test_fk import read_text, ref_fk_homogeneous, ref_local, ref_parse_bvh

SAMPLES = kinemath.sample_bvh_names()

# Fixture files shared with the Rust tests (crates/kinemath/tests/bvh.rs).
FIXTURES = Path(__file__).resolve().parent.parent / "data" / "bvh_fixtures"


def fixture(name: str) -> str:
    """A BVH file of ``tests/data/bvh_fixtures`` as text, line ends untouched."""
    return (FIXTURES / name).read_bytes().decode("utf-8")


def fixture_json(name: str):
    """A JSON table of ``tests/data/bvh_fixtures``."""
    return json.loads(fixture(name))


# ---------------------------------------------------------------------------------------
# Facts about the sample clips, read off the files by hand:
#   grep -c ROOT / JOINT / "End Site"; the `Frames:` and `Frame Time:` lines; CHANNELS
#   lines (6 on the root, 3 elsewhere); the first three values of the first row and the
#   last two values of the last row (awk); `file` for the line ends.
# ---------------------------------------------------------------------------------------

SAMPLE_FACTS = {
    "GAMES-105_lab1_walk60.bvh": dict(
        joints=20, end_sites=5, frames=182, frame_time=0.016667, channels=6 + 19 * 3, root="RootJoint",
        last_joint="rToeJoint_end", first=[-0.001735, 0.855388, 0.315499], last=[-0.262158, 1.565413],
    ),
    "GAMES-105_lab2_walk_forward.bvh": dict(
        joints=20, end_sites=5, frames=100, frame_time=0.01, channels=6 + 19 * 3, root="RootJoint",
        last_joint="rWrist_end", first=[-2.417790, 0.850296, 3.128956], last=[0.579678, -1.435666],
    ),
    "bvhio_example.bvh": dict(
        joints=18, end_sites=5, frames=2, frame_time=0.033333, channels=6 + 17 * 3, root="Hips",
        last_joint="RightFoot_end", first=[8.03, 35.01, 88.36], last=[-25.93, 0.00],
    ),
    "deep-motion-editing_example.bvh": dict(
        joints=31, end_sites=7, frames=278, frame_time=0.0083333, channels=6 + 30 * 3, root="Hips",
        last_joint="RThumb_end", first=[7.1998, 15.3951, -37.2754], last=[-68.4168, -15.8269],
    ),
    "fairmotion_sinusoidal.bvh": dict(
        joints=4, end_sites=0, frames=120, frame_time=0.016666666666666666, channels=6 + 3 * 3, root="base",
        last_joint="child3", first=[-3.0, 6.0, 5.0], last=[0.0, 0.0],
    ),
    "pybvh_humanik_test3.bvh": dict(
        joints=60, end_sites=13, frames=100, frame_time=0.008333, channels=6 + 59 * 3, root="Hips",
        last_joint="LeftForeFoot_end", first=[1.4015, 0.2202, 34.6818], last=[0.0, -0.0],
    ),
    "bvh_anim_parser_sword_attack.bvh": dict(
        joints=29, end_sites=7, frames=598, frame_time=0.00833333, channels=6 + 28 * 3, root="Hips",
        last_joint="LeftToeBase_end", first=[0.0, 83.5315, 0.0], last=[-5.04062e-07, -1.24824e-06],
    ),
}


def test_sample_list_is_complete():
    assert sorted(SAMPLE_FACTS) == SAMPLES


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


def assert_identical(m1: kinemath.Motion, m2: kinemath.Motion):
    """Same skeleton, frame time and channel values, floats bit for bit."""
    s1, s2 = m1.skeleton, m2.skeleton
    assert s1.names == s2.names
    np.testing.assert_array_equal(s1.parents, s2.parents)
    np.testing.assert_array_equal(bits(s1.offsets), bits(s2.offsets))
    assert s1.channels == s2.channels
    np.testing.assert_array_equal(s1.end_site, s2.end_site)
    assert bits(m1.frame_time) == bits(m2.frame_time)
    assert m1.values.shape == m2.values.shape
    np.testing.assert_array_equal(bits(m1.values), bits(m2.values))


@pytest.fixture(scope="module", params=SAMPLES)
def sample(request):
    path = kinemath.sample_bvh(request.param)
    return request.param, path, kinemath.read_bvh(path)


def test_sample_counts_from_file_text(sample):
    name, path, m = sample
    facts = SAMPLE_FACTS[name]
    sk = m.skeleton
    assert len(sk) == facts["joints"] + facts["end_sites"]
    assert int(sk.end_site.sum()) == facts["end_sites"]
    assert len(m) == facts["frames"]
    assert m.frame_time == facts["frame_time"]
    assert m.values.shape == (facts["frames"], facts["channels"])
    assert sk.names[0] == facts["root"] and sk.names[-1] == facts["last_joint"]
    assert list(sk.parents).count(-1) == 1
    np.testing.assert_array_equal(m.values[0, :3], facts["first"])
    np.testing.assert_array_equal(m.values[-1, -2:], facts["last"])
    # end sites: named after the parent, no channels
    for j in np.flatnonzero(sk.end_site):
        assert sk.names[j] == sk.names[sk.parents[j]] + "_end"
        assert sk.channels[j] == ()
    assert m.fps == 1.0 / facts["frame_time"]


def test_sample_matches_grep_counts(sample):
    """The same counts straight from the text with regular expressions."""
    name, path, m = sample
    text = read_text(path)
    assert len(re.findall(r"^\s*(ROOT|JOINT)\s", text, re.M)) == int((~m.skeleton.end_site).sum())
    assert len(re.findall(r"^\s*End Site", text, re.M)) == int(m.skeleton.end_site.sum())
    assert int(re.search(r"Frames:\s*(\d+)", text).group(1)) == len(m)
    chans = [int(n) for n in re.findall(r"CHANNELS\s+(\d+)", text)]
    assert sum(chans) == m.values.shape[1]


def name_lines(text: str) -> list[str]:
    """The ROOT / JOINT / End Site lines of a BVH text, without surrounding blanks."""
    return [ln.strip(" \t") for ln in text.splitlines() if re.match(r"\s*(ROOT|JOINT|End)\b", ln)]


def test_sample_round_trip_exact(sample, tmp_path):
    name, path, m = sample
    out = tmp_path / name
    m.write_bvh(out)
    m2 = kinemath.read_bvh(out)
    assert_identical(m, m2)
    assert_identical(m, kinemath.parse_bvh(m.to_bvh()))
    # the writer normalises the layout (tabs, numbers), not the name lines
    lines = name_lines(out.read_text())
    assert lines == name_lines(read_text(path))
    assert len(lines) == len(m.skeleton)
    # the writer is deterministic and idempotent
    assert out.read_text() == m.to_bvh() == m2.to_bvh()


def test_sample_round_trip_6_decimals(sample, tmp_path):
    name, path, m = sample
    out = tmp_path / name
    m.write_bvh(out, decimals=6)
    m2 = kinemath.read_bvh(out)
    sk, sk2 = m.skeleton, m2.skeleton
    assert sk.names == sk2.names and sk.channels == sk2.channels
    np.testing.assert_array_equal(sk.parents, sk2.parents)
    np.testing.assert_array_equal(sk.end_site, sk2.end_site)
    assert m2.frame_time == m.frame_time  # frame time always exact
    np.testing.assert_allclose(sk2.offsets, sk.offsets, rtol=0, atol=1e-6)
    np.testing.assert_allclose(m2.values, m.values, rtol=0, atol=1e-6)
    # 6 decimals means 6 decimals
    assert not re.search(r"\d\.\d{7,}", out.read_text().split("Frame Time:")[1].split("\n", 1)[1])


def test_sample_fk_matches_reference_reader(sample):
    name, path, m = sample
    ref = ref_parse_bvh(read_text(path))
    rot, trans = ref_local(ref["channels"], ref["offsets"], ref["values"])
    pos, grot = ref_fk_homogeneous(ref["parents"], rot, trans)
    p, r = m.fk()
    np.testing.assert_allclose(p, pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.as_matrix(), grot, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------
# A small hand-made file and its hand-derived contents
# ---------------------------------------------------------------------------------------

BASE = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 5.5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 3 0
    }
  }
  JOINT Leg
  {
    OFFSET 2 -1 0.5
    CHANNELS 3 Xrotation Yrotation Zrotation
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5
4 5 6 40 50 60 -45 -15 35 -1.5 2.5 -3.5
"""
BASE_NAMES = ["Hips", "Chest", "Chest_end", "Leg"]
BASE_PARENTS = [-1, 0, 1, 0]
BASE_OFFSETS = [[0, 0, 0], [0, 5.5, 0], [0, 3, 0], [2, -1, 0.5]]
BASE_CHANNELS = [
    ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),
    ("Zrotation", "Xrotation", "Yrotation"),
    (),
    ("Xrotation", "Yrotation", "Zrotation"),
]
BASE_VALUES = [
    [1, 2, 3, 10, 20, 30, -5, 15, 25, 1.5, -2.5, 3.5],
    [4, 5, 6, 40, 50, 60, -45, -15, 35, -1.5, 2.5, -3.5],
]
BASE_FRAMES_LINE = 22  # line of `Frames: 2`
BASE_ROW_LINES = [24, 25]


def assert_is_base(m: kinemath.Motion):
    sk = m.skeleton
    assert sk.names == BASE_NAMES
    np.testing.assert_array_equal(sk.parents, BASE_PARENTS)
    assert sk.parents.dtype == np.int64
    np.testing.assert_array_equal(sk.offsets, BASE_OFFSETS)
    assert sk.channels == BASE_CHANNELS
    np.testing.assert_array_equal(sk.end_site, [False, False, True, False])
    assert m.frame_time == 0.0333333
    np.testing.assert_array_equal(m.values, BASE_VALUES)
    assert [sk.rotation_order(j) for j in range(4)] == ["ZXY", "ZXY", "", "XYZ"]


def test_base_parses():
    assert BASE.splitlines()[BASE_FRAMES_LINE - 1] == "Frames: 2"
    assert BASE.splitlines()[BASE_ROW_LINES[0] - 1].startswith("1 2 3")
    m = kinemath.parse_bvh(BASE)
    assert_is_base(m)
    assert_is_base(kinemath.parse_bvh(BASE.encode()))


def test_base_local_pose_by_hand():
    m = kinemath.parse_bvh(BASE)
    r = m.local_rotations
    # Hips frame 0: ZXY (10, 20, 30) intrinsic = Rz(10) Rx(20) Ry(30)
    hand = SR.from_euler("z", 10, degrees=True) * SR.from_euler("x", 20, degrees=True) * SR.from_euler(
        "y", 30, degrees=True)
    assert_same_rotation(r[0, 0].as_quat(), hand.as_quat(), atol=1e-14)
    # Leg frame 1: XYZ (-1.5, 2.5, -3.5)
    hand = SR.from_euler("x", -1.5, degrees=True) * SR.from_euler("y", 2.5, degrees=True) * SR.from_euler(
        "z", -3.5, degrees=True)
    assert_same_rotation(r[1, 3].as_quat(), hand.as_quat(), atol=1e-14)
    assert_same_rotation(r[:, 2].as_quat(), [[0, 0, 0, 1]] * 2, atol=0)  # end site: identity
    t = m.local_translations
    np.testing.assert_array_equal(t[:, 0], [[1, 2, 3], [4, 5, 6]])  # position channels replace OFFSET
    np.testing.assert_array_equal(t[:, 1], [[0, 5.5, 0]] * 2)
    np.testing.assert_array_equal(t[:, 3], [[2, -1, 0.5]] * 2)
    # FK by hand for the end site at frame 0: p_hips + G_hips (0, 5.5, 0) + G_hips R_chest (0, 3, 0)
    gh = SR.from_euler("ZXY", [10, 20, 30], degrees=True)
    gc = gh * SR.from_euler("ZXY", [-5, 15, 25], degrees=True)
    p_end = np.array([1, 2, 3]) + gh.apply([0, 5.5, 0]) + gc.apply([0, 3, 0])
    pos, _ = m.fk()
    np.testing.assert_allclose(pos[0, 2], p_end, rtol=0, atol=1e-12)


def _braces_inline(s):
    s = re.sub(r"(ROOT|JOINT) (\w+)\n\s*\{", r"\1 \2 {", s)
    s = re.sub(r"End Site\n\s*\{\n\s*(OFFSET [^\n]*)\n\s*\}", r"End Site { \1 }", s)
    return s


def _one_line_hierarchy(s):
    head, motion = s.split("Frame Time: 0.0333333\n")
    return " ".join(head.split()).replace("{ ", "{").replace(" }", "}") + " Frame Time: 0.0333333\n" + motion


WHITESPACE_VARIANTS = {
    "tabs": lambda s: s.replace("  ", "\t").replace(" ", "\t").replace("Frame\tTime:", "Frame Time:").replace(
        "End\tSite", "End Site"),
    "crlf": lambda s: s.replace("\n", "\r\n"),
    "cr-only": lambda s: s.replace("\n", "\r"),
    "mixed-line-ends": lambda s: s.replace("\n", "\r\n", 20),
    "blank-lines": lambda s: s.replace("\n", "\n\n"),
    "blank-lines-crlf": lambda s: s.replace("\n", "\r\n\r\n \t\r\n"),
    "trailing-spaces": lambda s: s.replace("\n", "   \t \n"),
    "leading-spaces": lambda s: "\n".join("   " + ln for ln in s.split("\n")),
    "many-spaces": lambda s: s.replace(" ", "     "),
    "no-final-newline": lambda s: s.rstrip("\n"),
    "final-blank-lines": lambda s: s + "\n\n   \n\t\n",
    "braces-inline": _braces_inline,
    "hierarchy-on-one-line": _one_line_hierarchy,
    "braces-glued": lambda s: s.replace("Hips\n{", "Hips{").replace("}\n  }", "}}").replace("\n}\nMOTION", "}MOTION"),
    "frames-no-space": lambda s: s.replace("Frames: 2", "Frames:2"),
    "frames-tab": lambda s: s.replace("Frames: 2", "Frames:\t2"),
    "frame-time-tab": lambda s: s.replace("Frame Time: 0.0333333", "Frame Time:\t\t0.0333333"),
    "bom": lambda s: "\ufeff" + s,
}


@pytest.mark.parametrize("variant", list(WHITESPACE_VARIANTS))
def test_whitespace_variants(variant):
    text = WHITESPACE_VARIANTS[variant](BASE)
    assert text != BASE or variant == "none"
    assert_is_base(kinemath.parse_bvh(text))


def test_whitespace_variant_of_every_sample_line_end(sample):
    """Each sample with its line ends converted to LF, CRLF and CR parses identically."""
    name, path, m = sample
    text = read_text(path)
    lf = text.replace("\r\n", "\n").replace("\r", "\n")
    for t in (lf, lf.replace("\n", "\r\n"), lf.replace("\n", "\r")):
        assert_identical(kinemath.parse_bvh(t), m)


@pytest.mark.parametrize("bad", ["ROOTHips", "OFFSET0", "CHANNELS6", "JOINTChest", "EndSite", "MOTIONX",
                                 "HIERARCHYX", "Frames:x2", "FrameTime:"])
def test_keywords_are_whole_tokens(bad):
    replacements = {
        "ROOTHips": ("ROOT Hips", "ROOTHips"),
        "OFFSET0": ("OFFSET 0 0 0", "OFFSET0 0 0"),
        "CHANNELS6": ("CHANNELS 6", "CHANNELS6"),
        "JOINTChest": ("JOINT Chest", "JOINTChest"),
        "EndSite": ("End Site", "EndSite"),
        "MOTIONX": ("MOTION", "MOTIONX"),
        "HIERARCHYX": ("HIERARCHY", "HIERARCHYX"),
        "Frames:x2": ("Frames: 2", "Frames:x2"),
        "FrameTime:": ("Frame Time:", "FrameTime:"),
    }
    old, new = replacements[bad]
    text = BASE.replace(old, new, 1)
    line = next(i + 1 for i, ln in enumerate(text.split("\n")) if new in ln)
    with pytest.raises(BvhError) as e:
        kinemath.parse_bvh(text)
    assert e.value.line == line, str(e.value)


@pytest.mark.parametrize(
    "name",
    ["mixamorig:Hips", "Bip01.L", "3", "Bip01_L_Thigh.001", "joint-1", "a/b\\c", "ünïcödé", "日本", "End", "Site",
     "OFFSET", "MOTION", "JOINT", "(x)", "#1", "a;b", "1.5e3", "Bip01 L Thigh", "a\tb", "two  spaces", "End Site",
     "OFFSET 0 0 0", "x Frames: 3", "Caf\u00e9 \u00a0 x"],
)
def test_joint_names(name):
    text = BASE.replace("JOINT Chest", f"JOINT {name}").replace("ROOT Hips", f"ROOT {name}x")
    m = kinemath.parse_bvh(text)
    assert m.skeleton.names == [name + "x", name, name + "_end", "Leg"]
    np.testing.assert_array_equal(m.values, BASE_VALUES)
    assert_identical(kinemath.parse_bvh(m.to_bvh()), m)


# A joint for every channel count 0..6, labels in odd orders, positions on non-root joints,
# a joint without a CHANNELS line, and an End Site at the end.
CHANNEL_FILE_JOINTS = [
    ("R", -1, [1, 2, 3], []),
    ("A", 0, [0, 1, 0], ["Yrotation"]),
    ("B", 1, [0, 1, 0], ["Zposition", "Xrotation"]),
    ("C", 2, [1, 0, 0], ["Yrotation", "Zrotation", "Xrotation"]),
    ("D", 3, [0, 0, 1], ["Xrotation", "Yposition", "Zrotation", "Xposition"]),
    ("E", 4, [1, 1, 1], ["Zrotation", "Zposition", "Yrotation", "Xposition", "Xrotation"]),
    ("G", 5, [-1, 0, 2], ["Yrotation", "Xposition", "Zrotation", "Yposition", "Xrotation", "Zposition"]),
    ("H", 6, [0.5, 0.5, 0.5], None),  # no CHANNELS line at all
]


def channel_file(values) -> str:
    out, depth = ["HIERARCHY"], 0
    for name, parent, off, ch in CHANNEL_FILE_JOINTS:
        pad = "  " * depth
        out.append(f"{pad}{'ROOT' if parent < 0 else 'JOINT'} {name}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET {off[0]} {off[1]} {off[2]}")
        if ch is not None:
            out.append(f"{pad}  CHANNELS {len(ch)} {' '.join(ch)}".rstrip())
        depth += 1
    pad = "  " * depth
    out += [pad + "End Site", pad + "{", pad + "  OFFSET 0 0 1", pad + "}"]
    for d in range(depth - 1, -1, -1):
        out.append("  " * d + "}")
    out += ["MOTION", f"Frames: {len(values)}", "Frame Time: 0.04"]
    out += [" ".join(repr(float(v)) for v in row) for row in values]
    return "\n".join(out) + "\n"


def test_channel_counts_orders_and_positions():
    nch = sum(len(ch or []) for *_, ch in CHANNEL_FILE_JOINTS)
    assert nch == 21
    rng = np.random.default_rng(3)
    values = rng.uniform(-170, 170, size=(6, nch))
    text = channel_file(values)
    m = kinemath.parse_bvh(text)
    sk = m.skeleton
    assert sk.names == [n for n, *_ in CHANNEL_FILE_JOINTS] + ["H_end"]
    assert sk.channels == [tuple(ch or ()) for *_, ch in CHANNEL_FILE_JOINTS] + [()]
    assert [sk.rotation_order(j) for j in range(len(sk))] == ["", "Y", "X", "YZX", "XZ", "ZYX", "YZX", "", ""]
    np.testing.assert_array_equal(m.values, values)
    rot, trans = ref_local(sk.channels, sk.offsets, values)
    np.testing.assert_allclose(m.local_rotations.as_matrix(), rot, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(m.local_translations, trans)
    # position channels replace exactly their components: B has Zposition (column 1)
    np.testing.assert_array_equal(m.local_translations[:, 2], np.stack(
        [np.zeros(6), np.ones(6), values[:, 1]], axis=1))
    # D (columns 6-9: Xrotation Yposition Zrotation Xposition): x from column 9, y from
    # column 7, z from the OFFSET (1)
    np.testing.assert_array_equal(m.local_translations[:, 4], np.stack(
        [values[:, 9], values[:, 7], np.ones(6)], axis=1))
    pos, grot = ref_fk_homogeneous(sk.parents, rot, trans)
    p, r = m.fk()
    np.testing.assert_allclose(p, pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.as_matrix(), grot, rtol=0, atol=1e-12)
    assert_identical(kinemath.parse_bvh(m.to_bvh()), m)


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XY", "ZX", "Y"])
def test_rotation_is_intrinsic_product_in_channel_order(order):
    rng = np.random.default_rng(len(order) * 7 + ord(order[0]))
    angles = rng.uniform(-180, 180, size=(5, len(order)))
    labels = " ".join(a + "rotation" for a in order)
    text = (f"HIERARCHY\nROOT a\n{{\nOFFSET 0 0 0\nCHANNELS {len(order)} {labels}\n}}\nMOTION\nFrames: 5\n"
            "Frame Time: 0.1\n" + "\n".join(" ".join(repr(float(v)) for v in row) for row in angles) + "\n")
    m = kinemath.parse_bvh(text)
    assert m.skeleton.rotation_order(0) == order
    ref = SR.from_euler(order, angles, degrees=True)
    assert_same_rotation(m.local_rotations[:, 0].as_quat(), ref.as_quat(), atol=1e-14)
    # the product of elementary rotations, first channel leftmost
    prod = SR.identity(5)
    for k, a in enumerate(order):
        prod = prod * SR.from_euler(a.lower(), angles[:, k:k + 1], degrees=True)
    assert_same_rotation(m.local_rotations[:, 0].as_quat(), prod.as_quat(), atol=1e-14)


@pytest.mark.parametrize("root_order, other_order", [("ZYX", "ZXY"), ("XYZ", "ZXY"), ("ZXY", "YXZ"), ("YX", "XYZ")])
def test_root_order_differs_from_the_other_joints(root_order, other_order):
    """Common in real files (e.g. a ZYX root over ZXY limbs): every joint is decoded in
    its own order, also when that order occurs only once in the skeleton."""
    rng = np.random.default_rng(5)
    f = 7
    root_lab = " ".join(a + "rotation" for a in root_order)
    other_lab = " ".join(a + "rotation" for a in other_order)
    text = ("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
            f"  CHANNELS {3 + len(root_order)} Xposition Yposition Zposition {root_lab}\n"
            f"  JOINT Spine\n  {{\n    OFFSET 0 10 0\n    CHANNELS 3 {other_lab}\n"
            f"    JOINT Neck\n    {{\n      OFFSET 0 5 1\n      CHANNELS 3 {other_lab}\n"
            "      End Site\n      {\n        OFFSET 0 3 0\n      }\n    }\n  }\n}\n"
            f"MOTION\nFrames: {f}\nFrame Time: 0.033333\n")
    vals = np.concatenate([rng.normal(size=(f, 3)), rng.uniform(-170, 170, size=(f, len(root_order) + 6))], axis=1)
    text += "\n".join(" ".join(repr(float(v)) for v in row) for row in vals) + "\n"
    m = kinemath.parse_bvh(text)
    assert [m.skeleton.rotation_order(j) for j in range(3)] == [root_order, other_order, other_order]
    assert_same_rotation(m.local_rotations[:, 0].as_quat(),
                         SR.from_euler(root_order, vals[:, 3:3 + len(root_order)], degrees=True).as_quat(), atol=1e-14)
    sk = m.skeleton
    rot, trans = ref_local(sk.channels, sk.offsets, vals)
    pos, _ = ref_fk_homogeneous(sk.parents, rot, trans)
    np.testing.assert_allclose(m.fk()[0], pos, rtol=0, atol=1e-9)


def _chain_file(order, angles, root_pos) -> str:
    """5-joint skeleton with a branch; every joint in rotation order ``order``."""
    joints = [("Root", -1, [0, 0, 0]), ("Spine", 0, [0, 10, 1]), ("Head", 1, [0, 8, 0]),
              ("Arm", 1, [5, 6, -1]), ("Hand", 3, [7, 0, 0.5]), ("Leg", 0, [-3, -2, 0])]
    rot = " ".join(a + "rotation" for a in order)
    lines = ["HIERARCHY"]
    stack = []
    for name, parent, off in joints:
        while stack and stack[-1] != parent:
            stack.pop()
            lines.append("}")
        lines.append(("ROOT " if parent < 0 else "JOINT ") + name)
        lines.append("{")
        lines.append("OFFSET " + " ".join(map(str, off)))
        lines.append(("CHANNELS 6 Xposition Yposition Zposition " if parent < 0 else "CHANNELS 3 ") + rot)
        if name in ("Head", "Hand", "Leg"):
            lines += ["End Site", "{", "OFFSET 0 1 0", "}"]
        stack.append(joints.index((name, parent, off)))
    lines += ["}"] * len(stack)
    f = angles.shape[0]
    vals = np.concatenate([root_pos, angles.reshape(f, -1)], axis=1)
    lines += ["MOTION", f"Frames: {f}", "Frame Time: 0.05"]
    lines += [" ".join(repr(float(v)) for v in row) for row in vals]
    return "\n".join(lines) + "\n"


def test_zxy_file_equals_xyz_file_of_the_same_pose():
    """Independent check of the channel semantics: the same pose written in ZXY and in
    XYZ order (angles converted with scipy) gives the same FK positions."""
    rng = np.random.default_rng(11)
    f, j = 20, 6
    zxy = rng.uniform(-170, 170, size=(f, j, 3))
    zxy[:, :, 1] = rng.uniform(-80, 80, size=(f, j))  # keep away from gimbal lock
    xyz = SR.from_euler("ZXY", zxy.reshape(-1, 3), degrees=True).as_euler("XYZ", degrees=True).reshape(f, j, 3)
    root = rng.normal(size=(f, 3)) * 10
    m_zxy = kinemath.parse_bvh(_chain_file("ZXY", zxy, root))
    m_xyz = kinemath.parse_bvh(_chain_file("XYZ", xyz, root))
    assert m_zxy.skeleton.rotation_order(0) == "ZXY" and m_xyz.skeleton.rotation_order(0) == "XYZ"
    p1, r1 = m_zxy.fk()
    p2, r2 = m_xyz.fk()
    np.testing.assert_allclose(p1, p2, rtol=0, atol=1e-9)
    assert_same_rotation(r1, r2, atol=1e-12)
    # ... and both match scipy's reading of the ZXY angles
    sk = m_zxy.skeleton
    rot, trans = ref_local(sk.channels, sk.offsets, m_zxy.values)
    ref_pos, _ = ref_fk_homogeneous(sk.parents, rot, trans)
    np.testing.assert_allclose(p1, ref_pos, rtol=0, atol=1e-9)
    # the test has teeth: the extrinsic reading of the same numbers is far off
    wrong = rot.copy()
    nonend = ~sk.end_site
    wrong[:, nonend] = SR.from_euler("zxy", zxy.reshape(-1, 3), degrees=True).as_matrix().reshape(f, j, 3, 3)
    wrong_pos, _ = ref_fk_homogeneous(sk.parents, wrong, trans)
    assert np.abs(wrong_pos - p1).max() > 1.0


def test_several_roots():
    text = """HIERARCHY
ROOT A
{
  OFFSET 1 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT A1
  {
    OFFSET 0 1 0
    CHANNELS 1 Zrotation
  }
}
ROOT B
{
  OFFSET 0 0 5
  CHANNELS 2 Yrotation Xposition
  End Site
  {
    OFFSET 0 0 1
  }
}
ROOT C
{
  OFFSET 7 7 7
}
MOTION
Frames: 1
Frame Time: 0.5
1 2 3 90 90 -1
"""
    m = kinemath.parse_bvh(text)
    sk = m.skeleton
    assert sk.names == ["A", "A1", "B", "B_end", "C"]
    np.testing.assert_array_equal(sk.parents, [-1, 0, -1, 2, -1])
    np.testing.assert_array_equal(sk.end_site, [False, False, False, True, False])
    assert sk.channels == [("Xposition", "Yposition", "Zposition"), ("Zrotation",), ("Yrotation", "Xposition"), (),
                           ()]
    pos, rot = m.fk()
    # A at (1,2,3); A1 = A + (0,1,0) (A has no rotation); B at (-1, 0, 5) (x replaced);
    # B_end = B + Ry(90) (0,0,1) = B + (1, 0, 0); C at its offset
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 3, 3], [-1, 0, 5], [0, 0, 5], [7, 7, 7]], atol=1e-12)
    assert_same_rotation(rot[0, 1].as_quat(), SR.from_euler("z", 90, degrees=True).as_quat(), atol=1e-14)
    assert_identical(kinemath.parse_bvh(m.to_bvh()), m)


def test_numbers_exponents_and_signed_zero():
    text = BASE.replace("OFFSET 2 -1 0.5", "OFFSET 1E-05 -0 +2.5").replace(
        "1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1E-05 -0 1e+2 -2.5E-3 .5 5. 0.0 -0.0 1e0 +7 1.25e-300 -3e2")
    m = kinemath.parse_bvh(text)
    np.testing.assert_array_equal(bits(m.skeleton.offsets[3]), bits([1e-05, -0.0, 2.5]))
    row = [1e-05, -0.0, 100.0, -0.0025, 0.5, 5.0, 0.0, -0.0, 1.0, 7.0, 1.25e-300, -300.0]
    np.testing.assert_array_equal(bits(m.values[0]), bits(row))
    assert np.signbit(m.values[0, 1]) and np.signbit(m.skeleton.offsets[3, 1])
    assert_identical(kinemath.parse_bvh(m.to_bvh()), m)


@pytest.mark.parametrize("ft", ["0.0083333", ".0083333", "0.016666666666666666", "1E-2", "0.1", "0.03333333333333333"])
def test_frame_time_exact(ft):
    m = kinemath.parse_bvh(BASE.replace("0.0333333", ft))
    assert bits(m.frame_time) == bits(float(ft))
    assert bits(kinemath.parse_bvh(m.to_bvh()).frame_time) == bits(float(ft))


def test_frames_zero_and_no_channels():
    text = "HIERARCHY\nROOT a\n{\nOFFSET 1 2 3\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n"
    m = kinemath.parse_bvh(text)
    assert len(m) == 0 and m.values.shape == (0, 1)
    pos, rot = m.fk()
    assert pos.shape == (0, 1, 3)
    # no channels at all: the frame count comes from the header
    m = kinemath.parse_bvh("HIERARCHY\nROOT a\n{\nOFFSET 1 2 3\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n")
    assert len(m) == 3 and m.values.shape == (3, 0)
    np.testing.assert_array_equal(m.fk()[0], [[[1, 2, 3]]] * 3)


def test_frame_count_mismatch():
    more = BASE + "7 8 9 0 0 0 0 0 0 0 0 0\n"
    with pytest.raises(BvhError) as e:
        kinemath.parse_bvh(more)
    assert e.value.line == 26  # the unexpected third row
    m = kinemath.parse_bvh(more, accept_frame_count_mismatch=True)
    assert len(m) == 3
    np.testing.assert_array_equal(m.values[2], [7, 8, 9] + [0] * 9)
    fewer = BASE.replace("Frames: 2", "Frames: 5")
    with pytest.raises(BvhError) as e:
        kinemath.parse_bvh(fewer)
    assert e.value.line in (BASE_FRAMES_LINE, BASE_ROW_LINES[-1] + 1), str(e.value)
    assert "5" in str(e.value) and "2" in str(e.value)
    m = kinemath.parse_bvh(fewer, accept_frame_count_mismatch=True)
    assert len(m) == 2
    np.testing.assert_array_equal(m.values, BASE_VALUES)
    # written back, the header says what is there
    assert "Frames: 2" in m.to_bvh()
    none = BASE.replace("Frames: 2", "Frames: 1").rsplit("1 2 3", 1)[0]
    m = kinemath.parse_bvh(none, accept_frame_count_mismatch=True)
    assert len(m) == 0


def test_read_bvh_option(tmp_path):
    p = tmp_path / "m.bvh"
    p.write_text(BASE.replace("Frames: 2", "Frames: 3"))
    with pytest.raises(BvhError):
        kinemath.read_bvh(p)
    assert len(kinemath.read_bvh(p, accept_frame_count_mismatch=True)) == 2
    assert len(kinemath.read_bvh(str(p), accept_frame_count_mismatch=True)) == 2


def _large_file(tmp_path, frames=12_000, bad_row=None):
    """A file of about 2 MB (read into a numpy array, see ``kinemath.bvh._read_file``)
    and the values written into it, each in its exact (repr) form."""
    values = np.random.default_rng(9).uniform(-180, 180, (frames, 12))
    rows = [" ".join(repr(float(v)) for v in row) for row in values]
    if bad_row is not None:
        rows[bad_row] = rows[bad_row].replace(" ", " x", 1)
    head = BASE.split("Frames:")[0] + f"Frames: {frames}\nFrame Time: 0.0333333\n"
    p = tmp_path / "large.bvh"
    p.write_bytes((head + "\n".join(rows) + "\n").encode())
    assert p.stat().st_size > kinemath.bvh._ARRAY_READ_BYTES
    return p, values, head.count("\n")


def test_read_bvh_large_file(tmp_path):
    p, values, _ = _large_file(tmp_path)
    m = kinemath.read_bvh(p)
    assert m.values.view(np.uint64).tolist() == values.view(np.uint64).tolist()
    assert m.skeleton.names == ["Hips", "Chest", "Chest_end", "Leg"]


def test_read_bvh_large_malformed_file_names_path_and_line(tmp_path):
    p, _, header_lines = _large_file(tmp_path, bad_row=7_000)
    with pytest.raises(BvhError) as e:
        kinemath.read_bvh(p)
    assert e.value.line == header_lines + 7_001
    assert e.value.source == str(p)
    assert str(e.value).startswith(f"{p}: line {header_lines + 7_001}, column ")


def test_read_bvh_file_that_grew_while_read(tmp_path, monkeypatch):
    # the size seen before reading is short of the file: the rest is read too
    p, values, _ = _large_file(tmp_path)
    real = kinemath.bvh.os.fstat

    class Shorter:
        def __init__(self, st):
            self.st_size = st.st_size - 1000

    monkeypatch.setattr(kinemath.bvh.os, "fstat", lambda fd: Shorter(real(fd)))
    m = kinemath.read_bvh(p)
    assert m.values.view(np.uint64).tolist() == values.view(np.uint64).tolist()


# ---------------------------------------------------------------------------------------
# Malformed input
# ---------------------------------------------------------------------------------------


def _raises_at(text, line=None, column=None, **kw) -> BvhError:
    with pytest.raises(BvhError) as e:
        kinemath.parse_bvh(text, **kw)
    err = e.value
    assert isinstance(err, ValueError)
    if line is not None:
        assert err.line == line, f"line {err.line} != {line}: {err}"
    if column is not None:
        assert err.column == column, f"column {err.column} != {column}: {err}"
    m = re.match(r"<string>: line (\d+), column (\d+): .+", str(err))
    assert m, str(err)
    assert (int(m.group(1)), int(m.group(2))) == (err.line, err.column)
    return err


def _token_ends(text):
    return [mo.end() for mo in re.finditer(r"[^\s{}]+|[{}]", text)]


def test_truncated_at_every_token():
    text = BASE.rstrip("\n")
    ends = _token_ends(text)
    motion_at = text.index("Frame Time: 0.0333333") + len("Frame Time: 0.0333333")
    row_ends = [len(ln) + sum(len(x) + 1 for x in text.split("\n")[: i]) for i, ln in enumerate(text.split("\n"))]
    complete_rows = {motion_at: 0, row_ends[BASE_ROW_LINES[0] - 1]: 1, row_ends[BASE_ROW_LINES[1] - 1]: 2}
    for e in ends:
        prefix = text[:e]
        last_line = prefix.count("\n") + 1
        if e == len(text):
            assert_is_base(kinemath.parse_bvh(prefix))
            continue
        with pytest.raises(BvhError) as err:
            kinemath.parse_bvh(prefix)
        if e < motion_at:
            # the hierarchy or header is cut: the error is at the end of the input
            assert err.value.line == last_line, (prefix[-30:], str(err.value))
        elif e in complete_rows:
            # whole rows but fewer than declared
            assert err.value.line in (BASE_FRAMES_LINE, last_line), str(err.value)
        else:
            # a row cut short: the error is on that row
            assert err.value.line == last_line, str(err.value)
        # with the option, prefixes ending at a row boundary are fine
        if e in complete_rows:
            m = kinemath.parse_bvh(prefix, accept_frame_count_mismatch=True)
            assert len(m) == complete_rows[e]
            np.testing.assert_array_equal(m.values, np.array(BASE_VALUES)[: complete_rows[e]].reshape(-1, 12))
        else:
            with pytest.raises(BvhError) as err2:
                kinemath.parse_bvh(prefix, accept_frame_count_mismatch=True)
            assert err2.value.line == last_line, str(err2.value)


def test_truncated_at_every_byte_never_crashes():
    data = BASE.encode()
    for n in range(len(data)):
        try:
            m = kinemath.parse_bvh(data[:n])
        except BvhError as e:
            assert isinstance(e.line, int) and isinstance(e.column, int) and e.line >= 1 and e.column >= 1
        else:
            # only a cut inside the very last number can still parse
            assert n > len(data) - 6, n
            assert m.values.shape == (2, 12)


def test_truncated_sample_header_at_every_token():
    text = read_text(kinemath.sample_bvh("bvhio_example.bvh"))
    header_end = text.index("MOTION")
    for e in _token_ends(text[:header_end]):
        prefix = text[:e]
        with pytest.raises(BvhError) as err:
            kinemath.parse_bvh(prefix)
        assert err.value.line == prefix.count("\n") + 1


# (old, new, line, offending token): the reported line is that of the offending token
# (the first token that cannot be part of a valid file), the column that of its first
# occurrence on that line -- or, for (marker, k), k characters into the first occurrence
# of marker; None where the column is not checked.
MALFORMED = [
    # CHANNELS count disagreeing with the labels
    ("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation Xrotation Yrotation", 9, "Yrotation"),
    # too few labels: the next token (`}` of Leg, line 19) is where a label was due
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 4 Xrotation Yrotation Zrotation", 19, "}"),
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 7 Xrotation Yrotation Zrotation", 18, "7"),
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS -1 Xrotation Yrotation Zrotation", 18, "-1"),
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS x Xrotation Yrotation Zrotation", 18, "x"),
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 3 Xrotation Yrotation Wrotation", 18, "Wrotation"),
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 3 Xrotation Yrotation Xrotation", 18,
     ("Yrotation Xrotation", 10)),  # duplicate label
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 3 Xrotation Yrotation Zrotation Xposition", 18, "Xposition"),
    ("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS", 19, "}"),
    # braces
    ("ROOT Hips\n{", "ROOT Hips\n", 4, "OFFSET"),  # OFFSET where `{` belongs
    ("  JOINT Leg\n  {", "  JOINT Leg\n", 17, "OFFSET"),
    ("    End Site\n    {", "    End Site\n", 12, "OFFSET"),
    # End Site's `}` missing: Chest's `}` closes it, Leg becomes Chest's child, and the
    # first token that cannot fit is MOTION where Hips' `}` is due
    ("      OFFSET 0 3 0\n    }", "      OFFSET 0 3 0\n", 21, "MOTION"),
    ("}\nMOTION", "MOTION", 20, "MOTION"),  # root not closed
    ("}\nMOTION", "}\n}\nMOTION", 21, "}"),  # one `}` too many
    ("ROOT Hips", "ROOT {", 2, "{"),  # missing name
    ("  JOINT Leg\n  {", "  JOINT Leg {{", 15, ("{{", 1)),
    # missing or non-numeric OFFSET
    ("OFFSET 0 5.5 0", "OFFSET 0 five 0", 8, "five"),
    ("OFFSET 0 5.5 0", "OFFSET 0 5.5", 9, "CHANNELS"),
    ("OFFSET 0 5.5 0", "OFFSET 0 5..5 0", 8, "5..5"),
    ("OFFSET 0 5.5 0", "OFFSET 0 nan 0", 8, "nan"),
    ("OFFSET 0 5.5 0", "OFFSET 0 inf 0", 8, "inf"),
    ("OFFSET 0 5.5 0", "OFFSET 0 1e400 0", 8, "1e400"),
    ("    OFFSET 0 5.5 0\n", "", 9, "End"),  # no OFFSET (CHANNELS may come first)
    # header
    ("HIERARCHY", "HIERARCHIE", 1, "HIERARCHIE"),
    ("MOTION\n", "", 21, "Frames:"),
    ("Frames: 2", "Frames: two", 22, "two"),
    ("Frames: 2", "Frames: -2", 22, "-2"),
    ("Frames: 2", "Frames: 2.0", 22, "2.0"),
    ("Frames: 2", "Frame: 2", 22, "Frame:"),
    ("Frame Time: 0.0333333", "Frame Time: -0.1", 23, "-0.1"),
    ("Frame Time: 0.0333333", "Frame Time: fast", 23, "fast"),
    ("Frame Time: 0.0333333", "Frame Tim: 0.0333333", 23, "Tim:"),
    # rows: non-numeric, too short, too long
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1 2 3 10 20 30 -5 x 25 1.5 -2.5 3.5", 24, "x"),
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5.", 24, "3.5."),
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1 2 3 10 20 30 -5 15 25 1.5 -2.5 nan", 24, "nan"),
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5,", 24, "3.5,"),
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1,2,3,10,20,30,-5,15,25,1.5,-2.5,3.5", 24, "1,2"),
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1 2 3 10 20 30 -5 15 25 1.5 -2.5", 24, None),
    ("1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5", "1 2 3 10 20 30 -5 15 25 1.5 -2.5 3.5 9", 24, ("3.5 9", 4)),
    ("4 5 6 40 50 60 -45 -15 35 -1.5 2.5 -3.5", "4 5 6 40 50 60 -45 -15 35 -1.5 2.5", 25, None),
    ("4 5 6 40 50 60 -45 -15 35 -1.5 2.5 -3.5", "4 5 6 40 50 60 -45 -15 35 -1.5 2.5 -3.5 0 0", 25, ("-3.5 0 0", 5)),
    ("4 5 6 40 50 60 -45 -15 35 -1.5 2.5 -3.5", "4 5 6 40 50 60\n-45 -15 35 -1.5 2.5 -3.5", 25, None),
]


@pytest.mark.parametrize("old, new, line, token", MALFORMED)
def test_malformed(old, new, line, token):
    assert old in BASE
    text = BASE.replace(old, new, 1)
    column = None
    if token is not None:
        marker, k = token if isinstance(token, tuple) else (token, 0)
        column = text.split("\n")[line - 1].index(marker) + 1 + k
    err = _raises_at(text, line, column)
    assert "line" in str(err)


def test_malformed_row_in_the_middle_of_a_sample(sample):
    """A row too short / too long / non-numeric in the middle of a real clip: the
    reported line is that row's line."""
    name, path, m = sample
    if len(m) < 2:
        pytest.skip("needs at least two rows")
    text = read_text(path)
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    first_row = next(i for i, ln in enumerate(lines) if ln.strip().startswith("Frame Time")) + 1
    k = first_row + len(m) // 2  # 0-based index of a row line
    assert lines[k].split()
    for mutate in (lambda ln: " ".join(ln.split()[:-1]), lambda ln: ln + " 1.0",
                   lambda ln: ln.replace(ln.split()[3], "oops", 1)):
        bad = lines.copy()
        bad[k] = mutate(bad[k])
        _raises_at("\n".join(bad), line=k + 1)


@pytest.mark.parametrize("text", [b"", b" ", b"\n\n\n", b"\r\n", b"\t \t", b"\xef\xbb\xbf", b"\x00"])
def test_empty_or_blank(text):
    err = _raises_at(text)
    assert err.line == 1 + text.count(b"\n") + (text.count(b"\r") - text.count(b"\r\n"))


def test_random_bytes():
    rng = np.random.default_rng(1234)
    for _ in range(300):
        n = int(rng.integers(0, 400))
        data = rng.integers(0, 256, size=n, dtype=np.uint8).tobytes()
        for d in (data, b"HIERARCHY\nROOT a\n{\n" + data):
            with pytest.raises(BvhError) as e:
                kinemath.parse_bvh(d)
            assert e.value.line >= 1 and e.value.column >= 1


def test_random_mutations_raise_or_parse_validly():
    """Mutants of a valid file (tokens deleted / duplicated / replaced, random bytes
    inserted): each raises BvhError or parses into a consistent Motion that round-trips."""
    rng = np.random.default_rng(99)
    base = BASE.encode()
    tokens = [(mo.start(), mo.end()) for mo in re.finditer(rb"\S+", base)]
    junk = [b"{", b"}", b"0", b"-1e3", b"JOINT", b"End", b"Site", b"OFFSET", b"CHANNELS", b"3", b"\n", b"\r",
            b"\xff", b"\xc3\xa9", b"Xrotation", b"MOTION", b"Frames:", b"nan", b"\t", b"\x00"]
    parsed = 0
    for _ in range(1500):
        data = bytearray(base)
        for _ in range(int(rng.integers(1, 4))):
            s, e = tokens[int(rng.integers(len(tokens)))]
            kind = int(rng.integers(4))
            if kind == 0:
                data[s:e] = b""
            elif kind == 1:
                data[s:e] = data[s:e] + b" " + data[s:e]
            elif kind == 2:
                data[s:e] = junk[int(rng.integers(len(junk)))]
            else:
                p = int(rng.integers(len(data)))
                data[p:p] = rng.integers(0, 256, size=int(rng.integers(1, 4)), dtype=np.uint8).tobytes()
        try:
            m = kinemath.parse_bvh(bytes(data))
        except BvhError as e:
            assert e.line >= 1 and e.column >= 1
            continue
        parsed += 1
        sk = m.skeleton
        assert m.values.shape == (len(m), sum(len(c) for c in sk.channels))
        assert np.all(sk.parents < np.arange(len(sk)))
        assert np.all(np.isfinite(m.values)) and np.all(np.isfinite(sk.offsets))
        assert_identical(kinemath.parse_bvh(m.to_bvh()), m)
    assert parsed > 0  # some mutations (e.g. a changed number) are valid files


def test_invalid_utf8():
    # in a number: an error at that token
    _raises_at(BASE.encode().replace(b"-2.5 3.5\n", b"-2.5 3.\xff5\n"), line=24)
    _raises_at(BASE.encode().replace(b"OFFSET 2 -1 0.5", b"OFFSET 2 \xc3\x28 0.5"), line=17, column=14)
    # in a keyword: an error at that token
    _raises_at(BASE.encode().replace(b"MOTION", b"MOTI\xffN"), line=21, column=1)
    _raises_at(BASE.encode().replace(b"CHANNELS 3 Z", b"CHANNELS 3 \xfe"), line=9, column=16)
    # in a name: the file's names are Latin-1, one character per byte
    for raw in (b"Ch\xffest", b"\xc3", b"\xed\xa0\x80x", b"\xf8\x88\x80\x80\x80", b"\x80\x9f"):
        data = BASE.encode().replace(b"JOINT Chest", b"JOINT " + raw)
        m = kinemath.parse_bvh(data)
        assert m.skeleton.name_encoding == "latin-1"
        assert m.skeleton.names[1] == "".join(chr(b) for b in raw)
        assert m.skeleton.names[2] == m.skeleton.names[1] + "_end"
        np.testing.assert_array_equal(m.values, BASE_VALUES)


def test_str_with_lone_surrogate_gives_bvherror():
    """A str that cannot be encoded as UTF-8 (a lone surrogate, as produced by
    ``errors='surrogateescape'``) is malformed input: BvhError, not UnicodeEncodeError."""
    with pytest.raises(BvhError):
        kinemath.parse_bvh(BASE.replace("Chest", "Ch\udcffest"))


def test_error_message_format_and_columns(tmp_path):
    # tabs count as one column: "\tOFFSET\t0\tfive" puts `five` in column 11
    text = BASE.replace("    OFFSET 0 5.5 0", "\tOFFSET\t0\tfive 0")
    err = _raises_at(text, line=8, column=11)
    assert "five" in str(err)
    # columns count characters, not bytes: in "  JOINT Lég日本{{" (line 15) the second
    # `{` (where OFFSET is due) is character 15 (byte 20)
    text = BASE.replace("  JOINT Leg\n  {", "  JOINT Lég日本{{")
    _raises_at(text, line=15, column=15)
    _raises_at(text.encode("utf-8"), line=15, column=15)
    p = tmp_path / "bad file.bvh"
    p.write_text(BASE.replace("Frames: 2", "Frames: x"))
    with pytest.raises(BvhError) as e:
        kinemath.read_bvh(p)
    assert str(e.value).startswith(f"{p}: line 22, column 9: "), str(e.value)
    assert (e.value.line, e.value.column) == (22, 9)
    with pytest.raises(BvhError) as e:
        kinemath.parse_bvh(BASE.replace("Frames: 2", "Frames: x"), source="clip.bvh")
    assert str(e.value).startswith("clip.bvh: line 22, column 9: ")


def test_bom_line_numbers():
    err = _raises_at("\ufeff" + BASE.replace("OFFSET 0 5.5 0", "OFFSET 0 x 0"), line=8, column=14)
    assert err


def test_bom_is_skipped_and_not_written(tmp_path):
    p = tmp_path / "bom.bvh"
    p.write_bytes(b"\xef\xbb\xbf" + BASE.encode())
    m = kinemath.read_bvh(p)
    assert_is_base(m)
    assert m.skeleton.name_encoding == "utf-8"
    m.write_bvh(tmp_path / "out.bvh")
    assert (tmp_path / "out.bvh").read_bytes().startswith(b"HIERARCHY\n")
    # not at the start: U+FEFF is an ordinary name character
    m = kinemath.parse_bvh(BASE.replace("JOINT Chest", "JOINT \ufeffChest"))
    assert m.skeleton.names[1] == "\ufeffChest"


# ---------------------------------------------------------------------------------------
# Round trips of hand-built motions
# ---------------------------------------------------------------------------------------


def test_round_trip_hand_made_files(tmp_path):
    rng = np.random.default_rng(8)
    texts = [BASE, channel_file(rng.uniform(-90, 90, size=(3, 21))),
             _chain_file("YZX", rng.uniform(-90, 90, size=(4, 6, 3)), rng.normal(size=(4, 3)))]
    for k, t in enumerate(texts):
        m = kinemath.parse_bvh(t)
        p = tmp_path / f"{k}.bvh"
        m.write_bvh(p)
        assert_identical(kinemath.read_bvh(p), m)


def test_round_trip_awkward_floats():
    rng = np.random.default_rng(21)
    vals = rng.normal(size=(4, 12)) * 10.0 ** rng.integers(-300, 300, size=(4, 12))
    vals[0, :4] = [np.nextafter(0, 1), -np.nextafter(0, 1), np.finfo(float).max, -0.0]
    vals[1, :3] = [0.1 + 0.2, 1 / 3, np.pi]
    m = kinemath.parse_bvh(BASE)
    m2 = kinemath.Motion(m.skeleton, vals, 1 / 120)
    assert_identical(kinemath.parse_bvh(m2.to_bvh()), m2)


# ---------------------------------------------------------------------------------------
# Names: to the end of the line, End Site names, Latin-1, duplicates
# ---------------------------------------------------------------------------------------

# A 3ds Max Biped-style file in the writer's own layout (so that it round-trips byte for
# byte): names with spaces, a named and a plain End Site.
BIPED = fixture("biped.bvh")
BIPED_NAMES = ["Bip01", "Bip01 Pelvis", "Bip01 L Thigh", "Bip01 L Toe0Nub", "Bip01 R Thigh", "Bip01 R Thigh_end"]


def test_names_with_spaces(tmp_path):
    m = kinemath.parse_bvh(BIPED)
    sk = m.skeleton
    assert sk.names == BIPED_NAMES
    np.testing.assert_array_equal(sk.parents, [-1, 0, 1, 2, 1, 4])
    np.testing.assert_array_equal(sk.end_site, [False, False, False, True, False, True])
    np.testing.assert_array_equal(sk.offsets[2], [1, -2, 0])
    assert m.values.shape == (2, 15) and m.values[1, -1] == -15
    assert sk.index("Bip01 L Thigh") == 2
    # written back byte for byte (file and text)
    p = tmp_path / "biped.bvh"
    p.write_bytes(BIPED.encode())
    out = tmp_path / "out.bvh"
    kinemath.read_bvh(p).write_bvh(out)
    assert out.read_bytes() == BIPED.encode()
    assert m.to_bvh() == BIPED


@pytest.mark.parametrize("variant", {
    "crlf": lambda s: s.replace("\n", "\r\n"),
    "cr-only": lambda s: s.replace("\n", "\r"),
    "trailing-blanks": lambda s: s.replace("\n", " \t \n"),
    "brace-on-name-line": lambda s: re.sub(r"(ROOT|JOINT) ([^\n]+)\n\s*\{", r"\1 \2 {", s),
    "brace-glued": lambda s: re.sub(r"(ROOT|JOINT) ([^\n]+)\n\s*\{", r"\1 \2{", s),
    "end-site-brace-on-line": lambda s: s.replace("Toe0Nub\n\t\t\t{", "Toe0Nub {"),
    "name-on-next-line": lambda s: s.replace("ROOT Bip01\n", "ROOT\n  Bip01\n"),
}.items(), ids=lambda v: v[0])
def test_names_with_spaces_layout_variants(variant):
    text = variant[1](BIPED)
    assert text != BIPED
    m = kinemath.parse_bvh(text)
    assert m.skeleton.names == BIPED_NAMES
    assert_identical(m, kinemath.parse_bvh(BIPED))
    assert m.to_bvh() == BIPED


def test_one_line_hierarchy_names_stop_at_braces():
    m = kinemath.parse_bvh("HIERARCHY ROOT a b { OFFSET 0 0 0 CHANNELS 1 Xrotation JOINT c d{OFFSET 1 0 0} "
                           "End Site e f { OFFSET 0 1 0 } End Site { OFFSET 0 0 1 } } MOTION Frames: 1 "
                           "Frame Time: 1\n5\n")
    assert m.skeleton.names == ["a b", "c d", "e f", "a b_end"]
    np.testing.assert_array_equal(m.skeleton.parents, [-1, 0, 0, 0])
    np.testing.assert_array_equal(m.skeleton.end_site, [False, False, True, True])


@pytest.mark.parametrize("case", fixture_json("malformed.json")["cases"], ids=lambda c: repr(c["text"])[:40])
def test_malformed_texts_keep_line_column_and_message(case):
    """The table shared with the Rust tests: names in the wrong place, empty or cut
    headers, values without channels."""
    err = _raises_at(case["text"], line=case["line"], column=case["column"])
    assert case["message"] in str(err)


SMALL = fixture("small.bvh")


@pytest.mark.parametrize("case", fixture_json("small_edits.json")["cases"],
                         ids=lambda c: f"{c['old']!r}->{c['new']!r}"[:50])
def test_malformed_edits_of_small_keep_line_column_and_message(case):
    """The table shared with the Rust tests: every ``old`` of ``small.bvh`` replaced by
    ``new`` (hierarchy, header and frame rows)."""
    assert case["old"] in SMALL
    err = _raises_at(SMALL.replace(case["old"], case["new"]), line=case["line"], column=case["column"])
    assert case["message"] in str(err)


def test_end_site_names():
    text = BASE.replace("    End Site\n", "    End Site Chest Nub\n")
    m = kinemath.parse_bvh(text)
    assert m.skeleton.names == ["Hips", "Chest", "Chest Nub", "Leg"]
    assert m.skeleton.end_site[2]
    assert "\t\tEnd Site Chest Nub\n" in m.to_bvh()
    assert_identical(kinemath.parse_bvh(m.to_bvh()), m)
    # a plain End Site: <parent>_end, written plain
    m = kinemath.parse_bvh(BASE)
    assert m.skeleton.names[2] == "Chest_end"
    assert "\t\tEnd Site\n" in m.to_bvh()


END_SITE_NAMES = fixture_json("end_site_names.json")["files"]


@pytest.mark.parametrize("file", sorted(END_SITE_NAMES))
def test_generated_end_site_names_never_collide(file, tmp_path):
    """Files (shared with the Rust tests) where a plain End Site's ``<parent>_end`` is
    taken by a real joint or a named end site: the generated names step over it."""
    text, want = fixture(file), END_SITE_NAMES[file]
    m = kinemath.parse_bvh(text)
    names = m.skeleton.names
    assert names == want["names"]
    assert len(set(names)) == len(names)
    np.testing.assert_array_equal(m.skeleton.end_site, want["end_site"])
    # generated names are written as plain End Sites: byte-identical
    assert m.to_bvh() == text
    p = tmp_path / "c.bvh"
    m.write_bvh(p)
    assert p.read_bytes() == text.encode()


def test_duplicate_names_are_kept_and_index_refuses_them():
    text = BASE.replace("JOINT Leg", "JOINT Chest")
    m = kinemath.parse_bvh(text)
    sk = m.skeleton
    assert sk.names == ["Hips", "Chest", "Chest_end", "Chest"]
    assert m.to_bvh() == kinemath.parse_bvh(m.to_bvh()).to_bvh()
    assert_identical(kinemath.parse_bvh(m.to_bvh()), m)
    with pytest.raises(ValueError, match=r"^joint name 'Chest' is ambiguous: joints 1 and 3 are named so; use an "
                                         r"index$"):
        sk.index("Chest")
    with pytest.raises(ValueError, match=r"^no joint named 'Nope'$"):
        sk.index("Nope")
    assert sk.index("Hips") == 0 and sk.index("Chest_end") == 2
    three = kinemath.Skeleton(["a", "b", "a", "a"], [-1, 0, 0, 1], np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"joints 0, 2 and 3 are named so"):
        three.index("a")


def _latin1_base(name: bytes) -> bytes:
    return BASE.encode().replace(b"JOINT Chest", b"JOINT " + name)


def test_latin1_names_round_trip_byte_for_byte(tmp_path):
    data = _latin1_base(b"Caf\xe9 Br\xfcst")
    p = tmp_path / "latin1.bvh"
    p.write_bytes(data)
    for m in (kinemath.read_bvh(p), kinemath.read_bvh(str(p)), kinemath.parse_bvh(data),
              kinemath.parse_bvh(bytearray(data)), kinemath.parse_bvh(memoryview(data))):
        sk = m.skeleton
        assert sk.name_encoding == "latin-1"
        assert sk.names == ["Hips", "Café Brüst", "Café Brüst_end", "Leg"]
        np.testing.assert_array_equal(m.values, BASE_VALUES)
    out = tmp_path / "out.bvh"
    m.write_bvh(out)
    written = out.read_bytes()
    line = [ln for ln in written.split(b"\n") if b"JOINT Caf" in ln]
    assert line == [b"\tJOINT Caf\xe9 Br\xfcst"]
    assert [ln.strip() for ln in data.split(b"\n") if b"JOINT Caf" in ln] == [line[0].strip()]
    assert_identical(kinemath.read_bvh(out), m)
    assert kinemath.read_bvh(out).skeleton.name_encoding == "latin-1"
    assert kinemath.bvh.format_bvh_bytes(m) == written
    # the text form holds the characters; parsed as text its names are UTF-8
    text = m.to_bvh()
    assert "\tJOINT Café Brüst\n" in text
    t = kinemath.parse_bvh(text)
    assert t.skeleton.names == m.skeleton.names and t.skeleton.name_encoding == "utf-8"
    assert t.skeleton == m.skeleton  # equality ignores the encoding
    # a copy keeps the encoding
    assert m.skeleton.copy().name_encoding == "latin-1"


def test_long_motions_are_written_as_their_rows_repeated(tmp_path):
    """A clip long enough to be written in parallel pieces (over 2**17 values) gives
    the rows of the same clip written alone, repeated; Latin-1 names too."""
    for m in (kinemath.read_bvh(kinemath.sample_bvh("bvh_anim_parser_sword_attack.bvh")),
              kinemath.parse_bvh(_latin1_base(b"Caf\xe9 Br\xfcst"))):
        k = -(-(3 << 16) // m.values.size) + 1
        long = kinemath.Motion.concatenate([m] * k)
        assert long.values.size > 3 << 16
        short_bytes, long_bytes = kinemath.bvh.format_bvh_bytes(m), kinemath.bvh.format_bvh_bytes(long)
        head, _, rows = short_bytes.partition(b"Frame Time:")
        long_head, _, long_rows = long_bytes.partition(b"Frame Time:")
        assert long_head == head.replace(f"Frames: {len(m)}".encode(), f"Frames: {len(long)}".encode())
        time_line, _, rows = rows.partition(b"\n")
        assert long_rows == time_line + b"\n" + rows * k
        back = kinemath.parse_bvh(long_bytes)
        assert back.skeleton.name_encoding == m.skeleton.name_encoding
        np.testing.assert_array_equal(back.values.view(np.uint64), long.values.view(np.uint64))
        out = tmp_path / "long.bvh"
        long.write_bvh(out)
        assert out.read_bytes() == long_bytes
        assert long.to_bvh().encode("latin-1" if m.skeleton.name_encoding == "latin-1" else "utf-8") == long_bytes


def test_utf8_file_with_latin1_looking_text_stays_utf8():
    m = kinemath.parse_bvh(_latin1_base("Café".encode()))
    assert m.skeleton.name_encoding == "utf-8" and m.skeleton.names[1] == "Café"
    assert kinemath.bvh.format_bvh_bytes(m).count("JOINT Café".encode()) == 1


def test_latin1_skeleton_is_written_as_utf8_when_latin1_would_not_read_back(tmp_path):
    m = kinemath.parse_bvh(_latin1_base(b"Caf\xe9"))
    for name, expected in [("Hip日本", "Hip日本".encode()), ("Ã©", "Ã©".encode()), ("plain", b"plain")]:
        sk = m.skeleton.copy()
        sk.names[1] = name
        sk.names[2] = name + "_end"
        mm = kinemath.Motion(sk, m.values, m.frame_time)
        data = kinemath.bvh.format_bvh_bytes(mm)
        assert b"JOINT " + expected + b"\n" in data
        back = kinemath.parse_bvh(data)
        assert back.skeleton.names == sk.names and back.skeleton.name_encoding == "utf-8"


def test_name_encoding_is_validated():
    with pytest.raises(ValueError, match=r"`name_encoding` must be 'utf-8' or 'latin-1', got 'ascii'\."):
        kinemath.Skeleton(["a"], [-1], [[0, 0, 0]], name_encoding="ascii")


def test_unwritable_names_are_rejected_by_the_writer():
    m = kinemath.parse_bvh(BASE)
    for bad in [" Chest", "Chest ", "Ch\nest", "Ch{est", "", "a\rb"]:
        sk = m.skeleton.copy()
        sk.names[1] = bad
        with pytest.raises(ValueError, match=r"invalid Bvh: joint 1: name .* is empty, has leading or trailing "
                                             r"whitespace, or contains a line break or a brace"):
            kinemath.Motion(sk, m.values, m.frame_time).to_bvh()


def test_parse_bvh_rejects_paths_and_other_types(tmp_path):
    import pathlib

    with pytest.raises(TypeError, match=r"`text` must be str or bytes, got pathlib\.\w*Path; use kinemath\.read_bvh"):
        kinemath.parse_bvh(pathlib.Path(tmp_path / "x.bvh"))
    with pytest.raises(TypeError, match=r"`text` must be str or bytes, got builtins\.int"):
        kinemath.parse_bvh(3)


# ---------------------------------------------------------------------------------------
# The PyPI readers `bvh` (0.3) and `bvhio` (1.5.4)
# ---------------------------------------------------------------------------------------


def test_against_pypi_bvh(sample):
    """`bvh` 0.3 exposes the joints (without End Sites), offsets, channels, parents, the
    frame count and frame time, and the motion rows as strings; it has no FK, so FK is
    computed with scipy from what *it* parsed.

    Known limitation of `bvh` 0.3: its tokenizer only emits a line when it sees a line
    end, so the last frame row is dropped when the file does not end with a newline
    (walk60, walk_forward, fairmotion); we compare the rows it read."""
    from bvh import Bvh

    name, path, m = sample
    with open(path) as f:
        text = f.read()
    b = Bvh(text)
    sk = m.skeleton
    nonend = [j for j in range(len(sk)) if not sk.end_site[j]]
    bnames = b.get_joints_names()
    assert bnames == [sk.names[j] for j in nonend]
    for jn in bnames:
        j = sk.index(jn)
        assert b.joint_offset(jn) == tuple(sk.offsets[j])
        assert tuple(b.joint_channels(jn)) == sk.channels[j]
        pi = b.joint_parent_index(jn)
        assert (pi == -1 and sk.parents[j] == -1) or bnames[pi] == sk.names[sk.parents[j]]
    assert b.nframes == len(m)
    assert b.frame_time == m.frame_time
    rows = np.array([[float(x) for x in r] for r in b.frames])
    expected_rows = len(m) if text.endswith("\n") else len(m) - 1
    assert rows.shape == (expected_rows, m.values.shape[1])
    np.testing.assert_array_equal(rows, m.values[:expected_rows])
    # FK from bvh's parse (scipy) vs kinemath
    offsets = np.array([b.joint_offset(jn) for jn in bnames])
    channels = [tuple(b.joint_channels(jn)) for jn in bnames]
    parents = np.array([b.joint_parent_index(jn) for jn in bnames])
    rot, trans = ref_local(channels, offsets, rows)
    ref_pos, ref_rot = ref_fk_homogeneous(parents, rot, trans)
    pos, grot = m.fk()
    np.testing.assert_allclose(pos[:expected_rows, nonend], ref_pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(grot[:expected_rows, nonend].as_matrix(), ref_rot, rtol=0, atol=1e-9)


def _glm_quat_xyzw(q):
    return [q.x, q.y, q.z, q.w]


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # bvhio's `import glm`
def test_against_bvhio(sample):
    """`bvhio` 1.5.4 keeps offsets, positions and quaternions in single precision (PyGLM
    vec3 / quat), so agreement is to float32 accuracy. It stores an End Site as an
    attribute of its parent (default (0, 1, 0) when there is none, e.g. fairmotion's leaf
    joint, which we skip) rather than as a joint."""
    import bvhio

    name, path, m = sample
    sk = m.skeleton
    b = bvhio.readAsBvh(path)
    lay = [j for j, _, _ in b.Root.layout()]
    nonend = [j for j in range(len(sk)) if not sk.end_site[j]]
    assert [j.Name for j in lay] == [sk.names[j] for j in nonend]
    assert b.FrameCount == len(m)
    assert b.FrameTime == m.frame_time
    lq, lt = m.local_rotations, m.local_translations
    scale = max(1.0, np.abs(sk.offsets).max(), np.abs(lt).max())
    for bj, j in zip(lay, nonend):
        np.testing.assert_allclose(list(bj.Offset), sk.offsets[j], rtol=1e-6, atol=1e-6)
        assert tuple(bj.Channels) == sk.channels[j]
        ends = [c for c in np.flatnonzero(sk.parents == j) if sk.end_site[c]]
        if ends:
            np.testing.assert_allclose(list(bj.EndSite), sk.offsets[ends[0]], rtol=1e-6, atol=1e-6)
        assert len(bj.Keyframes) == len(m)
        kp = np.array([list(k.Position) for k in bj.Keyframes])
        kq = np.array([_glm_quat_xyzw(k.Rotation) for k in bj.Keyframes])
        np.testing.assert_allclose(kp, lt[:, j], rtol=0, atol=1e-6 * scale)
        assert_same_rotation(kq, lq[:, j].as_quat(), atol=2e-6)
    # world positions from bvhio's own hierarchy evaluation
    root = bvhio.readAsHierarchy(path)
    hl = [j for j, _, _ in root.layout()]
    pos, _ = m.fk()
    pscale = max(1.0, np.abs(pos).max())
    step = max(1, len(m) // 60)
    for f in range(0, len(m), step):
        root.loadPose(f)
        p = np.array([list(j.PositionWorld) for j in hl])
        np.testing.assert_allclose(p, pos[f, nonend], rtol=0, atol=1e-6 * pscale, err_msg=f"frame {f}")
