"""Particle factories: count or mass, rate, no overlaps, reproducible with a seed."""

import numpy as np
import pytest

import demcal as dc
from demcal.core.errors import ConfigError

from ..naive.neighbours import pairs_within


def _scene(factory_kw):
    seed = dc.Material("rapeseed", density=1058.0, youngs_modulus=5.2e6, poisson_ratio=0.25)
    plate = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
    s = dc.Scene()
    s.interaction(seed, seed, restitution=0.35, static_friction=0.35, rolling_friction=0.0155)
    s.interaction(seed, plate, restitution=0.35, static_friction=0.38, rolling_friction=0.016)
    s.add_plane((0, 0, 0), (0, 0, 1), plate)
    s.add_cylinder((0, 0, 0), (0, 0, 1), 0.0095, 0.1, plate)
    region = dc.CylinderRegion(base=(0, 0, 0.01), axis=(0, 0, 1), radius=0.0095, height=0.03)
    s.add_factory(dc.ParticleFactory(material=seed, region=region, size=dc.NormalSize(1.96e-3, 0.12e-3),
                                     **factory_kw))
    return s


def test_count_at_a_rate_without_overlaps():
    sim = dc.Simulation(_scene(dict(count=200, rate=2000.0, seed=3)))
    sim.run(duration=0.05)
    n_mid = sim.state().count
    assert 80 <= n_mid <= 120  # 2000 /s for 0.05 s, inserted in batches of 1/100 of the fill time
    sim.run(duration=0.1)
    st = sim.state()
    assert st.count == 200 and sim.factories_done
    d = np.linalg.norm(st.positions[:, None] - st.positions[None], axis=2)
    np.fill_diagonal(d, 1.0)
    # no deep overlaps (contacts from falling and settling are fine, insertion overlaps are not)
    assert (d / (st.radii[:, None] + st.radii[None, :])).min() > 0.9


def test_inserted_particles_do_not_overlap_at_insertion():
    sim = dc.Simulation(_scene(dict(count=150, seed=1)))
    st = sim.state()
    assert st.count == 0
    sim.run(steps=1)
    st = sim.state()
    assert st.count == 150
    assert not pairs_within(st.positions, st.radii, -1e-12)


def test_mass_target_and_reproducible():
    a = dc.Simulation(_scene(dict(mass=0.0005, seed=7)))
    b = dc.Simulation(_scene(dict(mass=0.0005, seed=7)))
    a.run(steps=1)
    b.run(steps=1)
    ma = a.state().masses.sum()
    assert 0.0005 <= ma < 0.0005 + a.state().masses.max() + 1e-15
    assert np.array_equal(a.state().positions, b.state().positions)


def test_factory_bad_input():
    with pytest.raises(ConfigError, match="count"):
        _scene(dict(count=0))
    with pytest.raises(ConfigError, match="count"):
        _scene(dict(count=10, mass=0.01))
