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

from actuator_env import __version__
from actuator_env.step.params import TASK_SPECS, TASKS
from baselines.statistics import POWER, SIGNIFICANCE
from training.agents.entries import AgentEntry
from training.atomic import atomic_write_text
from training.comparison.evaluation import Episode
from training.comparison.failures import failure_counts, failure_table
from training.comparison.report.leaderboard import leaderboard, leaderboard_markdown
from training.comparison.report.tables import paired_table, task_table
from training.comparison.report.verdicts import (
    aggregate_note,
    aggregate_table,
    paired_note,
    sorted_levels,
    verdict_method,
)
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


def merge_note(merged: Sequence[Episode], folders: Sequence[Path], policies: Sequence[str]) -> str:
    """The header's account of ``--merge``: ``""`` without merged episodes, else how many episodes of
    which policies came from which earlier run folders (each named as it was given to ``--merge``)."""
    if not merged:
        return ""
    names = [p for p in policies if any(e.policy == p for e in merged)]
    where = ", ".join(f"`{folder}`" for folder in folders)
    return (
        f"; {len(merged)} more episodes, of {len(names)} polic{'y' if len(names) == 1 else 'ies'} not run now "
        f"({', '.join(names)}), merged from "
        f"the earlier run{'s' if len(folders) > 1 else ''} in {where} (`--merge`, the folder as given on the "
        "command line)"
    )


def retired_note(retired: Sequence[str]) -> str:
    """The header's account of the retired policies a default run leaves out: ``""`` for none, else
    their names and how to run them (``--all``)."""
    if not retired:
        return ""
    return f"; the retired policies {', '.join(retired)} not run (superseded by later ones; `--all` runs them too)"


# The opt-in planners the header names when a run left them out (they plan at every step or build
# roadmaps: longer than the main job's time), and PCS's ablations besides.
OPT_IN_PLANNERS = ("mpc", "roadmap")


def opt_in_note(policies: Sequence[str]) -> str:
    """The header's account of the opt-in planners a run left out: ``""`` when it ran them all,
    else their names and how to run them (``--policies``)."""
    left = [name for name in OPT_IN_PLANNERS if name not in policies]
    if not left:
        return ""
    return (
        f"; the opt-in planners {', '.join(left)} not run (`--policies pcs {' '.join(left)}` runs them; "
        "PCS's ablations likewise)"
    )


def snapshot_note(agents: Sequence[AgentEntry]) -> str:
    """One sentence naming the agents trained under a development snapshot (0.x), with its version:
    they are evaluated under this release's rules, but learned under others."""
    versions: dict[str, set[str]] = {}
    for agent in agents:
        if agent.from_snapshot:
            versions.setdefault(agent.name, set()).add(agent.package_version)
    if not versions:
        return ""
    named = ", ".join(f"`{name}` ({', '.join(sorted(v))})" for name, v in versions.items())
    return (
        f"Trained under development snapshots of the env (versions 0.x, whose rules differ from {__version__}'s; "
        f"the env card's version history says how): {named}. They are evaluated here under {__version__}'s rules."
    )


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
        parts += [f"## Verdicts against {reference}", "", verdict_method(aggregate), ""]
        for task in tasks:
            for noise in sorted_levels(aggregate, task):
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
            for noise in sorted_levels(paired, task):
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
