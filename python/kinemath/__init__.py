"""kinemath: rotations, rigid transforms and motion for character animation.

A Rust core with a numpy front end. :class:`Rotation` is a drop-in replacement for
``scipy.spatial.transform.Rotation``; :mod:`kinemath.quat` is the general
quaternion algebra and :mod:`kinemath.vec` the vector helpers. Conventions are
stated once in CONVENTIONS.md: quaternions ``[x, y, z, w]`` (``scalar_first=True``
for ``[w, x, y, z]``), column vectors, active right-handed rotations, uppercase
Euler sequences intrinsic and lowercase extrinsic, ``p * q`` applies ``q`` first,
radians unless ``degrees=True``.

Examples
--------
>>> from kinemath import Rotation
>>> Rotation.from_euler("xyz", [90, 0, 0], degrees=True).as_quat().round(6)
array([0.707107, 0.      , 0.      , 0.707107])
"""

from kinemath._core import BvhError
from kinemath._motion import Motion
from kinemath._rigid import RigidTransform
from kinemath._rotation import Rotation
from kinemath._slerp import RotationSpline, Slerp
from kinemath._skeleton import Skeleton, forward_kinematics, local_from_global
from kinemath.bvh import parse_bvh, read_bvh, sample_bvh, sample_bvh_names, write_bvh
from kinemath import frames, ik, interp, quat, vec  # noqa: E402  (after the classes they use)

__all__ = [
    "Rotation", "RigidTransform", "Slerp", "RotationSpline", "BvhError", "quat", "vec", "interp", "frames", "ik", "Motion", "Skeleton", "forward_kinematics", "local_from_global",
    "read_bvh", "parse_bvh", "write_bvh", "sample_bvh", "sample_bvh_names",
]
__version__ = "0.1.0"
