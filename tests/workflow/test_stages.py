"""Stage helpers: how sharp a confirmation mean is against its tolerance."""

import math

import pytest

from demcal.workflow.stages import _mean_interval, confirmation_sharpness


def test_mean_interval_is_the_student_t_half_width():
    # t(0.975, 3) = 3.1824: four replicates of sd 1 give a mean known to +-1.591
    ci, _ = _mean_interval(1.0, 4, 10.0)
    assert ci == pytest.approx(3.1824 / 2, rel=1e-4)


def test_replicates_for_tolerance_is_the_smallest_n_whose_interval_fits():
    # sd 5, tolerance 2: n 27 gives 2.0555 * 5 / sqrt(27) = 1.978, n 26 gives 2.0595 * 5 / sqrt(26) = 2.020
    assert _mean_interval(5.0, 2, 2.0)[1] == 27
    assert _mean_interval(5.0, 2, 0.01)[1] is None  # beyond 200 replicates
    assert math.isnan(_mean_interval(math.nan, 1, 2.0)[0]) and _mean_interval(math.nan, 1, 2.0)[1] is None


def test_sharpness_sentence_only_where_the_interval_is_wider_than_the_tolerance():
    # the alfalfa powder's quick confirmation: 48.89 +- 2.94 deg, n 2, against 41.69 deg +- 5 %
    ci, need = _mean_interval(2.94, 2, 0.05 * 41.69)
    r = {"ci95": ci, "n": 2, "target": 41.69, "replicates_for_tolerance": need}
    line = confirmation_sharpness("angle_silhouette_deg", r, 5.0, "deg")
    assert "mean of 2 replicates is known to ±26.4 deg (95 %)" in line and f"{need} replicates" in line
    assert confirmation_sharpness("a", {**r, "ci95": 1.0}, 5.0, "deg") is None
