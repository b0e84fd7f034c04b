"""The clip kernels of the core (``kinemath::motion``, ``skeleton::rest_positions``,
``bvh::encode_pose``) through their Python entry points, against independent
references: hand-derived values, scipy, and the numpy/scipy formulations of the
same operations written out here.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR

import kinemath
from conftest import assert_same_rotation, axis_angle_quat, random_quats, unit
from kinemath import Rotation, Skeleton, _core
from kinemath._motion import swing_twist_facing


def load(name):
    return kinemath.read_bvh(kinemath.sample_bvh(name))


@pytest.fixture(scope="module")
def walk():
    return load("GAMES-105_lab1_walk60.bvh")


# ---------------------------------------------------------------------------------
# swing-twist
# ---------------------------------------------------------------------------------


def ref_swing_twist(q: np.ndarray, axis: np.ndarray):
    """The decomposition from its definition with scipy: the twist angle about the
    unit ``axis`` is ``2 atan2(v . a, w)``, the swing ``twist^-1 q``."""
    a = axis / np.linalg.norm(axis)
    angle = 2.0 * np.arctan2(q[..., :3] @ a, q[..., 3])
    twist = SR.from_rotvec(angle[..., None] * a)
    return twist, twist.inv() * SR.from_quat(q)


@pytest.mark.parametrize("axis", [[0, 1, 0], [1, 0, 0], [0, 0, 3], [0.3, -0.5, 0.81]])
def test_swing_twist_matches_scipy(axis):
    q = random_quats(500, seed=3)
    twist, swing = swing_twist_facing(Rotation.from_quat(q), axis)
    rt, rs = ref_swing_twist(q, np.asarray(axis, float))
    assert_same_rotation(twist, rt.as_quat(), atol=1e-13)
    assert_same_rotation(swing, rs.as_quat(), atol=1e-13)
    # twist is about the axis; the swing axis is perpendicular to it
    a = unit(axis)
    tq, sq = twist.as_quat(), swing.as_quat()
    np.testing.assert_allclose(np.cross(tq[:, :3], a), 0.0, atol=1e-15)
    np.testing.assert_allclose(sq[:, :3] @ a, 0.0, atol=1e-15)
    # twist * swing is the input
    assert_same_rotation(SR.from_quat(tq) * SR.from_quat(sq), q, atol=1e-15)


def test_swing_twist_yaw_tilt_by_hand():
    """Ry(theta) Rx(phi) splits about y into exactly Ry(theta) and Rx(phi)."""
    theta, phi = np.deg2rad([-170.0, -30.0, 0.0, 45.0, 120.0]), np.deg2rad([60.0, -10.0, 80.0, 0.0, -45.0])
    q = (SR.from_rotvec(theta[:, None] * [0, 1, 0]) * SR.from_rotvec(phi[:, None] * [1, 0, 0])).as_quat()
    twist, swing = swing_twist_facing(Rotation.from_quat(q), [0, 1, 0])
    assert_same_rotation(twist, axis_angle_quat([0, 1, 0], theta), atol=1e-15)
    assert_same_rotation(swing, axis_angle_quat([1, 0, 0], phi), atol=1e-15)


def test_swing_twist_degenerate_cases():
    up = [0.0, 0.0, 1.0]
    # a rotation by pi about an axis perpendicular to up: the twist is undetermined;
    # it is the identity and the swing is the input, exactly
    for perp in ([1.0, 0.0, 0.0], [0.6, -0.8, 0.0]):
        q = np.array([*perp, 0.0])
        twist, swing = swing_twist_facing(Rotation.from_quat(q), up)
        assert twist.as_quat().tolist() == [0.0, 0.0, 0.0, 1.0]
        assert swing.as_quat(canonical=False).tolist() == q.tolist()
    # the identity: two identities
    twist, swing = swing_twist_facing(Rotation.identity(), up)
    assert twist.as_quat().tolist() == swing.as_quat().tolist() == [0.0, 0.0, 0.0, 1.0]
    # a pure twist by pi about up: all twist, no swing
    twist, swing = swing_twist_facing(Rotation.from_quat([0.0, 0.0, 1.0, 0.0]), up)
    assert_same_rotation(twist, [0.0, 0.0, 1.0, 0.0], atol=0.0)
    assert_same_rotation(swing, [0.0, 0.0, 0.0, 1.0], atol=0.0)
    # q and -q: the same rotations (the twist negated, the swing identical bit for bit)
    q = random_quats(50, seed=9)
    t1, s1 = swing_twist_facing(Rotation.from_quat(q), up)
    t2, s2 = swing_twist_facing(Rotation.from_quat(-q), up)
    assert np.array_equal(t2.as_quat(canonical=False), -t1.as_quat(canonical=False))
    assert np.array_equal(s2.as_quat(canonical=False), s1.as_quat(canonical=False))


def test_swing_twist_near_degenerate_still_recomposes():
    # pi about x after a tiny twist about z: the twist is ill-conditioned but the
    # product reproduces the input
    eps = np.array([1e-300, 1e-100, 1e-20, 1e-9])
    q = (SR.from_rotvec(eps[:, None] * [0, 0, 1]) * SR.from_rotvec([np.pi, 0, 0])).as_quat()
    twist, swing = swing_twist_facing(Rotation.from_quat(q), [0, 0, 1])
    assert_same_rotation(SR.from_quat(twist.as_quat()) * SR.from_quat(swing.as_quat()), q, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(twist.as_quat(), axis=-1), 1.0, atol=1e-15)


def test_swing_twist_shapes_and_errors():
    r = Rotation.from_quat(random_quats((3, 4), seed=2))
    twist, swing = swing_twist_facing(r, [0, 1, 0])
    assert twist.shape == swing.shape == (3, 4)
    twist, swing = swing_twist_facing(r[0, 0], [0, 1, 0])
    assert twist.single and swing.single
    with pytest.raises(ValueError, match=r"^Found zero-norm axis at index 0\.$"):
        swing_twist_facing(r, [0, 0, 0])
    with pytest.raises(ValueError, match=r"^Expected `axis` to have shape \(3,\), got \(2,\)\.$"):
        swing_twist_facing(r, [0, 1])
    with pytest.raises(ValueError, match=r"^Expected `quat` to have shape \(\.\.\., 4\), got \(3,\)\.$"):
        _core.motion_swing_twist(np.zeros(3), [0.0, 1.0, 0.0])


def test_split_facing_is_the_kernel_on_the_root(walk):
    facing, rest = walk.split_facing("y")
    _, rot = walk.fk()
    rt, rs = ref_swing_twist(rot[:, 0].as_quat(), np.array([0.0, 1.0, 0.0]))
    assert_same_rotation(facing, rt.as_quat(), atol=1e-12)
    assert_same_rotation(rest, rs.as_quat(), atol=1e-12)


# ---------------------------------------------------------------------------------
# rest pose, retarget
# ---------------------------------------------------------------------------------


def test_rest_positions_by_hand_and_against_fk(walk):
    sk = Skeleton(["r", "a", "b", "s"], [-1, 0, 1, -1], [[1, 2, 3], [0, 1, 0], [0, 0, 2], [5, 0, 0]])
    np.testing.assert_array_equal(sk.rest_positions(), [[1, 2, 3], [1, 3, 3], [1, 3, 5], [5, 0, 0]])
    # the walk skeleton: scipy-free FK of one identity frame, summed here by hand
    s = walk.skeleton
    want = np.zeros((len(s), 3))
    for j, p in enumerate(s.parents):
        want[j] = s.offsets[j] + (want[p] if p >= 0 else 0.0)
    np.testing.assert_array_equal(s.rest_positions(), want)
    with pytest.raises(ValueError, match=r"^Expected `offsets` to have shape \(4, 3\), got \(3, 3\)\.$"):
        _core.skeleton_rest_positions(sk.parents, np.zeros((3, 3)))


def test_parent_order_message_from_the_core():
    msg = r"^`parents\[1\]` = 2: parents must be -1 \(root\) or the index of an earlier joint\.$"
    with pytest.raises(ValueError, match=msg):
        Skeleton(["a", "b", "c"], [-1, 2, 0], np.zeros((3, 3)))
    with pytest.raises(ValueError, match=msg):
        kinemath.forward_kinematics([-1, 2, 0], np.zeros((3, 3)), Rotation.identity(shape=(1, 3)))


def ref_retarget(m, target):
    """Retargeting written out with numpy and scipy: a correction per joint from its
    rest-pose bones (scipy's ``align_vectors`` of the source's bones onto the
    target's: the minimal rotation for one bone, Kabsch for several; a leaf takes its
    parent's), ``G_t = G_s D``, locals by ``G_parent^-1 G``."""
    src = m.skeleton
    idx = [src.index(n) for n in target.names]
    rest = lambda sk: np.array(  # noqa: E731
        [sum((sk.offsets[k] for k in _chain(sk.parents, j)), np.zeros(3)) for j in range(len(sk))]
    )
    rs, rt = rest(src), rest(target)
    corr = np.tile([0.0, 0.0, 0.0, 1.0], (len(target), 1))
    for i, p in enumerate(target.parents):
        kids = np.flatnonzero(target.parents == i)
        dt, ds = rt[kids] - rt[i], rs[np.array(idx)[kids]] - rs[idx[i]]
        ok = (np.linalg.norm(dt, axis=1) > 0) & (np.linalg.norm(ds, axis=1) > 0)
        if ok.any():
            corr[i] = SR.align_vectors(ds[ok], dt[ok])[0].as_quat()
        elif p >= 0:
            corr[i] = corr[p]
    pos, rot = m.fk()
    g = SR.from_quat(rot.as_quat()[:, idx].reshape(-1, 4)) * SR.from_quat(np.tile(corr, (len(m), 1)))
    g = g.as_quat().reshape(len(m), len(target), 4)
    local = g.copy()
    for i, p in enumerate(target.parents):
        if p >= 0:
            local[:, i] = (SR.from_quat(g[:, p]).inv() * SR.from_quat(g[:, i])).as_quat()
    return local, pos[:, idx][:, target.parents < 0]


def _chain(parents, j):
    while j >= 0:
        yield j
        j = parents[j]


def test_retarget_matches_numpy_scipy_reference(walk):
    m = walk[:40]
    target = m.skeleton.copy()
    rng = np.random.default_rng(4)
    # another rest pose: every bone turned and stretched
    target.offsets = SR.from_rotvec(rng.normal(scale=0.4, size=(len(target), 3))).apply(target.offsets) * 1.3
    out = m.retarget(target)
    local, roots = ref_retarget(m, target)
    # two joints with several children (the root, the torso's top) fit by Kabsch
    assert sum(np.count_nonzero(target.parents == i) > 1 for i in range(len(target))) == 2
    # end sites, without channels, keep the identity: their parents' correction
    assert_same_rotation(out.local_rotations, local, atol=1e-9)  # via Euler channels
    np.testing.assert_allclose(out.local_translations[:, target.parents < 0], roots, rtol=0, atol=1e-12)


def test_retarget_core_checks_its_map():
    p = np.array([-1, 0], np.int64)
    z = np.zeros((2, 3))
    with pytest.raises(ValueError, match=r"^map\[1\] = 5: not a source joint index below 2$"):
        _core.motion_retarget(
            p, z, p, z, [0, 5], np.zeros((1, 2, 3)), np.tile([0.0, 0, 0, 1], (1, 2, 1)), False, 1.0, [0.0, 1.0, 0.0]
        )


# ---------------------------------------------------------------------------------
# blend / resample / mirror / scale kernels
# ---------------------------------------------------------------------------------


def test_blend_kernel_against_scipy_slerp():
    f, j = 7, 3
    q0, q1 = random_quats((f, j), seed=5), random_quats((f, j), seed=6)
    t0, t1 = np.random.default_rng(1).normal(size=(2, f, j, 3))
    w = np.linspace(-0.25, 1.25, f)
    q, t = _core.motion_blend(q0, t0, q1, t1, w)
    for k in range(f):
        for i in range(j):
            r0, r1 = SR.from_quat(q0[k, i]), SR.from_quat(q1[k, i])
            want = r0 * SR.from_rotvec((r0.inv() * r1).as_rotvec() * w[k])
            assert_same_rotation(q[k, i], want.as_quat(), atol=1e-14)
    np.testing.assert_allclose(t, t0 + (t1 - t0) * w[:, None, None], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match=r"^Expected `weights` to have shape \(7,\), got \(6,\)\.$"):
        _core.motion_blend(q0, t0, q1, t1, w[:6])


def test_blend_kernel_many_blocks_against_scipy():
    # 3,000 frames x 25 joints: many frame blocks, run in parallel, each reading its
    # consecutive frames of both poses in place
    f, j = 3000, 25
    q0, q1 = random_quats((f, j), seed=7), random_quats((f, j), seed=8)
    t0, t1 = np.random.default_rng(2).normal(size=(2, f, j, 3))
    w = np.random.default_rng(3).uniform(-0.5, 1.5, f)
    q, t = _core.motion_blend(q0, t0, q1, t1, w)
    r0, r1 = SR.from_quat(q0.reshape(-1, 4)), SR.from_quat(q1.reshape(-1, 4))
    want = r0 * SR.from_rotvec((r0.inv() * r1).as_rotvec() * np.repeat(w, j)[:, None])
    assert_same_rotation(q.reshape(-1, 4), want.as_quat(), atol=1e-14)
    np.testing.assert_allclose(t, t0 + (t1 - t0) * w[:, None, None], rtol=0, atol=1e-14)


def test_resample_kernel_frame_grid():
    # 4 frames 0.1 s apart at 25 fps: frames at 0, 0.04, 0.08, ..., 0.28 s (8 frames)
    q = np.ascontiguousarray(np.broadcast_to(axis_angle_quat([0, 0, 1], np.arange(4.0))[:, None], (4, 2, 4)))
    t = np.zeros((4, 2, 3))
    t[..., 0] = np.arange(4.0)[:, None]
    qn, tn = _core.motion_resample(q, t, 0.1, 25.0)
    assert qn.shape == (8, 2, 4) and tn.shape == (8, 2, 3)
    s = np.arange(8) * 0.04 / 0.1
    assert_same_rotation(qn[:, 0], axis_angle_quat([0, 0, 1], s), atol=1e-14)
    np.testing.assert_allclose(tn[:, 1, 0], s, rtol=0, atol=1e-14)


def test_mirror_and_scale_kernels_by_hand():
    q = np.array([[[0.1, 0.2, 0.3, 0.9], [0.5, 0.5, 0.5, 0.5]]])
    t = np.array([[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]])
    qm, tm = _core.motion_mirror(q, t, [1, 0], 1)
    assert qm.tolist() == [[[-0.5, 0.5, -0.5, 0.5], [-0.1, 0.2, -0.3, 0.9]]]
    assert tm.tolist() == [[[4.0, -5.0, 6.0], [1.0, -2.0, 3.0]]]
    o, v = _core.motion_scale(np.ones((1, 3)), np.array([[1.0, 2.0]]), [False, True], 10.0)
    assert o.tolist() == [[10.0, 10.0, 10.0]] and v.tolist() == [[1.0, 20.0]]


# ---------------------------------------------------------------------------------
# channel encoding
# ---------------------------------------------------------------------------------


@pytest.mark.parametrize("order", ["ZXY", "XYZ", "YZX"])
def test_encode_pose_is_scipy_intrinsic_euler(order):
    q = random_quats((5, 2), seed=8)
    t = np.random.default_rng(2).normal(size=(5, 2, 3))
    channels = [["Xposition", "Yposition", "Zposition"] + [a + "rotation" for a in order],
                [order[1] + "rotation", order[2] + "rotation", order[0] + "rotation", "Zposition"]]
    v = _core.bvh_encode_pose(channels, q, t)
    assert v.shape == (5, 10)
    # joint 0: columns 0-5; joint 1: rotations in columns 6-8, Zposition in column 9
    np.testing.assert_array_equal(v[:, :3], t[:, 0])
    np.testing.assert_array_equal(v[:, 9], t[:, 1, 2])
    np.testing.assert_allclose(v[:, 3:6], SR.from_quat(q[:, 0]).as_euler(order, degrees=True), rtol=0, atol=1e-10)
    rolled = order[1:] + order[0]
    np.testing.assert_allclose(v[:, 6:9], SR.from_quat(q[:, 1]).as_euler(rolled, degrees=True), rtol=0, atol=1e-10)


def test_encode_pose_rejects_partial_rotations():
    with pytest.raises(ValueError, match=r"^joint 0: 2 rotation channels \(XY\); a rotation is encoded in none "
                                         r"or three$"):
        _core.bvh_encode_pose([["Xrotation", "Yrotation"]], np.tile([0.0, 0, 0, 1], (1, 1, 1)), np.zeros((1, 1, 3)))
