"""Drop onto a settled bed of particles (seed 001 Table 8 set-up), tiny and soft."""

import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import Profile, drop

SEED = dc.Material("seed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
AL = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
SOFT = Profile("test", stiffness_factor=0.01)
# grains half the sphere's size (seed 001 drops a seed on a finer powder), 300 of them
BED = drop.Bed(diameter=0.98e-3, layers=2, width=6 * 1.96e-3, settle_time_max=0.3)


def test_bed_takes_energy_a_plate_does_not():
    e, H = 0.6, 0.03
    pair = dict(restitution=e, static_friction=0.5, rolling_friction=0.05)
    r = drop.run(SEED, AL, particle_wall=pair, particle_bed=pair,
                 params=drop.Drop(height=H, bed=BED), profile=SOFT, time_step_fraction=0.1)
    assert r.details["bed_settled"], r.flags
    assert r.details["bed_particles"] >= 200
    # grains pushed aside carry energy away: the rebound is below e on a bare plate (the
    # plate test gives e within 2 %); the bed still returns part of it (measured 0.33)
    assert 0.05 < r.responses["restitution"] < 0.9 * e
    H_eff = r.details["drop_height_from_touch_m"]
    assert H_eff == pytest.approx(H, abs=1.96e-3)
    assert r.responses["rebound_height"] == pytest.approx(r.responses["restitution"] ** 2 * H_eff)


def test_sinking_into_a_bed_is_flagged():
    # grains as heavy as the sphere take most of its momentum: it ends below where it
    # touched (measured -3.8 mm), which is flagged and reported as restitution 0
    pair = dict(restitution=0.3, static_friction=0.5, rolling_friction=0.05)
    bed = drop.Bed(layers=2, width=6 * 1.96e-3, settle_time_max=0.3)
    r = drop.run(SEED, AL, particle_wall=pair, particle_bed=pair,
                 params=drop.Drop(height=0.03, bed=bed), profile=SOFT, time_step_fraction=0.1)
    assert r.responses["restitution"] == 0.0 and not r.ok
    assert any("sank into the bed" in f for f in r.flags)


def test_bed_needs_pair_values():
    with pytest.raises(ConfigError, match="particle_bed"):
        drop.run(SEED, AL, particle_wall=dict(restitution=0.5, static_friction=0.5),
                 params=drop.Drop(height=0.03, bed=BED), profile=SOFT)
    with pytest.raises(ConfigError, match="Bed.layers"):
        drop.Bed(layers=0)
