"""Hertz-Mindlin with JKR cohesion in the engine: equilibrium, pull-off, break-off."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.contact import laws

GAMMA = 0.05  # J/m^2
R = 1e-3


def _sphere_on_plate(gamma, body_accel_up):
    ball = dc.Material("powder", density=1500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    plate = dc.Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(ball, plate, restitution=0.3, static_friction=0.3, surface_energy=gamma)
    s.add_plane((0, 0, 0), (0, 0, 1), plate)
    E_star = laws.effective_modulus(1e7, 0.3, 2e11, 0.3)
    a0 = (9 * math.pi * gamma * R**2 / E_star) ** (1 / 3)  # zero-force contact radius
    d0 = a0**2 / R - math.sqrt(4 * math.pi * gamma * a0 / E_star)
    s.add_spheres([[0, 0, R - d0]], [R], material=ball)
    sim = dc.Simulation(s)
    return sim, E_star, d0


def test_zero_force_overlap_is_an_equilibrium():
    sim, _, d0 = _sphere_on_plate(GAMMA, 0.0)
    assert d0 > 0
    sim.run(duration=0.01)
    assert sim.state().positions[0, 2] == pytest.approx(R - d0, abs=1e-3 * d0)
    assert abs(sim.state().velocities[0, 2]) < 1e-6


@pytest.mark.parametrize("fraction, stays", [(0.8, True), (1.2, False)])
def test_pull_off_at_three_pi_gamma_r(fraction, stays):
    """A body force below the JKR pull-off 3 pi gamma R* (the curve's minimum) is held; above
    it the sphere tears off."""
    sim, _, d0 = _sphere_on_plate(GAMMA, 0.0)
    m = sim.state().masses[0]
    f_pull = 3 * math.pi * GAMMA * R
    sim.gravity = (0.0, 0.0, fraction * f_pull / m)
    sim.run(duration=0.02)
    st = sim.state()
    if stays:
        assert st.positions[0, 2] < R + 1e-6 and abs(st.velocities[0, 2]) < 1e-4
        assert st.contacts[0] == 1
    else:
        assert st.positions[0, 2] > R + 1e-4 and st.velocities[0, 2] > 0
        assert st.contacts[0] == 0


def test_two_powder_particles_stick_without_gravity():
    ball = dc.Material("powder", density=1500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(ball, ball, restitution=0.5, static_friction=0.3, surface_energy=GAMMA)
    # approaching slowly: the JKR attraction captures them (no rebound)
    s.add_spheres([[-R - 1e-6, 0, 0], [R + 1e-6, 0, 0]], [R, R], material=ball,
                  velocities=[[0.005, 0, 0], [-0.005, 0, 0]])
    sim = dc.Simulation(s)
    sim.run(duration=0.02)
    st = sim.state()
    gap = np.linalg.norm(st.positions[1] - st.positions[0]) - 2 * R
    assert gap < 0  # in contact, at the JKR equilibrium overlap
    assert np.allclose(st.velocities, 0, atol=1e-5)
