"""Inverse kinematics (kinemath.ik): every solver on a chain, a branching skeleton and
the bundled walk clip, checked with an independent forward kinematics written here
on scipy's Rotation."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR

import kinemath as km
from conftest import scipy_fk
from kinemath import Rotation, ik

METHODS = ["dls", "ccd", "fabrik"]
# Position tolerance each solver is asked for, and held to.
TOL = {"dls": 1e-9, "ccd": 1e-5, "fabrik": 1e-5}


def bone_lengths(parents, pos):
    return np.stack([np.linalg.norm(pos[..., j, :] - pos[..., p, :], axis=-1) for j, p in enumerate(parents) if p >= 0], -1)


def angle(q1, q2):
    """The angle between rotations by scipy (atan2 of the relative quaternion, which
    resolves angles far below arccos's 3e-8 near 1)."""
    q1, q2 = np.asarray(q1, float), np.asarray(q2, float)
    shape = np.broadcast_shapes(q1.shape, q2.shape)[:-1]
    a = SR.from_quat(np.broadcast_to(q1, (*shape, 4)).reshape(-1, 4))
    b = SR.from_quat(np.broadcast_to(q2, (*shape, 4)).reshape(-1, 4))
    return (a.inv() * b).magnitude().reshape(shape)


ARM = ([-1, 0, 1, 2], np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]], float))
# A small body: root, leg (hip, knee, foot), spine, arm (shoulder, elbow, hand).
BODY = (
    [-1, 0, 1, 2, 0, 4, 5, 6],
    np.array(
        [[0.0, 1.0, 0.0], [0.1, -0.05, 0.0], [0.0, -0.45, 0.0], [0.0, -0.45, 0.05], [0.0, 0.3, 0.0], [0.2, 0.25, 0.0],
         [0.3, 0.0, 0.0], [0.25, 0.0, 0.0]]
    ),
)


@pytest.fixture(scope="module")
def walk():
    return km.read_bvh(km.sample_bvh("GAMES-105_lab1_walk60.bvh"))


@pytest.mark.parametrize("method", METHODS)
def test_chain_reaches_target(method):
    parents, off = ARM
    target = np.array([1.2, 1.9, 0.4])
    rot, tr, rep = ik.solve(parents, Rotation.identity(4), off, [3], target[None], method=method, tolerance=TOL[method])
    assert rep.converged
    pos, _ = scipy_fk(parents, rot.as_quat(), tr)
    assert np.linalg.norm(pos[0, 3] - target) <= TOL[method]
    assert rep.position_error[0] <= TOL[method]
    np.testing.assert_allclose(bone_lengths(parents, pos), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tr, off)  # no fixed joint: the root stays


@pytest.mark.parametrize("method", METHODS)
def test_branching_body_with_fixed_foot_moves_the_root(method):
    parents, off = BODY
    target = np.array([0.5, 1.35, 0.35])
    rot, tr, rep = ik.solve(
        parents, Rotation.identity(8), off, [7], target[None], fixed=3, method=method, tolerance=TOL[method]
    )
    assert rep.converged, rep
    p0, g0 = scipy_fk(parents, np.tile([0, 0, 0, 1.0], (8, 1)), off)
    pos, glob = scipy_fk(parents, rot.as_quat(), tr)
    assert np.linalg.norm(pos[0, 7] - target) <= TOL[method]
    assert np.abs(pos[0, 3] - p0[0, 3]).max() < 1e-12  # the foot stays
    assert angle(glob[0, 3], g0[0, 3]) < 1e-7
    assert np.abs(tr[0] - off[0]).max() > 1e-3  # the root moved
    np.testing.assert_allclose(bone_lengths(parents, pos), bone_lengths(parents, p0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_unreachable_target_reports_the_miss(method):
    parents, off = ARM
    rot, tr, rep = ik.solve(parents, Rotation.identity(4), off, [3], [[0.0, 5.0, 0.0]], method=method)
    assert not rep.converged
    assert rep.position_error[0] == pytest.approx(2.0, abs=1e-4)  # stretched: 5 - 3
    assert np.all(np.isfinite(rot.as_quat()))


@pytest.mark.parametrize("method", METHODS)
def test_target_on_a_pivot_and_zero_length_bone(method):
    parents = [-1, 0, 1]
    off = np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0]], float)  # bone 1 has zero length
    rot, tr, rep = ik.solve(parents, Rotation.identity(3), off, [2], [[0.0, 0.0, 0.0]], method=method)
    assert np.all(np.isfinite(rot.as_quat()))
    assert rep.position_error[0] == pytest.approx(1.0, abs=1e-12)
    assert not rep.converged


@pytest.mark.parametrize("method", METHODS)
def test_limits_are_respected(method):
    parents, off = ARM
    limits = {0: ik.Hinge([0, 0, 1], -30, 30, degrees=True), 1: ik.Cone([1, 0, 0], 20, (-5, 5), degrees=True)}
    rot, tr, rep = ik.solve(parents, Rotation.identity(4), off, [3], [[-1.0, 1.5, 0.5]], method=method, limits=limits)
    q = rot.as_quat()
    # joint 0: about z only, within 30 degrees
    assert abs(q[0, 0]) < 1e-12 and abs(q[0, 1]) < 1e-12
    assert SR.from_quat(q[0]).magnitude() <= np.radians(30) + 1e-12
    # joint 1: twist about x within 5 degrees, swing within 20
    w, x = q[1, 3], q[1, 0]
    twist = SR.from_quat(np.array([x, 0, 0, w]) / np.hypot(x, w))
    swing = SR.from_quat(q[1]) * twist.inv()
    assert twist.magnitude() <= np.radians(5) + 1e-12
    assert swing.magnitude() <= np.radians(20) + 1e-12
    assert not rep.converged  # the target is out of the limited reach


@pytest.mark.parametrize("method", ["dls", "ccd"])
def test_orientation_target(method):
    parents, off = ARM
    known = SR.from_rotvec([[0.1, 0.2, 0.3], [0.0, -0.4, 0.2], [0.3, 0.1, -0.2], [0, 0, 0]])
    pos, glob = scipy_fk(parents, known.as_quat(), off)
    target_rot = Rotation.from_quat(glob[0, 3:4])
    rot, tr, rep = ik.solve(
        parents, Rotation.identity(4), off, [3], pos[0, 3:4], target_orientations=target_rot,
        method=method, tolerance=1e-8, angle_tolerance=1e-8, max_iterations=2000,
    )
    assert rep.converged, rep
    p2, g2 = scipy_fk(parents, rot.as_quat(), tr)
    assert np.linalg.norm(p2[0, 3] - pos[0, 3]) <= 1e-8
    assert angle(g2[0, 3], glob[0, 3]) <= 1e-7


def _walk_arrays(m):
    sk = m.skeleton
    return np.asarray(sk.parents), m.local_rotations, m.local_translations


@pytest.mark.parametrize("method", METHODS)
def test_walk_lab_case_fixed_root(walk, method):
    """The lab's first case: the root fixed, the left arm chain reaches a point."""
    parents, lr, lt = _walk_arrays(walk)
    sk = walk.skeleton
    f0 = 0
    chain = [sk.index(n) for n in ("lShoulder", "lElbow", "lWrist")]
    wrist_end = sk.index("lWrist_end")
    p0, _ = scipy_fk(parents, lr[f0].as_quat(), lt[f0])
    target = p0[0, chain[0]] + np.array([0.25, -0.2, 0.3])
    rot, tr, rep = ik.solve(
        parents, lr[f0], lt[f0], [wrist_end], target[None], movable=chain, fixed=sk.index("RootJoint"),
        method=method, tolerance=TOL[method],
    )
    assert rep.converged, rep
    pos, _ = scipy_fk(parents, rot.as_quat(), tr)
    assert np.linalg.norm(pos[0, wrist_end] - target) <= TOL[method]
    others = np.setdiff1d(np.arange(len(parents)), chain)
    np.testing.assert_array_equal(rot.as_quat()[others], lr[f0].as_quat()[others])
    np.testing.assert_array_equal(tr, lt[f0])
    np.testing.assert_allclose(bone_lengths(parents, pos), bone_lengths(parents, p0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_walk_lab_case_fixed_toe_runs_through_the_root(walk, method):
    """The lab's second case: the left toe's end fixed, the chain from it through the
    root to the left wrist; the root moves."""
    parents, lr, lt = _walk_arrays(walk)
    sk = walk.skeleton
    toe, wrist = sk.index("lToeJoint_end"), sk.index("lWrist_end")
    path = [sk.index(n) for n in ("lToeJoint", "lAnkle", "lKnee", "lHip", "pelvis_lowerback", "lowerback_torso",
                                  "lTorso_Clavicle", "lShoulder", "lElbow", "lWrist")]
    p0, g0 = scipy_fk(parents, lr[0].as_quat(), lt[0])
    target = p0[0, wrist] + np.array([0.1, 0.15, -0.2])
    rot, tr, rep = ik.solve(
        parents, lr[0], lt[0], [wrist], target[None], movable=path, fixed=toe, method=method,
        tolerance=TOL[method], max_iterations=2000,
    )
    assert rep.converged, rep
    pos, glob = scipy_fk(parents, rot.as_quat(), tr)
    assert np.linalg.norm(pos[0, wrist] - target) <= TOL[method]
    assert np.abs(pos[0, toe] - p0[0, toe]).max() < 1e-12
    assert np.abs(tr[0] - lt[0, 0]).max() > 1e-4  # the root moved
    np.testing.assert_allclose(bone_lengths(parents, pos), bone_lengths(parents, p0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_walk_every_frame_from_the_shoulder(walk, method):
    """The lab's third case: IK on every frame, the left arm from the shoulder towards a
    target that moves with the root."""
    parents, lr, lt = _walk_arrays(walk)
    sk = walk.skeleton
    wrist = sk.index("lWrist_end")
    chain = [sk.index(n) for n in ("lShoulder", "lElbow", "lWrist")]
    p0, _ = scipy_fk(parents, lr.as_quat(), lt)
    targets = p0[:, sk.index("RootJoint")] + np.array([0.3, 0.45, 0.25])
    rot, tr, rep = ik.solve(
        parents, lr, lt, [wrist], targets[:, None], movable=chain, method=method, tolerance=TOL[method],
        from_previous=True,
    )
    assert rot.shape == lr.shape and tr.shape == lt.shape
    pos, _ = scipy_fk(parents, rot.as_quat(), tr)
    miss = np.linalg.norm(pos[:, wrist] - targets, axis=-1)
    np.testing.assert_allclose(miss, rep.position_error[:, 0], rtol=1e-6, atol=1e-12)
    # reachable frames are met; every frame reports honestly
    assert np.all(miss[rep.converged] <= TOL[method])
    assert rep.converged.mean() > 0.9


def test_batch_equals_single_frames():
    parents, off = ARM
    targets = np.array([[1.5, 0.5, 0.2], [0.3, 1.8, -0.4], [-1.0, 1.0, 1.0]])
    rot, tr, rep = ik.solve(parents, Rotation.identity(4), off, [3], targets[:, None], tolerance=1e-12)
    for f in range(3):
        r1, t1, rep1 = ik.solve(parents, Rotation.identity(4), off, [3], targets[f, None], tolerance=1e-12)
        np.testing.assert_array_equal(r1.as_quat(), rot.as_quat()[f])
        assert rep1.iterations == rep.iterations[f]


def test_inputs_are_not_mutated():
    parents, off = ARM
    r = Rotation.identity(4)
    q0 = r.as_quat().copy()
    off0 = off.copy()
    t = np.array([[1.2, 1.9, 0.4]])
    ik.solve(parents, r, off, [3], t)
    np.testing.assert_array_equal(r.as_quat(), q0)
    np.testing.assert_array_equal(off, off0)
    np.testing.assert_array_equal(t, [[1.2, 1.9, 0.4]])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(method="newton"), r"`method` must be one of \('ccd', 'fabrik', 'dls'\), got 'newton'"),
        (dict(effectors=[9]), r"`effectors` holds joint indices outside \[0, 4\): \[9\]"),
        (dict(effectors=[]), r"`effectors` must name at least one joint"),
        (dict(target_positions=[[1, 2]]), r"Expected `target_positions` to have shape \(1, 3\) or \(F, 1, 3\), got \(1, 2\)"),
        (dict(target_positions=[[np.nan, 0, 0]]), r"IK targets must be finite \(target_positions\)"),
        (dict(fixed=7), r"`fixed` = 7: not a joint index in \[0, 4\)"),
        (dict(movable=[True, False]), r"Expected `movable` as a boolean mask to have shape \(4,\), got \(2,\)"),
        (dict(weights=[-1.0]), r"effector 0: weights must be finite and non-negative, got -1 and 1"),
        (dict(local_translations=np.zeros((3, 3))), r"Expected `local_translations` to have shape \(4, 3\) or \(F, 4, 3\), got \(3, 3\)"),
        (dict(tolerance=-1.0), r"^`tolerance` must be a finite number >= 0, got -1.0\.$"),
        (dict(angle_tolerance=np.nan), r"^`angle_tolerance` must be a finite number >= 0, got nan\.$"),
    ],
)
def test_bad_arguments(kwargs, message):
    parents, off = ARM
    args = dict(parents=parents, local_rotations=Rotation.identity(4), local_translations=off, effectors=[3],
                target_positions=[[1.0, 1.0, 0.0]])
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        ik.solve(**args)


def test_tolerance_must_be_a_number():
    parents, off = ARM
    with pytest.raises(TypeError, match=r"^`tolerance` must be a number, got str\.$"):
        ik.Problem(parents, [3], tolerance="1e-6")


@pytest.mark.parametrize("method", METHODS)
def test_problem_held_and_solved_again(method):
    """One ik.Problem solved for target after target, one frame at a time and as a
    batch: each solution's scipy FK meets its target, and matches ik.solve's."""
    parents, off = BODY
    problem = ik.Problem(parents, [7], fixed=3, method=method, tolerance=TOL[method], max_iterations=2000)
    assert problem.joints == 8 and problem.effectors == [7]
    # all but the root: the common ancestor of foot and hand turns neither relative to the other
    assert sorted(problem.moving_joints) == [1, 2, 3, 4, 5, 6, 7]
    targets = np.array([[0.5, 1.35, 0.35], [0.3, 1.5, 0.2], [0.45, 1.2, -0.1]])
    rot_all, tr_all, rep_all = problem.solve(Rotation.identity(8), off, targets[:, None])
    assert rot_all.shape == (3, 8) and tr_all.shape == (3, 8, 3) and rep_all.iterations.shape == (3,)
    for f, target in enumerate(targets):
        rot, tr, rep = problem.solve(Rotation.identity(8), off, target[None])
        assert rot.shape == (8,) and tr.shape == (8, 3)
        assert isinstance(rep.iterations, int) and isinstance(rep.converged, bool) and rep.converged
        pos, _ = scipy_fk(parents, rot.as_quat(), tr)
        assert np.linalg.norm(pos[0, 7] - target) <= TOL[method]
        r2, t2, rep2 = ik.solve(parents, Rotation.identity(8), off, [7], target[None], fixed=3, method=method,
                                tolerance=TOL[method], max_iterations=2000)
        np.testing.assert_array_equal(r2.as_quat(), rot.as_quat())
        np.testing.assert_array_equal(t2, tr)
        np.testing.assert_array_equal(rot_all.as_quat()[f], rot.as_quat())
        np.testing.assert_array_equal(tr_all[f], tr)
        assert rep_all.iterations[f] == rep.iterations


def test_problem_frames_broadcast_and_must_agree():
    parents, off = ARM
    problem = ik.Problem(parents, [3])

    def identity(*shape):
        return Rotation.from_quat(np.broadcast_to([0.0, 0, 0, 1], (*shape, 4)))

    targets = np.array([[[1.5, 0.5, 0.2]], [[0.3, 1.8, -0.4]]])
    # one pose for two frames of targets, and one target for two frames of poses
    rot, tr, rep = problem.solve(Rotation.identity(4), off, targets)
    assert rot.shape == (2, 4) and tr.shape == (2, 4, 3) and rep.position_error.shape == (2, 1)
    rot2, tr2, _ = problem.solve(identity(2, 4), np.stack([off, off]), targets)
    np.testing.assert_array_equal(rot2.as_quat(), rot.as_quat())
    rot3, _, rep3 = problem.solve(identity(2, 4), off, targets[1])
    assert rot3.shape == (2, 4) and rep3.converged.shape == (2,)
    np.testing.assert_array_equal(rot3.as_quat()[0], rot.as_quat()[1])
    with pytest.raises(ValueError, match=r"^Frame counts differ: local_rotations 3, local_translations 1, "
                                         r"target_positions 2\.$"):
        problem.solve(identity(3, 4), off, targets)
    with pytest.raises(ValueError, match=r"^Expected `target_positions` to have shape \(1, 3\) or \(F, 1, 3\), "
                                         r"got \(2, 2, 3\)\.$"):
        problem.solve(Rotation.identity(4), off, np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match=r"^Expected `local_rotations` to have shape \(4, 4\) or \(F, 4, 4\), "
                                         r"got \(3, 4\)\.$"):
        problem.solve(Rotation.identity(3), off, targets[0])
    with pytest.raises(TypeError, match=r"`local_rotations` must be a kinemath.Rotation"):
        problem.solve(np.zeros((4, 4)), off, targets[0])


def test_limit_arguments_are_checked():
    with pytest.raises(ValueError, match=r"`axis` must be a finite non-zero vector, got \[0.0, 0.0, 0.0\]"):
        ik.Hinge([0, 0, 0])
    with pytest.raises(ValueError, match=r"Hinge range must satisfy -pi <= min <= max <= pi"):
        ik.Hinge([1, 0, 0], 1.0, -1.0)
    with pytest.raises(TypeError, match=r"`limits\[0\]` must be a kinemath.ik.Hinge or Cone, got tuple"):
        ik.solve(ARM[0], Rotation.identity(4), ARM[1], [3], [[1.0, 1.0, 0.0]], limits={0: (0, 1)})


# ---------------------------------------------------------------------------------
# Motion.ik: the same cases by joint name on the clip, checked on the FK of the
# returned Motion's decoded channels
# ---------------------------------------------------------------------------------


def _motion_fk(m):
    return scipy_fk(m.skeleton.parents, m.local_rotations.as_quat(), m.local_translations)


@pytest.mark.parametrize("method", METHODS)
def test_motion_ik_fixed_root_chain(walk, method):
    m = walk[:3]
    sk = m.skeleton
    p0, _ = _motion_fk(m)
    target = p0[0, sk.index("lShoulder")] + np.array([0.25, -0.2, 0.3])
    out, rep = m.ik({"lWrist_end": target}, fixed="RootJoint", chain=("lShoulder", "lWrist"), method=method,
                    tolerance=TOL[method], return_report=True)
    assert isinstance(out, km.Motion) and len(out) == 3 and rep.all_converged, rep
    pos, _ = _motion_fk(out)
    assert np.linalg.norm(pos[:, sk.index("lWrist_end")] - target, axis=-1).max() <= TOL[method] + 1e-12
    np.testing.assert_allclose(bone_lengths(sk.parents, pos), bone_lengths(sk.parents, p0), rtol=0, atol=1e-12)
    # only the chain's channels change: 6 root channels, then 3 per joint before lShoulder
    first, last = 6 + 3 * 7, 6 + 3 * 10
    np.testing.assert_array_equal(out.values[:, :first], m.values[:, :first])
    np.testing.assert_array_equal(out.values[:, last:], m.values[:, last:])
    assert out.skeleton == sk
    assert np.abs(out.values[:, first:last] - m.values[:, first:last]).max() > 1.0


@pytest.mark.parametrize("method", METHODS)
def test_motion_ik_fixed_toe_moves_the_root(walk, method):
    m = walk[:2]
    sk = m.skeleton
    p0, _ = _motion_fk(m)
    toe, wrist = sk.index("lToeJoint_end"), sk.index("lWrist")
    target = p0[:, wrist] + np.array([0.1, 0.15, -0.2])
    out, rep = m.ik({"lWrist": target}, fixed="lToeJoint_end", chain=("lToeJoint_end", "lWrist"), method=method,
                    tolerance=TOL[method], max_iterations=2000, return_report=True)
    assert rep.all_converged, rep
    pos, _ = _motion_fk(out)
    assert np.linalg.norm(pos[:, wrist] - target, axis=-1).max() <= TOL[method] + 1e-12
    assert np.abs(pos[:, toe] - p0[:, toe]).max() < 1e-12
    assert np.abs(pos[:, 0] - p0[:, 0]).max() > 1e-6  # the root moved ...
    np.testing.assert_allclose(out.values[:, :3], pos[:, 0], rtol=0, atol=1e-12)  # ... in its position channels
    np.testing.assert_allclose(bone_lengths(sk.parents, pos), bone_lengths(sk.parents, p0), rtol=0, atol=1e-12)
    # the right leg and arm are outside the path: their channels stay
    right = [c for j in ("rHip", "rKnee", "rAnkle", "rToeJoint", "rShoulder", "rElbow", "rWrist")
             for c in range(6 + 3 * (sk.index(j) - sum(sk.end_site[: sk.index(j)]) - 1),
                            9 + 3 * (sk.index(j) - sum(sk.end_site[: sk.index(j)]) - 1))]
    np.testing.assert_array_equal(out.values[:, right], m.values[:, right])


def test_motion_ik_every_frame_from_the_shoulder(walk):
    sk = walk.skeleton
    p0, _ = _motion_fk(walk)
    targets = p0[:, sk.index("RootJoint")] + np.array([0.3, 0.45, 0.25])
    out, rep = walk.ik({"lWrist_end": targets}, joints=["lShoulder", "lElbow", "lWrist"], from_previous=True,
                       tolerance=1e-9, return_report=True)
    pos, _ = _motion_fk(out)
    miss = np.linalg.norm(pos[:, sk.index("lWrist_end")] - targets, axis=-1)
    np.testing.assert_allclose(miss, rep.position_error[:, 0], rtol=1e-6, atol=1e-11)
    assert rep.converged.mean() > 0.9 and np.all(miss[rep.converged] <= 1e-9 + 1e-11)
    np.testing.assert_allclose(bone_lengths(sk.parents, pos), bone_lengths(sk.parents, p0), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(pos[:, 0], p0[:, 0])  # no fixed joint: the root stays
    # the solve is the one ik.solve gives on the clip's arrays
    rot, _, rep2 = ik.solve(sk.parents, walk.local_rotations, walk.local_translations, [sk.index("lWrist_end")],
                            targets[:, None], movable=sk.chain("lShoulder", "lWrist"), tolerance=1e-9,
                            from_previous=True)
    np.testing.assert_array_equal(rep.position_error, rep2.position_error)


def test_motion_ik_orientation_and_hinge_limit(walk):
    m = walk[:1]
    sk = m.skeleton
    p0, g0 = _motion_fk(m)
    wrist, elbow = sk.index("lWrist"), sk.index("lElbow")
    target = p0[0, wrist] + np.array([0.05, 0.05, 0.05])
    goal = SR.from_quat(g0[0, wrist]) * SR.from_euler("x", 20, degrees=True)
    # the hinge axis: the elbow's own rotation axis in the clip, so the start obeys it
    axis = SR.from_quat(m.local_rotations.as_quat()[0, elbow]).as_rotvec()
    axis /= np.linalg.norm(axis)
    out, rep = m.ik({"lWrist": target}, orientations={"lWrist": Rotation.from_quat(goal.as_quat())},
                    fixed="RootJoint", chain=("lTorso_Clavicle", "lWrist"), limits={"lElbow": ik.Hinge(axis, -2.5, 2.5)},
                    tolerance=1e-9, angle_tolerance=1e-9, max_iterations=500, return_report=True)
    assert rep.all_converged, rep
    pos, glob = _motion_fk(out)
    assert np.linalg.norm(pos[0, wrist] - target) <= 1e-9 + 1e-11
    assert angle(glob[0, wrist], goal.as_quat()) <= 1e-9 + 1e-10
    rv = SR.from_quat(out.local_rotations.as_quat()[0, elbow]).as_rotvec()
    assert np.linalg.norm(np.cross(rv, axis)) < 1e-10  # the elbow turns about its hinge axis only
    free = m.ik({"lWrist": target}, orientations={"lWrist": Rotation.from_quat(goal.as_quat())}, fixed="RootJoint",
                chain=("lTorso_Clavicle", "lWrist"), tolerance=1e-9, angle_tolerance=1e-9, max_iterations=500)
    rv = SR.from_quat(free.local_rotations.as_quat()[0, elbow]).as_rotvec()
    assert np.linalg.norm(np.cross(rv, axis)) > 1e-3  # without the limit it would not


def test_motion_ik_orientation_only_effector(walk):
    m = walk[:2]
    sk = m.skeleton
    _, g0 = _motion_fk(m)
    wrist = sk.index("lWrist")
    goal = SR.from_quat(g0[:, wrist]) * SR.from_euler("y", 20, degrees=True)
    out = m.ik(None, orientations={"lWrist": Rotation.from_quat(goal.as_quat())}, chain=("lShoulder", "lWrist"),
               angle_tolerance=1e-10)
    _, glob = _motion_fk(out)
    assert angle(glob[:, wrist], goal.as_quat()).max() <= 1e-10 + 1e-11


def test_motion_ik_weights_by_name(walk):
    """Two effectors pulled apart: the heavier one gets closer to its target."""
    m = walk[:1]
    p0, _ = _motion_fk(m)
    sk = m.skeleton
    far = {"lWrist_end": p0[0, sk.index("lWrist_end")] + [0.5, 0, 0],
           "lElbow": p0[0, sk.index("lElbow")] - [0.5, 0, 0]}
    _, rep = m.ik(far, chain=("lShoulder", "lWrist"), weights={"lWrist_end": 10.0}, return_report=True)
    assert rep.position_error[0, 0] < rep.position_error[0, 1]
    _, rep = m.ik(far, chain=("lShoulder", "lWrist"), weights={"lElbow": 10.0}, return_report=True)
    assert rep.position_error[0, 0] > rep.position_error[0, 1]


@pytest.mark.parametrize(
    "kwargs, exc, message",
    [
        (dict(targets={"lWrist": [0, 0, 0], "nose": [0, 0, 0]}, fixed="hip", joints=["lElbow", "tail"]), ValueError,
         r"^unknown joint names: 'nose', 'hip', 'tail'$"),
        (dict(limits={"knee": ik.Hinge([1, 0, 0])}), ValueError, r"^unknown joint names: 'knee'$"),
        (dict(chain=("lShoulder", "lWristy")), ValueError, r"^unknown joint names: 'lWristy'$"),
        (dict(chain=("lWrist", "lShoulder")), ValueError,
         r"^joint 'lWrist' \(11\) is not an ancestor of joint 'lShoulder' \(9\)"),
        (dict(chain=("lShoulder",)), ValueError, r"^`chain` must be a pair of joint names \(first, last\), got"),
        (dict(chain=("lShoulder", "lWrist"), joints=["lElbow"]), ValueError, r"^give `joints` or `chain`, not both$"),
        (dict(targets={}), ValueError, r"^`targets` \(or `orientations`\) must name at least one joint$"),
        (dict(targets={"lWrist": np.zeros((5, 3))}), ValueError,
         r"^Expected `targets\['lWrist'\]` to have shape \(3,\) or \(2, 3\), got \(5, 3\)\.$"),
        (dict(weights={"lElbow": 2.0}), ValueError, r"^`weights` names joints without a position target: 'lElbow'$"),
        (dict(orientations={"lWrist": Rotation.identity(3)}), ValueError,
         r"^Expected `orientations\['lWrist'\]` to be a single Rotation or of shape \(2,\), got \(3,\)\.$"),
        (dict(orientations={"lWrist": np.eye(3)}), TypeError,
         r"^`orientations\['lWrist'\]` must be a kinemath.Rotation, got ndarray$"),
        (dict(method="newton"), ValueError, r"^`method` must be one of \('ccd', 'fabrik', 'dls'\), got 'newton'\.$"),
    ],
)
def test_motion_ik_bad_arguments(walk, kwargs, exc, message):
    args = dict(targets={"lWrist": [0.0, 1.0, 0.0]})
    args.update(kwargs)
    targets = args.pop("targets")
    with pytest.raises(exc, match=message):
        walk[:2].ik(targets, **args)


def test_motion_ik_does_not_mutate(walk):
    m = walk[:2]
    v0 = m.values.copy()
    t = np.array([0.0, 1.0, 0.3])
    m.ik({"lWrist": t}, chain=("lShoulder", "lWrist"))
    np.testing.assert_array_equal(m.values, v0)
    np.testing.assert_array_equal(t, [0.0, 1.0, 0.3])
