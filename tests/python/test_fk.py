"""Forward kinematics against independent scipy references.

The references here share no code with kinemath:

* ``ref_parse_bvh`` is a tiny BVH reader written for the tests (whitespace split,
  braces split off, a hand-written recursive walk of the HIERARCHY section);
* ``ref_fk_homogeneous`` composes per-joint 4x4 homogeneous matrices whose rotation
  blocks come from ``scipy.spatial.transform.Rotation.from_euler`` (uppercase =
  intrinsic sequence in channel order, degrees), i.e. the BVH channel semantics;
* ``scipy_fk_loop`` is the textbook loop over joints, vectorised over frames,
  with scipy rotations: ``G_j = G_parent * R_j``, ``p_j = p_parent + G_parent.apply(t_j)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SR

import kinemath
from conftest import assert_same_rotation, random_quats, scipy_fk

SAMPLES = kinemath.sample_bvh_names()

# ---------------------------------------------------------------------------------------
# Independent reference implementations (also imported by test_bvh / test_motion)
# ---------------------------------------------------------------------------------------


def ref_parse_bvh(text: str) -> dict:
    """A deliberately simple BVH reader: returns names, parents, offsets, channels,
    end_site, frames, frame_time and values (F, C).  End Sites become joints named
    ``parent + '_end'``.  Only meant for well-formed files."""
    toks = text.replace("{", " { ").replace("}", " } ").split()
    k = 0

    def take():
        nonlocal k
        k += 1
        return toks[k - 1]

    assert take() == "HIERARCHY"
    names, parents, offsets, channels, end_site = [], [], [], [], []

    def joint(parent):
        name = take()
        assert take() == "{"
        me = len(names)
        names.append(name)
        parents.append(parent)
        offsets.append(None)
        channels.append(())
        end_site.append(False)
        while True:
            t = take()
            if t == "OFFSET":
                offsets[me] = [float(take()) for _ in range(3)]
            elif t == "CHANNELS":
                n = int(take())
                channels[me] = tuple(take() for _ in range(n))
            elif t == "JOINT":
                joint(me)
            elif t == "End":
                assert take() == "Site" and take() == "{" and take() == "OFFSET"
                names.append(name + "_end")
                parents.append(me)
                offsets.append([float(take()) for _ in range(3)])
                channels.append(())
                end_site.append(True)
                assert take() == "}"
            elif t == "}":
                return
            else:
                raise AssertionError(f"reference parser: unexpected token {t!r}")

    while True:
        t = take()
        if t == "ROOT":
            joint(-1)
        else:
            assert t == "MOTION"
            break
    t = take()
    frames = int(t[len("Frames:"):] or take()) if t.startswith("Frames:") else None
    assert take() == "Frame"
    t = take()
    frame_time = float(t[len("Time:"):] or take())
    nch = sum(len(c) for c in channels)
    values = np.array([float(x) for x in toks[k:]], dtype=float).reshape(-1, nch)
    return dict(names=names, parents=np.array(parents), offsets=np.array(offsets, dtype=float),
                channels=channels, end_site=np.array(end_site), frames=frames, frame_time=frame_time,
                values=values)


def ref_local(channels, offsets, values):
    """Local rotation matrices (F, J, 3, 3) and translations (F, J, 3) from raw channel
    values, with scipy: rotation = from_euler(uppercase order in channel order, degrees);
    position channels replace the matching offset component."""
    f = values.shape[0]
    j = len(channels)
    rot = np.broadcast_to(np.eye(3), (f, j, 3, 3)).copy()
    trans = np.broadcast_to(np.asarray(offsets, float), (f, j, 3)).copy()
    col = 0
    for i, ch in enumerate(channels):
        order = "".join(c[0].upper() for c in ch if c.lower().endswith("rotation"))
        rcols = [col + n for n, c in enumerate(ch) if c.lower().endswith("rotation")]
        for n, c in enumerate(ch):
            if c.lower().endswith("position"):
                trans[:, i, "XYZ".index(c[0].upper())] = values[:, col + n]
        if order:
            rot[:, i] = SR.from_euler(order, values[:, rcols], degrees=True).as_matrix()
        col += len(ch)
    return rot, trans


def ref_fk_homogeneous(parents, local_rot, local_trans):
    """Global positions (F, J, 3) and rotation matrices (F, J, 3, 3) as products of 4x4
    homogeneous matrices G_j = G_parent @ [R_j | t_j]."""
    f, j = local_rot.shape[:2]
    m = np.zeros((f, j, 4, 4))
    m[..., :3, :3] = local_rot
    m[..., :3, 3] = local_trans
    m[..., 3, 3] = 1.0
    g = np.empty_like(m)
    for i, p in enumerate(parents):
        g[:, i] = m[:, i] if p < 0 else g[:, p] @ m[:, i]
    return g[..., :3, 3].copy(), g[..., :3, :3].copy()


def scipy_fk_loop(parents, offsets, local_quats, local_trans=None):
    """The usual scipy implementation (conftest's ``scipy_fk``), with the offsets as
    the translations unless per-frame ones are given."""
    return scipy_fk(parents, local_quats, offsets if local_trans is None else local_trans)


def random_parents(j, rng, root_prob=0.15):
    """Random parents in topological order; joint 0 is a root, further roots likely."""
    p = np.empty(j, dtype=np.int64)
    for i in range(j):
        p[i] = -1 if i == 0 or rng.random() < root_prob else rng.integers(0, i)
    return p


def read_text(path) -> str:
    with open(path, newline="") as f:
        return f.read()


# ---------------------------------------------------------------------------------------
# Sample clips
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module", params=SAMPLES)
def clip(request):
    path = kinemath.sample_bvh(request.param)
    return request.param, kinemath.read_bvh(path), ref_parse_bvh(read_text(path))


def test_reference_parser_agrees_on_structure(clip):
    name, m, ref = clip
    sk = m.skeleton
    assert sk.names == ref["names"]
    np.testing.assert_array_equal(sk.parents, ref["parents"])
    np.testing.assert_array_equal(sk.offsets, ref["offsets"])
    assert sk.channels == list(ref["channels"])
    np.testing.assert_array_equal(sk.end_site, ref["end_site"])
    assert m.frame_time == ref["frame_time"]
    np.testing.assert_array_equal(m.values, ref["values"])


def test_local_pose_matches_scipy(clip):
    name, m, ref = clip
    rot, trans = ref_local(ref["channels"], ref["offsets"], ref["values"])
    np.testing.assert_allclose(m.local_rotations.as_matrix(), rot, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(m.local_translations, trans)


def test_motion_fk_matches_homogeneous_matrices(clip):
    name, m, ref = clip
    rot, trans = ref_local(ref["channels"], ref["offsets"], ref["values"])
    ref_pos, ref_rot = ref_fk_homogeneous(ref["parents"], rot, trans)
    pos, grot = m.fk()
    assert pos.shape == (len(m), len(m.skeleton), 3)
    assert grot.shape == (len(m), len(m.skeleton))
    np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(grot.as_matrix(), ref_rot, rtol=0, atol=1e-9)


def test_motion_fk_matches_scipy_loop(clip):
    name, m, ref = clip
    rot, trans = ref_local(ref["channels"], ref["offsets"], ref["values"])
    q = SR.from_matrix(rot.reshape(-1, 3, 3)).as_quat().reshape(rot.shape[:2] + (4,))
    ref_pos, ref_q = scipy_fk_loop(ref["parents"], ref["offsets"], q, trans)
    pos, grot = m.fk()
    np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-9)
    assert_same_rotation(grot.as_quat(), ref_q, atol=1e-9)


def test_module_fk_matches_motion_fk(clip):
    name, m, ref = clip
    sk = m.skeleton
    pos, rot = kinemath.forward_kinematics(sk.parents, sk.offsets, m.local_rotations, m.local_translations)
    pos_m, rot_m = m.fk()
    np.testing.assert_allclose(pos, pos_m, rtol=0, atol=1e-12)
    assert_same_rotation(rot, rot_m, atol=1e-12)


# ---------------------------------------------------------------------------------------
# forward_kinematics on random skeletons
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("with_translations", [False, True])
def test_forward_kinematics_random_skeletons(seed, with_translations):
    rng = np.random.default_rng(seed)
    j = int(rng.integers(1, 40))
    f = int(rng.integers(1, 12))
    parents = random_parents(j, rng)
    offsets = rng.normal(size=(j, 3)) * 10
    q = random_quats((f, j), seed=100 + seed)
    trans = rng.normal(size=(f, j, 3)) * 5 if with_translations else None
    pos, rot = kinemath.forward_kinematics(parents, offsets, kinemath.Rotation.from_quat(q), trans)
    ref_pos, ref_q = scipy_fk_loop(parents, offsets, q, trans)
    assert pos.shape == (f, j, 3) and rot.shape == (f, j)
    np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-9)
    assert_same_rotation(rot, ref_q, atol=1e-12)
    # the same through 4x4 matrices
    t = np.broadcast_to(offsets, (f, j, 3)) if trans is None else trans
    hp, hr = ref_fk_homogeneous(parents, SR.from_quat(q.reshape(-1, 4)).as_matrix().reshape(f, j, 3, 3), t)
    np.testing.assert_allclose(pos, hp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rot.as_matrix(), hr, rtol=0, atol=1e-12)


def test_forward_kinematics_large_batch_parallel_path():
    """Above the parallel threshold (16,384 elements) the result must not change."""
    rng = np.random.default_rng(42)
    j, f = 25, 1200  # 30,000 joint-frames
    parents = random_parents(j, rng, root_prob=0.05)
    offsets = rng.normal(size=(j, 3))
    q = random_quats((f, j), seed=7)
    trans = rng.normal(size=(f, j, 3))
    pos, rot = kinemath.forward_kinematics(parents, offsets, kinemath.Rotation.from_quat(q), trans)
    ref_pos, ref_q = scipy_fk_loop(parents, offsets, q, trans)
    np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-9)
    assert_same_rotation(rot, ref_q, atol=1e-12)
    # and a small slice gives the same numbers as the serial path
    pos_s, _ = kinemath.forward_kinematics(parents, offsets, kinemath.Rotation.from_quat(q[:3]), trans[:3])
    np.testing.assert_allclose(pos[:3], pos_s, rtol=0, atol=1e-12)


def test_forward_kinematics_hand_example():
    # root rotated 90 deg about z at (1, 2, 3); child offset (1, 0, 0) -> (1, 3, 3);
    # grandchild offset (0, 2, 0) with child's local rotation 90 deg about x:
    # G_child = Rz(90) Rx(90); Rx(90) (0, 2, 0) = (0, 0, 2), Rz(90) (0, 0, 2) = (0, 0, 2),
    # so the grandchild is at (1, 3, 5).
    r = SR.from_euler("z", 90, degrees=True)
    rx = SR.from_euler("x", 90, degrees=True)
    q = np.stack([r.as_quat(), rx.as_quat(), SR.identity().as_quat()])[None]
    pos, rot = kinemath.forward_kinematics([-1, 0, 1], [[1, 2, 3], [1, 0, 0], [0, 2, 0]],
                                           kinemath.Rotation.from_quat(q))
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 3, 3], [1, 3, 5]], atol=1e-12)
    assert_same_rotation(rot[0, 2], (r * rx).as_quat(), atol=1e-15)


def test_forward_kinematics_nan_propagates_to_descendants_only():
    parents = np.array([-1, 0, 1, 2, 1, 0, -1])
    offsets = np.arange(21, dtype=float).reshape(7, 3)
    q = random_quats((2, 7), seed=3)
    q[1, 2] = np.nan  # frame 1, joint 2
    pos, rot = kinemath.forward_kinematics(parents, offsets, kinemath.Rotation.from_quat(q))
    # joint 2's own position does not depend on its own rotation; its child 3 does
    nan_pos = np.zeros((2, 7), bool)
    nan_pos[1, 3] = True
    nan_rot = np.zeros((2, 7), bool)
    nan_rot[1, [2, 3]] = True
    np.testing.assert_array_equal(np.isnan(pos).any(-1), nan_pos)
    np.testing.assert_array_equal(np.isnan(rot.as_quat()).any(-1), nan_rot)


def test_forward_kinematics_empty_shapes():
    pos, rot = kinemath.forward_kinematics([-1, 0], np.zeros((2, 3)), kinemath.Rotation.identity(shape=(0, 2)))
    assert pos.shape == (0, 2, 3) and rot.shape == (0, 2)
    pos, rot = kinemath.forward_kinematics(np.zeros(0, np.int64), np.zeros((0, 3)),
                                           kinemath.Rotation.identity(shape=(3, 0)))
    assert pos.shape == (3, 0, 3) and rot.shape == (3, 0)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("with_translations", [False, True])
def test_forward_kinematics_one_pose(seed, with_translations):
    """One pose (rotations (J,)), given as the kernel reads it (int64 parents, float64
    C-contiguous arrays: the one-call path) or as lists and strided arrays (converted
    first): the same numbers, against scipy's chain, inputs untouched."""
    rng = np.random.default_rng(50 + seed)
    j = int(rng.integers(1, 60))
    parents = random_parents(j, rng)
    offsets = rng.normal(size=(j, 3)) * 10
    q = random_quats(j, seed=200 + seed)
    trans = rng.normal(size=(j, 3)) * 5 if with_translations else None
    r = kinemath.Rotation.from_quat(q)
    copies = [parents.copy(), offsets.copy(), r.as_quat(), None if trans is None else trans.copy()]
    pos, rot = kinemath.forward_kinematics(parents, offsets, r, trans)
    assert type(pos) is np.ndarray and pos.shape == (j, 3) and type(rot) is kinemath.Rotation and rot.shape == (j,)
    ref_pos, ref_q = scipy_fk_loop(parents, offsets, q[None], None if trans is None else trans[None])
    np.testing.assert_allclose(pos, ref_pos[0], rtol=0, atol=1e-9)
    assert_same_rotation(rot, ref_q[0], atol=1e-12)
    converted = kinemath.forward_kinematics(
        parents.tolist(), np.repeat(offsets, 2, axis=0)[::2], r, None if trans is None else trans.tolist())
    np.testing.assert_array_equal(pos, converted[0])
    np.testing.assert_array_equal(rot.as_quat(), converted[1].as_quat())
    for a, b in zip([parents, offsets, r.as_quat(), trans], copies):
        np.testing.assert_array_equal(a, b)
    assert not np.shares_memory(rot.as_quat(), q) and not np.shares_memory(pos, offsets)


@pytest.mark.parametrize(
    "parents, words",
    [([-1, 2, 0], ["parents[1]", "2"]), ([-1, 1, 0], ["parents[1]", "1"]), ([-2, 0, 1], ["parents[0]", "-2"])],
)
def test_forward_kinematics_one_pose_bad_parents(parents, words):
    """Out-of-order parents in an int64 array, with a single pose: the same ValueError
    as from a list."""
    for given in (np.array(parents, dtype=np.int64), parents):
        with pytest.raises(ValueError) as e:
            kinemath.forward_kinematics(given, _Z33, kinemath.Rotation.identity(3))
        for w in words:
            assert w in str(e.value), str(e.value)


def test_forward_kinematics_inputs_not_modified():
    rng = np.random.default_rng(5)
    parents = random_parents(10, rng)
    offsets = rng.normal(size=(10, 3))
    q = random_quats((4, 10), seed=9)
    trans = rng.normal(size=(4, 10, 3))
    r = kinemath.Rotation.from_quat(q)
    copies = [parents.copy(), offsets.copy(), r.as_quat().copy(), trans.copy()]
    kinemath.forward_kinematics(parents, offsets, r, trans)
    for a, b in zip([parents, offsets, r.as_quat(), trans], copies):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------------------------
# local_from_global
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_local_from_global_inverts_fk(seed):
    rng = np.random.default_rng(50 + seed)
    j, f = int(rng.integers(1, 30)), int(rng.integers(1, 8))
    parents = random_parents(j, rng)
    offsets = rng.normal(size=(j, 3)) * 3
    q = random_quats((f, j), seed=60 + seed)
    trans = rng.normal(size=(f, j, 3))
    pos, rot = kinemath.forward_kinematics(parents, offsets, kinemath.Rotation.from_quat(q), trans)
    lr, lt = kinemath.local_from_global(parents, pos, rot)
    assert_same_rotation(lr, q, atol=1e-12)
    np.testing.assert_allclose(lt, trans, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_local_from_global_matches_scipy(seed):
    """Arbitrary (not FK-consistent) globals against R_j = G_p^-1 G_j, t_j = G_p^-1 (p_j - p_p)."""
    rng = np.random.default_rng(70 + seed)
    j, f = 15, 4
    parents = random_parents(j, rng)
    gq = random_quats((f, j), seed=80 + seed)
    gp = rng.normal(size=(f, j, 3)) * 4
    lr, lt = kinemath.local_from_global(parents, gp, kinemath.Rotation.from_quat(gq))
    for i, p in enumerate(parents):
        g = SR.from_quat(gq[:, i])
        if p < 0:
            assert_same_rotation(lr[:, i], g.as_quat(), atol=1e-12)
            np.testing.assert_allclose(lt[:, i], gp[:, i], atol=1e-12)
        else:
            gpar = SR.from_quat(gq[:, p])
            assert_same_rotation(lr[:, i], (gpar.inv() * g).as_quat(), atol=1e-12)
            np.testing.assert_allclose(lt[:, i], gpar.inv().apply(gp[:, i] - gp[:, p]), rtol=0, atol=1e-12)


def test_local_from_global_inverts_clip_fk():
    m = kinemath.read_bvh(kinemath.sample_bvh("deep-motion-editing_example.bvh"))
    pos, rot = m.fk()
    lr, lt = kinemath.local_from_global(m.skeleton.parents, pos, rot)
    assert_same_rotation(lr, m.local_rotations, atol=1e-12)
    np.testing.assert_allclose(lt, m.local_translations, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------

_R23 = kinemath.Rotation.identity(shape=(2, 3))
_Z33 = np.zeros((3, 3))


@pytest.mark.parametrize(
    "parents, words",
    [
        ([-1, 2, 0], ["parents[1]", "2"]),  # child before parent
        ([-1, 1, 0], ["parents[1]", "1"]),  # its own parent
        ([-2, 0, 1], ["parents[0]", "-2"]),  # below -1
        ([0, 0, 1], ["parents[0]"]),  # first joint must be a root
        ([[-1, 0, 1]], ["parents", "(1, 3)"]),  # 2-D
        ([-1.0, 0.0, 1.0], ["parents", "float"]),  # not integers
        (["a", "b", "c"], ["parents"]),
    ],
)
def test_fk_bad_parents(parents, words):
    with pytest.raises(ValueError) as e:
        kinemath.forward_kinematics(parents, _Z33, _R23)
    for w in words:
        assert w in str(e.value), str(e.value)
    with pytest.raises(ValueError) as e:
        kinemath.local_from_global(parents, np.zeros((2, 3, 3)), _R23)
    assert "parents" in str(e.value)


@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda: kinemath.forward_kinematics([-1, 0, 1], np.zeros((3, 2)), _R23), ValueError, ["offsets", "3"]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], np.zeros((4, 3)), _R23), ValueError, ["offsets", "4"]),
        (lambda: kinemath.forward_kinematics([-1, 0], np.zeros((2, 3)), _R23), ValueError, ["local_rotations", "3"]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], _Z33, kinemath.Rotation.identity(2)), ValueError,
         ["Expected `local_rotations` to have shape (3,) or (F, 3), got (2,)."]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], _Z33, kinemath.Rotation.identity()), ValueError,
         ["local_rotations"]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], _Z33, _R23, np.zeros((2, 3, 2))), ValueError,
         ["local_translations"]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], _Z33, _R23, np.zeros((3, 3, 3))), ValueError,
         ["local_translations", "frames"]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], _Z33, _R23, np.zeros((2, 4, 3))), ValueError,
         ["local_translations"]),
        (lambda: kinemath.forward_kinematics([-1, 0, 1], _Z33, np.zeros((2, 3, 4))), TypeError,
         ["local_rotations", "Rotation", "ndarray"]),
        (lambda: kinemath.local_from_global([-1, 0, 1], np.zeros((2, 3, 3)), np.zeros((2, 3, 4))), TypeError,
         ["rotations", "Rotation"]),
        (lambda: kinemath.local_from_global([-1, 0, 1], np.zeros((2, 3, 2)), _R23), ValueError, ["positions"]),
        (lambda: kinemath.local_from_global([-1, 0, 1], np.zeros((3, 3, 3)), _R23), ValueError, ["positions"]),
        (lambda: kinemath.local_from_global([-1, 0], np.zeros((2, 3, 3)), _R23), ValueError, ["rotations"]),
    ],
    ids=["offsets-cols", "offsets-rows", "rot-joints", "rot-1d-joints", "rot-single", "trans-cols", "trans-frames",
         "trans-joints", "rot-ndarray", "lfg-rot-ndarray", "lfg-pos-cols", "lfg-pos-frames", "lfg-joints"],
)
def test_fk_bad_shapes_and_types(call, exc, words):
    with pytest.raises(exc) as e:
        call()
    for w in words:
        assert w in str(e.value), str(e.value)


def test_fk_scipy_rotation_is_rejected_with_a_distinguishing_message():
    """A scipy Rotation is not a kinemath Rotation; the TypeError should say which is
    which (a message "must be a Rotation, got Rotation" does not help the user)."""
    with pytest.raises(TypeError) as e:
        kinemath.forward_kinematics([-1, 0, 1], _Z33, SR.identity(3))
    msg = str(e.value)
    assert "local_rotations" in msg
    assert "kinemath" in msg or "scipy" in msg, msg


def test_fk_independent_of_input_memory_layout():
    """Fortran-ordered and strided inputs must give the same result as C-ordered ones
    (numpy arrays of any layout are valid input)."""
    rng = np.random.default_rng(17)
    j, f = 6, 5
    parents = random_parents(j, rng)
    offsets = rng.normal(size=(j, 3))
    q = random_quats((f, j), seed=18)
    trans = rng.normal(size=(f, j, 3))
    ref_pos, ref_q = scipy_fk_loop(parents, offsets, q, trans)
    layouts = {
        "fortran": (np.asfortranarray(offsets), np.asfortranarray(q), np.asfortranarray(trans)),
        "strided": (np.repeat(offsets, 2, axis=0)[::2], np.repeat(q, 2, axis=0)[::2], np.repeat(trans, 2, axis=0)[::2]),
    }
    for name, (o, qq, t) in layouts.items():
        assert not qq.flags.c_contiguous
        pos, rot = kinemath.forward_kinematics(parents, o, kinemath.Rotation.from_quat(qq), t)
        np.testing.assert_allclose(pos, ref_pos, rtol=0, atol=1e-9, err_msg=name)
        assert_same_rotation(rot, ref_q, atol=1e-12)
