"""Particle populations: size distributions (and, from the engine side, the factory).

>>> from demcal.particles import NormalSize
>>> NormalSize(mean_diameter=1.96e-3, std=0.12e-3).mean_radius
0.00098
"""

from demcal.particles.distributions import (
    FixedSize,
    LogNormalSize,
    MeasuredSize,
    NormalSize,
    SizeDistribution,
)

__all__ = ["FixedSize", "LogNormalSize", "MeasuredSize", "NormalSize", "SizeDistribution"]
