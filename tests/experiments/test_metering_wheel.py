"""Seed wheel: wrapped hole strip, bad input, and a tiny run (slow)."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import Profile
from demcal.experiments.metering import wheel
from demcal.experiments.metering.geometry import strip_with_holes

RS = dc.Material("rapeseed", density=1058, youngs_modulus=52e6, poisson_ratio=0.25)
AL = dc.Material("aluminium", density=2780, youngs_modulus=26e9, poisson_ratio=0.33)
AC = dc.Material("acrylic", density=1385, youngs_modulus=160e6, poisson_ratio=0.4)
PE = dc.Material("HDPE", density=945, youngs_modulus=7.2e9, poisson_ratio=0.46)


def _pair(e, mu, mr):
    return dict(restitution=e, static_friction=mu, rolling_friction=mr)


def test_hole_strip_is_on_the_rim_with_open_holes():
    R, hw, n, a = 0.025, 0.0018, 20, 0.0013
    m = strip_with_holes(R, hw, n, a)
    assert np.allclose(np.hypot(m.vertices[:, 0], m.vertices[:, 2]), R)
    # no facet reaches into a hole: every facet centre is at least ~a from every hole axis point
    cen = m.triangles.mean(axis=1)
    holes = np.array([[R * math.sin(2 * math.pi * k / n), 0.0, R * math.cos(2 * math.pi * k / n)] for k in range(n)])
    d = np.linalg.norm(cen[:, None, :] - holes[None, :, :], axis=2).min(axis=1)
    assert d.min() > 0.7 * a
    # area: strip minus the holes (20-gons, ~ circles), within the chord error
    assert m.area == pytest.approx(2 * math.pi * R * 2 * hw - n * math.pi * a * a, rel=0.01)


def test_hole_opening_lets_through_what_the_hole_diameter_says():
    """Bug: with 4 ray directions the hole polygon cut the opening to 0.84 x its radius, so the
    tiny wheel's 2.6 mm holes took only seeds under 2.19 mm (it filled 1 of 4)."""
    p = wheel.SeedWheel()
    R, a = p.radius, p.hole_diameter / 2
    m = strip_with_holes(R, a + 0.5e-3, p.holes, a, p.hole_directions)
    # unroll the strip (arc length s, y) around the hole at the top
    tri = m.triangles
    flat = np.stack([R * np.arctan2(tri[..., 0], tri[..., 2]), tri[..., 1]], axis=-1)
    flat = flat[np.abs(flat[:, :, 0]).max(axis=1) < 2 * math.pi * R / p.holes]

    def covered(pt):
        t = flat
        v0, v1, v2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0], np.asarray(pt) - t[:, 0]
        d = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
        u = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / d
        w = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / d
        return bool(np.any((u >= -1e-12) & (w >= -1e-12) & (u + w <= 1 + 1e-12)))

    for phi in np.linspace(0, 2 * np.pi, 72, endpoint=False):
        assert not covered((0.97 * a * math.cos(phi), 0.97 * a * math.sin(phi))), math.degrees(phi)
    assert covered((math.pi * R / p.holes, 0.0))   # the bridge between two holes is closed
    assert covered((1.05 * a, 0.0))


def test_wheel_bad_input_names_the_field():
    with pytest.raises(ConfigError, match="speed_rpm"):
        wheel.SeedWheel(speed_rpm=0)
    with pytest.raises(ConfigError, match="seed_count.*overflow"):
        wheel.SeedWheel(seed_count=20000)
    with pytest.raises(ConfigError, match="holes"):
        wheel.SeedWheel(holes=100)
    with pytest.raises(ConfigError, match="board_gap"):
        wheel.SeedWheel(board_gap=3e-3)


@pytest.mark.slow
def test_tiny_wheel_meters_single_seeds():
    # filled 1 of 4 holes while the hole polygon (4 ray directions) cut the 2.6 mm opening to 2.19 mm
    p = wheel.SeedWheel(wheel_diameter=0.03, holes=12, hopper_length=0.010, wheel_width=0.008, seed_count=30,
                        speed_rpm=30, settle_time=0.15, cells_to_count=4, hopper_height=0.012)
    r = wheel.run(RS, AL, AC, PE, particle_particle=_pair(0.35, 0.377, 0.017),
                  particle_hopper=_pair(0.35, 0.38, 0.016), particle_wheel=_pair(0.39, 0.36, 0.011),
                  particle_board=_pair(0.55, 0.43, 0.019), params=p, profile=Profile("q", stiffness_factor=0.01))
    counts = r.details["counts"]
    assert len(counts) == 4, r.flags
    assert sum(c == 1 for c in counts) >= 2, counts
    assert r.details["seeds_released"] <= sum(counts)


def test_default_fill_zone_is_steeper_at_its_ends_than_the_seeds_repose_angle():
    # with a 16 mm hopper (+-18.7 deg) the bed sat still on a rim flatter than rapeseed's 20.4 deg
    # angle of repose and holes passing under it stayed empty (45.8-70.8 % qualified at 20 r/min)
    p = wheel.SeedWheel()
    assert p.fill_half_angle == pytest.approx(28.69, abs=0.01)
    assert p.fill_half_angle > 1.3 * 20.41
    assert wheel.SeedWheel(hopper_length=0.016).fill_half_angle == pytest.approx(18.66, abs=0.01)
