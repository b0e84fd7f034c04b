"""``kinemath.frames`` against hand formulas, numpy 4x4 products and scipy compositions.

References: ``R p + t`` and ``R^T (x - t)`` with ``R`` from the textbook quaternion
formula (numpy); nested compositions of scipy ``RigidTransform`` objects along a chain;
forward kinematics by hand with 4x4 homogeneous matrices for a tree.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import RigidTransform as ST

import kinemath
from conftest import KR, SR, random_quats, random_vectors
from kinemath import frames

KT = kinemath.RigidTransform


def rot_matrix(q):
    """Rotation matrices from quaternions (xyzw), textbook formula."""
    x, y, z, w = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def homog(q, t):
    M = np.zeros(np.shape(q)[:-1] + (4, 4))
    M[..., :3, :3] = rot_matrix(q)
    M[..., :3, 3] = t
    M[..., 3, 3] = 1.0
    return M


def frame(shape=(), seed=0, scale=5.0):
    q = random_quats(shape, seed)
    t = random_vectors(shape, seed + 1, scale)
    return q, t, KT.from_components(t, KR.from_quat(q))


# ---------------------------------------------------------------------------------------
# Points and directions
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("fshape,pshape", [((), ()), ((), (7,)), ((6,), (6,)), ((6,), ()), ((2, 3), (2, 3))])
def test_to_global_by_hand(fshape, pshape):
    q, t, T = frame(fshape, 1)
    p = random_vectors(pshape, 2, 2.0)
    got = frames.to_global(T, p)
    R = rot_matrix(q)
    ref = np.einsum("...ij,...j->...i", R, p) + t
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize("fshape,pshape", [((), ()), ((), (7,)), ((6,), (6,)), ((2, 3), (2, 3))])
def test_to_object_by_hand(fshape, pshape):
    q, t, T = frame(fshape, 3)
    x = random_vectors(pshape, 4, 2.0)
    got = frames.to_object(T, x)
    R = rot_matrix(q)
    ref = np.einsum("...ji,...j->...i", R, x - t)
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize("fshape,pshape", [((), ()), ((), (7,)), ((6,), (6,)), ((2, 3), (2, 3))])
def test_directions_by_hand(fshape, pshape):
    q, t, T = frame(fshape, 5)
    d = random_vectors(pshape, 6)
    R = rot_matrix(q)
    np.testing.assert_allclose(frames.direction_to_global(T, d), np.einsum("...ij,...j->...i", R, d), rtol=0, atol=1e-14)
    np.testing.assert_allclose(frames.direction_to_object(T, d), np.einsum("...ji,...j->...i", R, d), rtol=0, atol=1e-14)
    # directions ignore the translation
    T0 = KT.from_components(np.zeros(fshape + (3,)), KR.from_quat(q))
    np.testing.assert_allclose(frames.direction_to_global(T, d), frames.to_global(T0, d), rtol=0, atol=1e-14)


@pytest.mark.parametrize("fshape,pshape", [((), ()), ((), (9,)), ((6,), (6,)), ((2, 3), (2, 3)), ((4,), (5, 4))])
def test_round_trips(fshape, pshape):
    _, _, T = frame(fshape, 7)
    p = random_vectors(pshape, 8, 10.0)
    np.testing.assert_allclose(frames.to_object(T, frames.to_global(T, p)), p, rtol=0, atol=1e-13)
    np.testing.assert_allclose(frames.to_global(T, frames.to_object(T, p)), p, rtol=0, atol=1e-13)
    np.testing.assert_allclose(frames.direction_to_object(T, frames.direction_to_global(T, p)), p, rtol=0, atol=1e-13)
    np.testing.assert_allclose(frames.direction_to_global(T, frames.direction_to_object(T, p)), p, rtol=0, atol=1e-13)


def test_hand_example():
    # object frame: origin at (1, 2, 3), axes rotated 90 deg about z (x_obj = global y)
    T = KT.from_components([1.0, 2.0, 3.0], KR.from_euler("z", 90, degrees=True))
    np.testing.assert_allclose(frames.to_global(T, [1.0, 0, 0]), [1, 3, 3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(frames.to_object(T, [1.0, 3, 3]), [1, 0, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(frames.direction_to_global(T, [1.0, 0, 0]), [0, 1, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(frames.direction_to_object(T, [0.0, 1, 0]), [1, 0, 0], rtol=0, atol=1e-15)
    # the rotation's columns are the object axes in global coordinates
    R = T.rotation.as_matrix()
    for i, e in enumerate(np.eye(3)):
        np.testing.assert_allclose(frames.direction_to_global(T, e), R[:, i], rtol=0, atol=1e-15)


def test_inputs_not_mutated():
    q, t, T = frame((4,), 9)
    p = random_vectors(4, 10)
    p0 = p.copy()
    m0 = T.as_matrix().copy()
    for f in (frames.to_global, frames.to_object, frames.direction_to_global, frames.direction_to_object):
        f(T, p)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(T.as_matrix(), m0)


# ---------------------------------------------------------------------------------------
# chain
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("lead", [(), (4,), (2, 3)])
@pytest.mark.parametrize("J", [1, 2, 6])
def test_chain_vs_nested_scipy(lead, J):
    q = random_quats(lead + (J,), 11)
    t = random_vectors(lead + (J,), 12, 2.0)
    local = KT.from_components(t, KR.from_quat(q))
    got = frames.chain(local)
    assert got.shape == lead + (J,)
    # scipy transforms per joint (scipy indexes only the first axis)
    s = [ST.from_components(t[..., j, :], SR.from_quat(q[..., j, :])) for j in range(J)]
    acc = s[0]
    refs = [acc]
    for j in range(1, J):
        acc = acc * s[j]
        refs.append(acc)
    gm = got.as_matrix()
    for j in range(J):
        np.testing.assert_allclose(gm[..., j, :, :], refs[j].as_matrix(), rtol=0, atol=1e-12)


def _hand_fk(M, parents):
    """Global 4x4 matrices: G_j = G_parent(j) @ L_j (roots: L_j)."""
    G = np.empty_like(M)
    for j, p in enumerate(parents):
        G[..., j, :, :] = M[..., j, :, :] if p < 0 else G[..., p, :, :] @ M[..., j, :, :]
    return G


TREES = {
    "chain": [-1, 0, 1, 2],
    "star": [-1, 0, 0, 0, 0],
    "humanoid": [-1, 0, 1, 2, 3, 2, 5, 6, 2, 8, 9, 0, 11, 12, 0, 14, 15],
    "two roots": [-1, 0, 1, -1, 3, 3],
    "all roots": [-1, -1, -1],
}


@pytest.mark.parametrize("name", list(TREES))
@pytest.mark.parametrize("lead", [(), (5,)])
def test_chain_tree_vs_hand_fk(name, lead):
    parents = TREES[name]
    J = len(parents)
    q = random_quats(lead + (J,), 13)
    t = random_vectors(lead + (J,), 14, 1.5)
    got = frames.chain(KT.from_components(t, KR.from_quat(q)), parents=parents)
    assert got.shape == lead + (J,)
    ref = _hand_fk(homog(q, t), parents)
    np.testing.assert_allclose(got.as_matrix(), ref, rtol=0, atol=1e-12)
    # points in each joint's frame land where the hand FK puts them
    p = random_vectors(lead + (J,), 15)
    ref_p = np.einsum("...ij,...j->...i", ref[..., :3, :3], p) + ref[..., :3, 3]
    np.testing.assert_allclose(frames.to_global(got, p), ref_p, rtol=0, atol=1e-12)


def test_chain_many_frames_vs_hand_fk():
    # 20,000 runs of a 5-joint tree: the kernel splits them over threads
    parents = [-1, 0, 1, 1, 3]
    q = random_quats((20000, 5), 20)
    t = random_vectors((20000, 5), 21)
    got = frames.chain(KT.from_components(t, KR.from_quat(q)), parents=parents)
    np.testing.assert_allclose(got.as_matrix(), _hand_fk(homog(q, t), parents), rtol=0, atol=1e-12)


def test_chain_parents_as_array_and_default_equal():
    q = random_quats((3, 4), 16)
    t = random_vectors((3, 4), 17)
    local = KT.from_components(t, KR.from_quat(q))
    a = frames.chain(local)
    b = frames.chain(local, parents=np.array([-1, 0, 1, 2]))
    np.testing.assert_allclose(a.as_matrix(), b.as_matrix(), rtol=0, atol=0)


def test_chain_does_not_mutate_local():
    q = random_quats((2, 5), 18)
    t = random_vectors((2, 5), 19)
    local = KT.from_components(t, KR.from_quat(q))
    m0 = local.as_matrix().copy()
    frames.chain(local, parents=[-1, 0, 0, 2, 3])
    np.testing.assert_array_equal(local.as_matrix(), m0)


def test_chain_bad_input():
    local = KT.identity(4)
    with pytest.raises(ValueError):
        frames.chain(local, parents=[-1, 0, 1])
    with pytest.raises(ValueError):
        frames.chain(local, parents=[-1, 0, 3, 1])  # not topological
    with pytest.raises(ValueError):
        frames.chain(local, parents=[-1, -2, 0, 1])
    with pytest.raises(ValueError):
        frames.chain(KT.identity())
    with pytest.raises(TypeError):
        frames.chain(KR.identity(4))
    for f in (frames.to_global, frames.to_object, frames.direction_to_global, frames.direction_to_object):
        with pytest.raises(TypeError):
            f(KR.identity(), [1, 2, 3])
        with pytest.raises(TypeError):
            f(ST.identity(), [1, 2, 3])
        with pytest.raises(ValueError):
            f(KT.identity(), [1, 2])
