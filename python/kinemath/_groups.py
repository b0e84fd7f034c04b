"""The finite rotation groups: icosahedral, octahedral, tetrahedral, dihedral, cyclic.

The elements come from the core (``kinemath::rotation::group``), listed as scipy
lists them, so ``create_group`` returns the same rotations in the same order; this
module parses the group's name and axis.
"""

from __future__ import annotations

from kinemath import _core
from kinemath._rotation import Rotation, _raw


def create_group(group, axis: str = "Z") -> Rotation:
    """The rotation group named ``group`` ('I', 'O', 'T', 'Dn', 'Cn'), about ``axis``.

    Examples
    --------
    >>> len(create_group("D3", "x"))
    6
    """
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
    # an order of 0 is an error of the core ("Group order must be positive")
    return _raw(_core.rotation_group(symbol, order, "xyz".index(axis.lower())))
