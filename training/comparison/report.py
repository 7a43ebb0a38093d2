"""``results/report.md``: the comparison as a person reads it (leaderboard, verdicts, tables, figures, the suite).

It leads with the leaderboard (:func:`leaderboard`, also ``results/leaderboard.json``): per task,
a row per policy with its success per family at the default noise, its pooled difference to PCS
with its interval and the verdict. Then the aggregate verdicts against PCS per task and noise level
(:func:`aggregate_table`), and the per-cell tables, one per task and noise level with the families
as columns: no table is wider than 12 columns. :func:`leaderboard_page` is the docs page of a
leaderboard, :func:`short_leaderboard_table` the README's; :func:`verdict_table` renders the
aggregate verdicts of one task at every noise level.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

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


HEADLINE_NOISE = 1.0  # the environment's default noise level (ActuatorNetEnv's noise=1.0): the leaderboard's
REFERENCE = "reference"  # the leaderboard's verdict for the reference itself


def _leaderboard_noise(rows: Sequence[Mapping[str, Any]], noise: float) -> float:
    """``noise`` if the run has it, else the run's level nearest to it (the lower of two as near)."""
    levels = sorted({float(r["noise"]) for r in rows})
    if not levels or noise in levels:
        return noise
    return min(levels, key=lambda level: (abs(level - noise), level))


def leaderboard(
    rows: Sequence[Mapping[str, Any]],
    aggregate: Sequence[Mapping[str, Any]],
    noise: float = HEADLINE_NOISE,
    run: str = "",
) -> dict[str, Any]:
    """The leaderboard of a comparison (``leaderboard.json``): per task, every policy at ``noise``
    (the default level; the run's nearest level if it has no results there), ranked by its pooled
    difference to the reference.

    ``rows`` are the summary rows (``summary.json`` / ``.csv``: ``policy``, ``task``, ``family``,
    ``noise``, ``cases``, ``success_rate``), ``aggregate`` the aggregate rows (``aggregate.json``);
    ``run`` describes the run (the report's header). The result::

        {"run": ..., "noise": 1.0, "reference": "pcs", "families": [...], "holm_tests": 81,
         "tasks": {"reach": [entry, ...], "hold": [...]}}

    An entry: ``policy``; ``families``: its success per family (the seed mean), only where it
    ran; ``cases`` and ``success``: its mean success over all of them (each case weighs the same);
    and, from its aggregate row at ``noise``, ``compared_families`` (pooled with the reference),
    ``reference_success`` (the reference's on those), ``difference`` [``low``, ``high``] (the 95%
    stratified paired bootstrap interval), ``p_holm`` (Holm over the ``holm_tests`` aggregate rows)
    and ``verdict`` (``ahead`` / ``behind`` / ``no difference detected``); the reference's own
    entry has ``difference`` 0 and ``verdict`` ``"reference"``; a policy without an aggregate row
    has ``difference`` and ``verdict`` ``None``. The order: by ``difference``, highest first, the
    reference at 0 among them; then the policies without one, by ``success``; ties keep the order
    of ``rows``. ``reference`` is ``None`` where ``aggregate`` is empty.
    """
    noise = _leaderboard_noise(rows, noise)
    at = [r for r in rows if float(r["noise"]) == noise]
    families = sorted({str(r["family"]) for r in at}, key=lambda f: FAMILY_ORDER.get(f, len(FAMILY_ORDER)))
    reference = str(aggregate[0]["reference"]) if aggregate else None
    tasks: dict[str, list[dict[str, Any]]] = {}
    for task in [t for t in TASKS if any(r["task"] == t for r in at)]:
        pooled = {r["policy"]: r for r in aggregate if r["task"] == task and float(r["noise"]) == noise}
        entries = []
        for policy in dict.fromkeys(str(r["policy"]) for r in at if r["task"] == task):
            cells = {str(r["family"]): r for r in at if (r["task"], r["policy"]) == (task, policy)}
            cases = sum(int(r["cases"]) for r in cells.values())
            entry: dict[str, Any] = {
                "policy": policy,
                "families": {f: float(cells[f]["success_rate"]) for f in families if f in cells},
                "cases": cases,
                "success": sum(float(r["success_rate"]) * int(r["cases"]) for r in cells.values()) / cases,
                "compared_families": None, "reference_success": None, "difference": None, "low": None,
                "high": None, "p_holm": None, "verdict": None,
            }  # fmt: skip
            mine = pooled.get(policy)
            if mine is not None:
                entry |= {key: mine[key] for key in ("reference_success", "difference", "low", "high", "p_holm")}
                entry |= {"compared_families": list(mine["families"]), "verdict": mine["verdict"]}
            elif policy == reference:
                entry |= {"reference_success": entry["success"], "difference": 0.0, "verdict": REFERENCE}
            entries.append(entry)
        entries.sort(key=lambda e: (0, -e["difference"]) if e["difference"] is not None else (1, -e["success"]))
        tasks[task] = entries
    return {
        "run": run,
        "noise": noise,
        "reference": reference,
        "families": families,
        "holm_tests": len(aggregate),
        "tasks": tasks,
    }


def _entry_name(entry: Mapping[str, Any], families: int) -> str:
    """The policy's name, then `` (k of K families)`` where it was compared on fewer families than the board has."""
    compared = entry["compared_families"]
    fewer = compared is not None and len(compared) < families
    return str(entry["policy"]) + (f" ({len(compared)} of {families} families)" if fewer else "")


def _entry_difference(entry: Mapping[str, Any]) -> str:
    if entry["verdict"] == REFERENCE:
        return "0"
    return "-" if entry["difference"] is None else difference_text(entry)


def leaderboard_table(board: Mapping[str, Any], task: str) -> str:
    """Markdown: the leaderboard of ``task`` (:func:`leaderboard`), a row per policy in its order.

    Columns: policy (`` (k of K families)`` where it was compared with the reference on fewer
    families than the board has); its success per family (``-`` where it did not run); *all*: its
    success over every case it ran; *vs {reference} [95%]*: the pooled difference in percentage
    points with its interval (``0`` for the reference itself); the verdict."""
    entries = board["tasks"].get(task)
    if not entries:
        return f"No results for {task}."
    families = board["families"]
    versus = f"vs {board['reference']} [95%]" if board["reference"] else "vs reference"
    lines = [
        "| policy | " + " | ".join(families) + f" | all | {versus} | verdict |",
        "|---|" + "---|" * (len(families) + 3),
    ]
    for e in entries:
        cells = [f"{points(e['families'][f])}%" if f in e["families"] else "-" for f in families]
        lines.append(
            f"| {_entry_name(e, len(families))} | " + " | ".join(cells)
            + f" | {points(e['success'])}% | {_entry_difference(e)} | {e['verdict'] or '-'} |"
        )  # fmt: skip
    return "\n".join(lines)


README_TOP = 5  # the README's leaderboards: the best ranked policies, and ALWAYS_SHOWN
ALWAYS_SHOWN = ("pcs", "pcs-paper")  # the planner and the paper's method alone


def short_leaderboard_table(
    board: Mapping[str, Any], task: str, top: int = README_TOP, always: Sequence[str] = ALWAYS_SHOWN
) -> str:
    """Markdown for the README: the first ``top`` policies of ``task``'s leaderboard and those of
    ``always`` below them, in the leaderboard's order; columns policy, *success* (over every case
    it ran), *vs {reference} [95%]*, verdict (as in :func:`leaderboard_table`)."""
    entries = board["tasks"].get(task)
    if not entries:
        return f"No results for {task}."
    shown = [e for k, e in enumerate(entries) if k < top or e["policy"] in always]
    families = len(board["families"])
    lines = [f"| policy | success | vs {board['reference']} [95%] | verdict |", "|---|---|---|---|"]
    for e in shown:
        lines.append(
            f"| {_entry_name(e, families)} | {points(e['success'])}% | {_entry_difference(e)} | {e['verdict'] or '-'} |"
        )
    return "\n".join(lines)


def _leaderboard_method(board: Mapping[str, Any]) -> str:
    """The paragraph above the leaderboard tables: what the columns are."""
    reference = board["reference"]
    text = (
        f"Success at noise {board['noise']:g} (the environment's default level) per family, mean over a "
        "learned agent's training seeds; *all*: over every case the policy ran"
    )
    if reference is None:
        return text + ". No verdicts: the reference, pcs, was not among the policies."
    return text + (
        f"; *vs {reference} [95%]*: its success minus {reference}'s on the same cases, in percentage points, "
        "with the 95% paired bootstrap interval stratified by family; the verdict is the exact permutation "
        f"test's, Holm-corrected over all {board['holm_tests']} verdicts of the run: **ahead** / **behind** "
        f"only where the adjusted p < {SIGNIFICANCE:g}, *no difference detected* otherwise (not a tie). "
        f"Ranked by the difference ({reference} itself at 0)."
    )


def leaderboard_markdown(board: Mapping[str, Any], level: int = 2) -> str:
    """Markdown: the explanation of the columns and a leaderboard table per task, each under a
    heading of ``level``."""
    parts = [_leaderboard_method(board), ""]
    for task in board["tasks"]:
        parts += [f"{'#' * level} {task}", "", leaderboard_table(board, task), ""]
    return "\n".join(parts).rstrip("\n")


LEADERBOARD_PAGE_NOTE = (
    "<!-- Generated from results/leaderboard.json by python -m training.comparison.publish; do not edit. -->"
)


def leaderboard_page(board: Mapping[str, Any]) -> str:
    """The docs page ``docs/leaderboard.md`` of a leaderboard (:func:`leaderboard`)."""
    return "\n".join(
        [
            "# Leaderboard",
            "",
            LEADERBOARD_PAGE_NOTE,
            "",
            f"The published comparison ([the full report](results/report.md), [how it is run](comparison.md)): "
            f"{board['run']}."
            if board["run"]
            else "The published comparison ([the full report](results/report.md)).",
            "",
            leaderboard_markdown(board),
            "",
        ]
    )


def terminal_text(board: Mapping[str, Any], report: Path) -> str:
    """What the comparison prints first: the leaderboard, then where the rest is."""
    return "\n".join(
        [
            f"# Leaderboard at noise {board['noise']:g}",
            "",
            leaderboard_markdown(board),
            "",
            f"The rest is in {report}: the verdicts against the reference at every noise level, the suite, "
            "success and paired differences per family and noise level with their intervals, the figures, "
            "per-seed rates and how episodes ended.",
        ]
    )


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
      and [L, H] its interval (``low``, ``high``), every number ``round(100 * value)`` (Python's round),
      a negative D, L or H that rounds to 0 written ``-0`` (:func:`~training.comparison.evaluation.signed_points`);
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


class Skipped(NamedTuple):
    """An agent the comparison did not run on a (family, task): trained for other spaces."""

    policy: str
    seed: int
    family: str
    task: str


def _skipped_groups(skipped: Sequence[Skipped]) -> list[tuple[str, str, list[int], list[str]]]:
    """``(policy, task, seeds, families)`` per policy and task of ``skipped``, in their first order
    (the families in the suite's order)."""
    groups: dict[tuple[str, str], tuple[set[int], set[str]]] = {}
    for s in skipped:
        seeds, families = groups.setdefault((s.policy, s.task), (set(), set()))
        seeds.add(s.seed)
        families.add(s.family)
    return [
        (policy, task, sorted(seeds), sorted(families, key=lambda f: FAMILY_ORDER.get(f, len(FAMILY_ORDER))))
        for (policy, task), (seeds, families) in groups.items()
    ]


def skipped_table(skipped: Sequence[Skipped]) -> str:
    """Markdown: the agents not run, a row per policy and task: its seeds and the families skipped."""
    lines = ["| policy | task | seeds | families not run |", "|---|---|---|---|"]
    for policy, task, seeds, families in _skipped_groups(skipped):
        lines.append(f"| {policy} | {task} | {', '.join(map(str, seeds))} | {', '.join(families)} |")
    return "\n".join(lines)


def skipped_lines(skipped: Sequence[Skipped]) -> list[str]:
    """The terminal's lines of the agents not run: one per policy and task."""
    return [
        f"not run (trained for other spaces): {policy} on {task}, seeds {', '.join(map(str, seeds))}: "
        f"{', '.join(families)}"
        for policy, task, seeds, families in _skipped_groups(skipped)
    ]


def _link(figure: Path, folder: Path) -> str:
    """``figure``'s path from ``folder`` (the report's), with forward slashes (symbolic links not
    followed: a link to a figure is named as the link)."""
    return Path(os.path.relpath(figure, folder)).as_posix()


def write_report(
    path: Path,
    header: str,
    rows: Sequence[dict[str, Any]],
    suite: Sequence[Case],
    episodes: Sequence[Episode],
    figures: Mapping[str, Path],
    skipped: Sequence[Skipped],
    paired: Sequence[dict[str, Any]] = (),
    aggregate: Sequence[dict[str, Any]] = (),
    snapshots: str = "",
    board: Mapping[str, Any] | None = None,
) -> None:
    """Write the markdown report (``snapshots``: a sentence on agents trained under older rules, shown
    under the header; figures are referenced by their path from ``path``'s folder): the leaderboard
    first (``board``, else :func:`leaderboard` of ``rows`` and ``aggregate``), then the aggregate
    verdicts per noise level (when ``aggregate`` has rows), the suite, the success and paired tables
    per task and noise level, the figures, per-seed rates, endings and the agents not run."""
    tasks = [task for task in TASKS if any(r["task"] == task for r in rows)]
    board = leaderboard(rows, aggregate, run=header) if board is None else board
    folder = path.parent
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
        f"## Leaderboard (noise {board['noise']:g})",
        "",
        leaderboard_markdown(board, level=3),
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
    ]
    for task in tasks:
        parts += [f"## Success: {task}", ""]
        if task == tasks[0]:
            parts += [
                "**How to read a success cell.** `86% [75-93] (79-84)`: mean success over the cases, then [its 95% "
                "Wilson score interval with n = the number of cases: how much the figure depends on which cases "
                "the suite drew; for several seeds it is taken on the seed-mean rate] and, for learned agents with "
                "several training seeds, (the seed-level 95% interval, stratified bootstrap over seeds: how much "
                "it depends on which seeds were trained), all in percent. Scripted policies are one seed.",
                "",
            ]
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
    parts += ["## Success against noise", "", f"![success against noise]({_link(figures['success'], folder)})", ""]
    for task in tasks:
        key = f"trajectories_{task}"
        if key in figures:
            parts += [f"## Trajectories: {task}", "", f"![trajectories, {task}]({_link(figures[key], folder)})", ""]
    if "layouts" in figures:
        parts += [
            "## Agents beside PCS on unseen layouts",
            "",
            f"![unseen random layouts]({_link(figures['layouts'], folder)})",
            "",
        ]
    parts += ["## Learned agents, seed by seed", "", _seed_table(rows), "", "## How episodes ended", "",
              "Per policy and task over every family and noise level: each ending, and where a planner refused a "
              "case, the refusal's code instead (PCS's `final_squeeze`: the goal is no feasible minimum of the "
              "squeeze it may use; `no_path`, `start_blocked`, ...: `baselines/pcs/settings.py`).", "",
              failure_table(failure_counts(episodes, key=lambda e: (e.policy, e.task))), ""]  # fmt: skip
    if skipped:
        parts += ["## Not run", "", "Agents trained for other observation or action spaces than these families':", ""]
        parts += [skipped_table(skipped), ""]
    atomic_write_text(path, "\n".join(parts))
