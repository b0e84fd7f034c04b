"""Motion editing methods against independent references.

References: raw channel values and the scipy decoding / FK of ``test_fk``
(``ref_local``, ``ref_fk_homogeneous``); scipy ``Slerp`` per joint for interpolation;
reflections, scalings and bone directions computed with numpy from FK positions.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR
from scipy.spatial.transform import Slerp

import kinemath
from conftest import assert_same_rotation
from kinemath import Motion
from test_fk import ref_fk_homogeneous, ref_local

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


def load(name) -> Motion:
    return kinemath.read_bvh(kinemath.sample_bvh(name))


@pytest.fixture(scope="module")
def walk():
    return load("GAMES-105_lab1_walk60.bvh")


@pytest.fixture(scope="module")
def dme():
    return load("deep-motion-editing_example.bvh")


@pytest.fixture(scope="module")
def classic():
    return load("bvhio_example.bvh")


def ref_fk(m: Motion):
    """FK of a motion from its raw values only (scipy)."""
    sk = m.skeleton
    rot, trans = ref_local(sk.channels, sk.offsets, m.values)
    return ref_fk_homogeneous(sk.parents, rot, trans)


def ref_local_rotations(m: Motion) -> SR:
    sk = m.skeleton
    rot, trans = ref_local(sk.channels, sk.offsets, m.values)
    f, j = rot.shape[:2]
    return SR.from_matrix(rot.reshape(-1, 3, 3)), trans, (f, j)


def assert_same_fk(m1: Motion, m2: Motion, atol=1e-9):
    p1, r1 = m1.fk()
    p2, r2 = m2.fk()
    assert p1.shape == p2.shape
    np.testing.assert_allclose(p1, p2, rtol=0, atol=atol)
    assert_same_rotation(r1, r2, atol=1e-9)


def snapshot(m: Motion):
    return m.values.copy(), m.skeleton.copy(), m.frame_time, len(m)


def assert_unchanged(m: Motion, snap):
    values, sk, ft, n = snap
    np.testing.assert_array_equal(m.values, values)
    assert m.skeleton == sk
    assert m.frame_time == ft and len(m) == n


def starts(m: Motion) -> np.ndarray:
    """Column of each joint's first channel."""
    return np.cumsum([0] + [len(c) for c in m.skeleton.channels])


def lr_pairs(names, left, right):
    """``{left name: right name}`` for names that start with ``left`` and have a partner."""
    out = {}
    for n in names:
        if n.startswith(left) and right + n[len(left):] in names:
            out[n] = right + n[len(left):]
    return out


# ---------------------------------------------------------------------------------------
# Editing methods return new motions and never touch their input
# ---------------------------------------------------------------------------------------

EDITS = {
    "slice": lambda m, o: m[10:50],
    "index": lambda m, o: m[3],
    "fancy": lambda m, o: m[np.array([5, 1, 1, 7])],
    "mask": lambda m, o: m[np.arange(len(m)) % 3 == 0],
    "concatenate": lambda m, o: Motion.concatenate([m, o]),
    "resample": lambda m, o: m.resample(37.0),
    "blend": lambda m, o: m.blend(o, 0.3),
    "reorder": lambda m, o: m.reorder("YZX"),
    "scale": lambda m, o: m.scale(2.5),
    "mirror": lambda m, o: m.mirror(lr_pairs(m.skeleton.names, "l", "r")),
    "retarget": lambda m, o: m.retarget(m.skeleton.copy()),
}


@pytest.mark.parametrize("edit", list(EDITS))
def test_edit_returns_new_motion_and_keeps_input(walk, edit):
    m = Motion(walk.skeleton.copy(), walk.values[:60], walk.frame_time)
    o = Motion(walk.skeleton.copy(), walk.values[100:160], walk.frame_time)
    m.fk()  # populate any cache first
    sm, so = snapshot(m), snapshot(o)
    fk_before = m.fk()[0].copy()
    out = EDITS[edit](m, o)
    assert isinstance(out, Motion)
    assert out is not m and out is not o
    assert_unchanged(m, sm)
    assert_unchanged(o, so)
    # no aliasing: writing into the result leaves the inputs alone
    assert out.skeleton is not m.skeleton
    for a in (m.values, o.values):
        assert not np.shares_memory(out.values, a)
    for a in (m.skeleton.offsets, o.skeleton.offsets):
        assert not np.shares_memory(out.skeleton.offsets, a)
    out.values[...] = 12.5
    out.skeleton.offsets[...] = -3.0
    out.skeleton.names[0] = "changed"
    out.skeleton.channels[0] = ()
    assert_unchanged(m, sm)
    assert_unchanged(o, so)
    np.testing.assert_array_equal(m.fk()[0], fk_before)


def test_split_facing_and_fk_keep_input(walk):
    m = Motion(walk.skeleton.copy(), walk.values[:40], walk.frame_time)
    s = snapshot(m)
    facing, rest = m.split_facing("y")
    pos, rot = m.fk()
    pos[...] = 0
    lt = m.local_translations
    lt[...] = 0
    lq = m.local_rotations
    lq._quat[...] = 0  # even poking the returned object's storage must not reach the motion
    m.to_bvh()
    assert_unchanged(m, s)
    np.testing.assert_allclose(m.fk()[0], ref_fk(m)[0], rtol=0, atol=1e-9)


def test_in_place_edit_of_values_is_seen_by_fk(walk):
    """``values`` is the documented source of truth and a public array: after editing it
    in place, FK must describe the edited values, not a cached decoding of the old ones."""
    m = Motion(walk.skeleton.copy(), walk.values[:20], walk.frame_time)
    m.fk()
    m.values[:, 3:6] += 30.0  # root rotation channels
    np.testing.assert_allclose(m.fk()[0], ref_fk(m)[0], rtol=0, atol=1e-9)


def test_motion_constructor_validates():
    m = load("fairmotion_sinusoidal.bvh")
    with pytest.raises(ValueError):
        Motion(m.skeleton, m.values[:, :-1], m.frame_time)
    with pytest.raises(ValueError):
        Motion(m.skeleton, m.values[0], m.frame_time)
    for ft in (-1.0, np.nan, np.inf):  # 0 is kept: files use it for single poses
        with pytest.raises(ValueError):
            Motion(m.skeleton, m.values, ft)
    with pytest.raises(TypeError):
        Motion("skeleton", m.values, m.frame_time)
    v = m.values.copy()
    m2 = Motion(m.skeleton, v, m.frame_time)
    v[...] = 0  # the constructor copies
    np.testing.assert_array_equal(m2.values, m.values)


def test_channel_labels_read_in_any_case_and_bad_ones_named():
    """Channel labels are read case-insensitively (as in files); an unknown label is a
    ValueError naming it, a label that is not a str a TypeError, in every call that
    decodes the channels."""
    m = load("fairmotion_sinusoidal.bvh")
    sk = m.skeleton

    def with_channels(channels):
        s = kinemath.Skeleton(sk.names, sk.parents, sk.offsets, channels, sk.end_site)
        return Motion(s, m.values, m.frame_time)

    shouted = with_channels([tuple(c.upper() for c in ch) for ch in sk.channels])
    np.testing.assert_array_equal(shouted.fk()[0], m.fk()[0])
    np.testing.assert_array_equal(shouted.fk(3)[0], m.fk(3)[0])
    np.testing.assert_array_equal(shouted.local_translations, m.local_translations)
    j = next(i for i, ch in enumerate(sk.channels) if ch)
    for bad, exc, words in [("Xrot", ValueError, ["unknown BVH channel", "Xrot"]),
                            (7, TypeError, ["channel label", "str", "int"])]:
        channels = list(sk.channels)
        channels[j] = (bad,) + tuple(channels[j][1:])
        bad_motion = with_channels(channels)
        for call in (bad_motion.fk, lambda: bad_motion.fk(0), lambda: bad_motion.local_translations,
                     lambda: bad_motion.local_rotations, bad_motion.to_bvh):
            with pytest.raises(exc) as e:
                call()
            for w in words:
                assert w in str(e.value), str(e.value)


# ---------------------------------------------------------------------------------------
# Slicing and concatenation
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("index", [slice(10, 50), slice(None, None, 3), slice(-20, None), slice(0, 0),
                                   np.array([4, 2, 2, 9]), -1, 0])
def test_slicing_exact(dme, index):
    s = dme[index]
    expected = np.atleast_2d(dme.values[index])
    np.testing.assert_array_equal(s.values, expected)
    assert s.skeleton == dme.skeleton and s.frame_time == dme.frame_time
    if len(s):
        pos, _ = dme.fk()
        np.testing.assert_allclose(s.fk()[0], np.atleast_3d(pos[index]).reshape(len(s), -1, 3), rtol=0,
                                   atol=1e-12)


def test_boolean_mask(dme):
    mask = np.zeros(len(dme), bool)
    mask[[0, 5, 100, 277]] = True
    np.testing.assert_array_equal(dme[mask].values, dme.values[mask])


def test_concatenate_exact(dme):
    parts = [dme[:100], dme[100:101], dme[101:]]
    c = Motion.concatenate(parts)
    np.testing.assert_array_equal(c.values, dme.values)
    assert c.skeleton == dme.skeleton and c.frame_time == dme.frame_time
    c2 = Motion.concatenate([dme[:10], dme[:10]])
    np.testing.assert_array_equal(c2.values, np.concatenate([dme.values[:10]] * 2))
    np.testing.assert_array_equal(Motion.concatenate([dme]).values, dme.values)
    assert_same_fk(c, dme, atol=1e-12)


def test_concatenate_rejects_mismatch(dme, walk):
    with pytest.raises(ValueError):
        Motion.concatenate([dme[:5], walk[:5]])
    with pytest.raises(ValueError):
        Motion.concatenate([dme[:5], Motion(dme.skeleton, dme.values[:5], 0.5)])
    with pytest.raises((TypeError, ValueError)):
        Motion.concatenate([])


# ---------------------------------------------------------------------------------------
# Resampling
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["GAMES-105_lab1_walk60.bvh", "deep-motion-editing_example.bvh",
                                  "fairmotion_sinusoidal.bvh", "bvhio_example.bvh"])
def test_resample_to_own_fps_reproduces(name):
    m = load(name)
    r = m.resample(m.fps)
    assert len(r) == len(m)
    assert r.frame_time == pytest.approx(m.frame_time, rel=1e-15)
    assert_same_fk(r, m)


def test_resample_60_to_30_picks_every_other_frame(walk):
    m = Motion(walk.skeleton, walk.values, 1 / 60)
    r = m.resample(30)
    assert len(r) == (len(m) - 1) // 2 + 1 == 91
    assert r.frame_time == 1 / 30
    assert_same_fk(r, m[::2])
    np.testing.assert_allclose(r.fk()[0], ref_fk(m)[0][::2], rtol=0, atol=1e-9)


def _reference_resample(m: Motion, fps: float):
    """Per joint: scipy Slerp over the source keyframes for rotations, linear
    interpolation for translations, at t = k / fps for t in [0, duration]."""
    lrot, trans, (f, j) = ref_local_rotations(m)
    lrot = SR.from_quat(lrot.as_quat().reshape(f, j, 4).transpose(1, 0, 2).reshape(-1, 4))  # joint-major
    duration = (f - 1) * m.frame_time
    n = int(np.floor(duration * fps + 1e-9)) + 1
    t = np.arange(n) / fps
    key_times = np.arange(f) * m.frame_time
    t = np.minimum(t, key_times[-1])
    quats = np.empty((n, j, 4))
    for i in range(j):
        quats[:, i] = Slerp(key_times, lrot[i * f:(i + 1) * f])(t).as_quat()
    tr = np.empty((n, j, 3))
    for i in range(j):
        for a in range(3):
            tr[:, i, a] = np.interp(t, key_times, trans[:, i, a])
    return n, quats, tr


@pytest.mark.parametrize("name, frame_time, fps", [
    ("GAMES-105_lab1_walk60.bvh", 1 / 60, 45.0),
    ("GAMES-105_lab1_walk60.bvh", None, 24.0),
    ("GAMES-105_lab2_walk_forward.bvh", None, 30.0),
    ("deep-motion-editing_example.bvh", None, 100.0),
    ("deep-motion-editing_example.bvh", None, 173.0),  # upsampling
    ("bvhio_example.bvh", None, 100.0),
])
def test_resample_intermediate_frames_match_scipy_slerp(name, frame_time, fps):
    m = load(name)
    if frame_time is not None:
        m = Motion(m.skeleton, m.values, frame_time)
    r = m.resample(fps)
    n, quats, tr = _reference_resample(m, fps)
    assert len(r) == n
    assert r.frame_time == pytest.approx(1 / fps, rel=1e-15)
    assert r.skeleton.names == m.skeleton.names
    assert_same_rotation(r.local_rotations, quats, atol=1e-9)
    np.testing.assert_allclose(r.local_translations, tr, rtol=0, atol=1e-9)
    f, j = n, len(m.skeleton)
    ref_pos, _ = ref_fk_homogeneous(m.skeleton.parents, SR.from_quat(quats.reshape(-1, 4)).as_matrix().reshape(
        f, j, 3, 3), tr)
    np.testing.assert_allclose(r.fk()[0], ref_pos, rtol=0, atol=1e-9)


def test_resample_rejects_bad_fps(walk):
    for fps in (0, -30, np.nan):
        with pytest.raises(ValueError):
            walk.resample(fps)


# ---------------------------------------------------------------------------------------
# Blending
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_clips(walk):
    return walk[0:60], walk[100:160]


def test_blend_endpoints(two_clips):
    a, b = two_clips
    assert_same_fk(a.blend(b, 0.0), a)
    assert_same_fk(a.blend(b, 1.0), b)
    assert_same_fk(a.blend(b, np.zeros(len(a))), a)
    assert_same_fk(a.blend(b, np.ones(len(a))), b)


def _reference_blend(a: Motion, b: Motion, w):
    ra, ta, (f, j) = ref_local_rotations(a)
    rb, tb, _ = ref_local_rotations(b)
    qa, qb = ra.as_quat(), rb.as_quat()
    w = np.broadcast_to(np.asarray(w, float), (f,))
    out = np.empty((f * j, 4))
    for k in range(f * j):
        out[k] = Slerp([0.0, 1.0], SR.from_quat([qa[k], qb[k]]))(w[k // j]).as_quat()
    return out.reshape(f, j, 4), ta + (tb - ta) * w[:, None, None]


@pytest.mark.parametrize("weight", [0.5, 0.25, "ramp"])
def test_blend_matches_scipy_slerp(two_clips, weight):
    a, b = two_clips
    w = np.linspace(0, 1, len(a)) if weight == "ramp" else weight
    out = a.blend(b, w)
    q, t = _reference_blend(a, b, w)
    assert_same_rotation(out.local_rotations, q, atol=1e-9)
    np.testing.assert_allclose(out.local_translations, t, rtol=0, atol=1e-9)
    f, j = q.shape[:2]
    ref_pos, _ = ref_fk_homogeneous(a.skeleton.parents, SR.from_quat(q.reshape(-1, 4)).as_matrix().reshape(
        f, j, 3, 3), t)
    np.testing.assert_allclose(out.fk()[0], ref_pos, rtol=0, atol=1e-9)


def test_blend_of_another_channel_layout_matches_scipy_slerp(two_clips):
    # the other clip's channels in another order (each clip decoded with its own layout)
    a, b = two_clips
    b = b.reorder("ZXY")
    assert b.skeleton.channels != a.skeleton.channels
    out = a.blend(b, 0.3)
    assert out.skeleton.channels == a.skeleton.channels
    q, t = _reference_blend(a, b, 0.3)
    assert_same_rotation(out.local_rotations, q, atol=1e-9)
    np.testing.assert_allclose(out.local_translations, t, rtol=0, atol=1e-9)


def test_blend_leaves_its_inputs(two_clips):
    a, b = two_clips
    va, vb = a.values.copy(), b.values.copy()
    a.blend(b, np.linspace(0, 1, len(a)))
    np.testing.assert_array_equal(a.values, va)
    np.testing.assert_array_equal(b.values, vb)


def test_blend_rejects_mismatch(two_clips, dme):
    a, b = two_clips
    with pytest.raises(ValueError):
        a.blend(b[:10], 0.5)
    with pytest.raises(ValueError):
        a.blend(dme[:60], 0.5)


# ---------------------------------------------------------------------------------------
# Reordering
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("name", ["deep-motion-editing_example.bvh", "bvhio_example.bvh",
                                  "GAMES-105_lab1_walk60.bvh"])
def test_reorder_keeps_fk_and_changes_labels(name, order):
    m = load(name)
    r = m.reorder(order)
    sk, rsk = m.skeleton, r.skeleton
    assert rsk.names == sk.names and rsk.end_site.tolist() == sk.end_site.tolist()
    np.testing.assert_array_equal(rsk.offsets, sk.offsets)
    for j in range(len(sk)):
        old = sk.channels[j]
        pos = tuple(c for c in old if c.endswith("position"))
        if any(c.endswith("rotation") for c in old):
            assert rsk.channels[j] == pos + tuple(a + "rotation" for a in order)
            assert rsk.rotation_order(j) == order
        else:
            assert rsk.channels[j] == old
    # FK of the re-encoded values, decoded by the scipy reference, equals the original's
    np.testing.assert_allclose(ref_fk(r)[0], ref_fk(m)[0], rtol=0, atol=1e-9)
    assert_same_fk(r, m)
    # position channel values are carried over unchanged
    for j in range(len(sk)):
        for k, c in enumerate(sk.channels[j]):
            if c.endswith("position"):
                kk = rsk.channels[j].index(c)
                np.testing.assert_array_equal(r.values[:, starts(r)[j] + kk], m.values[:, starts(m)[j] + k])


@pytest.mark.parametrize("bad", ["XY", "XXY", "xyz", "XYZX", "", 3])
def test_reorder_rejects_bad_order(classic, bad):
    with pytest.raises(ValueError):
        classic.reorder(bad)


# ---------------------------------------------------------------------------------------
# Scaling
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("factor", [100.0, 0.01, -1.0])
def test_scale(walk, factor):
    s = walk.scale(factor)
    pos, rot = walk.fk()
    spos, srot = s.fk()
    np.testing.assert_allclose(spos, factor * pos, rtol=1e-12, atol=1e-9)
    assert_same_rotation(srot, rot, atol=1e-14)
    np.testing.assert_allclose(s.skeleton.offsets, factor * walk.skeleton.offsets, rtol=1e-15, atol=0)
    np.testing.assert_allclose(ref_fk(s)[0], factor * ref_fk(walk)[0], rtol=1e-12, atol=1e-9)
    # rotation channels untouched
    rot_cols = [starts(walk)[j] + k for j, ch in enumerate(walk.skeleton.channels) for k, c in enumerate(ch)
                if c.endswith("rotation")]
    np.testing.assert_array_equal(s.values[:, rot_cols], walk.values[:, rot_cols])


# ---------------------------------------------------------------------------------------
# Facing
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("up", ["y", "z", "x"])
@pytest.mark.parametrize("name", ["GAMES-105_lab1_walk60.bvh", "deep-motion-editing_example.bvh"])
def test_split_facing_properties(name, up):
    m = load(name)
    facing, rest = m.split_facing(up=up)
    assert facing.shape == (len(m),) and rest.shape == (len(m),)
    k = "xyz".index(up)
    others = [a for a in range(3) if a != k]
    fq = facing.as_quat()
    # facing is a rotation about the up axis only
    np.testing.assert_allclose(fq[:, others], 0, atol=1e-12)
    # facing * rest is the root's global rotation (from the scipy FK reference)
    _, ref_rot = ref_fk(m)
    prod = (SR.from_quat(fq) * SR.from_quat(rest.as_quat())).as_matrix()
    np.testing.assert_allclose(prod, ref_rot[:, 0], rtol=0, atol=1e-12)
    # rest has no twist about up: its twist angle 2 atan2(q . up, w) is 0
    rq = rest.as_quat()
    twist = 2 * np.arctan2(rq[:, k], rq[:, 3])
    np.testing.assert_allclose(np.sin(twist), 0, atol=1e-12)
    # ... equivalently rest maps `up` into the plane spanned by up and the swing axis:
    # the swing axis is perpendicular to up, so rest never rotates about up


def test_split_facing_yaw_tilt_by_hand():
    """Root rotation Ry(theta) Rx(phi) Rz(0) (channels 'Yrotation Xrotation Zrotation',
    tilt |phi| < 90): the facing is exactly Ry(theta) and the rest Rx(phi). (Both joints
    use the same order so that this test does not depend on the decoding of a joint
    whose rotation order is unique in the skeleton, see test_bvh.)"""
    rng = np.random.default_rng(4)
    theta = rng.uniform(-179, 179, size=25)
    phi = rng.uniform(-80, 80, size=25)
    rows = "\n".join(f"0 0 0 {float(t)!r} {float(p)!r} 0 10 20 30" for t, p in zip(theta, phi))
    text = ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n"
            "CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
            "JOINT c\n{\nOFFSET 0 1 0\nCHANNELS 3 Yrotation Xrotation Zrotation\n}\n}\n"
            f"MOTION\nFrames: 25\nFrame Time: 0.1\n{rows}\n")
    m = kinemath.parse_bvh(text)
    facing, rest = m.split_facing("y")
    assert_same_rotation(facing, SR.from_euler("y", theta[:, None], degrees=True).as_quat(), atol=1e-12)
    assert_same_rotation(rest, SR.from_euler("x", phi[:, None], degrees=True).as_quat(), atol=1e-12)


# ---------------------------------------------------------------------------------------
# Mirroring
# ---------------------------------------------------------------------------------------


def _swap_index(names, pairs):
    swap = np.arange(len(names))
    for a, b in pairs.items():
        swap[names.index(a)], swap[names.index(b)] = names.index(b), names.index(a)
    return swap


def test_walk_skeleton_is_symmetric(walk):
    """Precondition of the exact mirror test: right offsets are the x-reflected left ones."""
    sk = walk.skeleton
    pairs = lr_pairs(sk.names, "l", "r")
    assert len(pairs) == 10  # hip knee ankle toe toe_end, clavicle shoulder elbow wrist wrist_end
    swap = _swap_index(sk.names, pairs)
    np.testing.assert_array_equal(sk.offsets[swap] * [-1, 1, 1], sk.offsets)


def test_mirror_twice_is_identity(walk, dme):
    for m, pairs in [(walk, lr_pairs(walk.skeleton.names, "l", "r")),
                     (dme, {**lr_pairs(dme.skeleton.names, "Left", "Right"), "LHipJoint": "RHipJoint",
                            "LThumb": "RThumb", "LThumb_end": "RThumb_end"})]:
        for axis in "xyz":
            mm = m.mirror(pairs, axis=axis).mirror(pairs, axis=axis)
            assert_same_fk(mm, m)
            np.testing.assert_allclose(ref_fk(mm)[0], ref_fk(m)[0], rtol=0, atol=1e-9)


def test_mirror_reflects_and_swaps(walk):
    sk = walk.skeleton
    pairs = lr_pairs(sk.names, "l", "r")
    swap = _swap_index(sk.names, pairs)
    mir = walk.mirror(pairs, axis="x")
    pos, rot = ref_fk(walk)
    refl = np.diag([-1.0, 1.0, 1.0])
    mpos, mrot = mir.fk()
    np.testing.assert_allclose(mpos, pos[:, swap] @ refl, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mrot.as_matrix(), refl @ rot[:, swap] @ refl, rtol=0, atol=1e-9)
    # the pairs may be given in either direction
    assert_same_fk(walk.mirror({b: a for a, b in pairs.items()}, axis="x"), mir)
    # and the scipy decoding of the mirrored values agrees
    np.testing.assert_allclose(ref_fk(mir)[0], mpos, rtol=0, atol=1e-9)


def test_mirror_rejects_unknown_joint(walk):
    with pytest.raises(ValueError, match=r"^no joint named 'noSuchJoint'$"):
        walk.mirror({"lHip": "noSuchJoint"})


def _with_duplicate_name(m: Motion) -> tuple[Motion, str, list[int]]:
    """``m`` with joint 2 renamed to the root's name (BVH files may repeat names)."""
    sk = m.skeleton.copy()
    sk.names[2] = sk.names[0]
    return Motion(sk, m.values, m.frame_time), sk.names[0], [0, 2]


def test_name_lookups_refuse_ambiguous_names(walk):
    dup, name, idx = _with_duplicate_name(walk)
    message = rf"^joint name '{name}' is ambiguous: joints {idx[0]} and {idx[1]} are named so; use an index$"
    with pytest.raises(ValueError, match=message):
        dup.mirror({name: "lHip"})
    with pytest.raises(ValueError, match=message):
        dup.retarget(dup.skeleton.copy())
    with pytest.raises(ValueError, match=message):
        walk.retarget(dup.skeleton)
    # unambiguous names still work on the same skeleton
    pairs = lr_pairs(dup.skeleton.names, "l", "r")
    assert "lHip" in pairs and name not in pairs and name not in pairs.values()
    assert_same_fk(dup.mirror(pairs).mirror(pairs), dup)


# ---------------------------------------------------------------------------------------
# Retargeting
# ---------------------------------------------------------------------------------------


def _descendants(parents, j):
    out = []
    for i in range(j + 1, len(parents)):
        p = parents[i]
        if p == j or p in out:
            out.append(i)
    return out


def _a_pose(sk: kinemath.Skeleton) -> kinemath.Skeleton:
    """The T-pose walk skeleton with both arms lowered 45 degrees about the forward (z)
    axis: the offsets below each shoulder rotated rigidly."""
    a = sk.copy()
    for side, angle in (("lShoulder", -45.0), ("rShoulder", 45.0)):
        r = SR.from_euler("z", angle, degrees=True)
        for d in _descendants(sk.parents, sk.index(side)):
            a.offsets[d] = r.apply(sk.offsets[d])
    return a


def _bone_directions(pos, parents):
    child = np.flatnonzero(parents >= 0)
    d = pos[:, child] - pos[:, parents[child]]
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    keep = (n > 1e-9).all(axis=0)[:, 0]
    return (d / n)[:, keep], child[keep]


def test_a_pose_precondition(walk):
    t, a = walk.skeleton, _a_pose(walk.skeleton)
    e = t.index("lElbow")
    np.testing.assert_allclose(a.offsets[e], 0.245 * np.array([np.sqrt(0.5), -np.sqrt(0.5), 0]), atol=1e-15)
    assert not np.allclose(a.offsets, t.offsets)


@pytest.mark.parametrize("direction", ["A->T", "T->A"])
def test_retarget_matches_bone_directions(walk, direction):
    t_sk, a_sk = walk.skeleton.copy(), _a_pose(walk.skeleton)
    src_sk, dst_sk = (a_sk, t_sk) if direction == "A->T" else (t_sk, a_sk)
    src = Motion(src_sk, walk.values, walk.frame_time)
    out = src.retarget(dst_sk)
    assert out.skeleton.names == dst_sk.names
    np.testing.assert_array_equal(out.skeleton.offsets, dst_sk.offsets)
    assert len(out) == len(src)
    spos, _ = ref_fk(src)
    opos, _ = out.fk()
    ds, cs = _bone_directions(spos, src_sk.parents)
    do, co = _bone_directions(opos, dst_sk.parents)
    np.testing.assert_array_equal(cs, co)
    np.testing.assert_allclose(do, ds, rtol=0, atol=1e-9)
    # root trajectory carried over; and bone lengths are equal here, so positions match too
    np.testing.assert_allclose(opos[:, 0], spos[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(opos, spos, rtol=0, atol=1e-9)
    # the directions differ from simply replaying the channels on the other skeleton
    naive = Motion(dst_sk, walk.values, walk.frame_time)
    dn, _ = _bone_directions(naive.fk()[0], dst_sk.parents)
    assert np.abs(dn - ds).max() > 0.1


def test_retarget_to_same_skeleton_reproduces(dme):
    out = dme.retarget(dme.skeleton.copy())
    assert_same_fk(out, dme)


# ---------------------------------------------------------------------------------------
# from_global / from_local
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", kinemath.sample_bvh_names())
def test_from_global_reproduces_fk(name):
    m = load(name)
    pos, rot = m.fk()
    g = Motion.from_global(m.skeleton, pos, rot, m.frame_time)
    assert g.skeleton.names == m.skeleton.names and len(g) == len(m)
    gpos, grot = g.fk()
    ref_pos, ref_rot = ref_fk(m)
    np.testing.assert_allclose(gpos, ref_pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(grot.as_matrix(), ref_rot, rtol=0, atol=1e-9)
    # the re-encoded channel values decode (with scipy) to the same FK
    np.testing.assert_allclose(ref_fk(g)[0], ref_pos, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", kinemath.sample_bvh_names())
def test_from_local_reproduces_fk(name):
    m = load(name)
    g = Motion.from_local(m.skeleton, m.local_rotations, m.local_translations, m.frame_time)
    np.testing.assert_allclose(ref_fk(g)[0], ref_fk(m)[0], rtol=0, atol=1e-9)
    assert g.skeleton.channels == m.skeleton.channels


def test_decoding_of_a_long_clip_of_several_orders_matches_scipy():
    """Above the parallel threshold, joints of five rotation orders decoded in blocks of
    frames; angles spread over many turns (the fast sine and cosine's whole range)."""
    m = load("pybvh_humanik_test3.bvh")
    reps = -(-_PAR_FRAMES // len(m))
    rng = np.random.default_rng(5)
    values = np.tile(m.values, (reps, 1)) + rng.uniform(-720, 720, (reps * len(m), m.values.shape[1]))
    long = Motion(m.skeleton, values, m.frame_time)
    rot, trans, shape = ref_local_rotations(long)
    assert_same_rotation(long.local_rotations.as_quat().reshape(-1, 4), rot.as_quat(), atol=1e-13)
    np.testing.assert_array_equal(long.local_translations, trans)
    q, t = long.local_rotations, long.local_translations
    assert q.shape == shape and t.shape == (*shape, 3)


_PAR_FRAMES = kinemath._core.PAR_THRESHOLD // 60 + 17


def test_encoding_of_a_long_clip_of_several_orders_decodes_back_by_scipy():
    """from_local above the parallel threshold, five rotation orders: scipy's decoding
    of the written channels gives the rotations back, positions are copied exactly."""
    m = load("pybvh_humanik_test3.bvh")
    reps = -(-_PAR_FRAMES // len(m))
    rng = np.random.default_rng(6)
    q = SR.random(reps * len(m) * len(m.skeleton), rng=rng).as_quat().reshape(reps * len(m), -1, 4)
    t = rng.normal(size=(*q.shape[:2], 3))
    out = Motion.from_local(m.skeleton, kinemath.Rotation.from_quat(q), t, m.frame_time)
    assert out.skeleton.channels == m.skeleton.channels
    rot, trans, _ = ref_local_rotations(out)
    has_rot = np.array([bool(out.skeleton.rotation_order(j)) for j in range(len(out.skeleton))])
    assert_same_rotation(rot.as_quat().reshape(q.shape)[:, has_rot], q[:, has_rot], atol=1e-13)
    pos = [j for j, ch in enumerate(out.skeleton.channels) if any(c.endswith("position") for c in ch)]
    np.testing.assert_array_equal(trans[:, pos], t[:, pos])
