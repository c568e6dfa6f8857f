"""Normal and oblique impacts against closed-form Hertz theory and rigid-body limits.

References: Chung & Ooi (2011) benchmark tests 1-4, with analytical values from
shared/docs/physics.md §7.1 (delta_max = (15 m* V^2 / (16 E* sqrt(R*)))^(2/5),
F_max = 4/3 E* sqrt(R*) delta_max^1.5, t_c = 2.9435 delta_max / V).
"""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.contact import laws

from .impact import contact_summary, trace


def _two_spheres(E, nu, rho, R, v, e=1.0, mu=0.0, dt=None):
    m = dc.Material("ball", density=rho, youngs_modulus=E, poisson_ratio=nu)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(m, m, restitution=e, static_friction=mu)
    gap = 0.02 * R
    s.add_spheres([[-(R + gap / 2), 0, 0], [R + gap / 2, 0, 0]], [R, R], material=m,
                  velocities=[[v, 0, 0], [-v, 0, 0]])
    return dc.Simulation(s, time_step=dt, rolling_model="none"), m, gap


@pytest.mark.parametrize("E, nu, rho", [(4.8e10, 0.20, 2800.0), (2.0e10, 0.25, 2500.0)])
def test_elastic_sphere_sphere_impact_matches_hertz(E, nu, rho):
    """Chung & Ooi test 1 (glass, limestone): +-10 m/s, R = 10 mm, e = 1; within 2 %."""
    R, v = 0.01, 10.0
    sim, mat, gap = _two_spheres(E, nu, rho, R, v, dt=1e-7)
    tr = trace(sim, gap / (2 * v) + 80e-6, lambda st: 2 * R - (st.positions[1, 0] - st.positions[0, 0]))
    got = contact_summary(tr, sim.time_step)
    m = rho * 4 / 3 * math.pi * R**3
    E_star, R_star, m_star, V = laws.effective_modulus(E, nu, E, nu), R / 2, m / 2, 2 * v
    d_max = laws.hertz_max_overlap(E_star, R_star, m_star, V)
    assert got["max_overlap"] == pytest.approx(d_max, rel=0.02)
    assert got["max_force"] == pytest.approx(laws.hertz_normal_force(E_star, R_star, d_max), rel=0.02)
    assert got["duration"] == pytest.approx(laws.hertz_contact_time(E_star, R_star, m_star, V), rel=0.02)
    # published values of physics.md §7.1 (glass: 274.1 um, 10.70 kN, 40.34 us)
    if E == 4.8e10:
        assert d_max == pytest.approx(274.1e-6, rel=1e-3)


def _sphere_on_plane(E, nu, rho, R, v, e=1.0, mu=0.0, wall_E=None, dt=None, vt=0.0, spin=(0, 0, 0),
                     rolling="none"):
    ball = dc.Material("ball", density=rho, youngs_modulus=E, poisson_ratio=nu)
    # a "rigid" plane: 1000x the sphere modulus (as the Yade Chung & Ooi scripts do)
    plane = dc.Material("plane", density=rho, youngs_modulus=wall_E or 1000 * E, poisson_ratio=nu)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(ball, plane, restitution=e, static_friction=mu)
    s.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=plane)
    gap = 0.01 * R
    s.add_spheres([[0, 0, R + gap]], [R], material=ball, velocities=[[vt, 0, -v]], angular_velocities=[spin])
    return dc.Simulation(s, time_step=dt, rolling_model=rolling), gap


@pytest.mark.parametrize("E, nu, rho", [(7.0e10, 0.30, 2699.0), (4.0e10, 0.35, 1800.0)])
def test_elastic_sphere_plane_impact_matches_hertz(E, nu, rho):
    """Chung & Ooi test 2 (Al and Mg alloy on a rigid plane): 0.2 m/s, R = 0.1 m; within 2 %."""
    R, v = 0.1, 0.2
    sim, gap = _sphere_on_plane(E, nu, rho, R, v, dt=1e-6)
    tr = trace(sim, gap / v + 1.2e-3, lambda st: R - st.positions[0, 2])
    got = contact_summary(tr, sim.time_step)
    m = rho * 4 / 3 * math.pi * R**3
    E_star = laws.effective_modulus(E, nu, 1000 * E, nu)
    d_max = laws.hertz_max_overlap(E_star, R, m, v)
    assert got["max_overlap"] == pytest.approx(d_max, rel=0.02)
    assert got["max_force"] == pytest.approx(laws.hertz_normal_force(E_star, R, d_max), rel=0.02)
    assert got["duration"] == pytest.approx(laws.hertz_contact_time(E_star, R, m, v), rel=0.02)


def _rebound_speed_pair(e):
    # 2 m/s relative: the Hertz contact lasts ~57 us; 0.2 us steps resolve it with ~280 steps
    # (at 20 % Rayleigh, 4 us, it gets ~14 and e = 0.1 comes out 16 % low; the error is first
    # order in dt because the damping force uses the half-step velocity)
    sim, _, gap = _two_spheres(1e8, 0.3, 1500.0, 1e-3, 1.0, e=e, dt=2e-7)
    sim.run(duration=gap / 2 + 5e-4)
    st = sim.state()
    return (st.velocities[1, 0] - st.velocities[0, 0]) / 2.0


@pytest.mark.parametrize("e", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_restitution_sphere_sphere(e):
    """The EDEM damping law returns the set restitution (physics.md §1.2): within 1 %."""
    assert _rebound_speed_pair(e) == pytest.approx(e, rel=0.01)


@pytest.mark.parametrize("e", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_restitution_sphere_wall(e):
    """Chung & Ooi test 3 (Al oxide on a rigid plane, 3.9 m/s, R = 2.5 mm): e_out = e_in within 1 %."""
    sim, gap = _sphere_on_plane(3.8e11, 0.23, 4000.0, 0.0025, 3.9, e=e, dt=1e-8)
    sim.run(duration=gap / 3.9 + 2.5e-5)
    assert sim.state().velocities[0, 2] / 3.9 == pytest.approx(e, rel=0.01)


@pytest.mark.parametrize("theta_deg", [40.0, 55.0, 70.0, 85.0])
def test_oblique_impact_sliding_regime(theta_deg):
    """Chung & Ooi test 4 (Al oxide, e = 0.98, mu = 0.092, 3.9 m/s): gross sliding for theta > 32.5 deg.

    Rigid-body limits: e_t = 1 - mu (1 + e) cot(theta), omega' = 2.5 mu (1 + e) V cos(theta) / R.
    Tolerance 2 %: tangential compliance does not matter once the whole contact slides.
    """
    E, nu, rho, R, V, e, mu = 3.8e11, 0.23, 4000.0, 0.0025, 3.9, 0.98, 0.092
    th = math.radians(theta_deg)
    sim, gap = _sphere_on_plane(E, nu, rho, R, V * math.cos(th), e=e, mu=mu, dt=2e-8, vt=V * math.sin(th))
    sim.run(duration=gap / (V * math.cos(th)) + 2.5e-5)
    st = sim.state()
    e_t = st.velocities[0, 0] / (V * math.sin(th))
    assert e_t == pytest.approx(1 - mu * (1 + e) / math.tan(th), rel=0.02)
    assert abs(st.angular_velocities[0, 1]) == pytest.approx(2.5 * mu * (1 + e) * V * math.cos(th) / R, rel=0.02)


def test_oblique_impact_sticking_regime_near_rolling_limit():
    """Small angle (10 deg): the rigid limit is rolling, e_t = 5/7. Mindlin compliance lets the
    contact point reverse, so Chung & Ooi's curves lie near but not on 5/7; we require the ball
    to leave nearly rolling: |v_t - R omega| < 0.2 v_t (a sliding ball would leave with
    v_t - R omega = v_t(1 - 3.5 mu (1+e) cot theta) < 0 here, far from 0)."""
    E, nu, rho, R, V, e, mu = 3.8e11, 0.23, 4000.0, 0.0025, 3.9, 0.98, 0.092
    th = math.radians(10.0)
    sim, gap = _sphere_on_plane(E, nu, rho, R, V * math.cos(th), e=e, mu=mu, dt=2e-8, vt=V * math.sin(th))
    sim.run(duration=gap / (V * math.cos(th)) + 2.5e-5)
    st = sim.state()
    vt, w = st.velocities[0, 0], st.angular_velocities[0, 1]
    assert abs(vt - R * w) < 0.2 * abs(vt)
    assert vt / (V * math.sin(th)) == pytest.approx(5 / 7, abs=0.12)


def test_momentum_conserved_in_oblique_spinning_pair_contact():
    """Linear momentum exactly, angular momentum (about the origin) without rolling friction."""
    m = dc.Material("ball", density=1200.0, youngs_modulus=5e7, poisson_ratio=0.3)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(m, m, restitution=0.4, static_friction=0.5)
    s.add_spheres([[0, 0, 0], [2.05e-3, 0.8e-3, 0.3e-3]], [1e-3, 1.1e-3], material=m,
                  velocities=[[0.5, 0.1, 0.0], [-0.4, 0.0, 0.2]], angular_velocities=[[0, 0, 300.0], [50, -80, 0]])
    sim = dc.Simulation(s, rolling_model="none")

    def moments(st):
        p = np.sum(st.masses[:, None] * st.velocities, axis=0)
        inertia = 0.4 * st.masses * st.radii**2
        L = np.sum(np.cross(st.positions, st.masses[:, None] * st.velocities), axis=0)
        L += np.sum(inertia[:, None] * st.angular_velocities, axis=0)
        return p, L

    p0, L0 = moments(sim.state())
    sim.run(duration=2e-3)
    p1, L1 = moments(sim.state())
    assert np.allclose(p1, p0, rtol=0, atol=1e-12 * np.linalg.norm(p0))
    assert np.allclose(L1, L0, rtol=0, atol=1e-6 * np.linalg.norm(L0))
    assert sim.state().velocities[0, 0] < 0.4  # they did collide


def test_energy_conserved_elastic_frictionless_gas():
    """e = 1, mu = 0: kinetic energy after many collisions equals the initial within 0.5 %
    (measured when no contact is active, so no energy is stored in springs)."""
    rng = np.random.default_rng(3)
    m = dc.Material("ball", density=1000.0, youngs_modulus=1e7, poisson_ratio=0.3)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(m, m, restitution=1.0, static_friction=0.0)
    s.add_box((-0.01, -0.01, -0.01), (0.01, 0.01, 0.01), m, open_faces=())
    g = np.linspace(-0.007, 0.007, 4)
    pos = np.array(np.meshgrid(g, g, g)).reshape(3, -1).T
    s.add_spheres(pos, np.full(len(pos), 1.5e-3), material=m, velocities=rng.normal(0, 0.5, (len(pos), 3)))
    sim = dc.Simulation(s, rolling_model="none")
    e0 = sim.state().kinetic_energy()
    sim.run(duration=0.05)
    for _ in range(200):  # step on until no contact is active
        if sim.state().contacts.sum() == 0:
            break
        sim.run(steps=5)
    st = sim.state()
    assert st.contacts.sum() == 0
    assert st.kinetic_energy() == pytest.approx(e0, rel=5e-3)
    assert sim.stats["rebuilds"] > 1


@pytest.mark.parametrize("gap_fraction", [0.0101, 0.0133, 0.0167])
def test_impact_speed_bounds_time_step_for_accurate_restitution(gap_fraction):
    """Given the impact speed, dt <= T_H/20 resolves the contact: e within 1 % whatever the
    phase at which the contact starts (at 20 % Rayleigh alone the rapeseed contact below
    spans ~17 steps and e varies by a few %)."""
    ball = dc.Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    plate = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
    R, v = 0.98e-3, 1.0
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(ball, plate, restitution=0.5, static_friction=0.3)
    s.add_plane((0, 0, 0), (0, 0, 1), plate)
    s.add_spheres([[0, 0, R * (1 + gap_fraction)]], [R], material=ball, velocities=[[0, 0, -v]])
    sim = dc.Simulation(s, impact_speed=v)
    assert sim.time_step == pytest.approx(sim.hertz_time / 20)
    assert sim.time_step < 0.2 * sim.rayleigh_time_step
    sim.run(duration=3e-4)
    assert sim.state().velocities[0, 2] / v == pytest.approx(0.5, rel=0.01)
