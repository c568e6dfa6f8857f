"""Summary statistics of repeated measurements: mean, SD, n, 95 % CI, normality, histogram.

The confidence interval of the mean uses Student's t with n - 1 degrees of freedom; the
normality test is Shapiro-Wilk (3 <= n <= 5000), as the papers' "normally distributed"
statements are usually checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import MeasurementError

__all__ = ["Summary", "summarize", "histogram"]


@dataclass(frozen=True)
class Summary:
    """Statistics of one measured quantity (SI ``unit``).

    ``sd``, ``ci_low``/``ci_high`` are None for a single value; ``normality_p`` is the
    Shapiro-Wilk p-value (None when n < 3 or all values are equal).
    """

    name: str
    unit: str
    n: int
    mean: float
    sd: float | None
    ci_low: float | None
    ci_high: float | None
    confidence: float = 0.95
    normality_p: float | None = None
    minimum: float = math.nan
    maximum: float = math.nan

    @property
    def sem(self) -> float | None:
        """Standard error of the mean."""
        return None if self.sd is None else self.sd / math.sqrt(self.n)

    def looks_normal(self, alpha: float = 0.05) -> bool | None:
        """True when Shapiro-Wilk does not reject normality at ``alpha``."""
        return None if self.normality_p is None else self.normality_p >= alpha

    def to_dict(self) -> dict:
        d = {"name": self.name, "unit": self.unit, "n": self.n, "mean": self.mean}
        for k in ("sd", "ci_low", "ci_high", "normality_p"):
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        d["confidence"] = self.confidence
        d["min"], d["max"] = self.minimum, self.maximum
        return d


def summarize(values, *, name: str = "value", unit: str = "", confidence: float = 0.95) -> Summary:
    """Mean, sample SD (ddof=1), n, t-based CI of the mean and a normality test.

    >>> s = summarize([1.0, 2.0, 3.0], name="x", unit="m")
    >>> s.mean, s.sd, round(s.ci_high, 3)
    (2.0, 1.0, 4.484)
    """
    from scipy import stats

    v = np.asarray(values, dtype=float).ravel()
    if v.size == 0:
        raise MeasurementError(f"{name}: no values to summarise")
    if not np.all(np.isfinite(v)):
        raise MeasurementError(f"{name}: values must be finite, got {v[~np.isfinite(v)][:3]}")
    if not (0.0 < confidence < 1.0):
        raise MeasurementError(f"confidence = {confidence!r} is not allowed: expected 0 < c < 1")
    n = int(v.size)
    mean = float(v.mean())
    sd = ci_lo = ci_hi = p = None
    if n >= 2:
        sd = float(v.std(ddof=1))
        half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
        ci_lo, ci_hi = mean - half, mean + half
    if 3 <= n <= 5000 and np.ptp(v) > 0:
        p = float(stats.shapiro(v).pvalue)
    return Summary(
        name=name,
        unit=unit,
        n=n,
        mean=mean,
        sd=sd,
        ci_low=ci_lo,
        ci_high=ci_hi,
        confidence=confidence,
        normality_p=p,
        minimum=float(v.min()),
        maximum=float(v.max()),
    )


def histogram(values, *, bins: int | str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """Counts and bin edges (numpy's rules), for a size-distribution plot or table.

    >>> counts, edges = histogram([1, 2, 2, 3], bins=3)
    >>> counts.tolist()
    [1, 2, 1]
    """
    v = np.asarray(values, dtype=float).ravel()
    if v.size == 0:
        raise MeasurementError("histogram: no values")
    return np.histogram(v, bins=bins)
