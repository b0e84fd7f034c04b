"""The finite rotation groups: icosahedral, octahedral, tetrahedral, dihedral, cyclic.

Elements are listed as scipy lists them, so ``create_group`` returns the same
rotations in the same order.
"""

from __future__ import annotations

import numpy as np

from kinemath._rotation import Rotation

_PHI = (1 + 5**0.5) / 2


def _tetrahedral() -> np.ndarray:
    c = 0.5
    corners = [[c, sy * c, sz * c, sw * c] for sw in (1, -1) for sy in (-1, 1) for sz in (-1, 1)]
    return np.concatenate([np.eye(4), np.array(corners)])


def _octahedral() -> np.ndarray:
    c = np.sqrt(2) / 2
    edges = [
        [c, 0, 0, c], [0, c, 0, c], [0, 0, c, c], [0, 0, -c, c], [0, -c, 0, c], [-c, 0, 0, c],
        [0, c, c, 0], [0, -c, c, 0], [c, 0, c, 0], [-c, 0, c, 0], [c, c, 0, 0], [-c, c, 0, 0],
    ]
    return np.concatenate([_tetrahedral(), np.array(edges, dtype=float)])


def _icosahedral() -> np.ndarray:
    # Even permutations of (a, b, c, 0) with a = 1/2, b = 1/(2 phi), c = phi/2, the
    # first component positive, in scipy's order.
    vals = {"a": 0.5, "b": 0.5 / _PHI, "c": _PHI / 2}
    templates = [
        ("a", "b", "c", None), ("a", "c", None, "b"), ("a", "-b", "c", None), ("a", "-c", None, "b"),
        ("a", None, "b", "c"), ("a", None, "-b", "c"),
        ("b", "a", None, "c"), ("b", "c", "a", None), ("b", "-a", None, "c"), ("b", "-c", "a", None),
        ("b", None, "c", "a"), ("b", None, "-c", "a"),
        ("c", "a", "b", None), ("c", "b", None, "a"), ("c", "-a", "b", None), ("c", "-b", None, "a"),
        ("c", None, "a", "b"), ("c", None, "-a", "b"),
        (None, "a", "c", "b"), (None, "a", "-c", "b"), (None, "b", "a", "c"), (None, "b", "-a", "c"),
        (None, "c", "b", "a"), (None, "c", "-b", "a"),
    ]
    rows = []
    for t in templates:
        # the last non-zero entry takes both signs; all others are fixed by the template
        last = max(i for i, x in enumerate(t) if x is not None)
        for sign in (1.0, -1.0):
            row = [0.0] * 4
            for i, x in enumerate(t):
                if x is None:
                    continue
                v = -vals[x[1]] if x.startswith("-") else vals[x]
                row[i] = v * sign if i == last else v
            rows.append(row)
    return np.concatenate([_tetrahedral(), np.array(rows)])


def _cyclic_rotvecs(n: int, axis: int) -> np.ndarray:
    thetas = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rv = np.zeros((n, 3))
    rv[:, axis] = thetas
    return rv


def _dicyclic_rotvecs(n: int, axis: int) -> np.ndarray:
    thetas = np.linspace(0, np.pi, n, endpoint=False)
    flips = np.zeros((n, 3))
    flips[:, (axis + 1) % 3] = np.pi * np.cos(thetas)
    flips[:, (axis + 2) % 3] = np.pi * np.sin(thetas)
    return np.concatenate([_cyclic_rotvecs(n, axis), flips])


def create_group(group, axis: str = "Z") -> Rotation:
    """The rotation group named ``group`` ('I', 'O', 'T', 'Dn', 'Cn'), about ``axis``."""
    if not isinstance(group, str):
        raise ValueError("`group` argument must be a string")
    permitted = ["x", "y", "z", "X", "Y", "Z"]
    if axis not in permitted:
        raise ValueError("`axis` must be one of " + ", ".join(permitted))
    if group in ("I", "O", "T"):
        symbol, order = group, 1
    elif group[:1] in ("C", "D") and group[1:].isdigit():
        symbol, order = group[:1], int(group[1:])
    else:
        raise ValueError("`group` must be one of 'I', 'O', 'T', 'Dn', 'Cn'")
    if order < 1:
        raise ValueError("Group order must be positive")
    ax = "xyz".index(axis.lower())
    if symbol == "I":
        return Rotation.from_quat(_icosahedral())
    if symbol == "O":
        return Rotation.from_quat(_octahedral())
    if symbol == "T":
        return Rotation.from_quat(_tetrahedral())
    if symbol == "D":
        return Rotation.from_rotvec(_dicyclic_rotvecs(order, ax))
    return Rotation.from_rotvec(_cyclic_rotvecs(order, ax))
