"""Particle size distributions, described in diameters, sampled as radii.

Users quote seed sizes as diameters ("d = 1.96 ± 0.12 mm"), so every distribution is set up
with diameters; the engine works with radii, so :meth:`sample_radii` returns radii. All
values are SI metres.

Each distribution is a frozen dataclass validated at construction and offers

* ``sample_radii(n, seed)`` -- ``n`` radii (m), deterministic for an int seed;
* ``min_radius`` / ``max_radius`` -- hard bounds the sampler can produce (the neighbour
  search sizes its cells and the time step its Rayleigh limit from these, so they are the
  truncation bounds, not sample extremes);
* ``mean_radius``, ``std_radius`` -- expected value and standard deviation of the radius;
* ``mean_volume`` -- expected sphere volume (m^3), so that a total mass can be turned into a
  particle count: ``n ≈ mass / (density * mean_volume)``.

The moments are analytic (truncated normal / truncated log-normal formulas) rather than
estimated from a sample, so they do not depend on a seed.

>>> d = NormalSize(mean_diameter=1.96e-3, std=0.12e-3)
>>> r = d.sample_radii(1000, seed=1)
>>> bool(r.min() >= d.min_radius and r.max() <= d.max_radius)
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from demcal.core.errors import bad_value
from demcal.core.rng import as_generator

__all__ = [
    "FixedSize",
    "LogNormalSize",
    "MeasuredSize",
    "NormalSize",
    "SizeDistribution",
]


@runtime_checkable
class SizeDistribution(Protocol):
    """What the particle factory needs from a size distribution."""

    def sample_radii(self, n: int, seed: int | np.random.Generator | None) -> np.ndarray: ...

    @property
    def min_radius(self) -> float: ...

    @property
    def max_radius(self) -> float: ...

    @property
    def mean_radius(self) -> float: ...

    @property
    def mean_volume(self) -> float: ...


# --------------------------------------------------------------------------------------------
# helpers


def _finite(field: str, value: object) -> float:
    # bool is an int subclass; True as a diameter is surely a mistake
    if isinstance(value, bool):
        raise bad_value(field, value, "a real number")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise bad_value(field, value, "a real number") from None
    if not math.isfinite(v):
        raise bad_value(field, value, "a finite number")
    return v


def _positive(field: str, value: object, unit: str = "m") -> float:
    v = _finite(field, value)
    if v <= 0.0:
        raise bad_value(field, value, f"{field.rsplit('.', 1)[-1]} > 0 {unit}".rstrip())
    return v


def _truncate_sigma(owner: str, value: object) -> float:
    field = f"{owner}.truncate_sigma"
    k = _finite(field, value)
    # Below ~0.05 the rejection sampler accepts < 4 % of its draws and the distribution is
    # practically fixed anyway; above 10 nothing is truncated in float64 terms.
    if not (0.05 <= k <= 10.0):
        raise bad_value(
            field, value, "0.05 <= truncate_sigma <= 10 (number of standard deviations)"
        )
    return k


def _check_n(n: object) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer):
        raise bad_value("n", n, "a whole number of particles >= 0")
    if n < 0:
        raise bad_value("n", n, "n >= 0")
    return int(n)


def _phi(x: float) -> float:
    """Standard normal cumulative distribution function."""
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def _pdf(x: float) -> float:
    return math.exp(-0.5 * x * x) / math.sqrt(2.0 * math.pi)


def _truncated_standard_normal(n: int, k: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` draws of Z ~ N(0, 1) conditioned on |Z| <= k, by rejection.

    Rejection (redraw what falls outside) is what EDEM and LAMMPS set-ups do for a truncated
    normal; unlike clipping it puts no spike of mass on the bounds. Draws come in batches
    sized from the acceptance rate, so the result is deterministic for a given generator
    state and ``n``.
    """
    out = np.empty(n, dtype=np.float64)
    accept = 2.0 * _phi(k) - 1.0
    filled = 0
    while filled < n:
        need = n - filled
        batch = int(need / accept * 1.05) + 16
        z = rng.standard_normal(batch)
        z = z[np.abs(z) <= k][:need]
        out[filled : filled + z.size] = z
        filled += z.size
    return out


def _truncated_normal_z2(k: float) -> float:
    """E[Z^2] for Z ~ N(0, 1) truncated to [-k, k]."""
    return 1.0 - 2.0 * k * _pdf(k) / (2.0 * _phi(k) - 1.0)


def _truncated_normal_mgf(t: float, k: float) -> float:
    """E[exp(t Z)] for Z ~ N(0, 1) truncated to [-k, k] (moments of a truncated log-normal)."""
    return math.exp(0.5 * t * t) * (_phi(k - t) - _phi(-k - t)) / (_phi(k) - _phi(-k))


_SPHERE = math.pi / 6.0  # volume of a sphere of diameter d is (pi / 6) d^3


# --------------------------------------------------------------------------------------------
# distributions


@dataclass(frozen=True)
class FixedSize:
    """Every particle has the same diameter (m).

    >>> FixedSize(2e-3).sample_radii(3, seed=0)
    array([0.001, 0.001, 0.001])
    """

    diameter: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "diameter", _positive("FixedSize.diameter", self.diameter))

    def sample_radii(self, n: int, seed: int | np.random.Generator | None = None) -> np.ndarray:
        """``n`` radii (m); ``seed`` is accepted for a uniform interface and unused."""
        return np.full(_check_n(n), 0.5 * self.diameter, dtype=np.float64)

    @property
    def min_radius(self) -> float:
        return 0.5 * self.diameter

    @property
    def max_radius(self) -> float:
        return 0.5 * self.diameter

    @property
    def mean_radius(self) -> float:
        return 0.5 * self.diameter

    @property
    def std_radius(self) -> float:
        return 0.0

    @property
    def mean_volume(self) -> float:
        return _SPHERE * self.diameter**3


@dataclass(frozen=True)
class NormalSize:
    """Normal distribution of diameters truncated at ± ``truncate_sigma`` standard deviations.

    ``mean_diameter`` and ``std`` are the parameters of the untruncated normal (m), as users
    and EDEM quote them; values outside ``mean ± k std`` are redrawn (rejection), so the
    truncation bounds are hard. ``std = 0`` gives a fixed size. The lower bound must stay
    positive: ``mean_diameter - truncate_sigma * std > 0``.

    >>> d = NormalSize(mean_diameter=1.96e-3, std=0.12e-3)
    >>> round(d.min_radius * 1e3, 3), round(d.max_radius * 1e3, 3)
    (0.8, 1.16)
    """

    mean_diameter: float
    std: float
    truncate_sigma: float = 3.0

    def __post_init__(self) -> None:
        mean = _positive("NormalSize.mean_diameter", self.mean_diameter)
        std = _finite("NormalSize.std", self.std)
        if std < 0.0:
            raise bad_value("NormalSize.std", self.std, "std >= 0 m")
        k = _truncate_sigma("NormalSize", self.truncate_sigma)
        if mean - k * std <= 0.0:
            raise bad_value(
                "NormalSize.std",
                self.std,
                f"mean_diameter - truncate_sigma * std > 0, i.e. std < {mean / k:.6g} m for "
                f"mean_diameter = {mean:.6g} m and truncate_sigma = {k:g} (diameters must stay "
                "positive; lower truncate_sigma or use LogNormalSize for a wide spread)",
            )
        object.__setattr__(self, "mean_diameter", mean)
        object.__setattr__(self, "std", std)
        object.__setattr__(self, "truncate_sigma", k)

    def sample_radii(self, n: int, seed: int | np.random.Generator | None = None) -> np.ndarray:
        """``n`` radii (m) drawn from the truncated normal; deterministic for an int ``seed``."""
        n = _check_n(n)
        if self.std == 0.0:
            return np.full(n, 0.5 * self.mean_diameter, dtype=np.float64)
        z = _truncated_standard_normal(n, self.truncate_sigma, as_generator(seed))
        r = 0.5 * (self.mean_diameter + self.std * z)
        # |z| <= k already bounds r; the clip only absorbs a possible last-ulp rounding
        # difference so that min_radius <= r <= max_radius holds exactly.
        return np.clip(r, self.min_radius, self.max_radius)

    @property
    def min_radius(self) -> float:
        return 0.5 * (self.mean_diameter - self.truncate_sigma * self.std)

    @property
    def max_radius(self) -> float:
        return 0.5 * (self.mean_diameter + self.truncate_sigma * self.std)

    @property
    def mean_radius(self) -> float:
        # symmetric truncation leaves the mean where it was
        return 0.5 * self.mean_diameter

    @property
    def std_radius(self) -> float:
        return 0.5 * self.std * math.sqrt(_truncated_normal_z2(self.truncate_sigma))

    @property
    def mean_volume(self) -> float:
        # E[(mu + s Z)^3] = mu^3 + 3 mu s^2 E[Z^2]; odd moments of the symmetric Z vanish
        mu, s = self.mean_diameter, self.std
        return _SPHERE * (mu**3 + 3.0 * mu * s * s * _truncated_normal_z2(self.truncate_sigma))


@dataclass(frozen=True)
class LogNormalSize:
    """Log-normal distribution of diameters, truncated in log space.

    ``ln d ~ N(ln median_diameter, ln geometric_std)``, redrawn outside ± ``truncate_sigma``
    standard deviations of ``ln d``; the diameters therefore lie in
    ``[median / gsd^k, median * gsd^k]``. ``geometric_std`` is the multiplicative standard
    deviation (e.g. 1.06 for about ± 6 %); 1 gives a fixed size.

    >>> d = LogNormalSize(median_diameter=2e-3, geometric_std=1.1, truncate_sigma=2.0)
    >>> round(d.max_radius / d.min_radius, 4)   # gsd ** (2 k)
    1.4641
    """

    median_diameter: float
    geometric_std: float
    truncate_sigma: float = 3.0

    def __post_init__(self) -> None:
        med = _positive("LogNormalSize.median_diameter", self.median_diameter)
        gsd = _finite("LogNormalSize.geometric_std", self.geometric_std)
        if gsd < 1.0:
            raise bad_value(
                "LogNormalSize.geometric_std",
                self.geometric_std,
                "geometric_std >= 1 (a multiplicative factor exp(sd of ln d); "
                f"an sd of ln d of {gsd:g} is geometric_std = {math.exp(max(gsd, 0.0)):.6g})",
            )
        k = _truncate_sigma("LogNormalSize", self.truncate_sigma)
        object.__setattr__(self, "median_diameter", med)
        object.__setattr__(self, "geometric_std", gsd)
        object.__setattr__(self, "truncate_sigma", k)

    @property
    def _sigma(self) -> float:
        return math.log(self.geometric_std)

    def sample_radii(self, n: int, seed: int | np.random.Generator | None = None) -> np.ndarray:
        """``n`` radii (m) drawn from the truncated log-normal; deterministic for an int seed."""
        n = _check_n(n)
        if self.geometric_std == 1.0:
            return np.full(n, 0.5 * self.median_diameter, dtype=np.float64)
        z = _truncated_standard_normal(n, self.truncate_sigma, as_generator(seed))
        r = 0.5 * self.median_diameter * np.exp(self._sigma * z)
        # vectorised exp may round differently from math.exp in the last ulp
        return np.clip(r, self.min_radius, self.max_radius)

    @property
    def min_radius(self) -> float:
        return 0.5 * self.median_diameter * math.exp(-self.truncate_sigma * self._sigma)

    @property
    def max_radius(self) -> float:
        return 0.5 * self.median_diameter * math.exp(self.truncate_sigma * self._sigma)

    def _moment(self, m: float) -> float:
        """E[d^m] of the truncated log-normal."""
        return self.median_diameter**m * _truncated_normal_mgf(m * self._sigma, self.truncate_sigma)

    @property
    def mean_radius(self) -> float:
        return 0.5 * self._moment(1.0)

    @property
    def std_radius(self) -> float:
        var = self._moment(2.0) - self._moment(1.0) ** 2
        return 0.5 * math.sqrt(max(var, 0.0))

    @property
    def mean_volume(self) -> float:
        return _SPHERE * self._moment(3.0)


@dataclass(frozen=True)
class MeasuredSize:
    """Diameters drawn with replacement from a list of measured diameters (m).

    The list is kept as a tuple so the distribution stays hashable and immutable.

    >>> d = MeasuredSize([1.9e-3, 2.0e-3, 2.1e-3])
    >>> round(d.mean_radius * 1e3, 6)
    1.0
    """

    diameters: Sequence[float]

    def __post_init__(self) -> None:
        values = self.diameters
        if isinstance(values, str | bytes) or not hasattr(values, "__len__"):
            raise bad_value("MeasuredSize.diameters", values, "a non-empty list of diameters (m)")
        if len(values) == 0:
            raise bad_value("MeasuredSize.diameters", values, "at least one measured diameter (m)")
        checked = tuple(_positive(f"MeasuredSize.diameters[{i}]", v) for i, v in enumerate(values))
        object.__setattr__(self, "diameters", checked)

    def sample_radii(self, n: int, seed: int | np.random.Generator | None = None) -> np.ndarray:
        """``n`` radii (m) drawn uniformly with replacement; deterministic for an int seed."""
        n = _check_n(n)
        d = np.asarray(self.diameters, dtype=np.float64)
        idx = as_generator(seed).integers(0, d.size, size=n)
        return 0.5 * d[idx]

    @property
    def min_radius(self) -> float:
        return 0.5 * min(self.diameters)

    @property
    def max_radius(self) -> float:
        return 0.5 * max(self.diameters)

    @property
    def mean_radius(self) -> float:
        return 0.5 * float(np.mean(self.diameters))

    @property
    def std_radius(self) -> float:
        # population sd: sampling with replacement draws from exactly this empirical law
        return 0.5 * float(np.std(self.diameters))

    @property
    def mean_volume(self) -> float:
        return _SPHERE * float(np.mean(np.asarray(self.diameters) ** 3))
