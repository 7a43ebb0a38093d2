"""The statistics every evaluation here reports: intervals of success rates and paired comparisons.

- :func:`wilson_interval`: the 95% Wilson score interval of one binomial proportion (a scripted
  policy's success over episodes: ``baselines.evaluate``, the roadmap's edge estimates).

Interval estimates with the training seed as the unit (the method of rliable, written plainly).

A policy's results on one (task, family, noise) cell are a score matrix ``(S, C)``: success (0/1) of
each of its S training seeds (a scripted policy is one seed) on each of the C suite cases.

- :func:`seed_interval`: the mean success with rliable's stratified bootstrap (Agarwal et al.,
  "Deep RL at the Edge of the Statistical Precipice", 2021): for every case (stratum), the seeds
  are resampled with replacement, independently of the other cases; the interval is the percentile
  interval of the resampled means. It measures how much the result depends on which seeds were
  trained; for one seed it is a point.
- :func:`case_interval`: the same mean with the cases resampled (paired across seeds): how much the
  result depends on which cases the suite drew.
- :func:`paired_difference`: the difference of two policies' mean success on the same cases, with
  the cases resampled together (a paired bootstrap): every policy runs the same cases, so the case
  draw's variation, which dominates each policy's own interval, cancels in the difference. This is
  what a ranking reads; :func:`mcnemar_p` is the exact test on the discordant cases beside it.

rliable itself (1.2) installs but does not import beside the pandas that SB3's tooling brings
(its ``arch`` dependency fails), hence this plain version; tests check it on data whose bootstrap
distribution is known exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import binom

BOOTSTRAP_REPS = 2000
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Interval:
    """A point estimate with a percentile interval."""

    mean: float
    low: float
    high: float


def _scores(scores: ArrayLike) -> NDArray[np.float64]:
    matrix = np.asarray(scores, dtype=np.float64)
    if matrix.ndim != 2 or matrix.size == 0:
        raise ValueError(f"scores must be a non-empty (seeds, cases) matrix, got shape {matrix.shape}")
    return matrix


def _percentiles(samples: NDArray[np.float64], mean: float, confidence: float) -> Interval:
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(samples, [tail, 100.0 - tail])
    return Interval(mean, float(low), float(high))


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


def case_interval(
    scores: ArrayLike, reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> Interval:
    """Mean of ``scores (S, C)`` with the cases resampled with replacement (the same for every seed)."""
    matrix = _scores(scores)
    per_case = matrix.mean(axis=0)  # (C,)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, per_case.size, size=(reps, per_case.size))
    return _percentiles(per_case[picks].mean(axis=1), float(matrix.mean()), confidence)


def per_seed_rates(scores: ArrayLike) -> list[float]:
    """Each seed's success rate over the cases."""
    return [float(row.mean()) for row in _scores(scores)]


def paired_difference(
    scores: ArrayLike, reference: ArrayLike, reps: int = BOOTSTRAP_REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> Interval:
    """Mean of ``scores (S, C)`` minus mean of ``reference (R, C)`` on the same C cases, with the cases
    resampled with replacement for both at once (each case's success averaged over its seeds first)."""
    mine, theirs = _scores(scores), _scores(reference)
    if mine.shape[1] != theirs.shape[1]:
        raise ValueError(f"paired scores need the same cases, got {mine.shape[1]} and {theirs.shape[1]}")
    per_case = mine.mean(axis=0) - theirs.mean(axis=0)  # (C,)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, per_case.size, size=(reps, per_case.size))
    return _percentiles(per_case[picks].mean(axis=1), float(per_case.mean()), confidence)


def mcnemar_p(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar p-value: ``only_first`` cases one policy solved and the other did not,
    ``only_second`` the reverse; under the null each discordant case goes either way with 1/2."""
    if only_first < 0 or only_second < 0:
        raise ValueError(f"counts must be >= 0, got {only_first} and {only_second}")
    discordant = only_first + only_second
    if discordant == 0:
        return 1.0
    return float(min(1.0, 2.0 * binom.cdf(min(only_first, only_second), discordant, 0.5)))


WILSON_Z = 1.96  # 95% two-sided


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """95% Wilson score interval of a binomial proportion."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return (max(0.0, centre - half), min(1.0, centre + half))
