"""ContactOptions.rolling_on_total: the rolling limit on |F_n| incl. damping (LAMMPS's Fncrit).

A frictionless sphere (mu_s = 0) spinning at w0 hits a plate; EDEM type A (``standard``)
brakes its spin with mu_r F R (lever R: reduced_lever_arm off). With the normal force clipped
at 0, |F_n| = F_n, so with the option the spin lost is fixed by the normal impulse alone:
  I (w0 - w1) = mu_r R sum(F_n dt) = mu_r R m (v_in + v_out),  I = 0.4 m R^2
(velocity Verlet kicks v and w with the same step forces, so this holds to round-off). Without
the option the torque follows the elastic force, whose impulse differs (it is larger while the
dashpot pulls on the rebound and smaller on loading).
"""

import math

import pytest

import demcal as dc
from demcal.engine.simulation import ContactOptions

R, RHO, MUR, V_IN, W0 = 1e-3, 1100.0, 0.1, 0.5, 500.0
M = RHO * 4 / 3 * math.pi * R**3


def _landing(on_total):
    ball = dc.Material("ball", density=RHO, youngs_modulus=5e7, poisson_ratio=0.3)
    plate = dc.Material("plate", density=2700.0, youngs_modulus=7e10, poisson_ratio=0.33)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(ball, plate, restitution=0.3, static_friction=0.0, rolling_friction=MUR)
    s.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=plate)
    s.add_spheres([[0, 0, R + 1e-6]], [R], material=ball, velocities=[[0, 0, -V_IN]], angular_velocities=[[0, W0, 0]])
    opts = ContactOptions(clip_normal_force=True, reduced_lever_arm=False, rolling_on_total=on_total)
    sim = dc.Simulation(s, rolling_model="standard", contact=opts, threads=1)
    sim.run(duration=2e-4)  # the contact lasts ~0.05 ms
    st = sim.state()
    assert st.positions[0, 2] > R  # separated again
    return float(st.velocities[0, 2]), float(st.angular_velocities[0, 1])


def test_rolling_limit_on_total_force_follows_the_normal_impulse():
    v_out, w1 = _landing(True)
    assert v_out > 0.05
    assert 0.4 * M * R * R * (W0 - w1) == pytest.approx(MUR * R * M * (V_IN + v_out), rel=1e-9)


def test_default_rolling_limit_follows_the_elastic_force():
    v_out, w1 = _landing(False)
    lost, impulse = 0.4 * M * R * R * (W0 - w1), MUR * R * M * (V_IN + v_out)
    assert lost / impulse == pytest.approx(0.855, abs=0.03)  # the elastic impulse is ~15 % smaller here
    assert ContactOptions().rolling_on_total is False  # EDEM's choice stays the default
