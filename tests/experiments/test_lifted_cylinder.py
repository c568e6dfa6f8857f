"""Lifted cylinder with a tiny, soft, high-friction fill (seconds per run)."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import Profile
from demcal.experiments import lifted_cylinder as lc

SEED = dc.Material("seed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
AL = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
STICKY = dict(restitution=0.3, static_friction=0.5, rolling_friction=0.1)
# stiffness x0.01: time step x10; a quasi-static pile does not care (benchmarks show the size)
TINY = Profile("test", stiffness_factor=0.01)


def tiny(**kw):
    base = dict(count=400, inner_diameter=0.012, outer_diameter=0.014, tube_height=0.03,
                mean_diameter=1.0e-3, std_diameter=0.06e-3,
                lift_speed=0.05, plate_half_size=0.05, n_planes=4)
    base.update(kw)
    return lc.LiftedCylinder(**base)


@pytest.fixture(scope="module")
def sticky_pile(tmp_path_factory):
    out = tmp_path_factory.mktemp("lc")
    # three side views (not the default two): test_silhouette_views_are_the_views_measured
    return lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY, params=tiny(silhouette_views=3),
                  profile=TINY, threads=1, output_dir=str(out), vtk=True)


def test_sticky_pile_stands_and_is_measured(sticky_pile):
    r = sticky_pile
    assert r.ok, r.flags
    assert r.details["settled"] and r.details["at_rest"]
    # rim cleared the top grain: the pile is free of the tube
    assert r.details["rim_height_at_free_m"] >= r.responses["pile_height_m"]
    # strong rolling resistance keeps a heap (no run-out monolayer; measured 18.8 deg)
    assert 10.0 < r.responses["angle_deg"] < 50.0
    assert r.details["pile"]["n_fitted"] >= 4
    assert math.isfinite(r.responses["angle_silhouette_deg"])
    assert r.timings["particle_steps_per_s"] > 0 and r.timings["wall_time_s"] > 0
    assert set(r.pictures) == {"side_view", "vtk"}


def test_silhouette_views_are_the_views_measured(sticky_pile):
    # silhouette_views = 3: views at 0, 60, 120 deg, the response their mean
    views = sticky_pile.details["silhouette"]
    assert [v["view_azimuth_deg"] for v in views] == [0.0, 60.0, 120.0]
    assert sticky_pile.responses["angle_silhouette_deg"] == pytest.approx(np.mean([v["angle_deg"] for v in views]))
    assert lc.LiftedCylinder().silhouette_views == 2  # the default every earlier result used


def test_column_settles_below_its_lattice_height(sticky_pile):
    # the loose lattice start (~0.4) compacts to a random packing: the bed is shorter than
    # the lattice and taller than the densest random packing (0.64) would make it
    d = sticky_pile.details
    p = tiny()
    assert p.column_height(0.64) < d["column_height_m"] < p.column_height(0.40)


def test_tube_too_small_is_an_error():
    with pytest.raises(ConfigError, match="cylinder too small"):
        lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY,
               params=tiny(count=5000), profile=TINY)


def test_pile_not_at_rest_is_flagged():
    r = lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY,
               params=tiny(count=60, relax_time_max=0.005, check_interval=0.0025),
               profile=TINY, threads=1)
    assert not r.ok
    assert any("not at rest" in f for f in r.flags)
    assert any("'standard_limited'" in f for f in r.flags)  # the default type A: the creep hint


def test_pile_not_at_rest_under_the_limited_law_gets_no_type_a_hint():
    r = lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY,
               params=tiny(count=60, relax_time_max=0.005, check_interval=0.0025),
               profile=TINY, rolling_model="standard_limited", threads=1)
    assert any("not at rest" in f for f in r.flags)
    assert not any("'standard_limited'" in f for f in r.flags)


def test_contact_options_reach_the_engine():
    from demcal.engine.simulation import ContactOptions

    def final(contact):
        r = lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY, profile=TINY, threads=1, contact=contact,
                   params=tiny(count=150, relax_time_max=0.005, check_interval=0.0025))  # 150: grains stack and turn
        return r.state.positions

    default = final(None)
    assert np.array_equal(final(ContactOptions()), default)  # None = the engine's defaults
    assert not np.array_equal(final(ContactOptions(reduced_lever_arm=False)), default)


def test_bad_parameters_name_the_field():
    with pytest.raises(ConfigError, match="outer_diameter"):
        lc.LiftedCylinder(inner_diameter=0.02, outer_diameter=0.01)
    with pytest.raises(ConfigError, match="inner_diameter"):
        lc.LiftedCylinder(inner_diameter=0.003, outer_diameter=0.01)
    with pytest.raises(ConfigError, match="count"):
        lc.LiftedCylinder(count=None, fill_height=None)
    for bad in (0, 2.5, True):
        with pytest.raises(ConfigError, match="silhouette_views"):
            lc.LiftedCylinder(silhouette_views=bad)
    with pytest.raises(ConfigError, match="profile"):
        lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY, params=tiny(),
               profile="fast")


def test_lattice_fill_has_no_overlaps():
    rng = np.random.default_rng(1)
    radii = dc.NormalSize(1.96e-3, 0.12e-3).sample_radii(400, rng)
    p = lc.lattice_fill(radii, 9.5e-3, rng)
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1) - radii[:, None] - radii[None]
    np.fill_diagonal(dist, 1.0)
    assert dist.min() > 0
    assert (np.hypot(p[:, 0], p[:, 1]) + radii).max() < 9.5e-3


@pytest.mark.slow
def test_table6_centre_pile_lifted_slowly_stands_near_the_lab_angle():
    """Seed 002's deck (5 000 spheres, 150 mm tube, quick profile) at the slow lift, 0.002 m/s:
    measured 20.70 / 21.29 deg (profiles), 20.16 / 20.62 deg (silhouette) for fill seeds 0 / 1;
    the lab's photographed pile is 20.41 deg. ~30 min on one free core."""
    rapeseed = dict(restitution=0.35, static_friction=0.35, rolling_friction=0.0155)
    r = lc.run(SEED, AL, particle_particle=rapeseed,
               particle_wall=dict(restitution=0.35, static_friction=0.38, rolling_friction=0.0155),
               params=lc.LiftedCylinder(count=5000, tube_height=0.15, lift_speed=0.002), profile="quick",
               threads=1)
    assert r.details["at_rest"], r.flags
    assert abs(r.responses["angle_silhouette_deg"] - 20.41) < 2.0, r.responses


def test_observer_sees_the_stages_and_changes_nothing():
    # the diagnostic hook of bench_pile_protocol.py crosscode (settled / lift / final positions)
    stages = []

    def run(observer):
        return lc.run(SEED, AL, particle_particle=STICKY, particle_wall=STICKY, profile=TINY, threads=1,
                      params=tiny(count=150, relax_time_max=0.005, check_interval=0.0025), observer=observer)

    seen = run(lambda stage, sim: stages.append((stage, sim.time, sim.state().count)))
    assert stages[0][0] == "settled" and stages[-1][0] == "relaxed"
    lift = [s for s in stages if s[0] == "lift"]
    assert len(lift) >= 1 and all(a[1] < b[1] for a, b in zip(lift, lift[1:], strict=False))
    assert stages[-1][1] == pytest.approx(seen.state.time)
    assert np.array_equal(run(None).state.positions, seen.state.positions)
