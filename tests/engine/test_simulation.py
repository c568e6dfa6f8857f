"""Simulation: time step choice, guards, bad input, determinism, continuation, removal."""

import numpy as np
import pytest

import demcal as dc
from demcal.contact.timestep import rayleigh_time_step
from demcal.core.errors import ConfigError, SimulationDivergedError, TimeStepWarning


def _scene(n=1, floor=True, **kw):
    ball = dc.Material("ball", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    plate = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
    s = dc.Scene(**kw)
    s.interaction(ball, ball, restitution=0.35, static_friction=0.35, rolling_friction=0.0155)
    s.interaction(ball, plate, restitution=0.35, static_friction=0.38, rolling_friction=0.016)
    if floor:
        s.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=plate)
    pos = np.column_stack([np.zeros(n), np.zeros(n), 0.002 + 0.0025 * np.arange(n)])
    s.add_spheres(pos, np.full(n, 0.98e-3), material=ball)
    return s, ball, plate


def test_auto_time_step_is_twenty_percent_of_rayleigh():
    s, ball, _ = _scene()
    sim = dc.Simulation(s)
    tr = rayleigh_time_step(0.98e-3, 1058.0, ball.shear_modulus, 0.25)
    assert sim.rayleigh_time_step == pytest.approx(tr)
    assert sim.time_step == pytest.approx(0.2 * tr)


def test_time_step_above_forty_percent_warns():
    s, _, _ = _scene()
    tr = dc.Simulation(s).rayleigh_time_step
    with pytest.warns(TimeStepWarning, match="40 %"):
        dc.Simulation(s, time_step=0.5 * tr)


@pytest.mark.parametrize("kwargs, field", [
    (dict(rolling_model="type-a"), "rolling_model"),
    (dict(on_lost="ignore"), "on_lost"),
    (dict(time_step=-1.0), "time_step"),
    (dict(max_overlap_fraction=0.0), "max_overlap_fraction"),
])
def test_bad_simulation_options(kwargs, field):
    s, _, _ = _scene()
    with pytest.raises(ConfigError, match=field):
        dc.Simulation(s, **kwargs)


def test_missing_pair_is_an_error_unless_mixing():
    a = dc.Material("a", density=1000.0, youngs_modulus=1e7)
    b = dc.Material("b", density=1000.0, youngs_modulus=1e7)
    s = dc.Scene()
    s.interaction(a, a, restitution=0.5, static_friction=0.3)
    s.interaction(b, b, restitution=0.3, static_friction=0.5)
    s.add_spheres([[0, 0, 0]], [1e-3], material=a)
    s.add_spheres([[0.01, 0, 0]], [1e-3], material=b)
    with pytest.raises(ConfigError, match=r"\('a', 'b'\)"):
        dc.Simulation(s)
    s.mixing_rule = "mean"
    assert dc.Simulation(s).time_step > 0


def test_bad_particle_input():
    s, ball, _ = _scene()
    with pytest.raises(ConfigError, match=r"radii\[1\]"):
        s.add_spheres([[0, 0, 0], [1, 0, 0]], [1e-3, -1e-3], material=ball)
    with pytest.raises(ConfigError, match="positions"):
        s.add_spheres([[0, 0]], [1e-3], material=ball)


def test_blow_up_stops_with_time_step_advice():
    s, _, _ = _scene()
    ball = s.materials[0]
    s.add_spheres([[0, 0, 0.03]], [1e-3], material=ball, velocities=[[0, 0, -50.0]])
    with pytest.warns(TimeStepWarning):
        sim = dc.Simulation(s, time_step=5 * dc.Simulation(s).rayleigh_time_step)
    with pytest.raises(SimulationDivergedError, match="time_step"):
        sim.run(duration=0.01)


def test_lost_particle_error_and_removal():
    s, _, _ = _scene(n=2, floor=False, domain=((-0.01, -0.01, -0.01), (0.01, 0.01, 0.01)))
    sim = dc.Simulation(s)
    with pytest.raises(SimulationDivergedError, match="left the domain"):
        sim.run(duration=0.2)
    s2, _, _ = _scene(n=2, floor=False, domain=((-0.01, -0.01, -0.01), (0.01, 0.01, 0.01)))
    sim = dc.Simulation(s2, on_lost="remove")
    sim.run(duration=0.2)
    assert sim.state().count == 0
    assert [r[1] for r in sim.removed] == [0, 1]


def test_same_inputs_same_trajectory_and_continuation():
    rng = np.random.default_rng(0)

    def build():
        s, ball, plate = _scene(n=0)
        s.add_cylinder((0, 0, 0), (0, 0, 1), 0.006, 0.03, plate)
        g = np.linspace(-0.003, 0.003, 3)
        pos = np.array(np.meshgrid(g, g, 0.002 + 0.0025 * np.arange(5))).reshape(3, -1).T
        s.add_spheres(pos, 0.98e-3 + 0.05e-3 * rng.standard_normal(len(pos)), material=ball)
        return s

    s1 = build()
    rng = np.random.default_rng(0)
    s2 = build()
    a, b = dc.Simulation(s1), dc.Simulation(s2)
    a.run(steps=12000)
    b.run(steps=5000)
    b.run(steps=7000)  # a later run continues where the last stopped
    assert a.step_count == b.step_count
    assert np.array_equal(a.state().positions, b.state().positions)
    assert np.array_equal(a.state().angular_velocities, b.state().angular_velocities)


def test_history_records_energy_and_coordination():
    s, _, _ = _scene(n=3)
    sim = dc.Simulation(s)
    sim.run(duration=0.1, record_interval=0.01)
    h = sim.history()
    assert len(h["time"]) >= 10
    assert h["coordination_number"][-1] == pytest.approx(2 * 2 / 3 + 1 / 3)  # a resting stack
    assert h["kinetic_energy_translational"][-1] < 1e-9


def test_callback_can_stop_the_run():
    s, _, _ = _scene(n=1)
    sim = dc.Simulation(s)
    sim.run(duration=1.0, callback=lambda sm: sm.time > 0.05, callback_interval=0.01)
    assert 0.05 < sim.time < 0.07


def test_snapshots_vtk_npz_and_series(tmp_path):
    from demcal.engine.output import read_npz, read_vtk

    s, _, _ = _scene(n=3)
    sim = dc.Simulation(s)
    sim.run(duration=0.05, output_dir=tmp_path, output_interval=0.01)
    vtps = sorted(tmp_path.glob("particles_*.vtp"))
    assert len(vtps) == 6  # t = 0 and every 0.01 s
    poly = read_vtk(vtps[-1])
    st = sim.state()
    assert np.allclose(poly.points, st.positions)
    assert np.allclose(poly.point_data["radius"], st.radii)
    arrays = read_npz(sorted(tmp_path.glob("state_*.npz"))[-1])
    assert np.array_equal(arrays["positions"], st.positions)
    assert len(arrays["contact_i"]) == 2  # the stack of three touches twice
    assert (tmp_path / "particles.pvd").read_text().count("<DataSet") == 6


def test_checkpoint_restores_an_identical_continuation(tmp_path):
    """A run killed after a checkpoint continues exactly as if it had never stopped."""
    def build():
        s, ball, plate = _scene(n=0)
        s.add_cylinder((0, 0, 0), (0, 0, 1), 0.006, 0.03, plate, motion=dc.Motion(velocity=(0, 0, 0.01), start=0.01))
        region = dc.CylinderRegion(base=(0, 0, 0.004), axis=(0, 0, 1), radius=0.005, height=0.02)
        s.add_factory(dc.ParticleFactory(material=ball, region=region, size=dc.NormalSize(1.96e-3, 0.1e-3),
                                         count=40, rate=2000.0, seed=5))
        return s

    a = dc.Simulation(build())
    a.run(steps=3000)
    a.save_checkpoint(tmp_path / "run.npz")
    a.run(steps=4000)
    b = dc.Simulation(build())
    b.load_checkpoint(tmp_path / "run.npz")
    b.run(steps=4000)
    assert a.state().count == b.state().count == 40
    assert np.array_equal(a.state().positions, b.state().positions)
    assert np.array_equal(a.state().angular_velocities, b.state().angular_velocities)
    assert np.array_equal(a.wall_origin(0), b.wall_origin(0))


def test_remove_particles_and_change_gravity():
    s, _, _ = _scene(n=3)
    sim = dc.Simulation(s)
    sim.run(duration=0.05)
    assert sim.remove_particles([2]) == 1
    assert sim.state().ids.tolist() == [0, 1]
    sim.gravity = (0.0, 0.0, 0.0)
    sim.run(duration=0.02)
    assert np.allclose(sim.gravity, 0.0)
    with pytest.raises(ConfigError, match="gravity"):
        sim.gravity = (0, 0)


def test_threads_option_validated():
    s, _, _ = _scene()
    with pytest.raises(ConfigError, match="threads"):
        dc.Simulation(s, threads=0).run(steps=1)


def test_snapshots_at_chosen_times(tmp_path):
    s, _, _ = _scene(n=2)
    sim = dc.Simulation(s)
    sim.run(duration=0.05, output_dir=tmp_path, output_times=[0.01, 0.033])
    names = sorted(p.name for p in tmp_path.glob("particles_*.vtp"))
    steps = [int(n.split("_")[1].split(".")[0]) for n in names]
    assert steps == [0, round(0.01 / sim.time_step), round(0.033 / sim.time_step)]
    with pytest.raises(ConfigError, match="output_times"):
        sim.run(duration=0.01, output_dir=tmp_path, output_times=[-1.0])
