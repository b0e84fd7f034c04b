"""Reading the pictures and animations the package writes, for the tests (Pillow)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_pixels(path) -> np.ndarray:
    """The RGB pixels ``(H, W, 3)`` of a PNG file (checked to be one)."""
    from PIL import Image

    assert Path(path).read_bytes()[:8] == PNG_SIGNATURE, f"{path} is not a PNG file"
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def gif_frames(path) -> tuple[list[np.ndarray], list[int]]:
    """Every frame of a GIF as RGB ``(H, W, 3)`` and each frame's duration in ms."""
    from PIL import Image, ImageSequence

    assert Path(path).read_bytes()[:6] in (b"GIF87a", b"GIF89a"), f"{path} is not a GIF file"
    frames, durations = [], []
    with Image.open(path) as im:
        for frame in ImageSequence.Iterator(im):
            frames.append(np.asarray(frame.convert("RGB")))
            durations.append(frame.info["duration"])
    return frames, durations


def assert_not_blank(pixels: np.ndarray, min_fraction: float = 0.01, min_colours: int = 8) -> None:
    """At least ``min_fraction`` of the pixels differ from the most common colour (the
    background), in at least ``min_colours`` different colours."""
    flat = pixels.reshape(-1, pixels.shape[-1]).astype(np.uint32)
    packed = sum(flat[:, i] << (8 * i) for i in range(flat.shape[1]))  # one integer per colour
    colours, counts = np.unique(packed, return_counts=True)
    drawn = 1.0 - counts.max() / len(packed)
    assert drawn >= min_fraction, f"only {drawn:.2%} of the pixels are drawn"
    assert len(colours) >= min_colours, f"only {len(colours)} colours"


def differ(a: np.ndarray, b: np.ndarray, min_pixels: int = 20) -> bool:
    """Whether two images differ in at least ``min_pixels`` pixels."""
    return int(np.any(a != b, axis=-1).sum()) >= min_pixels
