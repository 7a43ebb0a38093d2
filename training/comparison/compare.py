"""The main job: PCS, the heuristic baselines and the shipped agents on the benchmark suite.

Usage::

    python -m training.comparison                  # the test split (50 cases per family and task)
    python -m training.comparison --split dev      # the development split: tune and ablate here
    python -m training.comparison --quick          # a small suite (smoke test)
    python -m training.comparison --cases 20 --noise 0 1 --tasks hold --policies pcs greedy
    python -m training.comparison --address auto   # on the running Ray cluster of `ray start --head`

Both tasks (reach: touch the goal; hold: stay within the tolerance for 200 time units) on the
suite's seven families (:mod:`training.comparison.suite`: the paper preset, the paper layout with
random start/goal, random 8-, 12- and 20-actuator layouts, 10-actuator layouts without obstacles,
and the paper preset under the paper's own noise model) at noise 0, 1 and 2. The training seed is the unit:
each learned algorithm's seeds are its runs (a scripted policy is one), and every cell reports the
mean success with its 95% Wilson interval over the cases [in brackets] and, for several seeds, the
seed-level stratified-bootstrap interval (in parentheses).

Writes, in ``--out`` (default ``results/``):

- ``aggregate.json``: every policy against ``pcs`` per task and noise level, pooled over the
  families both ran (:func:`~training.comparison.analysis.aggregate_rows`): the difference with
  its family-stratified paired bootstrap interval, the probability of improvement, the
  permutation test's p, Holm's adjusted p over all the rows, and the verdict;
- ``paired.json``: the same per (task, family, noise) cell
  (:func:`~training.comparison.analysis.paired_rows`), Holm over each (task, noise) table's cells;
- ``leaderboard.json`` (:func:`~training.comparison.report.leaderboard.leaderboard`): per task, every policy's
  success per family at the default noise (1), its pooled difference to ``pcs`` with its interval
  and the verdict, ranked by the difference;
- ``report.md``: the leaderboard first, then the aggregate verdict tables per noise level, the
  success and paired tables per task and noise level (families as columns) and the figures;
- ``summary.json`` and ``.csv`` (a row per policy x task x family x noise), ``episodes.json``,
  ``cases.json``, ``success_vs_noise.png`` and ``trajectories_<task>.png``.

The terminal gets the leaderboard and where the rest is (``report.md``).

The batches (one policy on the cases of one family and task at one noise level,
:mod:`training.comparison.batches`) run on ``--jobs`` local processes, or with ``--address`` as Ray
tasks on a running Ray cluster (the ``ray`` extra): the same
episodes either way, written in the batches' order.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from actuator_env.cli import run_cli
from actuator_env.errors import ConfigError
from actuator_env.step.params import TASKS
from training.agents.policies import AgentEntry
from training.atomic import atomic_write_text
from training.comparison.analysis import aggregate_rows, paired_rows, summarize
from training.comparison.arguments import Options, parse_arguments
from training.comparison.batches import Job, run_on, suite_on, workers
from training.comparison.evaluation import Episode, episode_record
from training.comparison.report.document import (
    Skipped,
    merge_note,
    opt_in_note,
    retired_note,
    skipped_lines,
    snapshot_note,
    write_report,
)
from training.comparison.report.leaderboard import leaderboard, terminal_text
from training.comparison.report.plots import layouts_grid, success_grid, trajectory_grid
from training.comparison.suite import FAMILIES, Case

LAYOUT_POLICIES = ("pcs", "greedy-levels")  # drawn side by side on unseen random layouts, and one agent:
LAYOUT_AGENTS = ("dagger", "ppo-set-ft-log")  # the first of these the run has (dagger is retired: --all runs it)
LAYOUT_CASES = 4


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the comparison; returns the summary rows."""
    options = parse_arguments(argv, __doc__ or "")
    args = options.args
    started = time.perf_counter()
    with workers(args.jobs, args.address) as runner:  # started first: the workers start while the suite is drawn
        suite = suite_on(runner, options.cases_per_family, args.tasks, args.families, args.split)
        jobs = plan_jobs(suite, args.policies, options.agents, args.noise)
        episodes, unfit = run_on(runner, jobs)
        where = runner.description()
    skipped = skipped_cells(unfit)
    elapsed = time.perf_counter() - started
    merged = [e for folder in args.merge for e in merged_episodes(folder, suite, args.policies)]
    # The tables keep the default order whichever run a policy came from; other names go last.
    policies = sorted(
        dict.fromkeys([*args.policies, *(e.policy for e in merged)]),
        key=lambda name: options.known.index(name) if name in options.known else len(options.known),
    )
    episodes += merged
    rows, paired, aggregate = tabulate(episodes, policies)
    header = (
        f"{args.split} split, {len(suite)} cases ({options.cases_per_family} per family and task; "
        f"families {', '.join(args.families)}), "
        f"noise levels {args.noise}, {len(episodes) - len(merged)} episodes in {elapsed:.0f} s on {where}"
        + merge_note(merged, args.merge, policies)
        + retired_note(options.retired)
        + opt_in_note(policies)
    )
    board = leaderboard(rows, aggregate, run=header)
    _write(args.out, rows, episodes, suite)
    atomic_write_text(args.out / "paired.json", json.dumps(paired, indent=2) + "\n")
    atomic_write_text(args.out / "aggregate.json", json.dumps(aggregate, indent=2) + "\n")
    atomic_write_text(args.out / "leaderboard.json", json.dumps(board, indent=2) + "\n")
    figures = draw_figures(args.out, rows, suite, episodes, policies, options)
    snapshots = snapshot_note([a for a in options.agents if a.name in policies])
    write_report(
        args.out / "report.md", header, rows, suite, episodes, figures, skipped, paired, aggregate, snapshots, board
    )
    tell(args.out, board, header, skipped, episodes)
    return rows


def plan_jobs(
    suite: Sequence[Case], policies: Sequence[str], agents: Sequence[AgentEntry], noise: Sequence[float]
) -> list[Job]:
    """The batches to run, one per policy variant, family and task, and noise level (an agent only on
    its task's cases; whether it was trained for their spaces its batch finds out: :func:`_run`)."""
    groups: dict[tuple[str, str], tuple[Case, ...]] = {}
    for case in suite:
        groups.setdefault((case.family, case.task), ())
        groups[(case.family, case.task)] += (case,)
    jobs: list[Job] = []
    for name in policies:
        variants: list[AgentEntry | None] = [a for a in agents if a.name == name] or [None]
        for cases in groups.values():
            for agent in variants:
                if agent is None or agent.runs_on(cases[0].task):  # an agent of the other task is not news
                    jobs += [(name, agent, cases, level) for level in noise]
    return jobs


def skipped_cells(unfit: Sequence[Job]) -> list[Skipped]:
    """The agents' (family, task) cells they were not trained for, to be named in the report: one per
    agent variant and cell of the ``unfit`` batches (all its noise levels), in their order."""
    cells = [Skipped(name, agent.seed, cases[0].family, cases[0].task) for name, agent, cases, _ in unfit if agent]
    return list(dict.fromkeys(cells))


def tabulate(
    episodes: Sequence[Episode], policies: Sequence[str]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """The summary rows (policy, task, family, noise), and with ``pcs`` among the policies the paired
    cells and the pooled verdicts against it, each in the tables' order."""
    order = {name: k for k, name in enumerate(policies)}
    rows = sorted(
        summarize(episodes),
        key=lambda r: (order[r["policy"]], TASKS.index(r["task"]), FAMILIES.index(r["family"]), r["noise"]),
    )

    def in_order(row: dict[str, Any]) -> tuple[int, float, int, int]:
        """Tables' order: task, noise level, family (none in the aggregate), the policies' order."""
        family = FAMILIES.index(row["family"]) if "family" in row else 0
        return (TASKS.index(row["task"]), row["noise"], family, order[row["policy"]])

    paired = sorted(paired_rows(episodes), key=in_order) if "pcs" in policies else []
    aggregate = sorted(aggregate_rows(episodes), key=in_order) if "pcs" in policies else []
    return rows, paired, aggregate


def draw_figures(
    out: Path,
    rows: Sequence[dict[str, Any]],
    suite: Sequence[Case],
    episodes: Sequence[Episode],
    policies: Sequence[str],
    options: Options,
) -> dict[str, Path]:
    """The report's figures, by name: success against noise, trajectories per task and, on the
    ``random`` family at noise 1, layouts side by side."""
    args = options.args
    figures = {"success": out / "success_vs_noise.png"}
    success_grid(list(rows), figures["success"])
    for task in args.tasks:
        figures[f"trajectories_{task}"] = out / f"trajectories_{task}.png"
        trajectory_grid(list(suite), list(episodes), list(policies), task, figures[f"trajectories_{task}"])
    shown = [p for p in LAYOUT_POLICIES if p in policies] + [p for p in LAYOUT_AGENTS if p in policies][:1]
    if "random" in args.families and 1.0 in args.noise and shown:
        figures["layouts"] = out / "layouts_random.png"
        cases = range(min(LAYOUT_CASES, options.cases_per_family))
        layouts_grid(list(suite), list(episodes), shown, "random", 1.0, cases, figures["layouts"])
    return figures


def tell(
    out: Path, board: dict[str, Any], header: str, skipped: Sequence[Skipped], episodes: Sequence[Episode]
) -> None:
    """The terminal's account: the leaderboard, where the rest is, what was skipped or crashed.

    Raises:
        SystemExit: some episodes crashed (they are counted as failures, and listed).
    """
    print(terminal_text(board, out / "report.md"))
    print(f"\nActuatorNet comparison: {header}")
    for line in skipped_lines(skipped):
        print(line)
    crashed = [e for e in episodes if e.error]
    for e in crashed[:20]:
        print(f"CRASHED: {e.policy} {e.variant} on {e.family}/{e.task} case {e.index} at noise {e.noise:g}: {e.error}")
    print(
        f"wrote {out}/report.md, leaderboard.json, aggregate.json, paired.json, summary.json, summary.csv, "
        "episodes.json, cases.json and the figures"
    )
    if crashed:
        raise SystemExit(f"{len(crashed)} of {len(episodes)} episodes crashed (counted as failures; listed above)")


def merged_episodes(folder: Path, suite: Sequence[Case], running: Sequence[str]) -> list[Episode]:
    """The episodes of ``folder/episodes.json`` whose policy is not in ``running``, checked to be of
    this ``suite`` (the same case seeds, by ``folder/cases.json``).

    Raises:
        ConfigError: the folder holds no finished run, or one of another suite.
    """
    missing = [name for name in ("episodes.json", "cases.json") if not (folder / name).exists()]
    if missing:
        raise ConfigError(f"--merge {folder}: no {' or '.join(missing)} there (a comparison's --out folder)")
    seeds = {(c.family, c.task, c.index): c.seed for c in suite}
    theirs = {(c["family"], c["task"], c["index"]): c["seed"] for c in json.loads((folder / "cases.json").read_text())}
    differing = [key for key, seed in theirs.items() if key in seeds and seeds[key] != seed]
    if differing:
        raise ConfigError(
            f"--merge {folder}: its case {differing[0]} has another seed than this suite's (another split?)"
        )
    records = json.loads((folder / "episodes.json").read_text(encoding="utf-8"))
    return [
        Episode(**record)
        for record in records
        if record["policy"] not in running and (record["family"], record["task"], record["index"]) in seeds
    ]


def _write(out: Path, rows: list[dict[str, Any]], episodes: list[Episode], suite: list[Case]) -> None:
    """The machine-readable results, each file written atomically."""
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(rows, indent=2) + "\n")
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=[k for k in rows[0] if k != "per_seed"], extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "summary.csv", table.getvalue())
    atomic_write_text(out / "episodes.json", json.dumps([episode_record(e) for e in episodes]) + "\n")
    cases = [
        {"split": c.split, "family": c.family, "task": c.task, "index": c.index, "seed": c.seed,
         "goal_rate": c.goal_rate, "scenario": c.scenario.to_dict()}
        for c in suite
    ]  # fmt: skip
    atomic_write_text(out / "cases.json", json.dumps(cases) + "\n")


if __name__ == "__main__":
    run_cli(main)
