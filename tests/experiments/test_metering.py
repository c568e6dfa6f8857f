"""Cell-disc meter: generated geometry, counting rules, bad input, one tiny run."""

import math

import numpy as np
import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import Profile, metering
from demcal.experiments.metering.counting import CellCounter
from demcal.experiments.metering.geometry import MeshPart, annular_sector, band_with_holes, load_part

SEED = dc.Material("seed", density=1082, youngs_modulus=45.6e6, poisson_ratio=0.342)
PLA = dc.Material("PLA", density=1240, youngs_modulus=3.5e9, poisson_ratio=0.35)
PP = dict(restitution=0.3, static_friction=0.3, rolling_friction=0.01)
PW = dict(restitution=0.4, static_friction=0.3, rolling_friction=0.01)
#: a small disc (8 cells, 40 seeds) whose box sits just upstream of the port
TINY = dict(disc_diameter=0.04, pitch_radius=0.015, cells=8, seed_count=40, box_length=0.010, box_width=0.008,
            box_height=0.01, box_angle=270, settle_time=0.15)


def _covered(mesh, xy) -> bool:
    """Whether the point (x, y) lies on a facet of a flat mesh (barycentric test)."""
    t = mesh.triangles[:, :, :2]
    v0, v1, v2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0], np.asarray(xy) - t[:, 0]
    d = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    a = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / d
    b = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / d
    return bool(np.any((a >= 0) & (b >= 0) & (a + b <= 1)))


def test_disc_track_has_open_holes_and_closed_bridges():
    rp, n, hr = 0.03, 12, 0.0015
    m = band_with_holes(0.028, 0.032, rp, n, hr, 0.002, directions=4)
    for k in range(n):
        th = 2 * math.pi * k / n
        assert not _covered(m, (rp * math.cos(th), rp * math.sin(th)))            # the hole is open
        assert not _covered(m, ((rp + 0.9 * hr) * math.cos(th), (rp + 0.9 * hr) * math.sin(th)))
        for f in (0.5, 0.99):  # bridges between the holes, up to the sector seams
            assert _covered(m, (rp * math.cos(th + f * math.pi / n), rp * math.sin(th + f * math.pi / n)))
    # area: the annulus minus the holes' inscribed octagons (2 sqrt(2) r^2 each), to the arcs' chords
    full = math.pi * (0.032**2 - 0.028**2)
    assert m.area == pytest.approx(full - n * 2 * math.sqrt(2) * hr**2, rel=0.01)
    base = annular_sector(0.028, 0.032, 0.1, 2 * math.pi - 0.1, 0.0, 24)
    assert not _covered(base, (0.03, 0.0)) and _covered(base, (-0.03, 0.0))   # the port is a gap


def test_counter_counts_each_seed_once_and_adds_up():
    c = CellCounter(top_radius=1.5e-3, disc_top=2e-3)
    pos = np.array([[0.0, 0.0, 0.8e-3], [1e-3, 0.0, 2.2e-3], [0.0, 3e-3, 0.8e-3], [0.0, 0.0, 6e-3]])
    rad = np.full(4, 0.8e-3)
    ids = np.array([5, 6, 7, 8])
    assert c.count(0.1, 0, (0.0, 0.0), pos, rad, ids).seeds == 2   # 5 inside, 6 perched in the chamfer
    assert c.count(0.2, 1, (0.0, 3e-3), pos, rad, ids).seeds == 1   # 7
    again = c.count(1.1, 0, (0.0, 0.0), pos, rad, ids)              # 5 and 6 came round again
    assert again.seeds == 0 and c.recirculated == {5, 6}
    assert c.counts.tolist() == [2, 1, 0] and len(c.counted) == sum(c.counts)


def test_bad_input_names_the_field(tmp_path):
    with pytest.raises(ConfigError, match="speed_rpm"):
        metering.CellDisc(speed_rpm=0)
    with pytest.raises(ConfigError, match="speed_rpm"):
        metering.CellDisc(speed_rpm=-5)
    with pytest.raises(ConfigError, match="seed_count.*overflow"):
        metering.CellDisc(seed_count=5000)
    with pytest.raises(ConfigError, match="cells"):
        metering.CellDisc(cells=80)
    with pytest.raises(ConfigError, match="parts.hopper.material"):
        load_part(MeshPart("hopper", (np.eye(3), [[0, 1, 2]])))
    bad = tmp_path / "hopper.stl"
    bad.write_bytes(b"not an stl at all")
    with pytest.raises(ConfigError, match="parts.hopper.file"):
        load_part(MeshPart("hopper", bad, material=PLA, interaction=PW))
    with pytest.raises(ConfigError, match="parts.hopper.file"):
        load_part(MeshPart("hopper", tmp_path / "missing.stl", material=PLA, interaction=PW))


def test_cells_smaller_than_the_seeds_miss_every_cell_and_say_so():
    p = metering.CellDisc(**dict(TINY, seed_count=20), cell_diameter=1.0e-3, cell_depth=1.0e-3, chamfer=0.1e-3,
                          speed_rpm=80, cells_to_count=3)
    r = metering.run(SEED, PLA, particle_particle=PP, particle_wall=PW, params=p,
                     profile=Profile("soft", stiffness_factor=0.003))
    assert r.details["counts"] == [0, 0, 0]
    assert r.responses["missed_rate"] == 100.0 and r.responses["qualified_rate"] == 0.0
    assert any("smaller than the smallest seed" in f for f in r.flags)
    # nothing crossed the release plane: flagged, no spacing index invented
    assert any("no spacings" in f for f in r.flags) and math.isnan(r.responses["quality_of_feed_index"])
    assert r.details["seeds_released"] == 0 and not r.ok


def test_release_catch_gives_the_free_fall_crossing_time_and_removes_the_seed():
    """A seed caught 2 mm under its start lands on the plane 20 mm under it when free fall says,
    to a time step, as the engine's removal at the domain floor (the plane) does without a catch."""
    from demcal.experiments.metering.counting import ReleaseCatch, step_hooks

    def drop(with_catch):
        sc = dc.Scene(gravity=(0, 0, -9.81), domain=[(-0.01, -0.01, -0.02), (0.01, 0.01, 0.01)])
        sc.add_spheres(np.array([[0.0, 0.0, 0.0]]), np.array([1e-3]), material=SEED)
        sim = dc.Simulation(sc, on_lost="remove")
        catch = ReleaseCatch(catch_z=-0.002, plane_z=-0.02, every=7) if with_catch else None
        sim.run(duration=0.1, **step_hooks(sim, catch))
        assert sim.stats["particles"] == 0 and len(sim.removed) == 1
        return (catch.times[0] if with_catch else sim.removed[0][0]), sim
    exact = math.sqrt(2 * 0.02 / 9.81)                      # 63.9 ms from rest
    t_catch, sim = drop(True)
    assert sim.removed[0][0] < 0.03                          # taken out early (at ~2 mm), not at the floor
    assert t_catch == pytest.approx(exact, abs=1.5 * sim.time_step)
    t_floor, sim = drop(False)
    assert t_floor == pytest.approx(exact, abs=1.5 * sim.time_step)
    with pytest.raises(ValueError, match="under the catch"):
        ReleaseCatch(catch_z=-0.02, plane_z=-0.002)


def test_neighbour_skin_follows_the_profile_and_bad_skin_names_the_field():
    from demcal.experiments.metering._base import SKIN_FACTOR, neighbour_skin

    p = metering.CellDisc()
    assert neighbour_skin("CellDisc", p, 0.01, 1e-3) == pytest.approx(SKIN_FACTOR * 1e-3)   # softened: wide
    assert neighbour_skin("CellDisc", p, 1.0, 1e-3) == pytest.approx(0.2e-3)                # full: the engine's
    assert neighbour_skin("CellDisc", metering.CellDisc(skin_factor=0.4), 1.0, 1e-3) == pytest.approx(0.4e-3)
    with pytest.raises(ConfigError, match="skin_factor"):
        metering.CellDisc(skin_factor=0)
