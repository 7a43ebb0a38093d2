"""The statistics every evaluation here reports: intervals of success rates and paired comparisons.

A policy's results on one (task, family, noise) cell are a score matrix ``(S, C)``: success (0/1) of
each of its S training seeds (a scripted policy is one seed, one run) on each of the C suite cases.

**A proportion** (a success rate) gets one interval everywhere: the 95% Wilson score interval
(:func:`wilson_interval` for a count, :func:`rate_interval` for a rate over ``C`` cases, e.g. a
mean over seeds). Unlike a percentile bootstrap over cases it does not collapse to a point at 0%
or 100% (0 of 50 is 0-7%, not 0-0%).

**The seed level** (:func:`seed_interval`): the mean success with rliable's stratified bootstrap
(Agarwal et al., "Deep RL at the Edge of the Statistical Precipice", NeurIPS 2021): for every case
(stratum) the seeds are resampled with replacement, independently of the other cases. It measures
how much the result depends on which seeds were trained; for one seed it is a point.

**Paired comparisons** (:func:`paired_comparison`) of a policy against a reference on the same
cases, pooled over strata (the suite's families), give:

- the mean difference in success, ``mean over cases of (policy's mean over its seeds - reference's
  mean over its runs)``, each case weighing the same, with a paired bootstrap interval stratified
  by family: in every replicate each family's cases are resampled with replacement within the
  family, and for every drawn case the policy's seeds (and the reference's runs) are resampled with
  replacement, independently per drawn case (rliable's stratified bootstrap at the seed level);
- the probability of improvement P(X > Y) of Agarwal et al.: per case the mean over all pairs
  (seed i of X, run j of Y) of ``1 if x_i > y_j, 1/2 if x_i = y_j, 0 otherwise``, averaged over the
  cases, with the same replicates' interval. For success/failure scores it equals
  ``(1 + difference) / 2`` exactly, so it says what the difference says, on a 0-1 scale;
- the p-value of :func:`permutation_p`: the permutation test that exchanges runs within each case
  (under "no difference" the S + R runs of a case, the policy's and the reference's, are
  exchangeable), statistic the sum of the per-case differences, two-sided. For one seed against one
  run it is the sign flip of each case's difference, i.e. exact McNemar (:func:`mcnemar_p`). It is
  computed exactly for 0/1 scores (the statistic's null distribution is a convolution of the cases'
  hypergeometric distributions; cases whose runs all agree contribute nothing) and by a Monte Carlo
  count with a fixed seed and the ``(k + 1) / (n + 1)`` estimator otherwise. A sign flip of the
  per-case seed MEANS is not exact when the counts differ (3 seeds against 1 run: the per-case
  difference is skewed under the null, and at 95% success per case it rejects ~7% of equal pairs at
  0.05; the tests simulate this); nor is counting the cases where the seed mean is above or below
  the reference (McNemar on seed means, which rejects ~37% of equal pairs at 15% success).

Many cells are tested at once, so a verdict reads :func:`holm`'s step-down adjusted p-values; and
:func:`minimum_detectable_difference` says what a cell could not have detected.

rliable itself (1.2) installs but does not import beside the pandas that SB3's tooling brings
(its ``arch`` dependency fails), hence this plain version; tests check it on data whose answers are
known exactly.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import binom, hypergeom, norm

BOOTSTRAP_REPS = 2000
CONFIDENCE = 0.95
PERMUTATIONS = 9999  # Monte Carlo draws of the permutation test (non-binary scores): p >= 1 / 10,000
SIGNIFICANCE = 0.05  # the familywise level a verdict is taken at (after Holm)
POWER = 0.8  # the power a minimum detectable difference is quoted at
WILSON_Z = 1.96  # 95% two-sided
_RELATIVE_TIE = 1e-9  # |T*| within this (relative) of |t| counts as a tie: as extreme (Monte Carlo only)
_DRAW_BLOCK = 2_000_000  # Monte Carlo permutation draws are made in blocks of about this many values
_MAX_LATTICE = 100_000  # the exact test's integer support size beyond which it falls back to Monte Carlo

Method = Literal["auto", "exact", "monte-carlo"]
Strata = Sequence[tuple[ArrayLike, ArrayLike]]


@dataclass(frozen=True)
class Interval:
    """A point estimate with an interval."""

    mean: float
    low: float
    high: float


def _scores(scores: ArrayLike) -> NDArray[np.float64]:
    matrix = np.asarray(scores, dtype=np.float64)
    if matrix.ndim != 2 or matrix.size == 0:
        raise ValueError(f"scores must be a non-empty (seeds, cases) matrix, got shape {matrix.shape}")
    return matrix


def _pairs(strata: Strata) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    pairs = [(_scores(mine), _scores(theirs)) for mine, theirs in strata]
    if not pairs:
        raise ValueError("a paired comparison needs at least one stratum")
    for mine, theirs in pairs:
        if mine.shape[1] != theirs.shape[1]:
            raise ValueError(f"paired scores need the same cases, got {mine.shape[1]} and {theirs.shape[1]}")
    return pairs


def _percentiles(samples: NDArray[np.float64], mean: float, confidence: float) -> Interval:
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(samples, [tail, 100.0 - tail])
    return Interval(mean, float(low), float(high))


# --- proportions -------------------------------------------------------------------------------------------------


def wilson_interval(successes: float, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """95% Wilson score interval of a binomial proportion ``successes / trials`` (``(0, 1)`` for no trials).

    ``successes`` may be fractional (a rate times ``trials``: :func:`rate_interval`)."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate_interval(rate: float, cases: int) -> Interval:
    """A success rate over ``cases`` cases with its 95% Wilson interval at ``n = cases``.

    For one seed this is the plain Wilson interval of ``successes / cases``; for a mean over seeds
    the rate is the seed mean and ``n`` is still the number of cases (the seeds' extra runs of the
    same cases are not independent cases), so the interval covers the case draw only."""
    low, high = wilson_interval(rate * cases, cases)
    return Interval(rate, low, high)


def seed_interval(
    scores: ArrayLike, reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> Interval:
    """Mean of ``scores (S, C)`` with the stratified bootstrap over seeds (strata: the cases)."""
    matrix = _scores(scores)
    runs, cases = matrix.shape
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, runs, size=(reps, runs, cases))  # a run index per (rep, slot, case)
    resampled = matrix[picks, np.arange(cases)[None, None, :]]  # (reps, S, C)
    return _percentiles(resampled.mean(axis=(1, 2)), float(matrix.mean()), confidence)


def per_seed_rates(scores: ArrayLike) -> list[float]:
    """Each seed's success rate over the cases."""
    return [float(row.mean()) for row in _scores(scores)]


# --- paired comparisons ------------------------------------------------------------------------------------------


def per_case_differences(scores: ArrayLike, reference: ArrayLike) -> NDArray[np.float64]:
    """Per case: the mean of ``scores (S, C)`` over its seeds minus the mean of ``reference (R, C)`` over its runs."""
    ((mine, theirs),) = _pairs([(scores, reference)])
    difference: NDArray[np.float64] = mine.mean(axis=0) - theirs.mean(axis=0)
    return difference


def _improvement(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per case, P(x > y) + P(x = y) / 2 over all pairs of a run of x and a run of y.

    ``x (..., S)`` and ``y (..., R)`` hold a case's runs on the last axis."""
    a, b = x[..., :, None], y[..., None, :]
    score: NDArray[np.float64] = ((a > b) + 0.5 * (a == b)).mean(axis=(-2, -1))
    return score


def probability_of_improvement(strata: Strata) -> float:
    """Agarwal et al.'s P(X > Y) of the policy X (first matrix of each stratum) over the reference Y:
    the mean over all cases of every stratum of the per-case P(x > y) + P(x = y) / 2 over all pairs of
    a seed of X and a run of Y."""
    pairs = _pairs(strata)
    per_case = np.concatenate([_improvement(mine.T, theirs.T) for mine, theirs in pairs])
    return float(per_case.mean())


def _bootstrap(
    pairs: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]], reps: int, seed: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Replicates of (mean difference, probability of improvement): cases resampled within each
    stratum, then each drawn case's seeds and runs resampled with replacement."""
    rng = np.random.default_rng(seed)
    difference, improvement = np.zeros(reps), np.zeros(reps)
    total = 0
    for mine, theirs in pairs:
        (seeds, cases), runs = mine.shape, theirs.shape[0]
        drawn = rng.integers(0, cases, size=(reps, cases))[..., None]  # (reps, C, 1)
        x = mine[rng.integers(0, seeds, size=(reps, cases, seeds)), drawn]  # (reps, C, S)
        y = theirs[rng.integers(0, runs, size=(reps, cases, runs)), drawn]  # (reps, C, R)
        difference += (x.mean(axis=-1) - y.mean(axis=-1)).sum(axis=-1)
        improvement += _improvement(x, y).sum(axis=-1)
        total += cases
    return difference / total, improvement / total


def paired_difference(
    scores: ArrayLike, reference: ArrayLike, reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> Interval:
    """Mean of ``scores (S, C)`` minus mean of ``reference (R, C)`` on the same C cases, with the paired
    bootstrap of :func:`paired_comparison` (one stratum)."""
    return paired_comparison([(scores, reference)], reps, confidence, seed).difference


def _is_binary(matrix: NDArray[np.float64]) -> bool:
    return bool(np.all((matrix == 0.0) | (matrix == 1.0)))


def _exact_binary_p(pairs: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> float | None:
    """The exact p of :func:`permutation_p` for 0/1 scores (``None`` if its support is too large).

    Per case with N = S + R runs of which k succeeded, the reference's successes b are
    hypergeometric (N, k, R) under the null, and the case's difference is ``k / S - b (1/S + 1/R)``.
    On the integer lattice of ``L = lcm(S R)`` the statistic is ``L T = sum_c (L k_c / S_c - w_c b_c)``
    with ``w_c = L (1/S_c + 1/R_c)``: the null distribution of ``W = sum_c w_c b_c`` is the
    convolution of the cases' (dilated) hypergeometric distributions."""
    lattice = math.lcm(*(mine.shape[0] * theirs.shape[0] for mine, theirs in pairs))
    groups: Counter[tuple[int, int, int]] = Counter()  # (S, R, k) of the cases whose runs disagree
    offset, observed = 0, 0  # sum of L k_c / S_c and the observed W over those cases
    for mine, theirs in pairs:
        seeds, runs = mine.shape[0], theirs.shape[0]
        weight = lattice * (seeds + runs) // (seeds * runs)
        ks = (mine.sum(axis=0) + theirs.sum(axis=0)).astype(int)
        bs = theirs.sum(axis=0).astype(int)
        mixed = (ks > 0) & (ks < seeds + runs)
        for k, b in zip(ks[mixed], bs[mixed], strict=True):
            groups[(seeds, runs, int(k))] += 1
            offset += lattice * int(k) // seeds
            observed += weight * int(b)
    if not groups:
        return 1.0  # every case's runs agree: the statistic is 0 under every permutation
    support = sum(n * (lattice * (s + r) // (s * r)) * min(r, k) for (s, r, k), n in groups.items())
    if support > _MAX_LATTICE:
        return None
    pmf = np.ones(1)
    for (seeds, runs, k), count in groups.items():
        weight = lattice * (seeds + runs) // (seeds * runs)
        values = np.arange(max(0, runs - (seeds + runs - k)), min(runs, k) + 1)
        kernel = np.zeros(weight * int(values[-1]) + 1)
        kernel[weight * values] = hypergeom.pmf(values, seeds + runs, k, runs)
        for _ in range(count):
            pmf = np.convolve(pmf, kernel)
    w = np.arange(pmf.size)
    return float(min(1.0, pmf[np.abs(offset - w) >= abs(offset - observed)].sum()))


def _monte_carlo_p(pairs: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]], draws: int, seed: int) -> float:
    """:func:`permutation_p` by ``draws`` random within-case exchanges of runs: ``(k + 1) / (draws + 1)``
    with k the draws whose ``|T*|`` is at least the observed ``|t|``."""
    rng = np.random.default_rng(seed)
    observed = sum(float((mine.mean(axis=0) - theirs.mean(axis=0)).sum()) for mine, theirs in pairs)
    null = np.zeros(draws)
    for mine, theirs in pairs:
        seeds, runs = mine.shape[0], theirs.shape[0]
        pooled = np.concatenate([mine, theirs]).T  # (C, N)
        totals = pooled.sum(axis=1)
        block = max(1, _DRAW_BLOCK // pooled.size)
        for start in range(0, draws, block):
            n = min(block, draws - start)
            order = np.argsort(rng.random((n, *pooled.shape)), axis=-1)[..., :seeds]  # the policy's runs
            picked = np.take_along_axis(np.broadcast_to(pooled, (n, *pooled.shape)), order, axis=-1).sum(axis=-1)
            null[start : start + n] += (picked * (1 / seeds + 1 / runs) - totals / runs).sum(axis=-1)
    tie = _RELATIVE_TIE * max(1.0, abs(observed))
    extreme = int((np.abs(null) >= abs(observed) - tie).sum())
    return (extreme + 1) / (draws + 1)


def permutation_p(strata: Strata, method: Method = "auto", draws: int = PERMUTATIONS, seed: int = 0) -> float:
    """Two-sided p of "no difference" by exchanging runs within each case.

    ``strata``: pairs ``(policy (S, C), reference (R, C))`` (the families). The statistic is the sum
    over all cases of the per-case difference of means; under the null, in each case, which R of its
    S + R runs are the reference's is uniformly random. ``method``: ``"exact"`` (0/1 scores only),
    ``"monte-carlo"`` (``draws`` exchanges, generator seeded with ``seed``), or ``"auto"``: exact
    where the scores are 0/1, Monte Carlo otherwise. For one seed and one run this is exact McNemar
    on the discordant cases."""
    pairs = _pairs(strata)
    binary = all(_is_binary(mine) and _is_binary(theirs) for mine, theirs in pairs)
    if method == "exact" and not binary:
        raise ValueError("the exact permutation test needs 0/1 scores")
    if method != "monte-carlo" and binary:
        exact = _exact_binary_p(pairs)
        if exact is not None:
            return exact
        if method == "exact":
            raise ValueError(f"the exact test's support exceeds {_MAX_LATTICE} values")
    return _monte_carlo_p(pairs, draws, seed)


def null_sd(strata: Strata) -> float:
    """The standard deviation of the mean per-case difference under :func:`permutation_p`'s null.

    A case's S + R runs with population variance v give its difference the variance
    ``(1/S + 1/R)^2 * R v (N - R) / (N - 1)`` (sampling R of the N runs without replacement); the
    cases are independent. For one seed and one run it is ``sqrt(discordant cases) / cases``."""
    pairs = _pairs(strata)
    variance, cases = 0.0, 0
    for mine, theirs in pairs:
        seeds, runs = mine.shape[0], theirs.shape[0]
        pooled = np.concatenate([mine, theirs])
        spread = pooled.var(axis=0)  # population variance of each case's runs
        total = seeds + runs
        variance += float(((1 / seeds + 1 / runs) ** 2 * runs * spread * (total - runs) / (total - 1)).sum())
        cases += mine.shape[1]
    return math.sqrt(variance) / cases


@dataclass(frozen=True)
class PairedComparison:
    """A policy against a reference on the same cases (:func:`paired_comparison`).

    Attributes:
        cases: Cases compared (all strata).
        policy_success, reference_success: Mean success (over cases, then seeds / runs).
        difference: ``policy_success - reference_success`` with its stratified paired bootstrap interval.
        improvement: The probability of improvement P(policy > reference) with the same replicates' interval.
        p: Two-sided p of :func:`permutation_p`.
        null_sd: :func:`null_sd`, for :func:`minimum_detectable_difference`.
        policy_higher, reference_higher: Cases whose per-case difference is above / below 0 (for
            reading; not a test: with several seeds their split is skewed under the null).
    """

    cases: int
    policy_success: float
    reference_success: float
    difference: Interval
    improvement: Interval
    p: float
    null_sd: float
    policy_higher: int
    reference_higher: int


def paired_comparison(
    strata: Strata, reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> PairedComparison:
    """A policy against a reference over the cases of ``strata`` (pairs ``(policy (S, C), reference (R, C))``,
    one per family; S, R and C may differ between strata): see the module docstring for the method."""
    pairs = _pairs(strata)
    differences = np.concatenate([per_case_differences(mine, theirs) for mine, theirs in pairs])
    mine_mean = float(np.concatenate([mine.mean(axis=0) for mine, _ in pairs]).mean())
    theirs_mean = float(np.concatenate([theirs.mean(axis=0) for _, theirs in pairs]).mean())
    boot_difference, boot_improvement = _bootstrap(pairs, reps, seed)
    return PairedComparison(
        cases=int(differences.size),
        policy_success=mine_mean,
        reference_success=theirs_mean,
        difference=_percentiles(boot_difference, float(differences.mean()), confidence),
        improvement=_percentiles(boot_improvement, probability_of_improvement(pairs), confidence),
        p=permutation_p(pairs, seed=seed),
        null_sd=null_sd(pairs),
        policy_higher=int((differences > 0).sum()),
        reference_higher=int((differences < 0).sum()),
    )


def mcnemar_p(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar p-value for BINARY pairs (one run each): ``only_first`` cases one
    policy solved and the other did not, ``only_second`` the reverse; under the null each discordant
    case goes either way with 1/2. Not for counts of seed means (:func:`permutation_p` is)."""
    if only_first < 0 or only_second < 0:
        raise ValueError(f"counts must be >= 0, got {only_first} and {only_second}")
    discordant = only_first + only_second
    if discordant == 0:
        return 1.0
    return float(min(1.0, 2.0 * binom.cdf(min(only_first, only_second), discordant, 0.5)))


# --- many tests at once ------------------------------------------------------------------------------------------


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (in the order given): the i-th smallest of m p-values is
    multiplied by ``m - i + 1`` (i from 1), made non-decreasing along that order and capped at 1. A
    hypothesis is rejected at familywise level alpha where its adjusted p is below alpha."""
    values = np.asarray(pvalues, dtype=np.float64)
    if values.ndim != 1 or np.any(np.isnan(values)) or np.any((values < 0) | (values > 1)):
        raise ValueError(f"p-values must be a flat sequence in [0, 1], got {pvalues!r}")
    tests = values.size
    order = np.argsort(values, kind="stable")
    stepped = np.minimum(1.0, np.maximum.accumulate(values[order] * (tests - np.arange(tests))))
    adjusted = np.empty(tests)
    adjusted[order] = stepped
    return [float(v) for v in adjusted]


def minimum_detectable_difference(
    sd: float, tests: int = 1, alpha: float = SIGNIFICANCE, power: float = POWER
) -> float:
    """The smallest true difference a two-sided test at level ``alpha / tests`` (Bonferroni: Holm's
    strictest step, the level a family's strongest result is held to) detects with probability
    ``power``, in the normal approximation of a test statistic with null standard deviation ``sd``
    (:func:`null_sd`): ``(z_{1 - alpha / (2 tests)} + z_power) * sd``."""
    if tests < 1:
        raise ValueError(f"tests must be >= 1, got {tests}")
    return float((norm.ppf(1.0 - alpha / (2 * tests)) + norm.ppf(power)) * sd)
