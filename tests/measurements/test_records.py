"""Typed single-observation records validate and derive like the calculators."""

import math

import pytest

from demcal.core.errors import MeasurementError
from demcal.measurements.records import DropTest, InclineTest, ReposeMeasurement, SeedDimensions


def test_records_derive():
    s = SeedDimensions(1.74e-3, 1.63e-3, 1.53e-3)
    assert s.equivalent_diameter == pytest.approx((1.74 * 1.63 * 1.53) ** (1 / 3) * 1e-3)
    assert s.volume == pytest.approx(math.pi / 6 * 1.74e-3 * 1.63e-3 * 1.53e-3)
    assert DropTest(0.25, 0.022, "seed").restitution == pytest.approx(0.297, abs=5e-4)
    assert InclineTest(math.atan(0.52), "seed").static_friction == pytest.approx(0.52)
    assert ReposeMeasurement(24.3, "right").side == "right"


@pytest.mark.parametrize(
    "make, msg",
    [
        (lambda: SeedDimensions(-1e-3, 1e-3, 1e-3), "length"),
        (lambda: DropTest(0.25, 0.3, "PLA"), "rebound_height"),
        (lambda: InclineTest(2.0, "PLA"), "sliding_angle"),
        (lambda: ReposeMeasurement(95.0), "angle_deg"),
        (lambda: ReposeMeasurement(30.0, "top"), "side"),
    ],
)
def test_records_reject_non_physical(make, msg):
    with pytest.raises(MeasurementError, match=msg):
        make()
