"""Reading and writing BVH motion files.

The file semantics (whitespace, names, channels, position channels on any joint,
End Sites, several roots, frame counts) are stated in CONVENTIONS.md ("BVH files"). Parsing and
writing run in the Rust core; a malformed file raises :class:`kinemath.BvhError`
(a ValueError) whose message and ``line`` / ``column`` attributes point at the
offending token.

Examples
--------
>>> import kinemath
>>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
>>> m.skeleton.names[:2]
['base', 'child1']
"""

from __future__ import annotations

import os
from importlib import resources

import numpy as np

from kinemath import _core
from kinemath._core import BvhError
from kinemath._motion import Motion
from kinemath._skeleton import Skeleton

__all__ = ["read_bvh", "parse_bvh", "write_bvh", "format_bvh", "sample_bvh", "sample_bvh_names", "BvhError"]


def sample_bvh_names() -> list[str]:
    """File names of the sample clips shipped with the package."""
    root = resources.files("kinemath") / "data" / "bvh"
    return sorted(p.name for p in root.iterdir() if p.name.endswith(".bvh"))


def sample_bvh(name: str) -> str:
    """The path of a sample clip shipped with the package (see ``sample_bvh_names``)."""
    path = resources.files("kinemath") / "data" / "bvh" / name
    if not path.is_file():
        raise ValueError(f"no sample clip {name!r}; available: {', '.join(sample_bvh_names())}")
    return str(path)


def parse_bvh(text: str | bytes, *, accept_frame_count_mismatch: bool = False, source: str = "<string>") -> Motion:
    """A :class:`Motion` from BVH text.

    Parameters
    ----------
    text : str or bytes
    accept_frame_count_mismatch : bool, optional
        Accept the rows present when they disagree with ``Frames:`` (default: error).
    source : str, optional
        Name used in error messages.
    """
    if isinstance(text, str):
        try:
            data = text.encode("utf-8")
        except UnicodeEncodeError as e:  # lone surrogates: not text a file can hold
            line = text.count("\n", 0, e.start) + 1
            column = e.start - (text.rfind("\n", 0, e.start) + 1) + 1
            err = BvhError(f"{source}: line {line}, column {column}: the text is not valid Unicode ({e.reason})")
            err.line, err.column, err.source = line, column, source
            raise err from None
    else:
        data = bytes(text)
    try:
        names, parents, offsets, channels, end_site, frame_time, values = _core.bvh_parse(
            data, accept_frame_count_mismatch
        )
    except BvhError as e:
        err = BvhError(f"{source}: {e}")
        err.line, err.column, err.source = getattr(e, "line", None), getattr(e, "column", None), source
        raise err from None
    sk = Skeleton(names, np.asarray(parents, dtype=np.int64), offsets, [tuple(c) for c in channels],
                  np.asarray(end_site, dtype=bool))
    return Motion(sk, values, frame_time)


def read_bvh(path: str | os.PathLike, *, accept_frame_count_mismatch: bool = False) -> Motion:
    """Read a BVH file into a :class:`Motion` (see :func:`parse_bvh`)."""
    with open(path, "rb") as f:
        data = f.read()
    return parse_bvh(data, accept_frame_count_mismatch=accept_frame_count_mismatch, source=os.fspath(path))


def format_bvh(motion: Motion, *, decimals: int | None = None) -> str:
    """BVH text of a Motion; ``decimals=None`` writes every number exactly (shortest
    round-trip form), an int writes that many decimals."""
    sk = motion.skeleton
    return _core.bvh_write(
        sk.names, sk.parents.tolist(), sk.offsets, [list(c) for c in sk.channels], sk.end_site.tolist(),
        motion.frame_time, motion.values, decimals,
    )


def write_bvh(motion: Motion, path: str | os.PathLike, *, decimals: int | None = None) -> None:
    """Write a Motion as a BVH file (see :func:`format_bvh`)."""
    text = format_bvh(motion, decimals=decimals)
    with open(path, "w", newline="\n") as f:
        f.write(text)
