"""The seed-level and case-level bootstrap intervals on data with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from training.statistics import case_interval, per_seed_rates, seed_interval


def test_identical_seeds_give_a_point_and_cases_give_the_binomial_spread() -> None:
    scores = np.tile(np.array([1, 0, 1, 1, 0, 1, 1, 1, 0, 1] * 5, dtype=float), (3, 1))  # 70% on 50 cases
    seeds = seed_interval(scores)
    assert (seeds.mean, seeds.low, seeds.high) == pytest.approx((0.7, 0.7, 0.7))
    cases = case_interval(scores, reps=20_000)
    half = 1.96 * np.sqrt(0.7 * 0.3 / 50)  # the bootstrap of a mean of 50 Bernoullis ~ normal
    assert cases.low == pytest.approx(0.7 - half, abs=0.03)
    assert cases.high == pytest.approx(0.7 + half, abs=0.03)


def test_two_seeds_on_one_case_resample_to_the_exact_three_point_distribution() -> None:
    # Seeds score 0 and 1 on the only case: a resample of two runs has mean 0, 0.5 or 1 with
    # probabilities 1/4, 1/2, 1/4, so the 95% percentile interval is [0, 1] and the median 0.5.
    scores = np.array([[0.0], [1.0]])
    interval = seed_interval(scores, reps=40_000)
    assert (interval.mean, interval.low, interval.high) == (0.5, 0.0, 1.0)
    rng_free = seed_interval(scores, reps=40_000, confidence=0.4)  # the middle 40% is all 0.5
    assert (rng_free.low, rng_free.high) == (0.5, 0.5)


def test_per_seed_rates_and_bad_shapes() -> None:
    assert per_seed_rates([[1, 0], [1, 1]]) == [0.5, 1.0]
    with pytest.raises(ValueError, match=r"\(seeds, cases\) matrix, got shape \(3,\)"):
        seed_interval([1, 0, 1])
