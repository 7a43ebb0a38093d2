"""Interval estimates with the training seed as the unit (the method of rliable, written plainly).

A policy's results on one (task, family, noise) cell are a score matrix ``(S, C)``: success (0/1) of
each of its S training seeds (a scripted policy is one seed) on each of the C suite cases.

- :func:`seed_interval`: the mean success with rliable's stratified bootstrap (Agarwal et al.,
  "Deep RL at the Edge of the Statistical Precipice", 2021): for every case (stratum), the seeds
  are resampled with replacement, independently of the other cases; the interval is the percentile
  interval of the resampled means. It measures how much the result depends on which seeds were
  trained; for one seed it is a point.
- :func:`case_interval`: the same mean with the cases resampled (paired across seeds): how much the
  result depends on which cases the suite drew.

rliable itself (1.2) installs but does not import beside the pandas that SB3's tooling brings
(its ``arch`` dependency fails), hence this plain version; tests check it on data whose bootstrap
distribution is known exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
