"""Seed-on-powder tests (seed 001 Tables 8-10) and multi-sphere seeds in the pile experiments, tiny sizes."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.core.errors import ConfigError, SimulationError
from demcal.experiments import Profile, funnel
from demcal.experiments import seed_powder as spw
from demcal.experiments.incline import rollout_distance
from demcal.particles.seed_shape import fit_seed_template

SEED = dc.Material("alfalfa", density=1200, youngs_modulus=2.8e7, poisson_ratio=0.4)
POWDER = dc.Material("powder", density=1500, youngs_modulus=4.67e8, poisson_ratio=0.296)
STEEL = dc.Material("steel", density=7850, youngs_modulus=2.1e11, poisson_ratio=0.3)
SOFT = Profile("test", stiffness_factor=0.01)
PP = dict(restitution=0.15, static_friction=0.887, rolling_friction=0.319, surface_energy=0.162)
PW = dict(restitution=0.15, static_friction=0.72, rolling_friction=0.29)
SW = dict(restitution=0.5, static_friction=0.37, rolling_friction=0.38)


def test_rebound_on_a_powder_bed_grows_with_the_pair_restitution():
    h = []
    for e in (0.2, 0.6):
        r = spw.run_bed_drop(SEED, POWDER, STEEL, seed_powder=dict(restitution=e, static_friction=0.0),
                             powder_powder=PP, powder_wall=PW, seed_wall=SW,
                             params=spw.BedDrop(height=0.05, layers=1.0, width=0.012), profile=SOFT)
        assert r.ok, r.flags
        h.append(r.responses["rebound_height"])
        # the bed takes energy: below a rigid plate's e^2 H
        assert 0 <= r.responses["restitution"] < e
    assert h[1] > h[0] > 0


def test_rollout_on_a_powder_faced_plate_matches_the_kink_model():
    # one sphere, the powder pair on ramp and flat: the forward model of the sphere roll-out
    d = 1.4e-3
    pair = dict(restitution=0.3, static_friction=0.6, rolling_friction=0.2)
    r = spw.run_layer_rollout(SEED, POWDER, STEEL, seed_powder=pair, powder_wall=PW, seed_wall=SW,
                              params=spw.LayerRollout(ramp_length=0.01, seed_diameter=d, flat_length=0.05),
                              profile=SOFT)
    model = rollout_distance(0.2, 30, 0.01, restitution=0.3, radius=d / 2)
    assert r.responses["roll_distance_m"] == pytest.approx(model, rel=0.15)


def test_roll_out_needs_a_seed_that_rolls():
    # a straight 7-sphere chain rolls as a sphere does (the kink model of the sphere roll-out);
    # the side-by-side plane fit of the same seed stops within millimetres through impacts
    L, W, T = 2.356e-3, 1.390e-3, 1.071e-3
    pair = dict(restitution=0.246, static_friction=0.776, rolling_friction=0.25)
    params = spw.LayerRollout(ramp_length=0.03, flat_length=0.12)
    chain = fit_seed_template(L, W, T, count=7, arrangement="chain").template
    plane = fit_seed_template(L, W, T, count=7, arrangement="plane").template
    x = {}
    for name, tpl in (("chain", chain), ("plane", plane), ("sphere", None)):
        r = spw.run_layer_rollout(SEED, POWDER, STEEL, seed_powder=pair, powder_wall=PW, seed_wall=SW,
                                  template=tpl, params=spw.LayerRollout(**{**params.__dict__,
                                                                          "seed_diameter": 1.505e-3}),
                                  profile=SOFT)
        x[name] = r.responses["roll_distance_m"]
    assert x["chain"] == pytest.approx(x["sphere"], rel=0.05)
    assert x["plane"] < 0.5 * x["chain"]


def test_roll_out_says_when_the_seed_leaves_sideways():
    # a kidney-bent chain curves away on a frictionless roll: no distance, a clear error
    tpl = fit_seed_template(2.356e-3, 1.390e-3, 1.071e-3, count=7, outline="kidney", arrangement="chain").template
    with pytest.raises(SimulationError, match="did not roll straight"):
        spw.run_layer_rollout(SEED, POWDER, STEEL, seed_powder=dict(restitution=0.246, static_friction=0.776,
                                                                    rolling_friction=0.0),
                              powder_wall=PW, seed_wall=SW, template=tpl, params=spw.LayerRollout(flat_length=0.3),
                              profile=SOFT)


def test_clump_seed_slides_on_a_held_powder_layer():
    # the layer is one rigid body in its tray: it must not move while the seed slides off it
    tpl = fit_seed_template(2.356e-3, 1.390e-3, 1.071e-3, count=3).template
    r = spw.run_layer_slide(SEED, POWDER, STEEL, seed_powder=dict(restitution=0.3, static_friction=0.5),
                            powder_wall=PW, seed_wall=SW, template=tpl,
                            params=spw.LayerSlide(count=1, start_angle=5, tilt_rate=30, settle_time=0.02,
                                                  layer="grains"),
                            profile=SOFT)
    assert r.ok, r.flags
    assert 5 < r.responses["sliding_angle_deg"] < 60
    assert r.responses["static_friction"] == pytest.approx(math.tan(math.radians(r.responses["sliding_angle_deg"])))


def test_seed_on_a_powder_face_slides_at_the_friction_angle():
    # along the slope, with the rolling resistance on, a flat-lying seed slides at atan(mu_s)
    tpl = fit_seed_template(2.356e-3, 1.390e-3, 1.071e-3, count=7, outline="kidney").template
    kw = dict(powder_wall=PW, seed_wall=SW, template=tpl, profile=SOFT)
    r = spw.run_layer_slide(SEED, POWDER, STEEL, seed_powder=dict(restitution=0.246, static_friction=0.4,
                                                                  rolling_friction=0.229),
                            params=spw.LayerSlide(count=2, start_angle=10, tilt_rate=10.0), **kw)
    assert r.ok, r.flags
    assert r.responses["sliding_angle_deg"] == pytest.approx(math.degrees(math.atan(0.4)), abs=1.5)
    # across the slope with no rolling resistance (seed 001's a3 = 0) it tips over at an angle its
    # shape sets, below atan(mu_s) and the same for any mu_s: a test of shape, not of friction
    tipped = [spw.run_layer_slide(SEED, POWDER, STEEL, seed_powder=dict(restitution=0.246, static_friction=mu,
                                                                        rolling_friction=0.0),
                                  params=spw.LayerSlide(count=1, start_angle=10, tilt_rate=10.0,
                                                        orientation="across"), **kw).responses["sliding_angle_deg"]
              for mu in (0.6, 1.0)]
    assert tipped[0] == pytest.approx(tipped[1], abs=0.5)
    assert tipped[0] < math.degrees(math.atan(0.6)) - 5


def test_funnel_pours_clumps_whole():
    tpl = fit_seed_template(2.356e-3, 1.390e-3, 1.071e-3, count=3).template
    r = funnel.run(SEED, STEEL, particle_particle=dict(restitution=0.2, static_friction=0.7, rolling_friction=0.3),
                   particle_wall=SW, template=tpl, profile=Profile("t", stiffness_factor=0.05),
                   params=funnel.Funnel(mass=None, count=40, fill_time=0.05, top_diameter=0.03,
                                        outlet_diameter=0.008, cone_height=0.02, outlet_height=0.01,
                                        base_diameter=0.03, time_max=0.15))
    st = r.state
    assert st.count % 3 == 0 and np.all(st.body_ids >= 0)
    assert len(np.unique(st.body_ids)) == st.count // 3


@pytest.mark.parametrize("cls, kw, key", [
    (spw.BedDrop, {"height": 0.0}, "BedDrop.height"),
    (spw.BedDrop, {"powder_std": 1e-3}, "BedDrop.powder_std"),
    (spw.LayerSlide, {"count": 0}, "LayerSlide.count"),
    (spw.LayerSlide, {"start_angle": 70.0}, "LayerSlide.start_angle"),
    (spw.LayerSlide, {"orientation": "diagonal"}, "LayerSlide.orientation"),
    (spw.LayerSlide, {"layer": "sand"}, "LayerSlide.layer"),
    (spw.LayerRollout, {"ramp_angle": 95.0}, "LayerRollout.ramp_angle"),
    (spw.LayerRollout, {"layer": "sand"}, "LayerRollout.layer"),
])
def test_bad_settings_are_named(cls, kw, key):
    with pytest.raises(ConfigError, match=key):
        cls(**kw)


def test_powder_carpet_is_a_monolayer_without_overlaps():
    c, r = spw.powder_carpet(6, 5, 1e-3, 0.0, np.random.default_rng(1))
    d = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2) + np.eye(len(c))
    assert d.min() >= 2 * r.max() * 0.999 and math.isclose(float(np.ptp(c[:, 2])), 0.0)


def test_clump_drop_on_a_plate():
    from demcal.experiments import drop
    from demcal.particles.shapes import ClumpTemplate

    pair = dict(restitution=0.5, static_friction=0.3)
    one = drop.run(SEED, STEEL, particle_wall=pair, params=drop.Drop(height=0.02), profile=Profile("t", 0.1),
                   template=ClumpTemplate([[0, 0, 0]], [0.5e-3]))
    assert one.responses["rebound_height"] / 0.02 == pytest.approx(0.25, rel=0.03)  # one contact: e^2 H
    # three equal spheres landing flat hit on three contacts at once; each contact's damping takes
    # the whole body's mass (as EDEM's multi-sphere contacts do), so the body rebounds much less
    three = drop.run(SEED, STEEL, particle_wall=pair, params=drop.Drop(height=0.02), profile=Profile("t", 0.1),
                     template=ClumpTemplate.along_axis(2.4e-3, 1.0e-3, 3))
    assert three.responses["rebound_height"] / 0.02 < 0.15


def test_flat_clump_slides_at_atan_mu_on_the_incline():
    from demcal.experiments import incline
    from demcal.particles.shapes import ClumpTemplate

    tpl = ClumpTemplate.along_axis(2.4e-3, 1.0e-3, 3)  # long axis down the slope: it cannot roll
    r = incline.run_slide(SEED, STEEL, particle_wall=dict(restitution=0.5, static_friction=0.3), template=tpl,
                          params=incline.InclineSlide(count=1, start_angle=14, tilt_rate=10),
                          profile=Profile("t", stiffness_factor=0.01))
    assert r.responses["sliding_angle_deg"] == pytest.approx(math.degrees(math.atan(0.3)), abs=1.0)


def test_rms_speed_counts_a_clump_once():
    # bug: every row of a clump carries the body's mass, so the rms speed of clumps was divided
    # by sqrt(rows per body) and a moving pile of 7-sphere seeds passed for "at rest"
    from demcal.experiments._common import rms_speed
    from demcal.particles.shapes import ClumpTemplate

    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(SEED, SEED, restitution=0.5, static_friction=0.3)
    s.add_clumps(ClumpTemplate.along_axis(2.4e-3, 1.0e-3, 3), [[0, 0, 0.01]], SEED, velocities=[[0.2, 0, 0]])
    s.add_spheres([[0.02, 0, 0.01]], [0.5e-3], SEED, velocities=[[0.2, 0, 0]])
    assert rms_speed(dc.Simulation(s, threads=1)) == pytest.approx(0.2, rel=1e-9)


def test_lifted_cylinder_fills_with_whole_clumps():
    from demcal.experiments import lifted_cylinder as lc

    tpl = fit_seed_template(2.356e-3, 1.390e-3, 1.071e-3, count=3).template
    r = lc.run(SEED, STEEL, particle_particle=dict(restitution=0.2, static_friction=0.6, rolling_friction=0.1),
               particle_wall=SW, template=tpl, profile=Profile("t", stiffness_factor=0.05, lift_speed_factor=5),
               params=lc.LiftedCylinder(count=30, tube_height=0.015, inner_diameter=0.010, outer_diameter=0.012,
                                        settle_time_max=0.1, relax_time_max=0.1))
    st = r.state
    assert np.all(st.body_ids >= 0) and len(np.unique(st.body_ids)) * 3 == st.count
