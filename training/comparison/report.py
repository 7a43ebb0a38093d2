"""``results/report.md``: the comparison as a person reads it (tables, figures, the suite, how to read them)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.step.params import TASK_SPECS, TASKS
from training.atomic import atomic_write_text
from training.comparison.evaluation import Episode, paired_table, task_table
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


def _endings(episodes: Sequence[Episode]) -> str:
    """How the episodes ended, per policy and task (all families and noise levels)."""
    kinds = ("success", "collision", "hit_actuator", "exit", "time_limit", "crashed")
    lines = ["| policy | task | " + " | ".join(kinds) + " |", "|---|---|" + "---|" * len(kinds)]
    for policy in dict.fromkeys(e.policy for e in episodes):
        for task in [t for t in TASKS if any(e.task == t for e in episodes)]:
            mine = [e for e in episodes if (e.policy, e.task) == (policy, task)]
            if mine:
                counts = [sum(e.ending == k for e in mine) for k in kinds]
                lines.append(f"| {policy} | {task} | " + " | ".join(str(c) for c in counts) + " |")
    return "\n".join(lines)


def write_report(
    path: Path,
    header: str,
    rows: Sequence[dict[str, Any]],
    suite: Sequence[Case],
    episodes: Sequence[Episode],
    figures: Mapping[str, Path],
    skipped: Sequence[str],
    paired: Sequence[dict[str, Any]] = (),
) -> None:
    """Write the markdown report (figures are referenced relative to ``path``'s folder)."""
    tasks = [task for task in TASKS if any(r["task"] == task for r in rows)]
    parts = [
        "# ActuatorNet comparison",
        "",
        f"Written by `python -m training.comparison`: {header}.",
        "",
        "**Tasks.** *reach*: the element's position at the end of a step is within 1 unit of the goal "
        "(a fly-by counts). *hold*: it stays within 1 unit for 200 consecutive time units (40 steps), "
        "the paper's task of bringing it to rest at the goal; leaving resets the count. "
        f"Hold goals are holdable with a rate of at least {TASK_SPECS['hold'].goal_rate} per time unit.",
        "",
        "**How to read a cell.** Mean success over the cases, then [the case-level 95% interval: how much "
        "the figure depends on which cases the suite drew] and, for learned agents with several training "
        "seeds, (the seed-level 95% interval, stratified bootstrap over seeds: how much it depends on which "
        "seeds were trained). Scripted policies are one seed.",
        "",
        "## The suite",
        "",
        _suite_table(suite, episodes),
        "",
    ]
    parts += [f"## At the default noise (level {HEADLINE_NOISE:g})", "", headline_table(rows), ""]
    for task in tasks:
        parts += [f"## Success: {task}", "", task_table(rows, task), ""]
    if paired:
        parts += [
            "## Paired differences to pcs",
            "",
            "Every policy runs the same cases as `pcs`, so the right comparison is per case: each cell is the "
            "policy's mean success minus pcs's, in percentage points, with the 95% interval of a paired "
            "bootstrap over the cases (seeds averaged per case first). **win** / **loss** only where the "
            "interval excludes 0 and McNemar's exact test on the discordant cases agrees (p < 0.05); every "
            "other cell is a tie at this suite size. `paired.json` holds the discordant counts and p. The "
            "interval is over cases: for learned agents the seed-level spread is in the tables above.",
            "",
        ]
        for task in tasks:
            parts += [f"### {task}", "", paired_table(paired, task), ""]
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
              _endings(episodes), ""]  # fmt: skip
    if skipped:
        parts += ["## Not run", "", "Agents trained for other observation or action spaces:", ""]
        parts += [f"- {note}" for note in skipped] + [""]
    atomic_write_text(path, "\n".join(parts))
