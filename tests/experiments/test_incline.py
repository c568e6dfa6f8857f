"""Incline sliding and roll-out against rigid-body theory (single spheres, soft, seconds)."""

import math

import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import Profile
from demcal.experiments import incline as inc
from demcal.measurements.calc import rolling_friction_incline

RAPE = dc.Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
PAK = dc.Material("pakchoi", density=1082.0, youngs_modulus=45.6e6, poisson_ratio=0.342)
PLA = dc.Material("PLA", density=1240.0, youngs_modulus=3.5e9, poisson_ratio=0.35)
# stiffness x0.01: a quasi-static tilt and a slow roll do not feel it (measured: the same
# sliding angle to 0.01 deg and T to 0.4 % as stiffness x0.1)
SOFT = Profile("test", stiffness_factor=0.01)


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_locked_sphere_slides_at_atan_mu(mu):
    theory = inc.slide_theory_deg(mu)
    p = inc.InclineSlide(count=2, start_angle=theory - 2.0, tilt_rate=10.0)
    r = inc.run_slide(RAPE, PLA, particle_wall=dict(restitution=0.5, static_friction=mu),
                      params=p, profile=SOFT)
    assert r.ok, r.flags
    # the reading lags the true onset by at most p.lag_deg (0.34 deg at 10 deg/s, 1 mm/s);
    # measured 17.03 vs 16.70 + 0.34 and 31.28 vs 30.96 + 0.32
    a = r.responses["sliding_angle_deg"]
    assert theory - 0.05 < a < theory + p.lag_deg + 0.05
    assert r.responses["static_friction"] == pytest.approx(math.tan(math.radians(a)))
    assert r.parameters["rolling_friction_used"] == pytest.approx(inc.ROLLING_LOCK * mu)


@pytest.mark.parametrize("mu_r", [0.0, 0.02])
def test_rolling_sphere_slips_at_3_5_mu(mu_r):
    # a free sphere rolls at any tilt and slips only when tan = 3.5 mu_s - 2.5 mu_r
    mu = 0.1
    theory = inc.slide_theory_deg(mu, mu_r)
    p = inc.InclineSlide(count=1, start_angle=theory - 4.0, tilt_rate=20.0,
                         suppress_rolling=False)
    r = inc.run_slide(RAPE, PLA, particle_wall=dict(restitution=0.5, static_friction=mu,
                                                    rolling_friction=mu_r),
                      params=p, profile=SOFT)
    assert r.ok, r.flags
    a = r.responses["sliding_angle_deg"]
    # measured 18.98 / 17.31 against 19.29 / 16.70 (lag bound 0.48 deg at 20 deg/s): the
    # tangential spring lets the contact creep before Coulomb slip (-0.3 deg), and the
    # standard model's torque flips with omega every step, which blurs the onset (+0.13)
    assert theory - 0.4 < a < theory + p.lag_deg + 0.3
    # it rolled off well before it slipped
    assert r.responses["motion_angle_deg"] < a - 2.0


@pytest.mark.parametrize("mu_r,b", [(0.163, 0.075), (0.3, 0.02)])
def test_rollout_matches_kink_model_and_eq10_bias(mu_r, b):
    e = 0.473
    p = inc.InclineRollout(ramp_length=b)
    r = inc.run_rollout(PAK, PLA, particle_wall=dict(restitution=e, static_friction=0.46,
                                                     rolling_friction=mu_r),
                        params=p, profile=SOFT)
    assert r.ok, r.flags
    T = r.responses["roll_distance_m"]
    model = inc.rollout_distance(mu_r, 30.0, b, restitution=e, radius=p.diameter / 2)
    # the rigid impact model leaves out the finite contact time and the spring of the
    # tangential contact: measured +2.5 % (b = 75 mm) and +4 % (b = 20 mm)
    assert T == pytest.approx(model, rel=0.05)
    assert r.responses["rolling_friction_kink_model"] == pytest.approx(mu_r, rel=0.05)
    # Eq. 10 (lab inverse, reused from demcal.measurements.calc) ignores the kink: it reads
    # mu_r high (measured +24 % / +19 %); the response is exactly Eq. 10 of the simulated T
    assert r.responses["rolling_friction_eq10"] == pytest.approx(
        float(rolling_friction_incline(b, math.radians(30.0), T)))
    assert mu_r < r.responses["rolling_friction_eq10"] < 1.35 * mu_r


def test_forward_and_inverse_models_agree():
    for mu_r in (0.05, 0.163, 0.4):
        t = inc.rollout_distance(mu_r, 30, 0.075)
        assert float(rolling_friction_incline(0.075, math.radians(30), t)) == pytest.approx(mu_r)
        t = inc.rollout_distance(mu_r, 30, 0.075, restitution=0.47, radius=8e-4)
        assert inc.rolling_friction_from_rollout(t, 30, 0.075, restitution=0.47,
                                                 radius=8e-4) == pytest.approx(mu_r, rel=1e-8)


def test_bad_input_names_the_field():
    with pytest.raises(ConfigError, match="InclineSlide.start_angle"):
        inc.InclineSlide(start_angle=70, max_angle=60)
    with pytest.raises(ConfigError, match="InclineRollout.ramp_angle"):
        inc.InclineRollout(ramp_angle=95)
    with pytest.raises(ConfigError, match="rolling_friction"):
        inc.rollout_distance(0.7, 30, 0.075)  # > tan 30: the sphere stays on the ramp


def test_no_slide_below_max_angle_is_flagged():
    p = inc.InclineSlide(count=1, start_angle=10.0, max_angle=12.0, tilt_rate=20.0)
    r = inc.run_slide(RAPE, PLA, particle_wall=dict(restitution=0.5, static_friction=0.6),
                      params=p, profile=SOFT)
    assert not r.ok and any("did not slide" in f for f in r.flags)
    assert math.isnan(r.responses["sliding_angle_deg"])
