"""EDEM's JKR law against the identities of physics.md §3.2 (E* = 1e7 Pa, R* = 2 mm, gamma = 0.05)."""

import math

import numpy as np
import pytest

from demcal.contact import laws

E, R, GAM = 1e7, 2e-3, 0.05
L = (math.pi * GAM / E) ** (2 / 3) * R ** (1 / 3)


@pytest.mark.parametrize("delta", np.concatenate([np.linspace(-1.18 * L, 0, 7), np.geomspace(1e-9, 5e-5, 12)]))
def test_contact_radius_is_largest_quartic_root(delta):
    c0, c1, c2 = R**2 * delta**2, -4 * math.pi * GAM * R**2 / E, -2 * R * delta
    roots = np.roots([1.0, 0.0, c2, c1, c0])
    expect = max(r.real for r in roots if abs(r.imag) < 1e-9 * max(1.0, abs(r.real)))
    assert laws.jkr_contact_radius(E, R, GAM, delta) == pytest.approx(expect, rel=1e-9)


def test_sanity_values():
    a0 = (9 * math.pi * GAM * R**2 / E) ** (1 / 3)  # zero-force radius
    assert laws.jkr_normal_force(E, R, GAM, a0) == pytest.approx(0.0, abs=1e-12)
    assert laws.jkr_contact_radius(E, R, GAM, 0.0) == pytest.approx((4 * math.pi * GAM * R**2 / E) ** (1 / 3))
    # at delta = 0 the force is -8/9 of 3 pi gamma R*
    a = laws.jkr_contact_radius(E, R, GAM, 0.0)
    assert laws.jkr_normal_force(E, R, GAM, a) == pytest.approx(-8 / 9 * 3 * math.pi * GAM * R, rel=1e-9)


def test_break_off_and_minimum():
    d_c = laws.jkr_critical_overlap(E, R, GAM)
    assert d_c == pytest.approx(-1.1864 * L, rel=1e-4)
    # EDEM's a_c (on the unstable branch; the engine follows the stable, largest root) ...
    a_c = (9 * math.pi * GAM * R**2 / (2 * E) * (0.75 - 1 / math.sqrt(2))) ** (1 / 3)
    assert a_c**2 / R - math.sqrt(4 * math.pi * GAM * a_c / E) == pytest.approx(d_c)
    # ... gives EDEM's "pull-out force" -1.5 pi gamma R* exactly ...
    assert laws.jkr_normal_force(E, R, GAM, a_c) == pytest.approx(-1.5 * math.pi * GAM * R, rel=1e-6)
    # ... while the curve's minimum is twice that
    a = np.linspace(0.5 * a_c, 3 * a_c, 20001)
    f = [laws.jkr_normal_force(E, R, GAM, x) for x in a]
    assert min(f) == pytest.approx(-3 * math.pi * GAM * R, rel=1e-6)


def test_reduces_to_hertz_without_cohesion():
    d = 1e-5
    a = laws.jkr_contact_radius(E, R, 1e-12, d)
    assert laws.jkr_normal_force(E, R, 1e-12, a) == pytest.approx(laws.hertz_normal_force(E, R, d), rel=1e-4)
