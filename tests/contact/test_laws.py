"""Contact laws in plain Python against hand calculations (physics.md §1, §7.1)."""

import math

import pytest

from demcal.contact import laws
from demcal.contact.tables import build_pair_tables
from demcal.contact.timestep import rayleigh_time_step
from demcal.materials import Interaction, Material


def test_damping_ratio_limits():
    assert laws.damping_ratio_from_restitution(1.0) == 0.0
    b = laws.damping_ratio_from_restitution(0.35)
    assert b == pytest.approx(math.log(0.35) / math.sqrt(math.log(0.35) ** 2 + math.pi**2))
    assert b < 0


def test_hertz_energy_identity():
    """1/2 m* V^2 = 2/5 F_max delta_max (the identity LAMMPS' granular unit tests use)."""
    E, R, m, V = 2.5e10, 5e-3, 0.011729 / 2, 20.0
    d = laws.hertz_max_overlap(E, R, m, V)
    assert 0.5 * m * V**2 == pytest.approx(0.4 * laws.hertz_normal_force(E, R, d) * d, rel=1e-12)


def test_chung_ooi_reference_values():
    """physics.md §7.1 table, T1 glass and T3 aluminium oxide."""
    E_star = laws.effective_modulus(4.8e10, 0.2, 4.8e10, 0.2)
    m = 2800 * 4 / 3 * math.pi * 0.01**3
    d = laws.hertz_max_overlap(E_star, 0.005, m / 2, 20.0)
    assert d == pytest.approx(274.1e-6, rel=1e-3)
    assert laws.hertz_normal_force(E_star, 0.005, d) == pytest.approx(10.70e3, rel=1e-3)
    assert laws.hertz_contact_time(E_star, 0.005, m / 2, 20.0) == pytest.approx(40.34e-6, rel=1e-3)


def test_stiffnesses_are_tangents_of_hertz():
    E, R, d = 3e7, 1e-3, 1e-5
    h = 1e-10
    slope = (laws.hertz_normal_force(E, R, d + h) - laws.hertz_normal_force(E, R, d - h)) / (2 * h)
    assert laws.normal_stiffness(E, R, d) == pytest.approx(slope, rel=1e-6)
    assert laws.tangential_stiffness(1.0, R, d) == pytest.approx(8 * math.sqrt(R * d))


def test_rayleigh_matches_lammps_anchor():
    """shared/bench RESULTS.md: R = 0.80 mm rapeseed gives dt_R = 1.9539e-5 s."""
    assert rayleigh_time_step(0.8e-3, 1058.0, 52e6 / 2.5, 0.25) == pytest.approx(1.9539e-5, rel=1e-4)


def test_pair_tables_symmetric_and_mixed_modulus():
    seed = Material("seed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    plate = Material("plate", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.3)
    t = build_pair_tables([seed, plate], {(0, 0): Interaction(0.35, 0.35, 0.0155), (0, 1): Interaction(0.5, 0.38)})
    # RESULTS.md: E*_pw = 55.36 MPa for this pair
    assert t.E_star[0, 1] == pytest.approx(55.36e6, rel=1e-3)
    assert t.E_star[0, 1] == t.E_star[1, 0]
    assert t.static_friction[1, 0] == 0.38
    assert t.beta[1, 1] == 0.0  # wall-wall never meets
