"""Particle scaling (coarse graining): bigger particles, same materials, fewer of them.

Calibration practice (physics.md §6.3): radii are multiplied by a factor k >= 1 while density,
moduli, Poisson's ratio, restitution and friction stay as they are; Hertz-Mindlin forces then
scale with k^2 and masses with k^3, so bulk behaviour is only approximately preserved and
static/rolling friction are usually re-calibrated at the scaled size. The JKR surface energy
needs a rule of its own: gamma k keeps the ratio of cohesive to contact-elastic forces
(Thakur, Ooi & Ahmadian 2016; the default), gamma k^2 keeps the Bond number (cohesion/weight).
"""

from __future__ import annotations

import dataclasses
import math

from demcal.core.errors import bad_value
from demcal.particles.distributions import FixedSize, LogNormalSize, MeasuredSize, NormalSize


def _factor(factor: float) -> float:
    k = float(factor)
    if not (math.isfinite(k) and k > 0):
        raise bad_value("factor", factor, "a scale factor > 0 (usually >= 1)")
    return k


def scale_size(size, factor: float):
    """The same size distribution with every diameter multiplied by ``factor``.

    >>> scale_size(NormalSize(1.96e-3, 0.12e-3), 6).mean_diameter
    0.01176
    """
    k = _factor(factor)
    if isinstance(size, FixedSize):
        return dataclasses.replace(size, diameter=size.diameter * k)
    if isinstance(size, NormalSize):
        return dataclasses.replace(size, mean_diameter=size.mean_diameter * k, std=size.std * k)
    if isinstance(size, LogNormalSize):  # the geometric sd is a ratio: unchanged
        return dataclasses.replace(size, median_diameter=size.median_diameter * k)
    if isinstance(size, MeasuredSize):
        return dataclasses.replace(size, diameters=tuple(float(d) * k for d in size.diameters))
    raise bad_value("size", size, "FixedSize, NormalSize, LogNormalSize or MeasuredSize")


def scale_surface_energy(surface_energy: float, factor: float, *, exponent: float = 1.0) -> float:
    """JKR surface energy for particles scaled by ``factor``: gamma k^exponent (J/m^2).

    exponent 1 keeps cohesive/elastic force ratios (default), 2 keeps the Bond number.

    >>> scale_surface_energy(0.1, 6)
    0.6000000000000001
    """
    k = _factor(factor)
    if not (0.0 <= float(exponent) <= 3.0):
        raise bad_value("exponent", exponent, "0 <= exponent <= 3 (1: force ratio, 2: Bond number)")
    if not (surface_energy >= 0):
        raise bad_value("surface_energy", surface_energy, "surface_energy >= 0 J/m^2")
    return float(surface_energy) * k ** float(exponent)


def scaled_count(count: int, factor: float) -> int:
    """Particles needed for the same bulk volume after scaling: count / k^3 (at least 1).

    >>> scaled_count(21600, 6)
    100
    """
    k = _factor(factor)
    return max(1, int(round(count / k**3)))
