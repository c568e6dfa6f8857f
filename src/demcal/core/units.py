"""SI conventions. Every quantity inside demcal is SI (m, kg, s, N, Pa, J/m^2, rad)."""

from __future__ import annotations

import math

STANDARD_GRAVITY = 9.80665  # m/s^2; examples use 9.81 as the papers do


def deg(rad: float) -> float:
    """Radians to degrees. ``deg(math.pi) == 180.0``."""
    return math.degrees(rad)


def rad(deg_: float) -> float:
    """Degrees to radians. ``rad(180.0) == math.pi``."""
    return math.radians(deg_)
