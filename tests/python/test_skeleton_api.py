"""The skeleton API: joints by name or index, children, path, chain, subtree, default
channels, per-frame forward kinematics and single poses. Hierarchy queries are checked
against the walk clip's joint list written out by hand, FK against the scipy FK of
test_ik."""

import numpy as np
import pytest
from test_ik import scipy_fk

import kinemath as km
from kinemath import Motion, Rotation, Skeleton

WALK = km.sample_bvh("GAMES-105_lab1_walk60.bvh")
# The walk clip's joints and parents, read off the file by hand.
WALK_JOINTS = [
    ("RootJoint", -1), ("lHip", 0), ("lKnee", 1), ("lAnkle", 2), ("lToeJoint", 3), ("lToeJoint_end", 4),
    ("pelvis_lowerback", 0), ("lowerback_torso", 6), ("lTorso_Clavicle", 7), ("lShoulder", 8), ("lElbow", 9),
    ("lWrist", 10), ("lWrist_end", 11), ("rTorso_Clavicle", 7), ("rShoulder", 13), ("rElbow", 14), ("rWrist", 15),
    ("rWrist_end", 16), ("torso_head", 7), ("torso_head_end", 18), ("rHip", 0), ("rKnee", 20), ("rAnkle", 21),
    ("rToeJoint", 22), ("rToeJoint_end", 23),
]


@pytest.fixture(scope="module")
def walk():
    return km.read_bvh(WALK)


@pytest.fixture(scope="module")
def sk(walk):
    return walk.skeleton


def test_walk_joint_list_is_the_hand_written_one(sk):
    assert [(n, int(p)) for n, p in zip(sk.names, sk.parents)] == WALK_JOINTS


# ------------------------------------------------------------------ lookup


def test_getitem_is_index_for_every_name(sk):
    for i, (name, _) in enumerate(WALK_JOINTS):
        assert sk[name] == sk.index(name) == i
        assert sk[i] == i and sk[np.int64(i)] == i
    assert sk[-1] == 24


@pytest.mark.parametrize(
    "joint, exc, msg",
    [
        ("nope", ValueError, r"^no joint named 'nope'$"),
        (25, ValueError, r"^joint index 25 is out of range for 25 joints$"),
        (-26, ValueError, r"^joint index -26 is out of range for 25 joints$"),
        (1.0, TypeError, r"^a joint is an index or a name, got float$"),
        (True, TypeError, r"^a joint is an index or a name, got bool$"),
    ],
)
def test_bad_joints_raise_clear_errors(sk, joint, exc, msg):
    with pytest.raises(exc, match=msg):
        sk[joint]
    with pytest.raises(exc, match=msg):
        sk.children(joint)
    with pytest.raises(exc, match=msg):
        sk.subtree(joint)
    with pytest.raises(exc, match=msg):
        sk.path(joint, 0)
    with pytest.raises(exc, match=msg):
        sk.chain(0, joint)


def test_repeated_name_asks_for_an_index():
    s = Skeleton(["a", "b", "b"], [-1, 0, 0], np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"^joint name 'b' is ambiguous: joints 1 and 2 are named so; use an index$"):
        s["b"]
    assert s.children(0) == [1, 2] and s.chain(0, 2) == [0, 2]


# --------------------------------------------------------------- hierarchy


def test_children_by_hand(sk):
    assert sk.children("RootJoint") == [1, 6, 20]
    assert sk.children("lowerback_torso") == [8, 13, 18]
    assert sk.children(7) == [8, 13, 18]
    assert sk.children("lWrist_end") == []
    for j in range(len(sk)):
        assert sk.children(j) == [c for c, (_, p) in enumerate(WALK_JOINTS) if p == j]


def test_path_by_hand(sk):
    assert sk.path("lToeJoint_end", "lWrist") == [5, 4, 3, 2, 1, 0, 6, 7, 8, 9, 10, 11]
    assert sk.path("lWrist_end", "rWrist_end") == [12, 11, 10, 9, 8, 7, 13, 14, 15, 16, 17]
    assert sk.path("lShoulder", "lWrist") == [9, 10, 11]
    assert sk.path("lWrist", "lShoulder") == [11, 10, 9]
    assert sk.path(3, 3) == [3]
    assert sk.path("RootJoint", "rToeJoint_end") == [0, 20, 21, 22, 23, 24]


def test_path_across_trees_raises():
    s = Skeleton(["a", "b", "c"], [-1, 0, -1], np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"^joints 'b' \(1\) and 'c' \(2\) are in different trees: no path joins them$"):
        s.path("b", "c")


def test_chain_by_hand_and_its_error(sk):
    assert sk.chain("lShoulder", "lWrist") == [9, 10, 11]
    assert sk.chain("RootJoint", "lWrist_end") == [0, 6, 7, 8, 9, 10, 11, 12]
    assert sk.chain("lKnee", "lKnee") == [2]
    msg = (r"^joint 'lWrist' \(11\) is not an ancestor of joint 'lShoulder' \(9\); Skeleton\.path\(a, b\) joins them"
           r" through their common ancestor$")
    with pytest.raises(ValueError, match=msg):
        sk.chain("lWrist", "lShoulder")
    with pytest.raises(ValueError, match=r"^joint 'lHip' \(1\) is not an ancestor of joint 'rHip' \(20\)"):
        sk.chain("lHip", "rHip")


def test_subtree_by_hand(sk):
    assert np.flatnonzero(sk.subtree("lHip")).tolist() == [1, 2, 3, 4, 5]
    assert np.flatnonzero(sk.subtree("lowerback_torso")).tolist() == list(range(7, 20))
    assert sk.subtree("RootJoint").all()
    assert np.flatnonzero(sk.subtree("rToeJoint_end")).tolist() == [24]
    assert sk.subtree(0).dtype == bool and sk.subtree(0).shape == (25,)


# ---------------------------------------------------------- default channels

ROOT6 = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
ZXY = ("Zrotation", "Xrotation", "Yrotation")


def test_default_channels_and_end_sites():
    names = ["Hips", "Spine", "Head_end", "Arm_end", "Hand"]
    s = Skeleton(names, [-1, 0, 1, 1, 3], np.ones((5, 3)))
    # "Arm_end" has a child, so it is a joint, not an end site
    assert s.channels == [ROOT6, ZXY, (), ZXY, ZXY]
    assert s.end_site.tolist() == [False, False, True, False, False]
    told = Skeleton(names, [-1, 0, 1, 1, 3], np.ones((5, 3)), end_site=[False] * 5)
    assert told.channels == [ROOT6, ZXY, ZXY, ZXY, ZXY]
    given = Skeleton(["r", "a_end", "b_end"], [-1, 0, 0], np.ones((3, 3)), channels=[ROOT6, ZXY, ()])
    assert given.end_site.tolist() == [False, False, True]
    two_roots = Skeleton(["a", "b"], [-1, -1], np.zeros((2, 3)))
    assert two_roots.channels == [ROOT6, ROOT6]


def test_default_channels_make_a_working_motion():
    """6 + 3 + 0 values per frame; a Motion of them decodes ZXY degrees and the root
    position, checked with scipy."""
    from scipy.spatial.transform import Rotation as SR

    s = Skeleton(["Hips", "Spine", "Spine_end"], [-1, 0, 1], [[0, 0, 0], [0, 1, 0], [0, 1, 0]])
    values = np.array([[1.0, 2.0, 3.0, 10.0, 20.0, 30.0, -40.0, 15.0, 5.0]])
    m = Motion(s, values, 1 / 30)
    pos, _ = m.fk(0)
    q = np.stack([SR.from_euler("ZXY", values[0, 3:6], degrees=True).as_quat(),
                  SR.from_euler("ZXY", values[0, 6:9], degrees=True).as_quat(), [0, 0, 0, 1]])
    want, _ = scipy_fk(s.parents, q, [[1, 2, 3], [0, 1, 0], [0, 1, 0]])
    np.testing.assert_allclose(pos, want[0], rtol=0, atol=1e-13)


def test_values_that_do_not_fit_the_channels_say_what_they_are():
    s = Skeleton(["Hips", "Spine", "Spine_end"], [-1, 0, 1], np.zeros((3, 3)))
    msg = (r"^Expected `values` to have shape \(F, 9\), got \(2, 3\)\. The skeleton's channels per joint are"
           r" \[6, 3, 0\], 9 in total; set them with Skeleton\(names, parents, offsets, channels=\[\.\.\.\]\), one"
           r" tuple of labels such as \('Zrotation', 'Xrotation', 'Yrotation'\) per joint\.$")
    with pytest.raises(ValueError, match=msg):
        Motion(s, np.zeros((2, 3)), 1 / 30)


def test_wrong_end_site_shape():
    with pytest.raises(ValueError, match=r"^Expected `end_site` to have shape \(2,\), got \(3,\)\.$"):
        Skeleton(["a", "b"], [-1, 0], np.zeros((2, 3)), end_site=[True, False, False])


# ------------------------------------------------------------ per-frame FK


def test_fk_of_one_frame_some_frames_and_all(walk):
    sk = walk.skeleton
    lr, lt = walk.local_rotations, walk.local_translations
    want_p, want_q = scipy_fk(sk.parents, lr.as_quat(), lt)
    p, r = walk.fk(7)
    assert p.shape == (25, 3) and r.shape == (25,)
    np.testing.assert_allclose(p, want_p[7], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(r.as_quat() * want_q[7], -1)), 1, rtol=0, atol=1e-12)
    p, r = walk.fk(-1)
    np.testing.assert_allclose(p, want_p[-1], rtol=0, atol=1e-12)
    p, r = walk.fk(slice(10, 20, 3))
    assert p.shape == (4, 25, 3) and r.shape == (4, 25)
    np.testing.assert_allclose(p, want_p[10:20:3], rtol=0, atol=1e-12)
    p, r = walk.fk([0, 5, 5])
    assert p.shape == (3, 25, 3) and r.shape == (3, 25)
    np.testing.assert_allclose(p, want_p[[0, 5, 5]], rtol=0, atol=1e-12)
    p, r = walk.fk(np.arange(len(walk)) % 50 == 0)
    np.testing.assert_allclose(p, want_p[::50], rtol=0, atol=1e-12)
    p, r = walk.fk()
    assert p.shape == (len(walk), 25, 3)
    np.testing.assert_allclose(p, want_p, rtol=0, atol=1e-12)


def test_fk_frames_errors(walk):
    with pytest.raises(ValueError, match=r"^`frames` 182 does not index 182 frames: index 182 is out of bounds"):
        walk.fk(182)
    with pytest.raises(TypeError, match=r"^`frames` must be an int, a slice or an index array, got bool$"):
        walk.fk(True)
    with pytest.raises(ValueError, match=r"^`frames` as an array must be 1-D, got shape \(1, 2\)$"):
        walk.fk([[0, 1]])
    with pytest.raises(ValueError, match=r"^`frames` array\(\[0\.5\]\) does not index 182 frames: arrays used as"):
        walk.fk([0.5])
    p, _ = walk.fk((0, 1))
    assert p.shape == (2, 25, 3)


def test_forward_kinematics_and_its_inverse_on_a_single_pose(walk):
    sk = walk.skeleton
    lr, lt = walk.local_rotations[3], walk.local_translations[3]
    p, r = km.forward_kinematics(sk.parents, sk.offsets, lr, lt)
    assert p.shape == (25, 3) and r.shape == (25,)
    want_p, want_q = scipy_fk(sk.parents, lr.as_quat(), lt)
    np.testing.assert_allclose(p, want_p[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(r.as_quat() * want_q[0], -1)), 1, rtol=0, atol=1e-12)
    p0, _ = km.forward_kinematics(sk.parents, sk.offsets, lr)  # offsets as translations
    want0, _ = scipy_fk(sk.parents, lr.as_quat(), sk.offsets)
    np.testing.assert_allclose(p0, want0[0], rtol=0, atol=1e-12)
    back_r, back_t = km.local_from_global(sk.parents, p, r)
    assert back_r.shape == (25,) and back_t.shape == (25, 3)
    np.testing.assert_allclose(back_t, lt, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(back_r.as_quat() * lr.as_quat(), -1)), 1, rtol=0, atol=1e-12)


def test_single_pose_shape_errors(walk):
    sk = walk.skeleton
    lr = walk.local_rotations[0]
    with pytest.raises(ValueError, match=r"^Expected `local_translations` to have shape \(J, 3\) for a single pose,"
                                         r" got \(1, 25, 3\)\.$"):
        km.forward_kinematics(sk.parents, sk.offsets, lr, np.zeros((1, 25, 3)))
    with pytest.raises(ValueError, match=r"^Expected `positions` to have shape \(J, 3\) for a single pose, got"
                                         r" \(1, 25, 3\)\.$"):
        km.local_from_global(sk.parents, np.zeros((1, 25, 3)), lr)
    with pytest.raises(ValueError, match=r"^Expected `local_rotations` to have shape \(J,\) or \(F, J\), got \(\)\.$"):
        km.forward_kinematics(sk.parents, sk.offsets, Rotation.identity())


def test_default_channel_skeleton_round_trips_through_a_bvh_file():
    s = Skeleton(["Hips", "Spine", "Head_end", "Leg", "Leg_end"], [-1, 0, 1, 0, 3],
                 [[0, 0, 0], [0, 1, 0], [0, 1, 0], [0.2, -1, 0], [0, -1, 0]])
    values = np.arange(2 * 12, dtype=float).reshape(2, 12)
    m = Motion(s, values, 1 / 30)
    text = m.to_bvh()
    assert "End Site" in text and text.count("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation") == 1
    back = km.parse_bvh(text)
    assert back.skeleton == s
    np.testing.assert_array_equal(back.values, values)


def test_motion_methods_take_joint_names(walk):
    facing_by_name, rest_by_name = walk.split_facing(joint="RootJoint")
    facing, rest = walk.split_facing(joint=0)
    np.testing.assert_array_equal(facing_by_name.as_quat(), facing.as_quat())
    pairs = {"lHip": "rHip"}
    np.testing.assert_array_equal(walk.mirror(pairs).values, walk.mirror({1: 20}).values)


def test_skeleton_owns_its_arrays():
    """A Skeleton copies what it is given: changing the caller's arrays afterwards
    changes nothing (and the single-pose FK reads the caller's arrays unchanged)."""
    parents = np.array([-1, 0, 1], dtype=np.int64)
    offsets = np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0]])
    sk = Skeleton(["a", "b", "c"], parents, offsets)
    parents[1], offsets[1, 0] = -1, 9.0
    np.testing.assert_array_equal(sk.parents, [-1, 0, 1])
    np.testing.assert_array_equal(sk.offsets[1], [1.0, 0, 0])
    p0, o0 = sk.parents.copy(), sk.offsets.copy()
    pos, rot = km.forward_kinematics(sk.parents, sk.offsets, Rotation.from_rotvec([[0, 0, np.pi / 2]] * 3))
    assert pos.shape == (3, 3) and rot.shape == (3,)
    # by hand: joint b one unit along the rotated x (= y), c two along the twice-rotated y (= -y)
    np.testing.assert_allclose(pos, [[0, 0, 0], [0, 1, 0], [0, -1, 0]], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(sk.parents, p0)
    np.testing.assert_array_equal(sk.offsets, o0)
