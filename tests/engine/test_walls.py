"""Walls: geometry of each primitive, and moving walls transmitting their velocity."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.engine.kernels import walls as _walls


def _mats():
    ball = dc.Material("ball", density=1100.0, youngs_modulus=5e7, poisson_ratio=0.3)
    wall = dc.Material("wall", density=2700.0, youngs_modulus=7e10, poisson_ratio=0.33)
    return ball, wall


def _overlaps(scene, points, radius):
    sim_w = scene.walls
    kind = np.array([int(w.kind) for w in sim_w])
    f = lambda a: np.array([getattr(w, a) for w in sim_w], float)  # noqa: E731
    return _walls.wall_distances(kind, f("origin"), f("e1"), f("e2"), f("e3"), f("params"),
                               np.asarray(points, float), np.full(len(points), radius))


def test_primitive_distances():
    ball, wall = _mats()
    s = dc.Scene()
    s.add_plane((0, 0, 0), (0, 0, 1), wall)
    s.add_cylinder((0, 0, 0), (0, 0, 1), 0.01, 0.02, wall)
    s.add_cone((0, 0, 0.05), (0, 0, 1), 0.002, 0.012, 0.01, wall)
    s.add_plate((0.1, 0, 0), (0, 0, 1), (0.01, 0.02), wall)
    s.add_disc((0, 0.2, 0), (0, 1, 0), 0.01, wall)
    r = 1e-3
    ov = _overlaps(s, [[0, 0, 0.0005],      # plane: 0.5 mm above -> overlap 0.5 mm
                       [0.0095, 0, 0.01],    # inside the cylinder, 0.5 mm from the shell
                       [0.0105, 0, 0.01],    # outside the cylinder, 0.5 mm from the shell
                       [0.0, 0.0, 0.0205],   # above the rim: nearest is the rim circle, 10 mm away
                       [0.1 + 0.0105, 0, 0.0], [0, 0.2005, 0.0]], r)
    assert ov[0, 0] == pytest.approx(0.5e-3)
    assert ov[1, 1] == pytest.approx(0.5e-3)
    assert ov[2, 1] == pytest.approx(0.5e-3)  # two-sided shell
    assert ov[3, 1] == pytest.approx(r - math.hypot(0.01, 0.0005))
    assert ov[4, 3] == pytest.approx(0.5e-3)  # plate edge, 0.5 mm beyond it
    assert ov[5, 4] == pytest.approx(0.5e-3)  # disc
    # cone: point on the axis-normal through the middle of the mantle, 0.5 mm inside
    slope = math.atan2(0.01, 0.01)  # radius grows 10 mm over 10 mm
    mid = np.array([0.007, 0, 0.055])
    inward = np.array([-math.cos(slope), 0, math.sin(slope)])
    ov = _overlaps(s, [mid + 0.0005 * inward], r)
    assert ov[0, 2] == pytest.approx(0.5e-3)


def test_box_faces():
    _, wall = _mats()
    s = dc.Scene()
    g = s.add_box((0, 0, 0), (0.01, 0.02, 0.03), wall, open_faces=("+z",))
    assert len(g.indices) == 5
    ov = _overlaps(s, [[0.005, 0.01, 0.0005], [0.0095, 0.01, 0.015], [0.005, 0.0195, 0.015]], 1e-3)
    assert ov.max(axis=1) == pytest.approx([0.5e-3, 0.5e-3, 0.5e-3])


def test_lifted_cup_carries_a_sphere_at_its_speed():
    """A closed-bottom cylinder lifted at 0.05 m/s carries the sphere resting in it at 0.05 m/s."""
    ball, wall = _mats()
    s = dc.Scene(gravity=(0, 0, -9.81))
    s.interaction(ball, wall, restitution=0.3, static_friction=0.5)
    cup = s.add_cylinder((0, 0, 0), (0, 0, 1), 0.005, 0.01, wall, closed_bottom=True)
    s.add_spheres([[0, 0, 0.999e-3]], [1e-3], material=ball)
    sim = dc.Simulation(s)
    sim.run(duration=0.02)
    t0 = sim.time
    sim.set_motion(cup, dc.Motion(velocity=(0, 0, 0.05), start=t0))
    sim.run(duration=0.1)
    assert sim.state().velocities[0, 2] == pytest.approx(0.05, rel=0.01)
    assert sim.wall_origin(cup)[2] == pytest.approx(0.05 * (sim.time - t0), rel=1e-9)


def test_sphere_on_moving_belt_reaches_two_sevenths():
    """A ball at rest on a plate suddenly moving at V ends rolling at 2/7 V (angular momentum
    about the contact point is conserved while it slips)."""
    ball, wall = _mats()
    s = dc.Scene(gravity=(0, 0, -9.81))
    s.interaction(ball, wall, restitution=0.3, static_friction=0.3)
    s.add_plate((0, 0, 0), (0, 0, 1), (0.5, 0.05), wall, motion=dc.Motion(velocity=(0.1, 0, 0), start=0.01))
    s.add_spheres([[0, 0, 0.9999e-3]], [1e-3], material=ball)
    sim = dc.Simulation(s)
    sim.run(duration=0.2)
    assert sim.state().velocities[0, 0] == pytest.approx(2 / 7 * 0.1, rel=0.01)


def test_rotating_disc_drags_contact_point_with_it():
    """On a turntable the contact point of a ball moves with the table: v + w x (-R n) = Omega x r."""
    ball, wall = _mats()
    s = dc.Scene(gravity=(0, 0, -9.81))
    s.interaction(ball, wall, restitution=0.3, static_friction=0.8)
    omega = 2.0
    s.add_disc((0, 0, 0), (0, 0, 1), 0.1, wall, motion=dc.Motion(angular_velocity=omega, axis=(0, 0, 1)))
    s.add_spheres([[0.03, 0, 0.9999e-3]], [1e-3], material=ball)
    sim = dc.Simulation(s)
    sim.run(duration=0.05)
    st = sim.state()
    x, v, w = st.positions[0], st.velocities[0], st.angular_velocities[0]
    contact = v + np.cross(w, np.array([0, 0, -1e-3]))
    table = np.cross([0, 0, omega], [x[0], x[1], 0.0])
    assert np.linalg.norm(contact - table) < 0.01 * np.linalg.norm(table)


def test_rotating_plane_axes_stay_orthonormal():
    _, wall = _mats()
    ball = dc.Material("ball", density=1100.0, youngs_modulus=5e7, poisson_ratio=0.3)
    s = dc.Scene(gravity=(0, 0, 0))
    s.interaction(ball, wall, restitution=0.3, static_friction=0.3)
    g = s.add_plate((0, 0, 0.05), (0, 0, 1), (0.01, 0.01), wall,
                    motion=dc.Motion(angular_velocity=math.pi, axis=(1, 0, 0), axis_point=(0, 0, 0)))
    s.add_spheres([[0, 0, 0.2]], [1e-3], material=ball)
    sim = dc.Simulation(s)
    sim.run(duration=0.5)  # half a turn... pi rad/s for 0.5 s = 90 degrees
    o = sim.wall_origin(g)
    assert o == pytest.approx([0, -0.05, 0.0], abs=1e-6)


def test_bad_wall_input_names_the_argument():
    from demcal.core.errors import ConfigError

    _, wall = _mats()
    s = dc.Scene()
    with pytest.raises(ConfigError, match="radius"):
        s.add_cylinder((0, 0, 0), (0, 0, 1), -0.01, 0.1, wall)
    with pytest.raises(ConfigError, match="normal"):
        s.add_plane((0, 0, 0), (0, 0, 0), wall)
    with pytest.raises(ConfigError, match="open_faces"):
        s.add_box((0, 0, 0), (1, 1, 1), wall, open_faces=("top",))
    with pytest.raises(ConfigError, match="Motion.end"):
        dc.Motion(start=1.0, end=0.5)


def test_wall_candidates_keep_near_static_and_all_moving_walls():
    """A particle visits a static wall only while its gap is below the reach (the skin); a
    moving wall always; the history of a dropped pair is zeroed (it cannot be in contact)."""
    from demcal.contact.tables import PAIR_FIELDS
    from demcal.engine.kernels.records import WALL_PLANE
    from demcal.engine.kernels.walls import wall_candidates

    pos = np.array([[0.0, 0.0, 0.0011], [0.0, 0.0, 0.0030]])  # gaps 0.1 mm and 2 mm above z = 0
    rad = np.full(2, 1e-3)
    mat = np.zeros(2, np.int64)
    kind = np.array([WALL_PLANE, WALL_PLANE], np.int64)
    origin = np.zeros((2, 3))
    e1 = np.tile([1.0, 0, 0], (2, 1))
    e2 = np.tile([0, 1.0, 0], (2, 1))
    e3 = np.tile([0, 0, 1.0], (2, 1))
    whist = np.ones((2, 2, 12))
    coef = np.zeros((1, 1, len(PAIR_FIELDS)))
    start, cand = wall_candidates(2, pos, rad, mat, kind, origin, e1, e2, e3, np.zeros((2, 3)), mat,
                                  np.array([0, 1], np.int64), coef, 0.2e-3, whist)
    assert list(start) == [0, 2, 3] and list(cand) == [0, 1, 1]  # far particle: only the moving wall
    assert (whist[1, 0] == 0.0).all() and (whist[0] == 1.0).all() and (whist[1, 1] == 1.0).all()


def test_simulation_lists_a_resting_wall_within_half_the_skin_and_still_meets_it():
    """From its list-build position a sphere travels at most skin/2 before the next rebuild, so a
    resting floor 0.75 skin below it is not a candidate; falling, it still lands on the floor
    (the rebuild after skin/2 lists it) and comes to rest on it."""
    ball, wall = _mats()
    s = dc.Scene()
    s.interaction(ball, wall, restitution=0.3, static_friction=0.5)
    s.add_plane((0, 0, 0), (0, 0, 1), wall)
    s.add_spheres([[0.0, 0.0, 1e-3 + 0.75 * 0.2e-3]], [1e-3], material=ball)
    sim = dc.Simulation(s, skin=0.2e-3, threads=1)
    assert list(sim._wc_start) == [0, 0]
    sim.run(duration=0.05)
    assert list(sim._wc_start) == [0, 1] and sim.rebuild_count >= 2
    weight = 1100.0 * 4 / 3 * math.pi * 1e-9 * 9.81
    assert sim.state().forces[0, 2] == pytest.approx(0.0, abs=0.05 * weight)  # resting: the floor carries it
    assert 0.0 < 1e-3 - sim.state().positions[0, 2] < 0.01e-3
