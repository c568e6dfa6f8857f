"""Size distributions: determinism, hard bounds, moments against theory, bad input.

Statistical tolerances: with n = 100 000 draws the standard error of the sample mean is
sd / sqrt(n) and that of the sample standard deviation is sd * sqrt((kurtosis - 1) / (4 n))
(kurtosis estimated from the same sample). Every comparison allows 5 standard errors; the
seeds are fixed, so the tests are deterministic, and 5 SE would be exceeded by chance only
with probability ~6e-7 for a fresh seed. The analytic moments themselves are checked
against scipy (truncnorm, numerical quadrature), an independent implementation.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, stats

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.particles import (
    FixedSize,
    LogNormalSize,
    MeasuredSize,
    NormalSize,
    SizeDistribution,
)

N = 100_000
K_SE = 5.0

RAPESEED = NormalSize(mean_diameter=1.96e-3, std=0.12e-3)
EXAMPLES = [
    FixedSize(2.0e-3),
    RAPESEED,
    NormalSize(mean_diameter=5e-3, std=1e-3, truncate_sigma=1.5),
    LogNormalSize(median_diameter=2e-3, geometric_std=1.06),
    LogNormalSize(median_diameter=4e-3, geometric_std=1.5, truncate_sigma=2.0),
    MeasuredSize([1.8e-3, 1.9e-3, 1.95e-3, 2.0e-3, 2.2e-3]),
]
IDS = ["fixed", "rapeseed", "wide-normal", "lognormal", "wide-lognormal", "measured"]


def _check_moments(dist, r):
    """Sample mean and sd of radii within K_SE standard errors of the analytic values."""
    sd = dist.std_radius
    assert r.mean() == pytest.approx(dist.mean_radius, abs=K_SE * sd / math.sqrt(r.size), rel=1e-12)
    if sd > 0:
        kurt = stats.kurtosis(r, fisher=False)
        se_sd = sd * math.sqrt((kurt - 1.0) / (4.0 * r.size))
        assert r.std() == pytest.approx(sd, abs=K_SE * se_sd)
    v = math.pi / 6.0 * (2.0 * r) ** 3
    # rel=1e-12 absorbs summation rounding when the spread (and so the SE) is zero
    se_v = v.std() / math.sqrt(r.size)
    assert v.mean() == pytest.approx(dist.mean_volume, abs=K_SE * se_v, rel=1e-12)


@pytest.mark.parametrize("dist", EXAMPLES, ids=IDS)
def test_deterministic_for_a_seed(dist):
    a = dist.sample_radii(1000, seed=7)
    b = dist.sample_radii(1000, seed=7)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (1000,) and a.dtype == np.float64
    # a Generator is accepted and advances its state
    g = np.random.default_rng(7)
    np.testing.assert_array_equal(dist.sample_radii(1000, g), a)
    if dist.std_radius > 0:
        assert not np.array_equal(dist.sample_radii(1000, seed=8), a)
        assert not np.array_equal(dist.sample_radii(1000, g), a)


@pytest.mark.parametrize("dist", EXAMPLES, ids=IDS)
def test_bounds_and_moments(dist):
    r = dist.sample_radii(N, seed=2024)
    assert r.min() >= dist.min_radius
    assert r.max() <= dist.max_radius
    assert dist.min_radius <= dist.mean_radius <= dist.max_radius
    _check_moments(dist, r)


@pytest.mark.parametrize("dist", EXAMPLES, ids=IDS)
def test_satisfies_protocol_and_is_frozen(dist):
    assert isinstance(dist, SizeDistribution)
    field = dataclasses.fields(dist)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(dist, field, 1.0)
    assert dist.sample_radii(0, seed=1).shape == (0,)


def test_rapeseed_bounds_match_the_shared_set_up():
    # d = 1.96 +- 0.12 mm truncated at 3 sd lies in [1.60, 2.32] mm
    assert RAPESEED.min_radius == pytest.approx(0.80e-3, rel=1e-12)
    assert RAPESEED.max_radius == pytest.approx(1.16e-3, rel=1e-12)


def test_normal_is_truncated_by_rejection_not_clipping():
    # With k = 0.5 a clipping sampler would put ~62 % of the draws exactly on the bounds.
    d = NormalSize(mean_diameter=2e-3, std=0.2e-3, truncate_sigma=0.5)
    r = d.sample_radii(N, seed=3)
    at_bounds = np.count_nonzero((r == d.min_radius) | (r == d.max_radius))
    assert at_bounds <= 2
    # and the sample fills the interval: extremes within 0.1 % of its width of the bounds
    width = d.max_radius - d.min_radius
    assert r.min() - d.min_radius < 1e-3 * width
    assert d.max_radius - r.max() < 1e-3 * width
    # whole shape against scipy's truncated normal (radius = diameter / 2)
    ref = stats.truncnorm(-0.5, 0.5, loc=1e-3, scale=0.1e-3)
    assert stats.kstest(r, ref.cdf).pvalue > 1e-3


def test_normal_moments_agree_with_scipy():
    for k in (0.5, 1.5, 3.0):
        d = NormalSize(mean_diameter=2e-3, std=0.3e-3, truncate_sigma=k)
        ref = stats.truncnorm(-k, k, loc=1e-3, scale=0.15e-3)
        assert d.mean_radius == pytest.approx(ref.mean(), rel=1e-12)
        assert d.std_radius == pytest.approx(ref.std(), rel=1e-9)
        assert d.mean_volume == pytest.approx(4.0 / 3.0 * math.pi * ref.moment(3), rel=1e-9)


def test_lognormal_moments_agree_with_quadrature():
    d = LogNormalSize(median_diameter=3e-3, geometric_std=1.4, truncate_sigma=2.0)
    s, k = math.log(1.4), 2.0
    norm = stats.norm.cdf(k) - stats.norm.cdf(-k)

    def moment(m):
        f = lambda z: (1.5e-3 * math.exp(s * z)) ** m * stats.norm.pdf(z)  # noqa: E731
        return integrate.quad(f, -k, k, epsabs=0, epsrel=1e-12)[0] / norm

    assert d.mean_radius == pytest.approx(moment(1), rel=1e-9)
    assert d.std_radius == pytest.approx(math.sqrt(moment(2) - moment(1) ** 2), rel=1e-7)
    assert d.mean_volume == pytest.approx(4.0 / 3.0 * math.pi * moment(3), rel=1e-9)
    assert d.min_radius == pytest.approx(1.5e-3 / 1.4**2, rel=1e-12)
    assert d.max_radius == pytest.approx(1.5e-3 * 1.4**2, rel=1e-12)


def test_lognormal_is_normal_in_log_space():
    d = LogNormalSize(median_diameter=2e-3, geometric_std=1.2, truncate_sigma=1.0)
    z = np.log(2.0 * d.sample_radii(N, seed=11) / 2e-3) / math.log(1.2)
    assert np.abs(z).max() <= 1.0 + 1e-12
    assert stats.kstest(z, stats.truncnorm(-1.0, 1.0).cdf).pvalue > 1e-3
    # the median is the median
    assert np.median(2.0 * d.sample_radii(N, seed=12)) == pytest.approx(2e-3, rel=2e-3)


def test_measured_draws_only_listed_values_uniformly():
    values = [1.8e-3, 1.9e-3, 2.0e-3, 2.0e-3]  # a repeated value counts twice
    d = MeasuredSize(values)
    r = d.sample_radii(N, seed=5)
    uniq, counts = np.unique(2.0 * r, return_counts=True)
    np.testing.assert_allclose(uniq, [1.8e-3, 1.9e-3, 2.0e-3], rtol=1e-15)
    expected = np.array([0.25, 0.25, 0.5]) * N
    # binomial sd of each count is sqrt(N p (1 - p)) < 160; allow 5 of them
    np.testing.assert_allclose(counts, expected, atol=K_SE * 160)
    assert d.diameters == tuple(values)
    assert d.std_radius == pytest.approx(0.5 * np.std(values))
    # a numpy array is accepted and stored as a tuple
    assert MeasuredSize(np.array(values)).diameters == d.diameters


def test_zero_spread_is_fixed():
    for d in (NormalSize(2e-3, 0.0), LogNormalSize(2e-3, 1.0)):
        np.testing.assert_array_equal(d.sample_radii(5, seed=0), np.full(5, 1e-3))
        assert d.min_radius == d.max_radius == pytest.approx(1e-3)
        assert d.std_radius == 0.0
        assert d.mean_volume == pytest.approx(math.pi / 6 * 8e-9)


def test_facade_exports():
    assert dc.NormalSize is NormalSize
    assert dc.MeasuredSize is MeasuredSize


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: FixedSize(-1e-3), "FixedSize.diameter"),
        (lambda: FixedSize(0.0), "FixedSize.diameter"),
        (lambda: FixedSize(float("nan")), "FixedSize.diameter"),
        (lambda: FixedSize("2 mm"), "FixedSize.diameter"),
        (lambda: NormalSize(-2e-3, 1e-4), "NormalSize.mean_diameter"),
        (lambda: NormalSize(2e-3, -1e-4), "NormalSize.std"),
        (lambda: NormalSize(2e-3, 1e-3), "NormalSize.std"),  # 2 - 3*1 < 0
        (lambda: NormalSize(2e-3, 1e-4, truncate_sigma=0.0), "NormalSize.truncate_sigma"),
        (lambda: NormalSize(2e-3, 1e-4, truncate_sigma=math.inf), "NormalSize.truncate_sigma"),
        (lambda: LogNormalSize(0.0, 1.1), "LogNormalSize.median_diameter"),
        (lambda: LogNormalSize(2e-3, 0.06), "LogNormalSize.geometric_std"),
        (lambda: LogNormalSize(2e-3, 1.1, truncate_sigma=-1), "LogNormalSize.truncate_sigma"),
        (lambda: MeasuredSize([]), "MeasuredSize.diameters"),
        (lambda: MeasuredSize(2e-3), "MeasuredSize.diameters"),
        (lambda: MeasuredSize([2e-3, -1e-3]), r"MeasuredSize.diameters\[1\]"),
        (lambda: MeasuredSize([2e-3, "x"]), r"MeasuredSize.diameters\[1\]"),
    ],
)
def test_bad_input_names_field_value_and_range(make, field):
    with pytest.raises(ConfigError, match=field) as info:
        make()
    assert "is not allowed: expected" in str(info.value)


def test_lognormal_error_suggests_the_multiplicative_form():
    with pytest.raises(ConfigError, match=r"geometric_std = 1\.06"):
        LogNormalSize(2e-3, 0.06)


def test_normal_error_gives_the_largest_allowed_std():
    with pytest.raises(ConfigError, match=r"std < 0\.000666667 m"):
        NormalSize(2e-3, 1e-3)


@pytest.mark.parametrize("n", [-1, 2.5, "10", True])
def test_bad_sample_count(n):
    with pytest.raises(ConfigError, match="n = "):
        RAPESEED.sample_radii(n, seed=0)
