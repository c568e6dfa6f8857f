"""Particle scaling: distributions scaled in diameter, surface energy by the chosen law."""

import pytest

from demcal.core.errors import ConfigError
from demcal.particles import FixedSize, LogNormalSize, MeasuredSize, NormalSize
from demcal.particles.scaling import scale_size, scale_surface_energy, scaled_count


@pytest.mark.parametrize("size", [FixedSize(2e-3), NormalSize(1.96e-3, 0.12e-3), LogNormalSize(2e-3, 1.1),
                                  MeasuredSize([1.9e-3, 2.0e-3, 2.2e-3])])
def test_every_radius_scales(size):
    big = scale_size(size, 6)
    assert big.mean_radius == pytest.approx(6 * size.mean_radius, rel=1e-9)
    assert big.min_radius == pytest.approx(6 * size.min_radius, rel=1e-9)
    assert big.max_radius == pytest.approx(6 * size.max_radius, rel=1e-9)
    assert scale_size(size, 6).sample_radii(5, 1) == pytest.approx(6 * size.sample_radii(5, 1), rel=1e-9)


def test_surface_energy_laws_and_counts():
    assert scale_surface_energy(0.05, 6) == pytest.approx(0.3)
    assert scale_surface_energy(0.05, 6, exponent=2) == pytest.approx(1.8)
    assert scaled_count(21600, 6) == 100
    with pytest.raises(ConfigError, match="factor"):
        scale_size(FixedSize(1e-3), 0)
    with pytest.raises(ConfigError, match="size"):
        scale_size(object(), 2)
