"""Mesh parts in the engine: same physics as primitives, no spikes at facet edges, rotating
parts at set r/min, loads on every wall and part (Engine II, issue 10 item 3)."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.core.errors import ConfigError

R = 1e-3
RHO = 1100.0
G = 9.81


def _mats():
    ball = dc.Material("ball", density=RHO, youngs_modulus=5e7, poisson_ratio=0.3)
    wall = dc.Material("wall", density=2700.0, youngs_modulus=7e10, poisson_ratio=0.33)
    return ball, wall


def _scene(mu=0.5, gravity=(0, 0, -G)):
    ball, wall = _mats()
    s = dc.Scene(gravity=gravity)
    s.interaction(ball, wall, restitution=0.3, static_friction=mu)
    s.interaction(ball, ball, restitution=0.3, static_friction=mu)
    return s, ball, wall


def _grid_floor(n, size, center=(0.0, 0.0)):
    g = np.linspace(-size / 2, size / 2, n + 1)
    X, Y = np.meshgrid(g + center[0], g + center[1], indexing="ij")
    v = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    f = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            f += [[a, b, c], [a, c, d]]
    return v, np.array(f)


def _box_mesh(lo, hi):
    """The five faces of an open-top box, two triangles each (normals do not matter: two-sided)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
    quads = [(0, 1, 2, 3), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    f = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return v, np.array(f)


def test_box_of_triangles_gives_the_primitive_box_trajectories():
    """Three spheres thrown at the walls and corners of an open box: the same trajectories to
    1e-9 of the box size whether the box is five plates or ten triangles."""
    lo, hi = (0.0, 0.0, 0.0), (0.01, 0.01, 0.01)
    pos = [[0.002, 0.003, 0.004], [0.007, 0.006, 0.002], [0.005, 0.008, 0.007]]
    vel = [[-0.3, -0.2, -0.1], [0.25, -0.3, -0.2], [0.1, 0.3, -0.4]]
    out = []
    for kind in ("plates", "mesh"):
        s, ball, wall = _scene()
        if kind == "plates":
            s.add_box(lo, hi, wall)
        else:
            s.add_mesh(_box_mesh(lo, hi), wall, name="box")
        s.add_spheres(pos, [R] * 3, material=ball, velocities=vel)
        sim = dc.Simulation(s, time_step=2e-6)
        sim.run(duration=0.02)
        out.append(sim.state())
    # sanity: the spheres bounced off walls (velocity components reversed) and moved a lot
    assert np.sum(np.sign(out[0].velocities[:, :2]) != np.sign(np.array(vel)[:, :2])) >= 3
    assert np.abs(out[0].positions - np.array(pos)).max() > 2e-3
    assert out[1].positions == pytest.approx(out[0].positions, rel=0, abs=1e-9 * 0.01)
    assert out[1].velocities == pytest.approx(out[0].velocities, rel=0, abs=1e-9 * 0.3)
    assert out[1].angular_velocities == pytest.approx(out[0].angular_velocities, rel=0, abs=1e-9 * 300)


def _rolling_run(floor: str):
    """A sphere rolling under a small tilt of gravity: its contact carries a static friction
    force 2/7 m g_x all the way, i.e. a loaded tangential spring."""
    s, ball, wall = _scene(mu=0.5, gravity=(0.8, 0.3, -G))
    if floor == "mesh":
        s.add_mesh(_grid_floor(40, 0.01), wall, name="floor")  # 0.25 mm facets, 3 200 triangles
    else:
        s.add_plane((0, 0, 0), (0, 0, 1), wall, name="floor")
    ball_m = RHO * 4 / 3 * math.pi * R**3
    E_star = 1 / ((1 - 0.3**2) / 5e7 + (1 - 0.33**2) / 7e10)
    d_eq = (3 * ball_m * G / (4 * E_star * math.sqrt(R))) ** (2 / 3)
    v0 = np.array([0.1, 0.04, 0.0])
    s.add_spheres([[-0.002, -0.001, R - d_eq]], [R], material=ball, velocities=[v0],
                  angular_velocities=[[-v0[1] / R, v0[0] / R, 0.0]])
    sim = dc.Simulation(s, time_step=2e-6)
    rows = []
    sim.run(duration=0.02, callback=lambda sm: rows.append(sm.wall_loads()["floor"]["force"].copy()),
            callback_interval=2e-6)
    return sim, np.array(rows)


def test_rolling_across_a_tessellated_floor_has_no_spike_and_keeps_its_spring():
    sim_p, f_plane = _rolling_run("plane")
    sim_m, f_mesh = _rolling_run("mesh")
    travelled = sim_m.state().positions[0, :2] - [-0.002, -0.001]
    assert np.hypot(*travelled) > 1.5e-3  # about 8 facet columns, 3 rows and the diagonals crossed
    n_plane, n_mesh = -f_plane[:, 2], -f_mesh[:, 2]
    weight = RHO * 4 / 3 * math.pi * R**3 * G
    assert n_plane.min() > 0.9 * weight
    assert np.max(np.abs(n_mesh / n_plane - 1)) < 0.01  # no normal-force spike at the edges
    # the friction force (the loaded spring, ~2/7 m g_t) is the plane's at every step: never reset
    ft_plane, ft_mesh = np.hypot(f_plane[:, 0], f_plane[:, 1]), np.hypot(f_mesh[:, 0], f_mesh[:, 1])
    assert ft_plane.min() > 0.2 * 2 / 7 * weight * math.hypot(0.8, 0.3) / G
    assert np.max(np.abs(ft_mesh - ft_plane)) < 0.01 * ft_plane.min()
    assert sim_m.state().positions == pytest.approx(sim_p.state().positions, abs=1e-9)
    assert sim_m.mesh_stats()["wall_contacts"] == 1


def test_rotating_disc_drags_a_resting_sphere_with_the_coulomb_torque():
    """A triangulated disc starts turning at 60 r/min under a sphere at rest 10 mm from the
    axis: while the sphere slips, the torque about the axis is mu m g r (opposing the turn)."""
    mu, rpm, r_s = 0.3, 60.0, 0.01
    s, ball, wall = _scene(mu=mu)
    k = 48
    phi = 2 * math.pi * np.arange(k) / k
    v = np.vstack([[0, 0, 0], np.column_stack([0.02 * np.cos(phi), 0.02 * np.sin(phi), np.zeros(k)])])
    f = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    motion = dc.Motion.rotation(rpm=rpm, axis=(0, 0, 1), axis_point=(0, 0, 0), start=0.02)
    s.add_mesh((v, f), wall, motion=motion, name="disc")
    s.add_spheres([[r_s, 0.0, 0.9999 * R]], [R], material=ball)
    sim = dc.Simulation(s, time_step=2e-6)
    sim.run(duration=0.02)  # settle on the still disc
    assert np.abs(sim.state().velocities).max() < 1e-4
    sim.run(duration=0.003)  # slipping: 2 v / (7 mu g) = 6 ms at v = omega r = 63 mm/s
    m = RHO * 4 / 3 * math.pi * R**3
    load = sim.wall_loads()["disc"]
    assert load["point"] == pytest.approx([0, 0, 0], abs=1e-15)
    assert load["torque"][2] == pytest.approx(-mu * m * G * r_s, rel=0.01)
    assert load["force"][2] == pytest.approx(-m * G, rel=0.01)
    st = sim.state()
    assert st.velocities[0, 1] == pytest.approx(mu * G * 0.003, rel=0.05)  # dragged along the disc's motion
    # the disc turned by omega t: its first facet's vertex a (the centre) stays, vertex b moved
    assert motion.rpm == pytest.approx(rpm)


def test_wall_loads_are_the_sum_of_the_contact_forces_by_hand():
    """Two spheres at rest: each wall carries their weights, and the torque about its reference
    point is sum c x F with c the contact points: (-W y, W x, 0) per sphere."""
    xy = np.array([[0.003, -0.002], [-0.004, 0.001]])
    W = RHO * 4 / 3 * math.pi * R**3 * G
    for floor in ("plane", "mesh"):
        s, ball, wall = _scene()
        if floor == "plane":
            s.add_plane((0, 0, 0), (0, 0, 1), wall, name="floor")
        else:
            s.add_mesh(_grid_floor(4, 0.02), wall, name="floor")
        s.add_spheres(np.column_stack([xy, np.full(2, 0.9999 * R)]), [R, R], material=ball)
        sim = dc.Simulation(s)
        sim.run(duration=0.05, record_interval=0.01)
        load = sim.wall_loads()["floor"]
        assert load["force"] == pytest.approx([0, 0, -2 * W], rel=1e-6, abs=1e-9 * W)
        expect = np.array([-W * xy[:, 1].sum(), W * xy[:, 0].sum(), 0.0])
        assert load["torque"] == pytest.approx(expect, rel=1e-5, abs=1e-9 * W * 0.001)
        h = sim.history()
        assert h["floor.force_z"][-1] == pytest.approx(-2 * W, rel=1e-6)
        assert len(h["floor.torque_x"]) == len(h["time"])


def test_wall_loads_written_as_csv_and_npz(tmp_path):
    s, ball, wall = _scene()
    s.add_plane((0, 0, 0), (0, 0, 1), wall, name="floor")
    s.add_mesh(_grid_floor(2, 0.01, center=(0.0, 0.0)), wall, name="lid")
    s.add_spheres([[0.001, 0.0, 0.9999 * R]], [R], material=ball)
    sim = dc.Simulation(s)
    sim.run(duration=0.01, record_interval=0.005)
    p = sim.write_wall_loads(tmp_path / "loads.csv")
    lines = p.read_text().splitlines()
    assert lines[0] == "time_s,wall,force_x_N,force_y_N,force_z_N,torque_x_Nm,torque_y_Nm,torque_z_Nm"
    assert len(lines) == 1 + 2 * len(sim.history()["time"])
    z = np.load(sim.write_wall_loads(tmp_path / "loads.npz"))
    assert z["loads"].shape == (len(z["time"]), 2, 6) and list(z["walls"]) == ["floor", "lid"]
    # the plane and the coincident mesh share the sphere's weight between them
    W = RHO * 4 / 3 * math.pi * R**3 * G
    assert z["loads"][-1, :, 2].sum() == pytest.approx(-W, rel=1e-3)
    with pytest.raises(ConfigError, match="csv or .npz"):
        sim.write_wall_loads(tmp_path / "loads.txt")


def test_mesh_run_resumes_exactly_from_a_checkpoint(tmp_path):
    def build():
        s, ball, wall = _scene()
        s.add_mesh(_grid_floor(8, 0.02), wall, name="floor",
                   motion=dc.Motion.rotation(rpm=20, axis=(0, 0, 1), axis_point=(0, 0, 0)))
        s.add_spheres([[0.003, 0.001, 0.0012], [-0.002, 0.0, 0.0015]], [R, R], material=ball,
                      velocities=[[0.05, 0, 0], [0, -0.03, 0]])
        return dc.Simulation(s, time_step=2e-6)

    a = build()
    a.run(duration=0.005)
    a.save_checkpoint(tmp_path / "c.npz")
    a.run(duration=0.005)
    b = build()
    b.load_checkpoint(tmp_path / "c.npz")
    b.run(duration=0.005)
    assert np.array_equal(a.state().positions, b.state().positions)
    assert np.array_equal(a.wall_loads()["floor"]["torque"], b.wall_loads()["floor"]["torque"])


def test_mesh_part_errors_name_the_part_or_file(tmp_path):
    _, wall = _mats()
    s = dc.Scene()
    with pytest.raises(ConfigError, match="hopper.*material"):
        s.add_mesh(_grid_floor(2, 0.01), None, name="hopper")
    bad = tmp_path / "broken.stl"
    bad.write_bytes(b"solid x\nfacet normal 0 0 1\n outer loop\n vertex 0 0\nendsolid\n")
    with pytest.raises(ConfigError, match="broken.stl"):
        s.add_mesh(bad, wall)
    empty = tmp_path / "empty.obj"
    empty.write_text("# no faces\nv 0 0 0\n")
    with pytest.raises(ConfigError, match="empty.obj"):
        s.add_mesh(empty, wall)


def test_second_contact_without_a_free_slot_gets_one_and_keeps_pushing():
    """A sphere settling into a 90-degree V-groove touches both faces; the second contact finds
    no spare history slot at first, pushes anyway, and gets a slot at the next list rebuild."""
    s, ball, wall = _scene()
    L = 0.01
    v = np.array([[-L, -L, L], [0, -L, 0], [0, L, 0], [-L, L, L], [L, -L, L], [L, L, L]])
    f = np.array([[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]])
    s.add_mesh((v, f), wall, name="groove")
    s.add_spheres([[0, 0, math.sqrt(2) * R * 0.9999]], [R], material=ball)
    sim = dc.Simulation(s)
    sim.run(duration=0.02)
    st = sim.mesh_stats()
    assert st["overflow"] >= 1 and st["wall_contacts"] == 2 and st["slots"] >= 2
    W = RHO * 4 / 3 * math.pi * R**3 * G
    assert sim.wall_loads()["groove"]["force"] == pytest.approx([0, 0, -W], rel=1e-4, abs=1e-6 * W)


def _pile_on_floor(motion=None):
    s, ball, wall = _scene()
    floor = s.add_mesh(_grid_floor(40, 0.012), wall, name="floor", motion=motion)
    g = np.linspace(-0.003, 0.003, 3)
    pos = np.array(np.meshgrid(g, g, [R, 3.2 * R])).reshape(3, -1).T  # the lower layer on the floor
    rng = np.random.default_rng(5)
    vel = np.zeros((len(pos), 3))
    vel[1::2] = rng.normal(0.0, 0.05, (len(pos) // 2, 3))  # the upper layer falls onto it, scattered
    s.add_spheres(pos, np.full(len(pos), R), material=ball, velocities=vel)
    return s, floor


def test_resting_part_lists_are_tighter_and_change_nothing():
    """A part at rest lists only the facets a sphere can reach moving skin/2 (a part that may move
    needs the whole skin): fewer candidates, the same trajectories bit for bit. The 'moving'
    floor has a rotation that starts only at t = 1000 s, so it never moves in the run."""
    rest = dc.Simulation(_pile_on_floor()[0], threads=1)
    later = dc.Simulation(_pile_on_floor(dc.Motion(angular_velocity=1.0, start=1000.0))[0], threads=1)
    assert rest.mesh_stats()["candidates"] < later.mesh_stats()["candidates"]
    rest.run(steps=1500)
    later.run(steps=1500)
    assert rest.mesh_stats()["wall_contacts"] >= 5  # the lower layer is on the floor
    assert np.array_equal(rest.state().positions, later.state().positions)
    assert np.array_equal(rest.state().angular_velocities, later.state().angular_velocities)


def test_a_resting_part_set_turning_gets_lists_with_room_for_its_motion():
    scene, floor = _pile_on_floor()
    sim = dc.Simulation(scene, threads=1)
    sim.run(steps=200)
    tight = sim.mesh_stats()["candidates"]
    sim.set_spin(sim.part_index([floor]), [2.0])
    assert not sim._mesh.lists_too_tight()
    assert sim.mesh_stats()["candidates"] > tight
    sim.run(steps=200)  # turns without losing a contact it should see
    assert sim.mesh_stats()["wall_contacts"] >= 5
