"""Factors and the coded <-> actual mapping.

A factor's coded -1 and +1 are its ``low`` and ``high`` in actual units; coded 0 is the
centre. ``low`` may be larger than ``high`` (seed 001 codes its powder friction that way:
-1 = 0.9, +1 = 0.82), the mapping stays linear.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import ConfigError, bad_value

__all__ = ["Factor", "FactorSpace", "parse_factor"]


@dataclass(frozen=True)
class Factor:
    """One design factor.

    >>> f = Factor("mu_s", 0.1, 0.6)
    >>> float(f.to_coded(0.35)), float(f.to_actual(1.0))
    (0.0, 0.6)
    """

    name: str
    low: float
    high: float
    unit: str = ""

    def __post_init__(self) -> None:
        if not self.name or not str(self.name).strip():
            raise bad_value("factor name", self.name, "a non-empty name")
        for field in ("low", "high"):
            value = getattr(self, field)
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise bad_value(f"{self.name}.{field}", value, "a finite number")
        if self.low == self.high:
            raise bad_value(
                f"{self.name}.high", self.high, f"a value different from low = {self.low}"
            )
        object.__setattr__(self, "low", float(self.low))
        object.__setattr__(self, "high", float(self.high))

    @property
    def centre(self) -> float:
        """Actual value at coded 0."""
        return (self.low + self.high) / 2.0

    @property
    def half_range(self) -> float:
        """Actual change per coded unit (negative when ``low > high``)."""
        return (self.high - self.low) / 2.0

    def to_coded(self, actual):
        """Actual value(s) -> coded value(s)."""
        return (np.asarray(actual, dtype=float) - self.centre) / self.half_range

    def to_actual(self, coded):
        """Coded value(s) -> actual value(s)."""
        return self.centre + np.asarray(coded, dtype=float) * self.half_range

    def to_dict(self) -> dict:
        return {"name": self.name, "low": self.low, "high": self.high, "unit": self.unit}


def parse_factor(text: str) -> Factor:
    """Parse ``NAME=LOW:HIGH`` or ``NAME=LOW:HIGH:UNIT``.

    >>> parse_factor("X2=0.1:0.6")
    Factor(name='X2', low=0.1, high=0.6, unit='')
    """
    name, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or len(parts) not in (2, 3):
        raise bad_value("--factor", text, "NAME=LOW:HIGH or NAME=LOW:HIGH:UNIT")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise bad_value("--factor", text, "numbers for LOW and HIGH") from None
    return Factor(name.strip(), low, high, parts[2] if len(parts) == 3 else "")


class FactorSpace(Sequence[Factor]):
    """An ordered set of factors with distinct names.

    >>> fs = FactorSpace([Factor("A", 0, 10), Factor("B", 1, 3)])
    >>> fs.to_coded([[5, 3]]).tolist()
    [[0.0, 1.0]]
    """

    def __init__(self, factors: Iterable[Factor]):
        self._factors = tuple(factors)
        if not self._factors:
            raise ConfigError("a design needs at least one factor")
        names = [f.name for f in self._factors]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ConfigError(f"factor names must be distinct; repeated: {', '.join(dup)}")

    @classmethod
    def from_ranges(cls, ranges: Mapping[str, tuple[float, float]]) -> FactorSpace:
        """Build from ``{name: (low, high)}``."""
        return cls(Factor(n, lo, hi) for n, (lo, hi) in ranges.items())

    def __getitem__(self, key):  # type: ignore[override]
        if isinstance(key, str):
            for f in self._factors:
                if f.name == key:
                    return f
            raise bad_value("factor", key, f"one of {', '.join(self.names)}")
        return self._factors[key]

    def __len__(self) -> int:
        return len(self._factors)

    def __iter__(self) -> Iterator[Factor]:
        return iter(self._factors)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FactorSpace) and self._factors == other._factors

    def __repr__(self) -> str:
        return f"FactorSpace({list(self._factors)!r})"

    @property
    def names(self) -> list[str]:
        return [f.name for f in self._factors]

    @property
    def centre(self) -> np.ndarray:
        return np.array([f.centre for f in self._factors])

    @property
    def half_range(self) -> np.ndarray:
        return np.array([f.half_range for f in self._factors])

    def to_coded(self, actual) -> np.ndarray:
        """(n, k) actual matrix -> coded matrix."""
        a = np.atleast_2d(np.asarray(actual, dtype=float))
        self._check_width(a)
        return (a - self.centre) / self.half_range

    def to_actual(self, coded) -> np.ndarray:
        """(n, k) coded matrix -> actual matrix."""
        c = np.atleast_2d(np.asarray(coded, dtype=float))
        self._check_width(c)
        return self.centre + c * self.half_range

    def _check_width(self, m: np.ndarray) -> None:
        if m.shape[1] != len(self):
            raise ConfigError(
                f"expected {len(self)} factor columns ({', '.join(self.names)}), got {m.shape[1]}"
            )

    def to_list(self) -> list[dict]:
        return [f.to_dict() for f in self._factors]

    @classmethod
    def from_list(cls, items: Iterable[Mapping]) -> FactorSpace:
        return cls(Factor(d["name"], d["low"], d["high"], d.get("unit", "")) for d in items)
