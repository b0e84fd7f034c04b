"""Output files of the writers (renders, the viewer page, the command line): the
check of a path's suffix, and writing through a temporary file so that a failure
never leaves half a file."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence


def check_suffix(path, allowed: Sequence[str]) -> str:
    """The lower-case suffix of ``path``; ValueError naming the path and listing
    ``allowed`` unless it is one of them.

    >>> check_suffix("clip.GIF", [".gif", ".png"])
    '.gif'
    >>> check_suffix("clip", [".gif", ".png"])
    Traceback (most recent call last):
    ...
    ValueError: clip: unsupported output format '(none)'; use one of .gif, .png
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in allowed:
        raise ValueError(f"{path}: unsupported output format {ext or '(none)'!r}; use one of {', '.join(allowed)}")
    return ext


@contextlib.contextmanager
def replaced(path) -> Iterator[str]:
    """``with replaced(path) as tmp:`` write the file ``tmp`` (in the same folder,
    with the same suffix, so writers that go by the suffix pick the right format);
    it becomes ``path`` (mode 0o644) when the block succeeds and is removed when it
    fails."""
    path = os.fspath(path)
    folder, name = os.path.split(os.path.abspath(path))
    root, ext = os.path.splitext(name)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{root}.", suffix=f".part{ext}")
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
