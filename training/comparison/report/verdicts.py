"""The verdicts against PCS as tables and notes: the aggregate per task and noise level
(:func:`aggregate_table`, :func:`verdict_table`), the p-values as printed (:func:`p_text`), and
what each test could detect (:func:`paired_note`, :func:`aggregate_note`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from baselines.statistics import BOOTSTRAP_REPS, POWER, SIGNIFICANCE
from training.comparison.analysis import NO_DIFFERENCE
from training.comparison.report.tables import difference_text, points

P_DECIMALS = (0.01, 0.001)  # p-values at or above these get two / three decimals (p_text)


def p_text(p: float) -> str:
    """A p-value for a table: two decimals down to 0.01, three down to 0.001, then one significant
    digit in exponent form (``3e-05``)."""
    if p >= P_DECIMALS[0]:
        return f"{p:.2f}"
    if p >= P_DECIMALS[1]:
        return f"{p:.3f}"
    return f"{p:.0e}"


def sorted_levels(rows: Sequence[Mapping[str, Any]], task: str) -> list[float]:
    """The noise levels of ``task``'s rows, lowest first."""
    return sorted({r["noise"] for r in rows if r["task"] == task})


def _families_text(row: Mapping[str, Any], most: int) -> str:
    """``""``, or `` (4 of 7 families)`` where ``row`` pools fewer families than ``most``."""
    return f" ({len(row['families'])} of {most} families)" if len(row["families"]) < most else ""


def aggregate_table(aggregate: Sequence[Mapping[str, Any]], task: str, noise: float) -> str:
    """Markdown: every policy against the reference on ``task`` at ``noise``, pooled over the families.

    Columns: policy; cases pooled (with ``(k of K families)`` where fewer than the most any row of
    the table pools); the policy's and the reference's mean success; the difference in percentage
    points [95% stratified paired bootstrap interval]; P(policy > reference) [95% interval]; the
    permutation test's p; Holm's adjusted p over every aggregate row of the run; the verdict."""
    mine = [r for r in aggregate if r["task"] == task and r["noise"] == noise]
    if not mine:
        return f"No aggregate rows for {task} at noise {noise:g}."
    reference = mine[0]["reference"]
    most = max(len(r["families"]) for r in mine)
    lines = [
        f"| policy | cases | success | {reference} | difference [95%] | P(X > {reference}) [95%] | p | p (Holm) "
        "| verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in mine:
        lines.append(
            f"| {r['policy']} | {r['cases']}{_families_text(r, most)} | {points(r['policy_success'])}% | "
            f"{points(r['reference_success'])}% | {difference_text(r)} | {r['improvement_probability']:.2f} "
            f"[{r['improvement_low']:.2f}, {r['improvement_high']:.2f}] | {p_text(r['p'])} | {p_text(r['p_holm'])} | "
            f"{r['verdict']} |"
        )
    return "\n".join(lines)


def verdict_table(aggregate: Sequence[Mapping[str, Any]], task: str) -> str:
    """Markdown for the README: the aggregate verdicts of ``task``, a row per policy, a column per noise level.

    The exact format (a README test may parse it against ``results/aggregate.json``)::

        | policy | noise 0 | noise 1 | noise 2 |
        |---|---|---|---|
        | ppo-set | 86% vs 97%, -11 [-14, -8] **behind** | ... | ... |
        | ppo (4 of 7 families) | 40% vs 97%, -57 [-62, -52] **behind** | ... | ... |

    - The header is ``| policy |`` then ``noise {level:g} |`` for every noise level of ``task`` in
      ``aggregate``, ascending; the second line is ``|---|`` and one ``---|`` per level.
    - A row per policy, in the order of ``aggregate``. Its first cell is the policy's name, followed
      by `` ({k} of {K} families)`` where its rows pool fewer families (``k``: the most of its rows)
      than the most any row of ``task`` pools (``K``).
    - A cell is ``{S}% vs {R}%, {D:+d} [{L:+d}, {H:+d}]``, then `` **ahead**`` or `` **behind**``
      where that is the verdict (nothing for "no difference detected"): S and R the policy's and the
      reference's mean success (``policy_success``, ``reference_success``), D the difference ``difference``
      and [L, H] its interval (``low``, ``high``), every number ``round(100 * value)`` (Python's round),
      a negative D, L or H that rounds to 0 written ``-0`` (:func:`~training.comparison.report.tables.signed_points`);
      ``-`` where the policy has no row at that level. As a regular expression:
      ``(\\d+)% vs (\\d+)%, ([+-]\\d+) \\[([+-]\\d+), ([+-]\\d+)\\]( \\*\\*(ahead|behind)\\*\\*)?``.
    - The verdict is the aggregate's: Holm-adjusted p below 0.05 over every row of the run's aggregate.
    """
    mine = [r for r in aggregate if r["task"] == task]
    if not mine:
        return f"No aggregate rows for {task}."
    levels = sorted_levels(mine, task)
    most = max(len(r["families"]) for r in mine)
    cells = {(r["policy"], r["noise"]): r for r in mine}
    lines = [
        "| policy | " + " | ".join(f"noise {level:g}" for level in levels) + " |",
        "|---|" + "---|" * len(levels),
    ]
    for policy in dict.fromkeys(r["policy"] for r in mine):
        pooled = max(len(r["families"]) for r in mine if r["policy"] == policy)
        name = policy + (f" ({pooled} of {most} families)" if pooled < most else "")
        texts = []
        for level in levels:
            r = cells.get((policy, level))
            if r is None:
                texts.append("-")
                continue
            mark = f" **{r['verdict']}**" if r["verdict"] != NO_DIFFERENCE else ""
            texts.append(
                f"{points(r['policy_success'])}% vs {points(r['reference_success'])}%, {difference_text(r)}{mark}"
            )
        lines.append(f"| {name} | " + " | ".join(texts) + " |")
    return "\n".join(lines)


def _detectable(rows: Sequence[Mapping[str, Any]], tests: int) -> str:
    """The sentence on ``rows``' minimum detectable differences (their ``mdd``, at level alpha / ``tests``)."""
    detectable = sorted(r["mdd"] for r in rows if r["mdd"] is not None)
    if not detectable:
        return " Every row is identical on every case: nothing to size a test by."
    median = float(np.median(detectable))
    text = (
        f" Minimum detectable difference ({POWER:.0%} power at the Bonferroni level {SIGNIFICANCE:g}/{tests}, "
        f"from each row's own discordance): "
    )
    if len(detectable) == 1:
        text += f"{points(median)} points"
    else:
        text += f"median {points(median)} points, {points(detectable[0])} to {points(detectable[-1])}"
    if median > 1.0:  # more than the largest possible difference
        text += " (over 100 points: at this case count no difference can be detected)"
    identical = len(rows) - len(detectable)
    return text + (f"; {identical} identical on every case." if identical else ".")


def paired_note(paired: Sequence[Mapping[str, Any]], task: str, noise: float) -> str:
    """The line under a paired table: its Holm family, the verdicts it holds and its minimum detectable differences."""
    mine = [r for r in paired if r["task"] == task and r["noise"] == noise]
    if not mine:
        return ""
    counts = {v: sum(r["verdict"] == v for r in mine) for v in ("ahead", "behind")}
    cases = sorted({r["cases"] for r in mine})
    return (
        f"Holm over the {len(mine)} cells of this table ({'/'.join(str(c) for c in cases)} cases each): "
        f"{counts['ahead']} ahead, {counts['behind']} behind, the rest no difference detected."
    ) + _detectable(mine, mine[0]["holm_tests"])


def aggregate_note(aggregate: Sequence[Mapping[str, Any]], task: str, noise: float) -> str:
    """The line under an aggregate table: its cases and its rows' minimum detectable differences."""
    mine = [r for r in aggregate if r["task"] == task and r["noise"] == noise]
    if not mine:
        return ""
    cases = sorted({r["cases"] for r in mine})
    return f"{'/'.join(str(c) for c in cases)} cases pooled." + _detectable(mine, mine[0]["holm_tests"])


def verdict_method(aggregate: Sequence[Mapping[str, Any]]) -> str:
    """The paragraph above the aggregate tables: what each column is and how the verdict is taken."""
    reference = aggregate[0]["reference"]
    return (
        f"Every policy against `{reference}` per task and noise level, pooled over all the families both ran "
        "(each case weighs the same; `aggregate.json`). *difference*: mean success minus the reference's, in "
        "percentage points, per case the policy's mean over its training seeds minus the reference's; its "
        f"95% interval is a paired bootstrap ({BOOTSTRAP_REPS} replicates) stratified by family: the cases "
        "are resampled within their family, and each drawn case's seeds with replacement (rliable's "
        f"stratified bootstrap at the seed level). *P(X > {reference})*: the probability of improvement of "
        "Agarwal et al. (NeurIPS 2021), per case P(x > y) + P(x = y)/2 over all pairs of a seed and a "
        "reference run, averaged over the cases; for success/failure it is exactly (1 + difference)/2. "
        "*p*: the permutation test that exchanges runs within each case (under no difference a case's "
        "seeds and the reference's run are exchangeable), statistic the summed per-case difference, "
        "two-sided, computed exactly; for one seed against one run it is exact McNemar. *p (Holm)*: "
        f"Holm's step-down correction over all {len(aggregate)} rows of these tables. **ahead** / **behind** "
        f"only where p (Holm) < {SIGNIFICANCE:g}; otherwise *no difference detected*, which is not a tie: "
        "the interval says how large a difference could still be. The interval is not corrected for the many "
        "rows and, with few cases that differ, is narrower than the exact test: the verdict reads the test."
    )
