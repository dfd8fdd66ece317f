"""Monte-Carlo statistics with intervals: coverage checked on distributions with known answers."""

import math

import numpy as np
import pytest

from omni_analysis.studies.statistics import (
    draws_for_precision,
    quantile_estimate,
    worst_estimate,
)


@pytest.mark.parametrize(("q", "truth"), [(50.0, math.log(2.0)), (95.0, math.log(20.0))])
def test_the_bootstrap_interval_covers_the_true_quantile_about_95_percent_of_the_time(q, truth):
    """200 samples of 200 exponential draws: the interval holds the true quantile in about
    95 % of them (a binomial 99 % band around 0.95 for 200 trials: 0.91-0.99, widened for
    the percentile bootstrap's known small undercoverage at the tail)."""
    rng = np.random.default_rng(7)
    hits = [
        (e := quantile_estimate(rng.exponential(size=200), q, resamples=500, seed=k)).low
        <= truth
        <= e.high
        for k in range(200)
    ]
    assert 0.88 <= np.mean(hits) <= 0.99


def test_an_estimate_says_its_value_interval_and_draws():
    x = np.random.default_rng(0).normal(size=64)
    e = quantile_estimate(x, 95)
    assert e.value == np.percentile(x, 95) and e.low <= e.value <= e.high and e.draws == 64
    expected = {"value": e.value, "ci95": [e.low, e.high], "draws": 64, "statistic": "p95"}
    assert e.summary() == expected
    assert quantile_estimate(x, 50).statistic == "median"
    assert quantile_estimate(x, 95) == e  # the resampling is seeded: reproducible
    same = quantile_estimate(np.full(5, 2.0), 95)
    assert (same.value, same.low, same.high) == (2.0, 2.0, 2.0)


def test_the_worst_of_n_draws_exceeds_the_stated_percentile_with_95_percent_confidence():
    """The claim checked by simulation: over 4000 repeats of 64 uniform draws, the largest
    exceeds the stated quantile in 95 % of them."""
    _, level = worst_estimate(np.arange(64.0))
    assert level == pytest.approx(100 * 0.05 ** (1 / 64))
    maxima = np.random.default_rng(3).uniform(size=(4000, 64)).max(axis=1)
    assert np.mean(maxima > level / 100) == pytest.approx(0.95, abs=0.012)


def test_the_draws_for_a_five_percent_interval_give_one_near_five_percent():
    rng = np.random.default_rng(11)
    pilot = quantile_estimate(rng.exponential(size=100), 95)
    n = draws_for_precision(pilot, 0.05)
    assert n > 100
    half = [
        0.5 * (e.high - e.low) / e.value
        for e in (quantile_estimate(rng.exponential(size=n), 95, seed=k) for k in range(5))
    ]
    assert 0.03 <= float(np.mean(half)) <= 0.07


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: quantile_estimate([1.0], 95), "at least 2 draws"),
        (lambda: quantile_estimate([1.0, float("nan")], 95), "must be finite"),
        (lambda: quantile_estimate([1.0, 2.0], 100), "q must be a percentile"),
        (lambda: quantile_estimate([1.0, 2.0], 95, resamples=5), "resamples must be"),
        (lambda: draws_for_precision(worst_estimate([1.0, 2.0])[0]), "no interval"),
        (lambda: draws_for_precision(quantile_estimate([1.0, 2.0, 3.0]), 2.0), "relative"),
    ],
)
def test_bad_arguments_are_named(call, message):
    with pytest.raises(ValueError, match=message):
        call()
