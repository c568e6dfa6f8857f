"""Critical time steps: Rayleigh (EDEM's criterion) and Hertz contact duration."""

from __future__ import annotations

import math


def rayleigh_time_step(radius: float, density: float, shear_modulus: float, poisson_ratio: float) -> float:
    """T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s), for the smallest particle.

    >>> round(rayleigh_time_step(0.8e-3, 1058.0, 52e6 / 2.5, 0.25) * 1e6, 3)
    19.539
    """
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson_ratio + 0.8766)
