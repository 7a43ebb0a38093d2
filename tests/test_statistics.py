"""The seed-level and case-level bootstrap intervals on data with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.statistics import case_interval, mcnemar_p, paired_difference, per_seed_rates, seed_interval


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


def test_a_paired_difference_is_tighter_than_the_two_unpaired_intervals() -> None:
    # Policy a solves every case b solves plus 8 more of 50: +16 points. Their own case intervals
    # overlap (each is +-13 points), but the per-case difference is 0 or 1 with p = 8/50, so its
    # bootstrap is that of a mean of 50 Bernoulli(0.16): +16 +- ~10, excluding 0.
    base = np.array([1.0] * 30 + [0.0] * 20)
    better = base.copy()
    better[30:38] = 1.0
    a, b = better[None], base[None]
    assert case_interval(a).low < case_interval(b).high  # unpaired: overlapping
    diff = paired_difference(a, b, reps=20_000)
    assert diff.mean == pytest.approx(0.16)
    half = 1.96 * np.sqrt(0.16 * 0.84 / 50)
    assert diff.low == pytest.approx(0.16 - half, abs=0.03)
    assert diff.high == pytest.approx(0.16 + half, abs=0.03)
    assert diff.low > 0.0


def test_a_constant_paired_difference_is_a_point_and_seeds_are_averaged_per_case() -> None:
    a = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 1.0]])  # per case 0.5, 1, 0, 0.5
    b = np.array([[0.0, 0.5, -0.5, 0.0]]) + 0.5  # per case 0.5, 1, 0, 0.5 -> differences all 0
    diff = paired_difference(a, b)
    assert (diff.mean, diff.low, diff.high) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="same cases"):
        paired_difference(a, b[:, :3])


@pytest.mark.parametrize(
    ("only_first", "only_second", "p"),
    [(0, 0, 1.0), (0, 6, 2 * 0.5**6), (9, 1, 2 * 11 / 1024), (3, 3, 1.0)],  # exact binomial tails
)
def test_mcnemar_exact_p_values(only_first: int, only_second: int, p: float) -> None:
    assert mcnemar_p(only_first, only_second) == pytest.approx(p, rel=1e-12)


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    # Newcombe (1998), Table I, method 3 (Wilson's score interval): 0/10, 5/10 (from the closed form),
    # and 81/263 -> 0.2553-0.3662.
    [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634), (81, 263, 0.2553, 0.3662)],
)
def test_wilson_interval_against_published_values(successes: int, trials: int, low: float, high: float) -> None:
    from baselines.statistics import wilson_interval

    lo, hi = wilson_interval(successes, trials)
    assert lo == pytest.approx(low, abs=5e-5)
    assert hi == pytest.approx(high, abs=5e-5)


def test_paired_rows_call_a_cell_only_where_interval_and_mcnemar_agree() -> None:
    import dataclasses

    from training.comparison.evaluation import Episode, paired_rows
    from training.comparison.suite import build_suite

    case = build_suite(1, tasks=["reach"], families=["paper"])[0]
    blank = Episode.crashed("pcs", "", case, 1.0, RuntimeError("template"))

    def episodes(policy: str, successes: list[bool], family: str) -> list[Episode]:
        return [
            dataclasses.replace(blank, policy=policy, index=i, success=s, error="", family=family)
            for i, s in enumerate(successes)
        ]

    base = [True] * 30 + [False] * 20
    clear = [True] * 38 + [False] * 12  # 8 more cases, none fewer: p = 2 * 0.5^8
    margin = [True] * 30 + [True] * 5 + [False] * 15  # 5 more: p = 0.0625 though the interval may exclude 0
    rows = paired_rows(
        episodes("pcs", base, "paper") + episodes("a", clear, "paper")
        + episodes("pcs", base, "random") + episodes("a", margin, "random")
    )  # fmt: skip
    by_family = {r["family"]: r for r in rows}
    assert by_family["paper"]["verdict"] == "win"
    assert by_family["paper"]["mcnemar_p"] == pytest.approx(2 * 0.5**8)
    assert (by_family["paper"]["only_policy"], by_family["paper"]["only_reference"]) == (8, 0)
    assert by_family["random"]["mcnemar_p"] == pytest.approx(0.0625)
    assert by_family["random"]["verdict"] == "tie"
    assert {r["policy"] for r in rows} == {"a"}
