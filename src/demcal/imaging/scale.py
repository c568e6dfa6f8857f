"""Pixel -> length scale from a known base width or a reference mark of known length.

Angles do not need a scale (square pixels); pile height and base width in mm do.
"""

from __future__ import annotations

import math

from demcal.core.errors import MeasurementError

__all__ = ["scale_from_length", "scale_from_points", "scale_from_base_width"]


def scale_from_length(length_px: float, length_m: float) -> float:
    """Metres per pixel from a reference of ``length_m`` metres spanning ``length_px`` px.

    >>> scale_from_length(200.0, 0.1)
    0.0005
    """
    if not (length_px > 0 and math.isfinite(length_px)):
        raise MeasurementError(f"reference length = {length_px!r} px is not allowed: expected > 0")
    if not (length_m > 0 and math.isfinite(length_m)):
        raise MeasurementError(f"reference length = {length_m!r} m is not allowed: expected > 0")
    return float(length_m) / float(length_px)


def scale_from_points(p1: tuple[float, float], p2: tuple[float, float], length_m: float) -> float:
    """Metres per pixel from two marks ``(row, col)`` a known distance apart.

    >>> scale_from_points((10, 10), (10, 110), 0.05)
    0.0005
    """
    return scale_from_length(math.dist(p1, p2), length_m)


def scale_from_base_width(profile, base_width_m: float) -> float:
    """Metres per pixel from the pile's known base width (e.g. the base plate diameter)."""
    return scale_from_length(profile.base_width_px, base_width_m)
