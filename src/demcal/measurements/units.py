"""Units written by people (CSV headers ``length_mm``, CLI values ``250mm``) -> SI factors.

Only the boundary converts: everything past :func:`to_si` is in m, kg, m^3, Pa or rad.
"""

from __future__ import annotations

import math
import re

from demcal.core.errors import MeasurementError

#: dimension -> {unit spelling: factor to SI}
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6},
    "mass": {"kg": 1.0, "g": 1e-3, "mg": 1e-6},
    "volume": {"m3": 1.0, "l": 1e-3, "ml": 1e-6, "cm3": 1e-6, "mm3": 1e-9},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "stress": {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "gpa": 1e9},
    "force": {"n": 1.0, "mn": 1e-3, "kn": 1e3},
    "area": {"m2": 1.0, "cm2": 1e-4, "mm2": 1e-6},
    "fraction": {"pct": 1e-2, "percent": 1e-2, "frac": 1.0},
}

#: unit spelling -> dimension (spellings are unique across dimensions)
_DIMENSION_OF = {u: d for d, table in UNITS.items() for u in table}

SI_UNIT = {
    "length": "m",
    "mass": "kg",
    "volume": "m^3",
    "angle": "rad",
    "stress": "Pa",
    "force": "N",
    "area": "m^2",
    "fraction": "1",
}


def split_header(column: str) -> tuple[str, str | None]:
    """Split a CSV header into (quantity, unit); the unit is the last ``_`` part if known.

    >>> split_header("length_mm"), split_header("strain"), split_header("moisture_pct")
    (('length', 'mm'), ('strain', None), ('moisture', 'pct'))
    """
    name = column.strip().lower()
    base, sep, unit = name.rpartition("_")
    if sep and unit in _DIMENSION_OF:
        return base, unit
    return name, None


def dimension_of(unit: str) -> str:
    """The dimension a unit spelling measures, e.g. ``dimension_of("mm") == "length"``."""
    try:
        return _DIMENSION_OF[unit.lower()]
    except KeyError:
        raise MeasurementError(
            f"unit {unit!r} is not known: expected one of {sorted(_DIMENSION_OF)}"
        ) from None


def factor(unit: str, dimension: str) -> float:
    """SI factor of ``unit``, checking that it measures ``dimension``."""
    table = UNITS[dimension]
    u = unit.lower()
    if u not in table:
        raise MeasurementError(
            f"unit {unit!r} does not measure {dimension}: expected one of {sorted(table)}"
        )
    return table[u]


_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z0-9^]*)\s*$")


def parse_quantity(text: str, dimension: str, *, default_unit: str | None = None) -> float:
    """Parse ``"250mm"`` / ``"0.25 m"`` / ``"250"`` (with ``default_unit``) into SI.

    >>> parse_quantity("250mm", "length")
    0.25
    """
    m = _QUANTITY.match(str(text))
    if not m:
        raise MeasurementError(f"{text!r} is not a {dimension} like '250mm'")
    value, unit = float(m.group(1)), m.group(2).replace("^", "")
    if not unit:
        if default_unit is None:
            raise MeasurementError(f"{text!r} has no unit: write it like '250mm'")
        unit = default_unit
    return value * factor(unit, dimension)
