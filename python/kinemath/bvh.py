"""Reading and writing BVH motion files.

The file semantics (whitespace, names, channels, position channels on any joint,
End Sites, several roots, frame counts) are stated in CONVENTIONS.md ("BVH files"). Parsing and
writing run in the Rust core; a malformed file raises :class:`kinemath.BvhError`
(a ValueError) whose message and ``line`` / ``column`` attributes point at the
offending token.

Joint names run to the end of their line (``Bip01 L Thigh``). A file whose names are
not all valid UTF-8 has its names decoded as Latin-1; ``Skeleton.name_encoding`` is
then ``"latin-1"`` and :func:`write_bvh` writes them back byte for byte.

Examples
--------
>>> import kinemath
>>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
>>> m.skeleton.names[:2]
['base', 'child1']
>>> m = kinemath.parse_bvh(b"HIERARCHY\\nROOT Bip01 Caf\\xe9\\n{ OFFSET 0 0 0 }\\n"
...                        b"MOTION\\nFrames: 0\\nFrame Time: 0.04\\n")
>>> m.skeleton.names, m.skeleton.name_encoding
(['Bip01 Café'], 'latin-1')
>>> kinemath.bvh.format_bvh_bytes(m).splitlines()[1]
b'ROOT Bip01 Caf\\xe9'
"""

from __future__ import annotations

import os
from importlib import resources

import numpy as np

from kinemath import _core
from kinemath._core import BvhError
from kinemath._motion import Motion, _frame_time
from kinemath._skeleton import Skeleton

__all__ = ["read_bvh", "parse_bvh", "write_bvh", "format_bvh", "format_bvh_bytes", "sample_bvh", "sample_bvh_names",
           "BvhError"]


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
    """A :class:`Motion` from BVH text or the bytes of a BVH file.

    Parameters
    ----------
    text : str or bytes-like
        A str is read as text (its names are UTF-8, ``name_encoding="utf-8"``);
        bytes (``bytes``, ``bytearray``, ``memoryview``) are the file itself, whose
        names are decoded as UTF-8, or as Latin-1 when they are not all valid UTF-8.
    accept_frame_count_mismatch : bool, optional
        Accept the rows present when they disagree with ``Frames:`` (default: error).
    source : str, optional
        Name used in error messages.

    Returns
    -------
    Motion

    Examples
    --------
    >>> m = parse_bvh("HIERARCHY ROOT Hips { OFFSET 0 0 0 CHANNELS 1 Zrotation }\\n"
    ...               "MOTION Frames: 1 Frame Time: 0.5\\n90\\n")
    >>> m.skeleton.names, m.values.tolist()
    (['Hips'], [[90.0]])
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
    elif isinstance(text, (bytes, bytearray, memoryview)):
        data = bytes(text)
    else:
        t = type(text)
        raise TypeError(f"`text` must be str or bytes, got {t.__module__}.{t.__qualname__}"
                        + ("; use kinemath.read_bvh for a path" if isinstance(text, os.PathLike) else ""))
    return _parse(data, accept_frame_count_mismatch, source)


def _parse(data: bytes | np.ndarray, accept_frame_count_mismatch: bool, source: str) -> Motion:
    """:func:`parse_bvh` of the file's bytes (``bytes`` or a uint8 array)."""
    try:
        names, parents, offsets, channels, end_site, frame_time, values, encoding = _core.bvh_parse(
            data, accept_frame_count_mismatch
        )
    except BvhError as e:
        err = BvhError(f"{source}: {e}")
        err.line, err.column, err.source = getattr(e, "line", None), getattr(e, "column", None), source
        raise err from None
    sk = Skeleton(names, np.asarray(parents, dtype=np.int64), offsets, [tuple(c) for c in channels],
                  np.asarray(end_site, dtype=bool), name_encoding=encoding)
    # the parsed (F, C) array is fresh and the Motion's own: no copy (peak memory: the
    # file and the values)
    return Motion._wrap(sk, values, _frame_time(frame_time))


def read_bvh(path: str | os.PathLike, *, accept_frame_count_mismatch: bool = False) -> Motion:
    """Read a BVH file into a :class:`Motion` (see :func:`parse_bvh`; the file's bytes
    are parsed, so Latin-1 names are detected)."""
    return _parse(_read_file(path), accept_frame_count_mismatch, os.fspath(path))


def _read_file(path) -> bytes | np.ndarray:
    """The bytes of the file at ``path``; a large regular file is read into a uint8
    array (numpy backs large arrays with huge pages: reading a 40 MB file into one
    takes a fifth of the time ``f.read()`` takes to fill a ``bytes``)."""
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        if size < _ARRAY_READ_BYTES:  # small, or not a regular file (size 0)
            return f.read()
        buf = np.empty(size + 1, dtype=np.uint8)  # a byte to spare: a file that grew fills it
        got = f.readinto(buf)
        if got <= size:
            return buf[:got]
        return buf.tobytes() + f.read()  # the file grew while it was read


# files from this size on are read into a numpy array (see _read_file)
_ARRAY_READ_BYTES = 1 << 20


def format_bvh_bytes(motion: Motion, *, decimals: int | None = None) -> bytes:
    """The bytes of the BVH file of a Motion, names encoded in
    ``motion.skeleton.name_encoding`` (Latin-1 only when the names need it to read
    back, i.e. some name's Latin-1 bytes are not UTF-8; otherwise UTF-8).
    ``decimals=None`` writes every number exactly (shortest round-trip form), an int
    writes that many decimals."""
    sk = motion.skeleton
    return _core.bvh_write(
        sk.names, sk.parents.tolist(), sk.offsets, sk.channels, sk.end_site.tolist(),
        motion.frame_time, motion.values, decimals, sk.name_encoding,
    )


def format_bvh(motion: Motion, *, decimals: int | None = None) -> str:
    """BVH text of a Motion (:func:`format_bvh_bytes` decoded); ``decimals=None`` writes
    every number exactly (shortest round-trip form), an int writes that many decimals."""
    data = format_bvh_bytes(motion, decimals=decimals)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:  # Latin-1 names: every byte is one character
        return data.decode("latin-1")


def write_bvh(motion: Motion, path: str | os.PathLike, *, decimals: int | None = None) -> None:
    """Write a Motion as a BVH file (the bytes of :func:`format_bvh_bytes`)."""
    data = format_bvh_bytes(motion, decimals=decimals)
    with open(path, "wb") as f:
        f.write(data)
