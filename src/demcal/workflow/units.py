"""Quantities in a project file: a number in SI, or a string with a unit ("19 mm", "52 MPa").

A project file is written by people who read papers: ranges come in mm, MPa and degrees. A
value is accepted either as a bare number (already SI) or as ``"<number> <unit>"``; the unit
must belong to the quantity's dimension, so a pressure given in "mm" is an error naming the
allowed units instead of a silent factor of 10^9.

>>> to_si("19 mm", "length", "experiment.params.inner_diameter")
0.019
"""

from __future__ import annotations

import math
import re

from demcal.core.errors import bad_value

__all__ = ["DIMENSIONS", "parse_quantity", "to_si"]

#: unit -> factor to SI, per dimension; "" and "1" are the dimensionless spellings.
DIMENSIONS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "density": {"kg/m^3": 1.0, "kg/m3": 1.0, "g/cm^3": 1e3, "g/cm3": 1e3},
    "speed": {"m/s": 1.0, "mm/s": 1e-3, "cm/s": 1e-2},
    "time": {"s": 1.0, "ms": 1e-3},
    "mass": {"kg": 1.0, "g": 1e-3, "mg": 1e-6},
    "surface_energy": {"J/m^2": 1.0, "J/m2": 1.0, "mJ/m^2": 1e-3, "mJ/m2": 1e-3, "N/m": 1.0},
    "stiffness": {"N/m": 1.0, "kN/m": 1e3, "N/mm": 1e3},
    "damping_coefficient": {"N*s/m": 1.0, "Ns/m": 1.0, "kg/s": 1.0},
    "angle": {"deg": 1.0, "rad": 180.0 / math.pi},  # angles stay in degrees, as papers give them
    "percent": {"%": 1.0, "": 1.0},  # rates stay in percent, as the papers and ISO 7256-1 give them
    "dimensionless": {"": 1.0, "1": 1.0},
    "count": {"": 1.0},
}

_QTY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


def parse_quantity(value, dimension: str) -> float:
    """``value`` in SI; raises ValueError saying only what is allowed (the caller adds where).

    >>> parse_quantity("2 mm", "length")
    0.002
    """
    units = DIMENSIONS[dimension]
    allowed = ", ".join(repr(u) for u in units if u)
    how = f"a number or a string with one of the units {allowed}" if allowed else "a number"
    if isinstance(value, bool):
        raise ValueError(how)
    if isinstance(value, int | float):
        v = float(value)
        if not math.isfinite(v):
            raise ValueError("a finite number")
        return v
    if isinstance(value, str):
        m = _QTY.match(value)
        if m is None:
            raise ValueError(how)
        num, unit = float(m.group(1)), m.group(2)
        if unit not in units:
            raise ValueError(f"a {dimension} in one of the units {allowed}" if allowed
                             else f"a plain number ({dimension}, no unit)")
        return num * units[unit]
    raise ValueError(how)


def to_si(value, dimension: str, where: str) -> float:
    """``value`` (number or "number unit") converted to SI for ``dimension``.

    Raises ConfigError naming ``where`` (the dotted key path), the value and the allowed units.

    >>> to_si("52 MPa", "pressure", "materials.particle.youngs_modulus")
    52000000.0
    >>> to_si(0.35, "dimensionless", "x")
    0.35
    """
    try:
        return parse_quantity(value, dimension)
    except ValueError as exc:
        raise bad_value(where, value, str(exc)) from None
