"""Calculators against seed 000's (Pak Choi) worked numbers and against hand calculations."""

import math

import numpy as np
import pytest

from demcal.core.errors import MeasurementError
from demcal.measurements import calc

MM = 1e-3
# seed 000: mean triaxial dimensions L = 1.74, W = 1.63, H = 1.53 mm
L0, W0, T0 = 1.74 * MM, 1.63 * MM, 1.53 * MM


def test_pak_choi_equivalent_diameter_and_sphericity():
    # paper: "equivalent diameter ... about 1.63 mm, the sphericity was about 93.7 %"
    assert calc.equivalent_diameter(L0, W0, T0) / MM == pytest.approx(1.63, abs=0.005)
    assert 100 * calc.sphericity(L0, W0, T0) == pytest.approx(93.7, abs=0.05)


def test_pak_choi_volume_differs_from_paper():
    # Eq. 3 V = 4/3 pi l w h with the mean semi-axes gives 2.272 mm^3; the paper prints
    # "about 2.262" which does not follow from its own formula and mean dimensions (a mean
    # of per-seed volumes would be *larger*, not smaller, for independent dimensions).
    v = calc.ellipsoid_volume(L0, W0, T0) / MM**3
    assert v == pytest.approx(4 / 3 * math.pi * 0.87 * 0.815 * 0.765, rel=1e-12)
    assert v == pytest.approx(2.272, abs=5e-4)
    assert abs(v - 2.262) > 0.005


def test_pak_choi_restitution_from_rebound():
    # paper: rebounds of 56 and 22 mm from H = 250 mm give e = 0.473 and 0.297
    assert calc.restitution_from_heights(0.250, 0.056) == pytest.approx(0.473, abs=5e-4)
    assert calc.restitution_from_heights(0.250, 0.022) == pytest.approx(0.297, abs=5e-4)
    e = calc.restitution_from_heights(0.25, np.array([0.056, 0.022]))
    assert e.shape == (2,)


def test_pak_choi_shear_modulus_differs_from_paper():
    # Eq. 8 with E = 4.56e7 Pa and nu = 0.342 gives 1.699e7 Pa; the paper prints 1.66e7 Pa,
    # which does not follow from its own formula (it would need nu = 0.373).
    G = calc.shear_modulus(4.56e7, 0.342)
    assert G == pytest.approx(4.56e7 / (2 * 1.342), rel=1e-12)
    assert G == pytest.approx(1.699e7, rel=1e-3)
    assert abs(G - 1.66e7) / 1.66e7 > 0.02


def test_pak_choi_rolling_friction_eq10_round_trip():
    # The paper gives mu_r = 0.163 for b = 0.075 m, theta = 30 deg but not the roll-out T.
    # Eq. 10 inverted: T = sin(theta) b / mu_r - cos(theta) b; putting T back must give 0.163.
    b, th = 0.075, math.radians(30)
    T = math.sin(th) * b / 0.163 - math.cos(th) * b
    assert calc.rolling_friction_incline(b, th, T) == pytest.approx(0.163, rel=1e-12)
    # no roll-out on the flat: all the energy went on the ramp, mu_r = tan(theta)
    assert calc.rolling_friction_incline(b, th, 0.0) == pytest.approx(math.tan(th))


def test_other_formulas():
    assert calc.static_friction(math.atan(0.46)) == pytest.approx(0.46)
    assert calc.moisture_wet_basis(10.0, 9.218) == pytest.approx(0.0782)
    # 10 g of seeds displacing 9.242 ml -> 1.082 g/cm^3 as in seed 000
    assert calc.density_liquid_displacement(10e-3, 40e-6, 49.242e-6) == pytest.approx(1082, abs=0.1)
    assert calc.youngs_modulus_from_stress_strain(2e6, 0.05) == pytest.approx(4e7)
    # strains 0.02 lateral / 0.05 axial
    assert calc.poisson_ratio(2.0, 2.04, 1.5, 1.425) == pytest.approx(0.4)


def test_force_curve_linear_part(rng):
    d = np.linspace(0, 2e-4, 80)
    F = np.where(d < 1.2e-4, 5e3 * d, 5e3 * 1.2e-4 + 1e3 * (d - 1.2e-4))  # yields at 60 %
    F = F + rng.normal(0, 1e-4, d.size)
    E = calc.youngs_modulus_from_force_curve(F, d, thickness=1.5e-3, contact_area=1e-6)
    assert E == pytest.approx(5e3 * 1.5e-3 / 1e-6, rel=0.01)


@pytest.mark.parametrize(
    "call, msg",
    [
        (lambda: calc.equivalent_diameter(-1.0, 1.0, 1.0), "length = -1 is not allowed"),
        (lambda: calc.poisson_ratio(2.0, 2.2, 1.5, 1.4), "poisson_ratio"),
        (lambda: calc.shear_modulus(1e7, 0.5), "poisson_ratio = 0.5"),
        (lambda: calc.restitution_from_heights(0.25, 0.3), "rebound_height"),
        (lambda: calc.static_friction(2.0), "sliding_angle"),
        (lambda: calc.moisture_wet_basis(9.0, 10.0), "mass_dry"),
        (lambda: calc.density_liquid_displacement(1e-2, 40e-6, 39e-6), "volume_after"),
    ],
)
def test_non_physical_values_named(call, msg):
    with pytest.raises(MeasurementError, match=msg):
        call()


def test_labels_name_the_row():
    with pytest.raises(MeasurementError, match="dims.csv line 3: width"):
        calc.equivalent_diameter([1.0, 1.0], [1.0, -2.0], [1.0, 1.0],
                                 labels=["dims.csv line 2", "dims.csv line 3"])
