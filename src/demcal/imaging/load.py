"""Read an image file (or take an array) and make it a float greyscale image in [0, 1]."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from demcal.core.errors import MeasurementError

__all__ = ["read_image", "to_grey", "load_image"]


def read_image(path: str | os.PathLike) -> np.ndarray:
    """The image as stored (uint8/uint16/float, grey or RGB[A]); errors name the file."""
    import imageio.v3 as iio

    path = Path(path)
    if not path.is_file():
        raise MeasurementError(f"{path}: no such image file")
    if path.stat().st_size == 0:
        raise MeasurementError(f"{path}: empty file, not an image")
    # read the bytes ourselves: imageio's plugin probing leaks file handles on corrupt files
    data = path.read_bytes()
    try:
        img = np.asarray(iio.imread(data, extension=path.suffix.lower() or None))
    except Exception as exc:  # imageio raises many types for corrupt files
        raise MeasurementError(f"{path}: cannot read as an image ({type(exc).__name__})") from None
    if img.size == 0:
        raise MeasurementError(f"{path}: the image has no pixels")
    return img


def to_grey(image, *, name: str = "image") -> np.ndarray:
    """Float64 greyscale in [0, 1]: integer types scaled by their range, RGB by luminance.

    >>> float(to_grey(np.full((8, 8), 255, dtype=np.uint8)).max())
    1.0
    """
    img = np.asarray(image)
    if img.size == 0:
        raise MeasurementError(f"{name}: the image has no pixels")
    if img.ndim == 3 and img.shape[-1] in (3, 4):
        from skimage.color import rgb2gray

        rgb = img[..., :3]
        if np.issubdtype(rgb.dtype, np.integer):
            rgb = rgb / float(np.iinfo(rgb.dtype).max)
        img = rgb2gray(np.asarray(rgb, dtype=float))
    elif img.ndim == 3 and img.shape[-1] == 1:
        img = img[..., 0]
    if img.ndim != 2:
        raise MeasurementError(f"{name}: expected a 2-D grey or RGB image, got shape {img.shape}")
    if np.issubdtype(img.dtype, np.integer):
        img = img / float(np.iinfo(img.dtype).max)
    img = np.asarray(img, dtype=float)
    if not np.all(np.isfinite(img)):
        raise MeasurementError(f"{name}: the image holds NaN or infinite values")
    if img.min() < 0 or img.max() > 1:
        lo, hi = float(img.min()), float(img.max())
        img = (img - lo) / (hi - lo) if hi > lo else np.zeros_like(img)
    if min(img.shape) < 8:
        raise MeasurementError(f"{name}: image of {img.shape[1]}x{img.shape[0]} px is too small")
    return img


def load_image(source) -> np.ndarray:
    """A path or an array -> float greyscale in [0, 1] (see :func:`to_grey`)."""
    if isinstance(source, str | os.PathLike):
        return to_grey(read_image(source), name=str(source))
    return to_grey(source)
