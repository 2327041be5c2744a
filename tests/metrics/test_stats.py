"""The statistics the reaching claims rest on, on data whose answers are known."""

import math

import numpy as np
import pytest

from devstages.metrics.stats import (bootstrap_ci, geometric_mean, paired_compare,
                                     proportion_ci, sign_test_p)


def test_sign_test_matches_the_binomial_tail():
    # P(X >= 15 | n = 20, p = 1/2) = sum_{k=15}^{20} C(20, k) / 2^20
    exact = sum(math.comb(20, k) for k in range(15, 21)) / 2 ** 20
    assert sign_test_p(15, 5) == pytest.approx(exact, rel=1e-12)
    assert sign_test_p(10, 10) > 0.5
    assert sign_test_p(0, 0) == 1.0
    assert sign_test_p(20, 0) == pytest.approx(2.0 ** -20)
    assert sign_test_p(5, 15) > 0.99  # one-sided: losing is no evidence of winning


def test_paired_compare_counts_wins_losses_ties_and_knows_the_direction():
    a = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    b = np.array([2.0, 3.0, 3.0, 5.0, 4.0])  # A lower in 3, tie in 1, higher in 1
    c = paired_compare(a, b, lower_is_better=True)
    assert (c.wins, c.losses, c.ties, c.n) == (3, 1, 1, 5)
    assert c.win_rate == pytest.approx(0.75)
    assert c.p_value == pytest.approx(sign_test_p(3, 1))
    flipped = paired_compare(a, b, lower_is_better=False)
    assert (flipped.wins, flipped.losses) == (1, 3)
    assert c.median_a == 3.0 and c.mean_b == pytest.approx(3.4)
    assert c.ratio_kind == "ratio" and c.median_ratio == pytest.approx(np.median(a / b))


def test_paired_compare_is_paired_a_shift_hidden_by_spread_is_found():
    rng = np.random.default_rng(1)
    spread = rng.lognormal(0.0, 2.0, 40)  # movement-to-movement spread >> the effect
    a, b = spread * 0.9, spread  # A is 10 % lower on every movement
    c = paired_compare(a, b)
    assert c.wins == 40 and c.p_value < 1e-9
    assert c.median_ratio == pytest.approx(0.9)
    assert c.ratio_ci[0] == pytest.approx(0.9) and c.ratio_ci[1] == pytest.approx(0.9)
    # unpaired, the two means are not even in the right order half the time; paired it is exact
    noise = paired_compare(spread, spread[::-1])
    assert 0.2 < noise.win_rate < 0.8 and noise.p_value > 0.05


def test_paired_compare_uses_differences_when_values_are_not_positive():
    c = paired_compare([-1.0, 0.0, 1.0], [0.0, 1.0, 2.0])
    assert c.ratio_kind == "difference" and c.median_ratio == pytest.approx(-1.0)
    with pytest.raises(ValueError):
        paired_compare([1.0, 2.0], [1.0])


def test_bootstrap_interval_covers_the_mean_and_narrows_with_n():
    rng = np.random.default_rng(0)
    small = rng.normal(5.0, 1.0, 20)
    large = rng.normal(5.0, 1.0, 500)
    lo_s, hi_s = bootstrap_ci(small, np.mean, rng=np.random.default_rng(2), resamples=1000)
    lo_l, hi_l = bootstrap_ci(large, np.mean, rng=np.random.default_rng(2), resamples=1000)
    assert lo_s < 5.0 < hi_s and lo_l < 5.0 < hi_l
    assert (hi_l - lo_l) < 0.4 * (hi_s - lo_s)  # ~ 1/sqrt(n): sqrt(20/500) = 0.2
    # the vectorised form gives the same interval from the same resamples
    assert bootstrap_ci(small, lambda x: np.mean(x, axis=1), rng=np.random.default_rng(2),
                        resamples=1000, vectorized=True) == pytest.approx((lo_s, hi_s))
    # reproducible with the same generator seed
    assert bootstrap_ci(small, np.mean, rng=np.random.default_rng(2), resamples=1000) == \
        (lo_s, hi_s)


def test_proportion_interval_and_geometric_mean():
    lo, hi = proportion_ci(20, 20)
    assert hi == 1.0 and 0.8 < lo < 0.9  # Clopper-Pearson: 0.05^(1/20)... two-sided: 0.832
    assert geometric_mean([1.0, 100.0]) == pytest.approx(10.0)
