"""The intervals, the paired comparison, the permutation test, Holm and the detectable difference on
data with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from baselines.statistics import (
    holm,
    mcnemar_p,
    minimum_detectable_difference,
    null_sd,
    paired_comparison,
    paired_difference,
    per_case_differences,
    per_seed_rates,
    permutation_p,
    probability_of_improvement,
    rate_interval,
    seed_interval,
    wilson_interval,
)


def test_identical_seeds_give_a_point_at_the_seed_level() -> None:
    scores = np.tile(np.array([1, 0, 1, 1, 0, 1, 1, 1, 0, 1] * 5, dtype=float), (3, 1))  # 70% on 50 cases
    seeds = seed_interval(scores)
    assert (seeds.mean, seeds.low, seeds.high) == pytest.approx((0.7, 0.7, 0.7))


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


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    # Newcombe (1998), Table I, method 3 (Wilson's score interval): 0/10, 5/10 (from the closed form),
    # and 81/263 -> 0.2553-0.3662.
    [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634), (81, 263, 0.2553, 0.3662)],
)
def test_wilson_interval_against_published_values(successes: int, trials: int, low: float, high: float) -> None:
    lo, hi = wilson_interval(successes, trials)
    assert lo == pytest.approx(low, abs=5e-5)
    assert hi == pytest.approx(high, abs=5e-5)


def test_a_rate_interval_is_wilson_at_n_cases_and_does_not_collapse_at_100_percent() -> None:
    full = rate_interval(1.0, 50)  # 50 of 50: Wilson's lower bound is n / (n + z^2), not 100%
    assert (full.mean, full.high) == (1.0, 1.0)
    assert full.low == pytest.approx(50 / (50 + 1.96**2), rel=1e-12)
    assert rate_interval(0.0, 50).high == pytest.approx(1.96**2 / (50 + 1.96**2), rel=1e-12)
    seed_mean = rate_interval(2 / 3, 4)  # a mean over seeds: Wilson of (8/3) / 4 at n = 4 cases
    assert (seed_mean.low, seed_mean.high) == pytest.approx(wilson_interval(8 / 3, 4))


def test_a_paired_difference_is_tighter_than_the_two_proportions_intervals() -> None:
    # Policy a solves every case b solves plus 8 more of 50: +16 points. Their own Wilson intervals
    # overlap, but the per-case difference is 0 or 1 with p = 8/50, so its bootstrap is that of a
    # mean of 50 Bernoulli(0.16): +16 +- ~10, excluding 0.
    base = np.array([1.0] * 30 + [0.0] * 20)
    better = base.copy()
    better[30:38] = 1.0
    assert rate_interval(0.76, 50).low < rate_interval(0.6, 50).high  # unpaired: overlapping
    diff = paired_difference(better[None], base[None], reps=20_000)
    assert diff.mean == pytest.approx(0.16)
    half = 1.96 * np.sqrt(0.16 * 0.84 / 50)
    assert diff.low == pytest.approx(0.16 - half, abs=0.03)
    assert diff.high == pytest.approx(0.16 + half, abs=0.03)
    assert diff.low > 0.0


def test_the_paired_bootstrap_resamples_each_cases_seeds() -> None:
    # One case, the policy's seeds score 0 and 1, the reference's run 0: the seed resample's mean is
    # 0, 0.5 or 1 with 1/4, 1/2, 1/4, so the difference's 95% interval is [0, 1] (a point 0.5 if
    # the seeds were only averaged).
    diff = paired_difference([[0.0], [1.0]], [[0.0]], reps=40_000)
    assert (diff.mean, diff.low, diff.high) == (0.5, 0.0, 1.0)


def test_the_paired_bootstrap_resamples_cases_within_their_family() -> None:
    # Family A: the policy solves its 10 cases and the reference none (+1 each); family B: both
    # solve all (0 each). Resampled within each family, every replicate holds 10 cases of each:
    # the difference is 0.5 in every replicate. Cases pooled across families would vary it.
    ones, zeros = np.ones((1, 10)), np.zeros((1, 10))
    result = paired_comparison([(ones, zeros), (ones, ones)])
    assert (result.difference.mean, result.difference.low, result.difference.high) == (0.5, 0.5, 0.5)
    assert result.cases == 20
    assert (result.policy_success, result.reference_success) == (1.0, 0.5)


def test_paired_scores_need_the_same_cases() -> None:
    with pytest.raises(ValueError, match="same cases"):
        paired_difference(np.ones((2, 4)), np.ones((1, 3)))
    with pytest.raises(ValueError, match="at least one stratum"):
        paired_comparison([])


def test_the_probability_of_improvement_counts_pairs_of_runs_and_ties_as_half() -> None:
    # Agarwal et al.'s definition on hand-made (non-binary) scores: one case each.
    assert probability_of_improvement([([[1.0], [3.0]], [[2.0]])]) == 0.5  # 3 > 2, 1 < 2
    assert probability_of_improvement([([[2.0]], [[2.0]])]) == 0.5  # a tie counts half
    assert probability_of_improvement([([[3.0]], [[1.0], [2.0]])]) == 1.0
    # Averaged over cases: case 1 both seeds beat the run (1), case 2 both lose to it (0).
    a, b = np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([[0.0, 1.0]])
    assert probability_of_improvement([(a, b)]) == pytest.approx((1.0 + 0.0) / 2)


def test_for_success_and_failure_the_probability_of_improvement_is_half_of_one_plus_the_difference() -> None:
    rng = np.random.default_rng(5)
    mine = (rng.random((3, 50)) < 0.6).astype(float)
    theirs = (rng.random((1, 50)) < 0.7).astype(float)
    result = paired_comparison([(mine, theirs), (mine[:, :20], theirs[:, :20])])
    for poi, diff in [
        (result.improvement.mean, result.difference.mean),
        (result.improvement.low, result.difference.low),
        (result.improvement.high, result.difference.high),
    ]:
        assert poi == pytest.approx((1 + diff) / 2, abs=1e-12)
    assert result.difference.mean == pytest.approx(
        np.concatenate([per_case_differences(mine, theirs), per_case_differences(mine[:, :20], theirs[:, :20])]).mean()
    )


@pytest.mark.parametrize(
    ("only_first", "only_second", "p"),
    [(0, 0, 1.0), (0, 6, 2 * 0.5**6), (9, 1, 2 * 11 / 1024), (3, 3, 1.0)],  # exact binomial tails
)
def test_mcnemar_exact_p_values(only_first: int, only_second: int, p: float) -> None:
    assert mcnemar_p(only_first, only_second) == pytest.approx(p, rel=1e-12)


def _pairs(up: int, down: int, same: int) -> tuple[np.ndarray, np.ndarray]:
    """One seed against one run: ``up`` cases only the first solved, ``down`` only the second, ``same`` both."""
    first = np.array([[1.0] * up + [0.0] * down + [1.0] * same])
    second = np.array([[0.0] * up + [1.0] * down + [1.0] * same])
    return first, second


@pytest.mark.parametrize(("up", "down"), [(0, 0), (0, 6), (9, 1), (3, 3), (8, 0), (5, 0), (20, 9), (31, 12)])
def test_for_one_seed_against_one_run_the_permutation_test_is_exact_mcnemar(up: int, down: int) -> None:
    first, second = _pairs(up, down, same=7)
    assert permutation_p([(first, second)]) == pytest.approx(mcnemar_p(up, down), rel=1e-9)


def test_a_hand_computed_permutation_p() -> None:
    # One seed against one run, differences +1, +1, +1, 0, -1: the 4 discordant cases' signs are
    # free under the null, |T| >= 2 unless two go each way: p = 1 - C(4, 2) / 16 = 10/16.
    first, second = np.array([[1.0, 1, 1, 1, 0]]), np.array([[0.0, 0, 0, 1, 1]])
    assert permutation_p([(first, second)]) == pytest.approx(10 / 16, rel=1e-12)
    # Three seeds against one run. Cases 1 and 2: the seeds succeed, the run fails (d = +1). Under the
    # null the run is any of a case's 4 runs: the failure with 1/4 (d = +1), else a success (d = 2/3
    # - 1 = -1/3). T = 2 only if both runs are the failures: p = 1/16. Case 3, where all four runs
    # fail, contributes nothing. (A sign flip of the seed means would give 1/2.)
    mine = np.array([[1.0, 1.0, 0.0]] * 3)
    theirs = np.array([[0.0, 0.0, 0.0]])
    assert permutation_p([(mine, theirs)]) == pytest.approx(1 / 16, rel=1e-12)
    assert permutation_p([(mine[:, :2], theirs[:, :2])]) == pytest.approx(1 / 16, rel=1e-12)


def test_strata_pool_into_one_test() -> None:
    # 8 discordant cases all one way in one family and 0 in the other: pooled, McNemar (8, 0).
    a, b = _pairs(8, 0, same=5)
    assert permutation_p([(a, b), (np.ones((1, 9)), np.ones((1, 9)))]) == pytest.approx(2 * 0.5**8, rel=1e-12)
    # Strata with different seed counts (3 and 2 seeds): the exact test agrees with Monte Carlo.
    rng = np.random.default_rng(7)
    strata = [((rng.random((3, 30)) < 0.7).astype(float), (rng.random((1, 30)) < 0.5).astype(float)),
              ((rng.random((2, 30)) < 0.6).astype(float), (rng.random((1, 30)) < 0.5).astype(float))]  # fmt: skip
    exact = permutation_p(strata, method="exact")
    draws = 20_000
    monte_carlo = permutation_p(strata, method="monte-carlo", draws=draws)
    assert monte_carlo == pytest.approx(exact, abs=4 * np.sqrt(exact * (1 - exact) / draws) + 1 / draws)


def test_the_monte_carlo_p_is_k_plus_one_over_n_plus_one() -> None:
    first, second = _pairs(40, 0, same=10)  # exact p = 2^-39: no draw is as extreme
    assert permutation_p([(first, second)], method="monte-carlo", draws=999) == 1 / 1000
    equal = np.ones((1, 5))  # T = 0: every draw is as extreme
    assert permutation_p([(equal, equal)], method="monte-carlo", draws=999) == 1.0


def test_non_binary_scores_go_to_monte_carlo_and_the_exact_test_refuses_them() -> None:
    mine, theirs = np.array([[0.5, 1.0, 0.2, 0.9]]), np.array([[0.1, 0.0, 0.3, 0.2]])
    # One seed and one run: of the 16 sign flips of (0.4, 1, -0.1, 0.7), |T| >= 2.0 for +-2.2 and +-2.0.
    assert permutation_p([(mine, theirs)], draws=20_000) == pytest.approx(4 / 16, abs=0.015)
    with pytest.raises(ValueError, match="0/1 scores"):
        permutation_p([(mine, theirs)], method="exact")


def test_the_null_sd_is_the_square_root_of_the_discordant_cases_for_one_seed_against_one_run() -> None:
    first, second = _pairs(6, 3, same=41)
    assert null_sd([(first, second)]) == pytest.approx(np.sqrt(9) / 50, rel=1e-12)
    # Three seeds against one run, one case with 3 of 4 runs successful: the reference's run is the
    # failure with 1/4 (d = 1) or not (d = -1/3): variance 1/4 + 3/4 * 1/9 - 0 = 1/3.
    mine, theirs = np.ones((3, 1)), np.zeros((1, 1))
    assert null_sd([(mine, theirs)]) == pytest.approx(np.sqrt(1 / 4 * 1 + 3 / 4 * (1 / 9)), rel=1e-12)


def test_the_minimum_detectable_difference() -> None:
    assert minimum_detectable_difference(0.1) == pytest.approx((1.959964 + 0.841621) * 0.1, rel=1e-6)
    corrected = minimum_detectable_difference(0.1, tests=10)  # level 0.005 two-sided
    assert corrected == pytest.approx((norm.ppf(1 - 0.0025) + norm.ppf(0.8)) * 0.1, rel=1e-12)
    assert corrected == pytest.approx((2.807034 + 0.841621) * 0.1, rel=1e-6)
    with pytest.raises(ValueError, match="tests"):
        minimum_detectable_difference(0.1, tests=0)


def test_holm_against_a_hand_worked_example() -> None:
    # Sorted: 0.005 x 4 = 0.02, 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 = 0.04 -> 0.06 (monotone).
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02], rel=1e-12)
    assert holm([0.5, 0.5]) == [1.0, 1.0]  # capped at 1
    assert holm([0.02]) == [0.02]  # a family of one is uncorrected
    assert holm([]) == []
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        holm([0.1, 1.5])
