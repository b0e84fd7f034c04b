"""``Motion.retarget``: joint matching by name and ``names``, the rest-pose correction of
joints with several children (Kabsch), ``mode="global"``, and the scale of root
translations.

References: the clip's raw channel values decoded and composed by scipy
(``ref_local`` of ``test_fk``, conftest's ``scipy_fk``), scipy's
``Rotation.align_vectors`` for the best-fit rotation, and rest poses built here by
turning the offsets below chosen joints.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR

import kinemath
from conftest import assert_same_rotation, scipy_fk
from kinemath import Motion, Skeleton
from test_fk import ref_local


def load(name) -> Motion:
    return kinemath.read_bvh(kinemath.sample_bvh(name))


@pytest.fixture(scope="module")
def walk():
    return load("GAMES-105_lab1_walk60.bvh")[:60]


def ref_fk(m: Motion):
    """Global positions (F, J, 3) and quaternions (F, J, 4) of a motion from its raw
    channel values only: scipy's Euler decoding and scipy's FK loop."""
    sk = m.skeleton
    rot, trans = ref_local(sk.channels, sk.offsets, m.values)
    f, j = rot.shape[:2]
    quats = SR.from_matrix(rot.reshape(-1, 3, 3)).as_quat().reshape(f, j, 4)
    return scipy_fk(sk.parents, quats, trans)


def turned(sk: Skeleton, turns: dict[int, SR]) -> Skeleton:
    """``sk`` with the bones below each joint ``i`` of ``turns`` (its children's offsets)
    turned together by ``turns[i]``: the rest pose the same up to a rotation per joint."""
    out = sk.copy()
    for c, p in enumerate(sk.parents):
        if p in turns:
            out.offsets[c] = turns[p].apply(sk.offsets[c])
    return out


def renamed(sk: Skeleton, new: dict[str, str]) -> Skeleton:
    out = sk.copy()
    out.names = [new.get(n, n) for n in sk.names]
    return out


def bone_directions(pos, parents):
    """Unit vectors (F, B, 3) from each parent to its child, for the bones of non-zero length."""
    child = np.flatnonzero(parents >= 0)
    d = pos[:, child] - pos[:, parents[child]]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


# ---------------------------------------------------------------------------------
# joint matching
# ---------------------------------------------------------------------------------


def test_names_mapping_with_the_rest_matched_by_name(walk):
    new = {"RootJoint": "Hips", "lHip": "LeftUpLeg", "rShoulder": "RightArm"}
    target = renamed(walk.skeleton, new)
    out = walk.retarget(target, names=new)
    assert out.skeleton.names == target.names
    # the same rest pose under other names: the same motion, joint for joint
    spos, sq = ref_fk(walk)
    opos, oq = ref_fk(out)
    np.testing.assert_allclose(opos, spos, rtol=0, atol=1e-12)
    assert_same_rotation(oq, sq, atol=1e-12)


def test_joints_matched_across_orders_and_extra_source_joints_left_out(walk):
    # lab 2's skeleton has lab 1's joints in another order
    other = load("GAMES-105_lab2_walk_forward.bvh").skeleton
    assert sorted(other.names) == sorted(walk.skeleton.names) and other.names != walk.skeleton.names
    out = walk.retarget(other)
    spos, _ = ref_fk(walk)
    opos, _ = ref_fk(out)
    order = [walk.skeleton.index(n) for n in other.names]
    np.testing.assert_allclose(opos, spos[:, order], rtol=0, atol=1e-12)
    # a target without the end sites: the source's end sites are left out
    keep = np.flatnonzero(~walk.skeleton.end_site)
    new_index = {int(i): k for k, i in enumerate(keep)}
    sk = walk.skeleton
    bare = Skeleton([sk.names[i] for i in keep], [new_index.get(int(sk.parents[i]), -1) for i in keep],
                    sk.offsets[keep], channels=[sk.channels[i] for i in keep])
    out = walk.retarget(bare)
    np.testing.assert_allclose(ref_fk(out)[0], spos[:, keep], rtol=0, atol=1e-12)


def test_unmatched_joints_one_error_listing_all(walk):
    target = renamed(walk.skeleton, {"lElbow": "LeftForeArm", "rElbow": "RightForeArm", "lWrist": "LeftHand"})
    msg = (
        "cannot retarget: the source skeleton (25 joints) has no joints named 'LeftForeArm', 'LeftHand', "
        "'RightForeArm'. Match joints by name with names={source_name: target_name}."
    )
    with pytest.raises(ValueError, match=f"^{re.escape(msg)}$"):
        walk.retarget(target)
    # mapping one of them leaves the other two; a mapping naming absent joints adds
    # them, the target's too
    msg = (
        "cannot retarget: the source skeleton (25 joints) has no joints named 'Elbow', 'LeftHand', "
        "'RightForeArm'; the target skeleton (25 joints) has no joint named 'Knee'; target joint 'lKnee' has no "
        "source joint (the source joint of that name is mapped elsewhere in `names`). Match joints by name "
        "with names={source_name: target_name}."
    )
    with pytest.raises(ValueError, match=f"^{re.escape(msg)}$"):
        walk.retarget(target, names={"Elbow": "LeftForeArm", "lKnee": "Knee"})
    # all three mapped: no error
    walk.retarget(target, names={"lElbow": "LeftForeArm", "rElbow": "RightForeArm", "lWrist": "LeftHand"})


def test_mapping_errors(walk):
    sk = walk.skeleton
    # a source joint mapped away drives only its target: the target's joint of its
    # own name is then unmatched
    with pytest.raises(ValueError, match=r"^cannot retarget: target joint 'lHip' has no source joint \(the source "
                       r"joint of that name is mapped elsewhere in `names`\)\. "):
        walk.retarget(sk, names={"lHip": "rHip"})
    with pytest.raises(ValueError, match=r"`names` maps several source joints to 'lHip'\. "):
        walk.retarget(sk, names={"lHip": "lHip", "rHip": "lHip"})
    with pytest.raises(TypeError, match=r"^`names` maps source joint names to target joint names \(str\), got 'lHip': 3$"):
        walk.retarget(sk, names={"lHip": 3})
    with pytest.raises(TypeError, match=r"^`target` must be a Skeleton, got Motion$"):
        walk.retarget(walk)
    with pytest.raises(ValueError, match=r"^`mode` must be 'directions' or 'global', got 'local'$"):
        walk.retarget(sk, mode="local")


# ---------------------------------------------------------------------------------
# several children: Kabsch
# ---------------------------------------------------------------------------------


def test_joints_with_several_children_fit_all_their_bones(walk):
    sk = walk.skeleton
    branching = [i for i in range(len(sk)) if np.count_nonzero(sk.parents == i) > 1]
    assert [sk.names[i] for i in branching] == ["RootJoint", "lowerback_torso"]  # 3 children each
    rng = np.random.default_rng(7)
    # the bones below every joint turned together, by a rotation of its own
    turns = {i: SR.from_rotvec(rng.normal(scale=0.5, size=3)) for i in range(len(sk))}
    target = turned(sk, turns)
    out = walk.retarget(target)
    spos, _ = ref_fk(walk)
    opos, _ = ref_fk(out)
    np.testing.assert_allclose(bone_directions(opos, sk.parents), bone_directions(spos, sk.parents),
                               rtol=0, atol=1e-12)
    # the first child alone would not do: its minimal rotation leaves the other two
    # bones of the hips off
    kids = np.flatnonzero(sk.parents == sk.index("RootJoint"))
    first = SR.align_vectors([sk.offsets[kids[0]]], [target.offsets[kids[0]]])[0]
    other = first.apply(target.offsets[kids[1:]])
    unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    assert np.abs(unit(other) - unit(sk.offsets[kids[1:]])).max() > 0.05


def test_several_children_best_fit_is_scipys_align_vectors(walk):
    sk = walk.skeleton
    rng = np.random.default_rng(8)
    # every bone turned by its own rotation: no rotation fits all children exactly
    target = sk.copy()
    target.offsets = SR.from_rotvec(rng.normal(scale=0.3, size=(len(sk), 3))).apply(sk.offsets)
    out = walk.retarget(target)
    _, sq = ref_fk(walk)
    _, oq = ref_fk(out)
    corr = SR.from_quat(sq[0]).inv() * SR.from_quat(oq[0])  # D_i = G_s^-1 G_t
    rs, rt = sk.rest_positions(), target.rest_positions()
    for i in [sk.index("RootJoint"), sk.index("lowerback_torso")]:
        kids = np.flatnonzero(sk.parents == i)
        want, _ = SR.align_vectors(rs[kids] - rs[i], rt[kids] - rt[i])
        assert_same_rotation(corr[i].as_quat(), want.as_quat(), atol=1e-12)


# ---------------------------------------------------------------------------------
# mode="global"
# ---------------------------------------------------------------------------------


def test_global_mode_carries_global_rotations_with_twist(walk):
    sk = walk.skeleton
    rng = np.random.default_rng(9)
    target = turned(sk, {i: SR.from_rotvec(rng.normal(scale=0.6, size=3)) for i in range(len(sk))})
    # a clip whose forearms twist about the bone: add a roll about x (the T-pose arm
    # axis) to both elbows
    m = Motion(sk, walk.values.copy(), walk.frame_time)
    col = np.cumsum([0] + [len(c) for c in sk.channels])
    for name in ("lElbow", "rElbow"):
        j = sk.index(name)
        assert sk.channels[j][0] == "Xrotation"
        m.values[:, col[j]] += np.linspace(0.0, 80.0, len(m))
    out = m.retarget(target, mode="global")
    _, sq = ref_fk(m)
    _, oq = ref_fk(out)
    assert_same_rotation(oq, sq, atol=1e-12)
    # the default mode applies the rest-pose corrections instead
    _, dq = ref_fk(m.retarget(target))
    angle = (SR.from_quat(dq.reshape(-1, 4)).inv() * SR.from_quat(sq.reshape(-1, 4))).magnitude()
    assert angle.max() > 0.3


# ---------------------------------------------------------------------------------
# scale
# ---------------------------------------------------------------------------------


def root_positions(m: Motion) -> np.ndarray:
    """The root's position channels, straight from the values."""
    sk = m.skeleton
    assert sk.channels[0][:3] == ("Xposition", "Yposition", "Zposition")
    return m.values[:, :3]


def test_scale_auto_from_leg_length(walk):
    big = walk.scale(1.7).skeleton
    out = walk.retarget(big, scale="auto")
    np.testing.assert_allclose(root_positions(out), 1.7 * root_positions(walk), rtol=0, atol=1e-12)
    # the same character 1.7 times larger: every joint's position scales
    np.testing.assert_allclose(ref_fk(out)[0], 1.7 * ref_fk(walk)[0], rtol=0, atol=1e-12)
    # the arms' pose does not change the leg length: an A-pose target, 1.7 times larger
    a_pose = turned(big, {big.index("lShoulder"): SR.from_euler("z", -45, degrees=True),
                          big.index("rShoulder"): SR.from_euler("z", 45, degrees=True)})
    out = walk.retarget(a_pose, scale="auto")
    np.testing.assert_allclose(root_positions(out), 1.7 * root_positions(walk), rtol=0, atol=1e-12)


def test_scale_factor_and_default(walk):
    sk = walk.skeleton.copy()
    np.testing.assert_array_equal(root_positions(walk.retarget(sk)), root_positions(walk))
    np.testing.assert_allclose(root_positions(walk.retarget(sk, scale=0.5)), 0.5 * root_positions(walk),
                               rtol=0, atol=1e-15)
    # by hand: the toes are 0.051395 + 0.41 + 0.39 + 0.05 below the root; with both
    # knees and shins twice as long, 0.8 lower
    long_legs = sk.copy()
    for name in ("lKnee", "lAnkle", "rKnee", "rAnkle"):
        long_legs.offsets[sk.index(name)] *= 2.0
    ratio = (0.901395 + 0.8) / 0.901395
    np.testing.assert_allclose(root_positions(walk.retarget(long_legs, scale="auto")), ratio * root_positions(walk),
                               rtol=0, atol=1e-12)


def test_scale_errors(walk):
    sk = walk.skeleton
    with pytest.raises(ValueError, match=r"^`scale` must be a positive finite factor, got -1$"):
        walk.retarget(sk, scale=-1)
    with pytest.raises(ValueError, match=r"^`scale` must be a positive finite factor, got NaN$"):
        walk.retarget(sk, scale=float("nan"))
    with pytest.raises(ValueError, match=r"^`scale` must be None, 'auto' or a number, got 'big'$"):
        walk.retarget(sk, scale="big")
    with pytest.raises(TypeError, match=r"^`scale` must be None, 'auto' or a number, got True$"):
        walk.retarget(sk, scale=True)
    with pytest.raises(ValueError, match=r"^`scale` must be a scalar, got an array of shape \(2,\)$"):
        walk.retarget(sk, scale=[1, 2])
    with pytest.raises(TypeError, match=r"^`names` must be a mapping of source joint names to target joint names, "
                                        r"got str$"):
        walk.retarget(sk, names="ab")
    with pytest.raises(ValueError, match=r"^`up` must be one of 'x', 'y', 'z', got 'w'$"):
        walk.retarget(sk, scale="auto", up="w")
    # a skeleton standing on its root (every bone pointing up or sideways) has no
    # leg length
    flipped = sk.copy()
    flipped.offsets[:, 1] = np.abs(sk.offsets[:, 1])
    msg = (r"^the target skeleton \(25 joints\) has no leg length along `up` = \[0\.0, 1\.0, 0\.0\]: its root is not "
           r"above its lowest joint in the rest pose \(height 0\)$")
    with pytest.raises(ValueError, match=msg):
        walk.retarget(flipped, scale="auto")


# ---------------------------------------------------------------------------------
# A-pose -> T-pose
# ---------------------------------------------------------------------------------


def test_a_pose_clip_onto_t_pose_skeleton():
    # lab 2's clip on an A-pose version of its skeleton (arms 45 degrees down), then
    # back onto lab 1's T-pose skeleton, which has its joints in another order
    clip = load("GAMES-105_lab2_walk_forward.bvh")[:40]
    sk = clip.skeleton
    a_sk = turned(sk, {sk.index("lShoulder"): SR.from_euler("z", -45, degrees=True),
                       sk.index("rShoulder"): SR.from_euler("z", 45, degrees=True)})
    a_clip = clip.retarget(a_sk)
    t_sk = load("GAMES-105_lab1_walk60.bvh").skeleton
    out = a_clip.retarget(t_sk, scale="auto")
    cpos, _ = ref_fk(clip)
    apos, _ = ref_fk(a_clip)
    opos, _ = ref_fk(out)
    order = [sk.index(n) for n in t_sk.names]
    # the A-pose clip points its bones as the clip does, and so does the T-pose result
    np.testing.assert_allclose(bone_directions(apos, sk.parents), bone_directions(cpos, sk.parents),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(opos, cpos[:, order], rtol=0, atol=1e-12)
    # replaying the channels on the other rest pose would lower the arms by 45 degrees
    naive = Motion(a_sk, clip.values, clip.frame_time)
    npos, _ = ref_fk(naive)
    assert np.abs(bone_directions(npos, sk.parents) - bone_directions(cpos, sk.parents)).max() > 0.5
