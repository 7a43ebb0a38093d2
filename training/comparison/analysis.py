"""The episodes summarized and compared with the reference (PCS).

:func:`summarize` gives each cell's success with its Wilson (case) and bootstrap (seed) intervals;
:func:`paired_rows` compares every policy with the reference per cell, Holm-corrected over the cells
of each (task, noise) table; :func:`aggregate_rows` does it per (task, noise) pooled over the
families, Holm-corrected over all of them (the statistics: :mod:`baselines.statistics`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from baselines.statistics import (
    SIGNIFICANCE,
    PairedComparison,
    holm,
    minimum_detectable_difference,
    paired_comparison,
    per_seed_rates,
    rate_interval,
    seed_interval,
)
from training.comparison.evaluation import Episode
from training.comparison.suite import FAMILY_ORDER

NO_DIFFERENCE = "no difference detected"  # the verdict where Holm's adjusted p is not below SIGNIFICANCE


def _score_matrix(eps: Sequence[Episode]) -> tuple[list[str], list[int], NDArray[np.float64]]:
    """The variants, the case indices and the success matrix ``(variants, cases)`` of one cell's episodes."""
    variants = sorted({e.variant for e in eps})
    indices = sorted({e.index for e in eps})
    scores = np.zeros((len(variants), len(indices)))
    for e in eps:
        scores[variants.index(e.variant), indices.index(e.index)] = float(e.success)
    return variants, indices, scores


def summarize(episodes: Sequence[Episode]) -> list[dict[str, Any]]:
    """One row per (policy, task, family, noise): per-seed success rates, their mean with the
    seed-level and case-level intervals, and the episode metrics.

    ``seed_ci_low/high``: rliable's stratified bootstrap over seeds (:func:`seed_interval`; a point
    for one seed). ``case_ci_low/high``: the 95% Wilson interval of the success rate with n = the
    number of cases (:func:`rate_interval`; for one seed the plain Wilson interval of successes /
    cases, for several the seed-mean rate at n = cases): how much the figure depends on which cases
    the suite drew. It does not collapse at 0% or 100%."""
    groups: dict[tuple[str, str, str, float], list[Episode]] = {}
    for ep in episodes:
        groups.setdefault((ep.policy, ep.task, ep.family, ep.noise), []).append(ep)
    rows = []
    for (policy, task, family, noise), eps in groups.items():
        variants, indices, scores = _score_matrix(eps)
        seeds = seed_interval(scores)
        cases = rate_interval(float(scores.mean()), len(indices))
        successes = [e.time for e in eps if e.success]
        finished = [e.final_distance for e in eps if not e.error]
        rows.append(
            {
                "policy": policy,
                "task": task,
                "family": family,
                "noise": noise,
                "seeds": len(variants),
                "cases": len(indices),
                "errors": sum(bool(e.error) for e in eps),
                "success_rate": seeds.mean,
                "per_seed": per_seed_rates(scores),
                "seed_ci_low": seeds.low,
                "seed_ci_high": seeds.high,
                "case_ci_low": cases.low,
                "case_ci_high": cases.high,
                "reached_rate": float(np.mean([e.reached for e in eps])),
                "time_to_success": float(np.mean(successes)) if successes else math.nan,
                "collision_rate": float(np.mean([e.collision for e in eps])),
                "exit_rate": float(np.mean([e.exited for e in eps])),
                "energy": float(np.mean([e.energy for e in eps])),
                "final_distance": float(np.mean(finished)) if finished else math.nan,
            }
        )
    return rows


Cell = tuple[str, str, str, float]  # (policy, task, family, noise)


def _runs(episodes: Sequence[Episode]) -> dict[Cell, dict[str, dict[int, float]]]:
    """Per (policy, task, family, noise): per variant (seed), each case's success."""
    cells: dict[Cell, dict[str, dict[int, float]]] = {}
    for ep in episodes:
        cells.setdefault((ep.policy, ep.task, ep.family, ep.noise), {}).setdefault(ep.variant, {})[ep.index] = float(
            ep.success
        )
    return cells


def _paired_matrices(
    mine: dict[str, dict[int, float]], theirs: dict[str, dict[int, float]]
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """``(policy (S, C), reference (R, C))`` on the cases every seed of both ran (``None`` if none)."""
    shared = set.intersection(*(set(v) for v in (*mine.values(), *theirs.values())))
    cases = sorted(shared)
    if not cases:
        return None
    a = np.array([[runs[c] for c in cases] for _, runs in sorted(mine.items())])
    b = np.array([[runs[c] for c in cases] for _, runs in sorted(theirs.items())])
    return a, b


def _comparison_fields(result: PairedComparison, seeds: int, runs: int) -> dict[str, Any]:
    return {
        "cases": result.cases,
        "seeds": seeds,
        "reference_runs": runs,
        "policy_success": result.policy_success,
        "reference_success": result.reference_success,
        "difference": result.difference.mean,
        "low": result.difference.low,
        "high": result.difference.high,
        "improvement_probability": result.improvement.mean,
        "improvement_low": result.improvement.low,
        "improvement_high": result.improvement.high,
        "cases_policy_higher": result.policy_higher,
        "cases_reference_higher": result.reference_higher,
        "p": result.p,
        "null_sd": result.null_sd,
    }


def verdict(difference: float, p_holm: float, alpha: float = SIGNIFICANCE) -> str:
    """``"ahead"`` / ``"behind"`` where the Holm-adjusted p is below ``alpha`` (by the difference's
    sign), else ``"no difference detected"``."""
    if p_holm < alpha:
        return "ahead" if difference > 0 else "behind"
    return NO_DIFFERENCE


def _correct(rows: list[dict[str, Any]], family: Callable[[dict[str, Any]], Any]) -> None:
    """Add ``p_holm``, ``holm_tests``, ``mdd`` and ``verdict`` to ``rows``, Holm within each ``family(row)``."""
    families: dict[Any, list[dict[str, Any]]] = {}
    for row in rows:
        families.setdefault(family(row), []).append(row)
    for members in families.values():
        for row, adjusted in zip(members, holm([r["p"] for r in members]), strict=True):
            row["p_holm"] = adjusted
            row["holm_tests"] = len(members)
            sd = row["null_sd"]
            row["mdd"] = minimum_detectable_difference(sd, len(members)) if sd > 0 else None
            row["verdict"] = verdict(row["difference"], adjusted)


def paired_rows(episodes: Sequence[Episode], reference: str = "pcs") -> list[dict[str, Any]]:
    """Every other policy against ``reference`` per (task, family, noise) cell, on the cases both ran
    (:func:`baselines.statistics.paired_comparison`, one stratum).

    Fields (``results/paired.json``): ``policy``, ``reference``, ``task``, ``family``, ``noise``;
    ``cases``, ``seeds`` (the policy's), ``reference_runs``; ``policy_success``,
    ``reference_success``; ``difference`` [``low``, ``high``]: mean difference in success with its
    95% paired bootstrap interval (cases resampled, and each drawn case's seeds); ``improvement_probability``
    [``improvement_low``, ``improvement_high``]: P(policy > reference), = (1 + difference) / 2 for
    success/failure; ``cases_policy_higher`` / ``cases_reference_higher``: cases whose seed mean is
    above / below the reference's (for reading, not a test); ``p``: the permutation test's two-sided
    p (runs exchanged within each case; exact); ``p_holm``: Holm-adjusted over the ``holm_tests``
    cells of the cell's table (same task and noise level: every policy x family); ``null_sd``: the
    permutation null's SD of the difference; ``mdd``: :func:`minimum_detectable_difference` at the
    table's Bonferroni level and 80% power (``None`` where the two agree on every case);
    ``verdict``: ``"ahead"`` / ``"behind"`` where ``p_holm < SIGNIFICANCE``, else
    ``"no difference detected"``."""
    cells = _runs(episodes)
    rows = []
    for (policy, task, family, noise), mine in cells.items():
        theirs = cells.get((reference, task, family, noise))
        if policy == reference or theirs is None:
            continue
        matrices = _paired_matrices(mine, theirs)
        if matrices is None:
            continue
        a, b = matrices
        result = paired_comparison([(a, b)])
        rows.append(
            {"policy": policy, "reference": reference, "task": task, "family": family, "noise": noise}
            | _comparison_fields(result, a.shape[0], b.shape[0])
        )
    _correct(rows, lambda r: (r["task"], r["noise"]))
    return rows


def aggregate_rows(episodes: Sequence[Episode], reference: str = "pcs") -> list[dict[str, Any]]:
    """Every other policy against ``reference`` per (task, noise), pooled over the families both ran
    (``results/aggregate.json``): the fields of :func:`paired_rows` without ``family`` and with
    ``families`` (the families pooled, in the suite's order). The bootstrap is stratified by family
    (cases resampled within their family, then each drawn case's seeds); the permutation test
    exchanges runs within each case of every family; the probability of improvement averages over
    all pooled cases (each case weighs the same). Holm's family is every row of the run's aggregate
    (every policy x task x noise level)."""
    cells = _runs(episodes)
    pooled: dict[tuple[str, str, float], list[tuple[str, NDArray[np.float64], NDArray[np.float64]]]] = {}
    for (policy, task, family, noise), mine in cells.items():
        theirs = cells.get((reference, task, family, noise))
        if policy == reference or theirs is None:
            continue
        matrices = _paired_matrices(mine, theirs)
        if matrices is not None:
            pooled.setdefault((policy, task, noise), []).append((family, *matrices))
    rows = []
    for (policy, task, noise), strata in pooled.items():
        strata.sort(key=lambda s: FAMILY_ORDER.get(s[0], len(FAMILY_ORDER)))
        result = paired_comparison([(a, b) for _, a, b in strata])
        rows.append(
            {"policy": policy, "reference": reference, "task": task, "noise": noise,
             "families": [family for family, _, _ in strata]}
            | _comparison_fields(result, min(a.shape[0] for _, a, _ in strata), min(b.shape[0] for *_, b in strata))
        )  # fmt: skip
    _correct(rows, lambda r: "all")
    return rows
