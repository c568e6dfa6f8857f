"""Typed records of single lab observations (SI units), validated on construction.

For tables of many seeds use :mod:`demcal.measurements.io`; these records are for code that
handles one observation at a time (and for the virtual experiments' reports).
"""

from __future__ import annotations

from dataclasses import dataclass

from demcal.measurements import calc

__all__ = ["SeedDimensions", "DropTest", "InclineTest", "ReposeMeasurement"]


@dataclass(frozen=True)
class SeedDimensions:
    """Triaxial dimensions of one seed, m (length >= width >= thickness is not required).

    >>> round(SeedDimensions(1.74e-3, 1.63e-3, 1.53e-3).sphericity, 3)
    0.937
    """

    length: float
    width: float
    thickness: float

    def __post_init__(self) -> None:
        calc.equivalent_diameter(self.length, self.width, self.thickness)  # validates > 0

    @property
    def equivalent_diameter(self) -> float:
        return calc.equivalent_diameter(self.length, self.width, self.thickness)

    @property
    def sphericity(self) -> float:
        return calc.sphericity(self.length, self.width, self.thickness)

    @property
    def volume(self) -> float:
        return calc.ellipsoid_volume(self.length, self.width, self.thickness)


@dataclass(frozen=True)
class DropTest:
    """One drop: release height and first rebound height (m) onto ``surface``.

    >>> round(DropTest(0.25, 0.056, "PLA").restitution, 3)
    0.473
    """

    drop_height: float
    rebound_height: float
    surface: str

    def __post_init__(self) -> None:
        calc.restitution_from_heights(self.drop_height, self.rebound_height)

    @property
    def restitution(self) -> float:
        return calc.restitution_from_heights(self.drop_height, self.rebound_height)


@dataclass(frozen=True)
class InclineTest:
    """One sliding-angle reading (rad) on ``surface``: mu_s = tan(angle)."""

    angle: float
    surface: str

    def __post_init__(self) -> None:
        calc.static_friction(self.angle)

    @property
    def static_friction(self) -> float:
        return calc.static_friction(self.angle)


@dataclass(frozen=True)
class ReposeMeasurement:
    """An angle of repose (deg) with its side ("left", "right", "mean"), method and source."""

    angle_deg: float
    side: str = "mean"
    method: str = "image"
    source: str = ""

    def __post_init__(self) -> None:
        from demcal.core.errors import MeasurementError

        if not (0.0 < float(self.angle_deg) < 90.0):
            raise MeasurementError(f"angle_deg = {self.angle_deg!r} is not allowed: expected "
                                   f"0 < angle_deg < 90")
        if self.side not in ("left", "right", "mean"):
            raise MeasurementError(f"side = {self.side!r} is not allowed: expected 'left', "
                                   f"'right' or 'mean'")
