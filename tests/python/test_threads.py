"""Concurrency: eight Python threads run the parallel batch kernels (which release the
GIL) and forward kinematics at once on shared inputs. Every result must equal the
single-threaded one bit for bit, no input may change, and no thread may hang.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

import kinemath
from kinemath import RigidTransform, Rotation, Slerp

N = 40_000  # above kinemath._core.PAR_THRESHOLD: the kernels split the work over the pool
THREADS = 8
ROUNDS = 3
JOIN_TIMEOUT = 120.0


def _inputs():
    rng = np.random.default_rng(7)
    angles = rng.uniform(-4.0, 4.0, (N, 3))
    vectors = rng.normal(size=(N, 3))
    quats = rng.normal(size=(N, 4))
    translations = rng.normal(size=(N, 3))
    times = np.sort(rng.uniform(0.0, 10.0, N))
    keys = np.linspace(0.0, 10.0, 257)
    key_quats = rng.normal(size=(257, 4))
    return angles, vectors, quats, translations, times, keys, key_quats


ANGLES, VECTORS, QUATS, TRANSLATIONS, TIMES, KEYS, KEY_QUATS = _inputs()
MOTION = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
SHARED = {"angles": ANGLES, "vectors": VECTORS, "quats": QUATS, "translations": TRANSLATIONS, "times": TIMES}


def _work():
    """Each kernel once; the results as a dict of arrays."""
    r = Rotation.from_euler("ZXY", ANGLES)
    q = Rotation.from_quat(QUATS)
    slerp = Slerp(KEYS, Rotation.from_quat(KEY_QUATS))
    tf = RigidTransform.from_components(TRANSLATIONS, q)
    positions, rotations = MOTION.fk()
    return {
        "from_euler": r.as_quat(),
        "as_matrix": r.as_matrix(),
        "apply": r.apply(VECTORS),
        "mul": (r * q).as_quat(),
        "slerp": slerp(TIMES).as_quat(),
        "rigid_apply": tf.apply(VECTORS),
        "fk_positions": positions,
        "fk_rotations": rotations.as_quat(),
    }


def _run_threads(target, count):
    errors = []

    def guarded(i):
        try:
            target(i)
        except BaseException as e:  # noqa: BLE001 - reported below, in the main thread
            errors.append(e)

    threads = [threading.Thread(target=guarded, args=(i,), daemon=True) for i in range(count)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(JOIN_TIMEOUT)
    alive = [t.name for t in threads if t.is_alive()]
    assert not alive, f"threads still running after {JOIN_TIMEOUT} s (deadlock?): {alive}"
    if errors:
        raise errors[0]


def test_parallel_kernels_from_many_threads_match_one_thread():
    assert N > kinemath._core.PAR_THRESHOLD
    before = {k: v.copy() for k, v in SHARED.items()}
    expected = _work()
    results = [None] * THREADS

    def job(i):
        out = []
        for _ in range(ROUNDS):
            out.append(_work())
        results[i] = out

    _run_threads(job, THREADS)
    for i, rounds in enumerate(results):
        for k, res in enumerate(rounds):
            for name, value in expected.items():
                assert np.array_equal(res[name], value), f"thread {i}, round {k}: {name} differs"
    for k, v in SHARED.items():
        assert np.array_equal(v, before[k]), f"shared input {k} modified"


@pytest.mark.parametrize("kernel", ["from_euler", "apply", "slerp"])
def test_one_kernel_from_many_threads_on_one_array(kernel):
    # All threads read the very same array object, and write nothing shared.
    calls = {
        "from_euler": lambda: Rotation.from_euler("xyz", ANGLES).as_quat(),
        "apply": lambda: Rotation.from_quat(QUATS).apply(VECTORS, inverse=True),
        "slerp": lambda: Slerp(KEYS, Rotation.from_quat(KEY_QUATS))(TIMES).as_quat(),
    }
    expected = calls[kernel]()
    results = [None] * THREADS

    def job(i):
        results[i] = [calls[kernel]() for _ in range(ROUNDS)]

    _run_threads(job, THREADS)
    assert all(np.array_equal(r, expected) for rounds in results for r in rounds)
