"""fit_flank / repose_from_profiles against lines of known angle."""

import math

import numpy as np
import pytest

from demcal.core.errors import MeasurementError
from demcal.measurements.repose import MIN_POINTS, fit_flank, repose_from_profiles


def _cone(angle_deg, n=300, height=50.0, toe=40.0, cap=4.0):
    """A pile flank with a flat toe apron and a rounded cap that the exclusions must remove."""
    t = math.tan(math.radians(angle_deg))
    x = np.linspace(0.0, height / t + toe, n)
    z = np.clip(height - t * x, 0.0, None)
    z = np.minimum(z, height - cap + cap * np.exp(-x / 2))  # blunt top
    return x, z


@pytest.mark.parametrize("angle", [15.0, 27.5, 33.0, 45.0])
def test_exact_line_recovered(angle):
    x = np.linspace(0, 20, 60)
    fit = fit_flank(x, 20 - math.tan(math.radians(angle)) * x, exclude_top=0, exclude_toe=0)
    assert fit.angle_deg == pytest.approx(angle, abs=1e-9)
    assert fit.residual_rms < 1e-9
    assert fit.n_points == 60


@pytest.mark.parametrize("angle", [20.0, 35.0])
def test_toe_and_top_excluded(angle):
    x, z = _cone(angle)
    naive = fit_flank(x, z, exclude_top=0, exclude_toe=0).angle_deg
    fit = fit_flank(x, z, exclude_top=0.15, exclude_toe=0.1)
    # exclusions remove the apron and the cap, so the flank itself is fitted exactly
    assert abs(naive - angle) > 1.0
    assert fit.angle_deg == pytest.approx(angle, abs=0.05)
    assert fit.slope < 0
    assert fit.z_range[0] >= 0.1 * (z.max() - z.min()) - 1e-9


def test_sign_of_x_ignored_and_units_free():
    x, z = _cone(30)
    a = fit_flank(x, z).angle_deg
    assert fit_flank(-x, z).angle_deg == pytest.approx(a, abs=1e-12)
    assert fit_flank(x * 1e-3, z * 1e-3).angle_deg == pytest.approx(a, abs=1e-9)


def test_robust_resists_outliers(rng):
    x = np.linspace(0, 40, 300)
    z = 40 - math.tan(math.radians(32)) * x + rng.normal(0, 0.2, x.size)
    z[::15] += 6.0  # stray grains sitting on the flank
    ols = fit_flank(x, z, exclude_top=0, exclude_toe=0)
    rob = fit_flank(x, z, exclude_top=0, exclude_toe=0, robust=True)
    # tolerance: 0.3 deg is 1/3 of the distortion outliers give OLS here
    assert abs(rob.angle_deg - 32) < 0.3
    assert abs(rob.angle_deg - 32) < abs(ols.angle_deg - 32)


def test_both_flanks():
    x, z = _cone(30)
    xr, zr = _cone(34)
    r = repose_from_profiles((-x, z), np.column_stack([xr, zr]), exclude_top=0.15)
    assert r.left_deg == pytest.approx(30, abs=0.05)
    assert r.right_deg == pytest.approx(34, abs=0.05)
    assert r.angle_deg == pytest.approx(32, abs=0.05)
    assert set(r.to_dict()) >= {"left_deg", "right_deg", "angle_deg"}


def test_too_few_points():
    with pytest.raises(MeasurementError, match=f"at least {MIN_POINTS}"):
        fit_flank([0, 1, 2], [3, 2, 1])
    x = np.linspace(0, 1, 8)
    with pytest.raises(MeasurementError, match="left after excluding"):
        fit_flank(x, 1 - x, exclude_top=0.45, exclude_toe=0.45)


@pytest.mark.parametrize(
    "kw, msg",
    [({"exclude_top": -0.1}, "exclude_top"), ({"exclude_toe": 1.0}, "exclude_toe"),
     ({"exclude_top": 0.5, "exclude_toe": 0.5}, "leaves no part")],
)
def test_bad_fractions(kw, msg):
    x = np.linspace(0, 1, 20)
    with pytest.raises(MeasurementError, match=msg):
        fit_flank(x, 1 - x, **kw)


def test_bad_shapes_and_flat():
    with pytest.raises(MeasurementError, match="x has 3 points but z has 2"):
        fit_flank([1, 2, 3], [1, 2])
    with pytest.raises(MeasurementError, match="flat"):
        fit_flank(np.arange(10.0), np.ones(10))
    with pytest.raises(MeasurementError, match="right flank"):
        repose_from_profiles((np.arange(10.0), 10 - np.arange(10.0)), ([1, 2], [1, 2]))
