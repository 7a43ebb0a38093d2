"""``results/report.md``: the comparison as a person reads it (verdicts, tables, figures, the suite, how to read them).

It leads with the aggregate verdicts against PCS per task and noise level (:func:`aggregate_table`),
then the per-cell tables, one per task and noise level with the families as columns.
:func:`verdict_table` renders the aggregate verdicts of one task for the README.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.step.params import TASK_SPECS, TASKS
from baselines.statistics import BOOTSTRAP_REPS, POWER, SIGNIFICANCE
from training.atomic import atomic_write_text
from training.comparison.evaluation import NO_DIFFERENCE, Episode, difference_text, paired_table, points, task_table
from training.comparison.failures import failure_counts, failure_table
from training.comparison.suite import FAMILY_ORDER, Case


def _suite_table(suite: Sequence[Case], episodes: Sequence[Episode]) -> str:
    """Per family and task: cases, holdable goals, median goal rate, cases PCS has a plan for."""
    lines = [
        "| family | task | cases | holdable goals | median goal rate [1/time] | PCS has a plan |",
        "|---|---|---|---|---|---|",
    ]
    keys = sorted({(c.family, c.task) for c in suite}, key=lambda k: (FAMILY_ORDER.get(k[0], 99), TASKS.index(k[1])))
    for family, task in keys:
        mine = [c for c in suite if (c.family, c.task) == (family, task)]
        pcs = {e.index: e for e in episodes if e.policy == "pcs" and (e.family, e.task) == (family, task)}
        planned = f"{sum(not e.note for e in pcs.values())} / {len(pcs)}" if pcs else "-"
        rates = np.array([c.goal_rate for c in mine])
        lines.append(
            f"| {family} | {task} | {len(mine)} | {int((rates > 0).sum())} | {np.median(rates):.4f} | {planned} |"
        )
    return "\n".join(lines)


HEADLINE_NOISE = 1.0  # the environment's default noise level


def headline_table(rows: Sequence[dict[str, Any]], noise: float = HEADLINE_NOISE) -> str:
    """One row per family, one column per policy and task: mean success at ``noise`` (learned agents:
    the mean of their seeds). The README's table."""
    at = [r for r in rows if r["noise"] == noise]
    if not at:
        return f"No results at noise {noise:g} in this run."
    policies = list(dict.fromkeys(r["policy"] for r in at))
    tasks = [t for t in TASKS if any(r["task"] == t for r in at)]
    columns = [(p, t) for t in tasks for p in policies if any((r["policy"], r["task"]) == (p, t) for r in at)]
    families = sorted({r["family"] for r in at}, key=lambda f: FAMILY_ORDER.get(f, 99))
    cell = {(r["policy"], r["task"], r["family"]): r for r in at}
    lines = [
        "| family | " + " | ".join(f"{p}, {t}" for p, t in columns) + " |",
        "|---|" + "---|" * len(columns),
    ]
    for family in families:
        values = [cell.get((p, t, family)) for p, t in columns]
        lines.append(
            f"| {family} | " + " | ".join("-" if r is None else f"{r['success_rate']:.0%}" for r in values) + " |"
        )
    return "\n".join(lines)


def _seed_table(rows: Sequence[dict[str, Any]]) -> str:
    """Per-seed success rates of the policies with several seeds."""
    learned = [r for r in rows if r["seeds"] > 1]
    if not learned:
        return "No policy with several training seeds in this run."
    lines = [
        "| policy | task | family | noise | per-seed success | mean (seed-level 95% interval) |",
        "|---|---|---|---|---|---|",
    ]
    for r in learned:
        per_seed = ", ".join(f"{v:.0%}" for v in r["per_seed"])
        lines.append(
            f"| {r['policy']} | {r['task']} | {r['family']} | {r['noise']:g} | {per_seed} | "
            f"{r['success_rate']:.0%} ({r['seed_ci_low']:.0%}-{r['seed_ci_high']:.0%}) |"
        )
    return "\n".join(lines)


P_DECIMALS = (0.01, 0.001)  # p-values at or above these get two / three decimals (p_text)


def p_text(p: float) -> str:
    """A p-value for a table: two decimals down to 0.01, three down to 0.001, then one significant
    digit in exponent form (``3e-05``)."""
    if p >= P_DECIMALS[0]:
        return f"{p:.2f}"
    if p >= P_DECIMALS[1]:
        return f"{p:.3f}"
    return f"{p:.0e}"


def _sorted_levels(rows: Sequence[Mapping[str, Any]], task: str) -> list[float]:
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
      and [L, H] its interval (``low``, ``high``), every number ``round(100 * value)`` (Python's round);
      ``-`` where the policy has no row at that level. As a regular expression:
      ``(\\d+)% vs (\\d+)%, ([+-]\\d+) \\[([+-]\\d+), ([+-]\\d+)\\]( \\*\\*(ahead|behind)\\*\\*)?``.
    - The verdict is the aggregate's: Holm-adjusted p below 0.05 over every row of the run's aggregate.
    """
    mine = [r for r in aggregate if r["task"] == task]
    if not mine:
        return f"No aggregate rows for {task}."
    levels = _sorted_levels(mine, task)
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


def _verdict_method(aggregate: Sequence[Mapping[str, Any]]) -> str:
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


def write_report(
    path: Path,
    header: str,
    rows: Sequence[dict[str, Any]],
    suite: Sequence[Case],
    episodes: Sequence[Episode],
    figures: Mapping[str, Path],
    skipped: Sequence[str],
    paired: Sequence[dict[str, Any]] = (),
    aggregate: Sequence[dict[str, Any]] = (),
    snapshots: str = "",
) -> None:
    """Write the markdown report (``snapshots``: a sentence on agents trained under older rules, shown
    under the header) (figures are referenced relative to ``path``'s folder): the aggregate
    verdicts first (when ``aggregate`` has rows), then the suite, the success and paired tables per
    task and noise level, the figures, per-seed rates and endings."""
    tasks = [task for task in TASKS if any(r["task"] == task for r in rows)]
    parts = [
        "# ActuatorNet comparison",
        "",
        f"Written by `python -m training.comparison`: {header}.",
        "",
        *([snapshots, ""] if snapshots else []),
        "**Tasks.** *reach*: the element's position at the end of a step is within 1 unit of the goal "
        "(a fly-by counts). *hold*: it stays within 1 unit for 200 consecutive time units (40 steps), "
        "the paper's task of bringing it to rest at the goal; leaving resets the count. "
        f"Hold goals are holdable with a rate of at least {TASK_SPECS['hold'].goal_rate} per time unit.",
        "",
    ]
    if aggregate:
        reference = aggregate[0]["reference"]
        parts += [f"## Verdicts against {reference}", "", _verdict_method(aggregate), ""]
        for task in tasks:
            for noise in _sorted_levels(aggregate, task):
                parts += [f"### {task}, noise {noise:g}", "", aggregate_table(aggregate, task, noise), ""]
                parts += [aggregate_note(aggregate, task, noise), ""]
    parts += [
        "## The suite",
        "",
        _suite_table(suite, episodes),
        "",
        f"## At the default noise (level {HEADLINE_NOISE:g})",
        "",
        headline_table(rows),
        "",
        "**How to read a success cell.** `86% [75-93] (79-84)`: mean success over the cases, then [its 95% "
        "Wilson score interval with n = the number of cases: how much the figure depends on which cases the "
        "suite drew; for several seeds it is taken on the seed-mean rate] and, for learned agents with several "
        "training seeds, (the seed-level 95% interval, stratified bootstrap over seeds: how much it depends on "
        "which seeds were trained), all in percent. Scripted policies are one seed.",
        "",
    ]
    for task in tasks:
        parts += [f"## Success: {task}", ""]
        for noise in sorted({r["noise"] for r in rows if r["task"] == task}):
            parts += [f"### {task}, noise {noise:g}", "", task_table(rows, task, noise), ""]
    if paired:
        reference = paired[0]["reference"]
        parts += [
            f"## Paired differences to {reference}",
            "",
            f"Every policy runs the same cases as `{reference}`, so the comparison is per case: each cell is the "
            f"policy's mean success minus {reference}'s, in percentage points, with the 95% interval of a paired "
            "bootstrap over the cases (each drawn case's seeds resampled too). The test is the permutation "
            "test of the verdict tables above, per cell, and the cells of one table (one task and noise level, "
            "every policy and family) are one Holm family: **ahead** / **behind** only where the Holm-adjusted "
            f"p < {SIGNIFICANCE:g}; every other cell is *no difference detected* at this suite size, not a tie. "
            "The minimum detectable difference under each table is the true difference the corrected test would "
            f"find with {POWER:.0%} power (normal approximation of each cell's permutation null, at the table's "
            "Bonferroni level, Holm's strictest step). `paired.json` holds every cell's p, p_holm, interval and "
            "mdd.",
            "",
        ]
        for task in tasks:
            for noise in _sorted_levels(paired, task):
                parts += [f"### {task}, noise {noise:g}", "", paired_table(paired, task, noise), ""]
                parts += [paired_note(paired, task, noise), ""]
    parts += ["## Success against noise", "", f"![success against noise]({figures['success'].name})", ""]
    for task in tasks:
        key = f"trajectories_{task}"
        if key in figures:
            parts += [f"## Trajectories: {task}", "", f"![trajectories, {task}]({figures[key].name})", ""]
    if "layouts" in figures:
        parts += [
            "## Agents beside PCS on unseen layouts",
            "",
            f"![unseen random layouts]({figures['layouts'].name})",
            "",
        ]
    parts += ["## Learned agents, seed by seed", "", _seed_table(rows), "", "## How episodes ended", "",
              "Per policy and task over every family and noise level: each ending, and where a planner refused a "
              "case, the refusal's code instead (PCS's `final_squeeze`: the goal is no feasible minimum of the "
              "squeeze it may use; `no_path`, `start_blocked`, ...: `baselines/pcs/settings.py`).", "",
              failure_table(failure_counts(episodes, key=lambda e: (e.policy, e.task))), ""]  # fmt: skip
    if skipped:
        parts += ["## Not run", "", "Agents trained for other observation or action spaces:", ""]
        parts += [f"- {note}" for note in skipped] + [""]
    atomic_write_text(path, "\n".join(parts))
