"""Funnel pile with a tiny, soft fill: flow, rest, clogging, a too-small pile (seconds)."""

import math

import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import Profile, funnel

SEED = dc.Material("seed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
PLA = dc.Material("PLA", density=1240.0, youngs_modulus=3.5e9, poisson_ratio=0.35)
STICKY = dict(restitution=0.3, static_friction=0.5, rolling_friction=0.1)
TINY = Profile("test", stiffness_factor=0.01)


def tiny(**kw):
    base = dict(mass=None, count=200, fill_time=0.1, mean_diameter=1e-3, std_diameter=0.05e-3,
                top_diameter=0.02, outlet_diameter=0.008, cone_height=0.012, outlet_height=0.015,
                base_diameter=0.016, time_max=2.0)
    base.update(kw)
    return funnel.Funnel(**base)


def test_everything_passes_the_funnel_and_comes_to_rest():
    r = funnel.run(SEED, PLA, particle_particle=STICKY, particle_wall=STICKY, params=tiny(),
                   profile=TINY, threads=1)
    d = r.details
    assert not d["clogged"] and d["particles_in_funnel"] == 0
    assert d["factories_done"] and d["at_rest"]
    assert d["particles_generated"] == 200
    # what is not on the disc fell off its edge and was removed
    assert r.state.count + d["particles_lost"] == 200
    assert 0 < r.responses["pile_height_m"] < 0.015
    # 200 grains on a 16 mm disc make a heap ~3 grains high: too low to fit a flank past the
    # 1.5-diameter toe cut, which must be flagged, never returned as a silent number
    assert not r.ok and any("could not be measured" in f for f in r.flags)
    assert math.isnan(r.responses["angle_deg"])


def test_clogged_funnel_is_flagged():
    # a 2.5-diameter outlet jams with these frictional spheres
    r = funnel.run(SEED, PLA, particle_particle=STICKY, particle_wall=STICKY,
                   params=tiny(outlet_diameter=0.0025), profile=TINY, threads=1)
    assert r.details["clogged"] and not r.details["pile_reached_outlet"]
    assert r.details["particles_in_funnel"] > 150
    assert any("funnel clogged" in f and "outlet_diameter" in f for f in r.flags)


def test_bad_parameters_name_the_field():
    with pytest.raises(ConfigError, match="Funnel.outlet_diameter"):
        funnel.Funnel(outlet_diameter=1e-3)
    with pytest.raises(ConfigError, match="Funnel.mass"):
        funnel.Funnel(mass=0.01, count=100)
    with pytest.raises(ConfigError, match="Funnel.top_diameter"):
        funnel.Funnel(top_diameter=0.01, outlet_diameter=0.015)


def test_a_column_up_to_the_outlet_is_named_not_just_not_at_rest():
    # cohesive grains (Bond number ~25) with a rolling law that holds them: they stick where
    # they land and stand under the outlet until the factory cannot place more
    powder = dc.Material("powder", density=1500.0, youngs_modulus=46.7e6, poisson_ratio=0.3)
    sticky = dict(restitution=0.15, static_friction=0.8, rolling_friction=0.35, surface_energy=0.2)
    r = funnel.run(powder, PLA, particle_particle=sticky, particle_wall=STICKY,
                   params=tiny(outlet_height=0.006, base_diameter=0.03, time_max=0.5),
                   profile=TINY, rolling_model="standard_limited", threads=1)
    assert r.details["particles_in_funnel"] > 0 and not r.details["at_rest"]
    assert r.details["pile_reached_outlet"]
    col = [f for f in r.flags if "reached the funnel outlet" in f]
    assert col and "a column" in col[0], r.flags
    # a full funnel over a column is not a clog: no "wider outlet" advice
    assert not any("funnel clogged" in f for f in r.flags), r.flags
    assert not any("rolling_model 'standard'" in f for f in r.flags)  # it is not the creep


def test_a_type_a_pile_still_moving_gets_the_rolling_hint():
    r = funnel.run(SEED, PLA, particle_particle=STICKY, particle_wall=STICKY,
                   params=tiny(time_max=0.25), profile=TINY, rolling_model="standard", threads=1)
    assert not r.details["at_rest"] and r.details["particles_in_funnel"] == 0
    assert any("'standard_limited'" in f for f in r.flags), r.flags
