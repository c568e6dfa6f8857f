"""The time loop (engine.kernels.step): a call of many steps gives the numbers of one step per
call, rebuilds and guard stops included (the loop returns early for both and the host resumes)."""

import numpy as np

import demcal as dc


def _bed(domain=None, rng_seed=0, throw=False):
    ball = dc.Material("ball", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    plate = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
    s = dc.Scene() if domain is None else dc.Scene(domain=domain)
    s.interaction(ball, ball, restitution=0.35, static_friction=0.35, rolling_friction=0.0155)
    s.interaction(ball, plate, restitution=0.35, static_friction=0.38, rolling_friction=0.016)
    s.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=plate)
    s.add_cylinder((0, 0, 0), (0, 0, 1), 0.006, 0.03, plate)
    rng = np.random.default_rng(rng_seed)
    g = np.linspace(-0.003, 0.003, 3)
    pos = np.array(np.meshgrid(g, g, 0.002 + 0.0025 * np.arange(4))).reshape(3, -1).T
    vel = rng.normal(0.0, 0.2, (len(pos), 3))
    if throw:
        vel[-1] = [0.0, 0.0, 1.5]  # the top sphere flies out of the open top
    s.add_spheres(pos, 0.98e-3 + 0.05e-3 * rng.standard_normal(len(pos)), material=ball, velocities=vel)
    return s


def _arrays(sim):
    st = sim.state()
    return st.positions, st.velocities, st.angular_velocities, sim._force.copy(), sim._torque.copy()


def test_many_steps_per_call_equal_one_step_per_call():
    a, b = dc.Simulation(_bed(), threads=1), dc.Simulation(_bed(), threads=1)
    a.run(steps=600)
    for _ in range(600):
        b.run(steps=1)
    assert a.step_count == b.step_count == 600
    assert a.rebuild_count == b.rebuild_count and a.rebuild_count > 1  # rebuilds inside long calls too
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        assert np.array_equal(x, y)


def test_particle_removed_at_the_same_step_with_fused_steps():
    """A particle leaving the domain is removed at the end of the same step whether the step was
    one call or inside a long one, so the runs stay identical afterwards."""
    dom = ((-0.02, -0.02, -0.001), (0.02, 0.02, 0.012))
    a = dc.Simulation(_bed(dom, rng_seed=3, throw=True), threads=1, on_lost="remove")
    b = dc.Simulation(_bed(dom, rng_seed=3, throw=True), threads=1, on_lost="remove")
    a.run(steps=900)
    for _ in range(900):
        b.run(steps=1)
    assert a.removed and a.removed == b.removed
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        assert np.array_equal(x, y)


def test_row_overlap_is_the_largest_overlap_over_the_smaller_radius_exactly():
    """The pair pass divides delta / min(R_i, R_j) only where it can beat the row's worst so far
    (kernels.forces); the guard's number must still be that quotient to the last bit, also for
    near-ties and with a deeper overlap listed after shallower ones."""
    ball = dc.Material("ball", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    s = dc.Scene(gravity=(0.0, 0.0, 0.0))
    s.interaction(ball, ball, restitution=0.35, static_friction=0.35, rolling_friction=0.0155)
    r0, rj = 1.0e-3, np.array([0.9e-3, 1.1e-3, 0.95e-3, 1.05e-3, 0.9e-3])
    frac = np.array([0.05, 0.12, 0.12 * (1 + 3e-16), 0.08, 0.1200000001])  # of the smaller radius
    d = r0 + rj - frac * np.minimum(r0, rj)
    ang = np.linspace(0.0, 2.0 * np.pi, len(rj), endpoint=False)
    pos = np.vstack([[0.0, 0.0, 0.0], np.c_[d * np.cos(ang), d * np.sin(ang), np.zeros(len(rj))]])
    s.add_spheres(pos, np.r_[r0, rj], material=ball)
    sim = dc.Simulation(s, threads=1)
    p, r = sim._pos[: sim._n], sim._rad[: sim._n]
    dx, dy, dz = (p[0] - p[1:]).T
    delta = (r[0] + r[1:]) - np.sqrt(dx * dx + dy * dy + dz * dz)
    want = np.max(np.maximum(delta, 0.0) / np.minimum(r[0], r[1:]))
    assert sim._row_overlap[0] == want
