"""summarize: mean, SD, t-interval and normality test against scipy/hand values."""

import math

import numpy as np
import pytest
from scipy import stats

from demcal.core.errors import MeasurementError
from demcal.measurements.stats import histogram, summarize


def test_summary_matches_textbook(rng):
    x = rng.normal(2.0, 0.3, 40)
    s = summarize(x, name="length", unit="m")
    assert s.n == 40 and s.mean == pytest.approx(x.mean())
    assert s.sd == pytest.approx(x.std(ddof=1))
    lo, hi = stats.t.interval(0.95, 39, loc=x.mean(), scale=stats.sem(x))
    assert (s.ci_low, s.ci_high) == (pytest.approx(lo), pytest.approx(hi))
    assert s.looks_normal() is True
    assert s.sem == pytest.approx(stats.sem(x))


def test_non_normal_detected(rng):
    x = rng.exponential(1.0, 200)
    assert summarize(x).looks_normal() is False


def test_single_value_has_no_spread():
    s = summarize([1.082])
    assert s.sd is None and s.ci_low is None and s.normality_p is None
    assert "sd" not in s.to_dict()


def test_bad_values():
    with pytest.raises(MeasurementError, match="no values"):
        summarize([], name="density")
    with pytest.raises(MeasurementError, match="finite"):
        summarize([1.0, math.nan])


def test_histogram_counts_everything(rng):
    x = rng.normal(size=100)
    counts, edges = histogram(x, bins=10)
    assert counts.sum() == 100 and edges.size == 11
    assert np.all(np.diff(edges) > 0)
