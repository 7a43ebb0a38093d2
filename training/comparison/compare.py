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

The batches (one policy on the cases of one family and task at one noise level) run on ``--jobs``
local processes, or with ``--address`` as Ray tasks on a running Ray cluster
(:mod:`training.comparison.cluster`; the ``ray`` extra): the same episodes either way, written in
the batches' order.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Sequence
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from actuator_env.cli import progress, run_cli, stop_signals
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.errors import ConfigError, ModelFileError
from actuator_env.step.params import TASKS
from baselines.registry import SCRIPTED_SPECS
from training.agents.policies import (
    SCRIPTED_OBSERVATIONS,
    AgentEntry,
    make_policy,
)
from training.atomic import atomic_write_text
from training.comparison.analysis import aggregate_rows, paired_rows, summarize
from training.comparison.arguments import Options, parse_arguments
from training.comparison.cluster import ray_cluster
from training.comparison.evaluation import Episode, episode_record, run_cases
from training.comparison.report.document import Skipped, merge_note, skipped_lines, snapshot_note, write_report
from training.comparison.report.leaderboard import leaderboard, terminal_text
from training.comparison.report.plots import layouts_grid, success_grid, trajectory_grid
from training.comparison.suite import FAMILIES, Case, build_suite

LAYOUT_POLICIES = ("pcs", "greedy-levels", "dagger")  # drawn side by side on unseen random layouts
LAYOUT_CASES = 4
Job = tuple[str, AgentEntry | None, tuple[Case, ...], float]


def _run(job: Job) -> list[Episode] | None:
    """A batch's episodes; ``None`` for an agent trained for other spaces than these cases' (:func:`_fits`,
    checked here in the worker: the model it loads is the one the batch runs, loaded once a process)."""
    name, agent, cases, noise = job
    if agent is not None and not _fits(agent, cases):
        return None
    variant = "" if agent is None else f"s{agent.seed}"
    observation = SCRIPTED_OBSERVATIONS.get(name, "vector") if agent is None else agent.observation
    return run_cases(name, lambda env: make_policy(name, env, agent), cases, noise, variant, observation)


def _run_numbered(item: tuple[int, Job]) -> tuple[int, list[Episode] | None]:
    """A numbered batch's episodes, with its number: the episodes are put back in the jobs' order."""
    number, job = item
    return number, _run(job)


def _run_numbered_on_ray(item: tuple[int, Job]) -> tuple[int, list[Episode] | None]:
    """:func:`_run_numbered` as a Ray task: the worker's threads limited as the pool's are first."""
    _init_worker()
    return _run_numbered(item)


def _init_worker() -> None:
    import numba
    import torch
    from threadpoolctl import threadpool_limits

    # One process per core: torch's, BLAS's and the threaded transition's own threads would
    # oversubscribe the cores (their threads spin while they wait), costing more than they bring.
    torch.set_num_threads(1)
    numba.set_num_threads(1)
    threadpool_limits(1, user_api="blas")


def _fits(agent: AgentEntry, cases: tuple[Case, ...]) -> bool:
    """Whether ``agent`` was trained for these cases' spaces (actuator count, obstacle slots)."""
    if not agent.runs_on(cases[0].task):
        return False
    probe = ActuatorNetVectorEnv(
        1, scenario=cases[0].scenario, max_obstacles=max(len(c.scenario.obstacles) for c in cases),
        observation=agent.observation,
    )  # fmt: skip
    try:
        make_policy(agent.name, probe, agent)  # checks a residual agent against its residual spaces
    except ModelFileError as error:
        if "was trained with" in str(error):
            return False
        raise
    return True


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the comparison; returns the summary rows."""
    options = parse_arguments(argv, __doc__ or "")
    args = options.args
    started = time.perf_counter()
    suite = build_suite(options.cases_per_family, tasks=args.tasks, families=args.families, split=args.split)
    jobs = plan_jobs(suite, args.policies, options.agents, args.noise)
    episodes, where, unfit = run_batches(jobs, args.jobs, args.address)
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
    shown = [p for p in LAYOUT_POLICIES if p in policies]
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


# Scripted policies of these groups plan (PCS, its ablations, the roadmap, MPC): their batches, and a
# residual agent's around one of them, are the long ones.
PLANNING_GROUPS = ("pcs", "ablation", "roadmap", "mpc")


def _plans(name: str | None) -> bool:
    spec = SCRIPTED_SPECS.get(name or "")
    return spec is not None and spec.group in PLANNING_GROUPS


def dispatch_order(jobs: Sequence[Job]) -> list[int]:
    """The jobs' numbers in the order they are handed to the workers (not the order of the results:
    :func:`run_batches` puts those back in the jobs' order). The batches that plan come first, so no
    long one is left to run alone at the end: a scripted planner's and an agent's around one (a
    residual agent), one (family, task) after another, so that a worker meets a layout's other
    batches (other noise levels, seeds, policies) while its cache of plans still holds the layout
    (:meth:`baselines.pcs.PCSController.planned`). Then the rest, in the jobs' order."""
    groups = list(dict.fromkeys((cases[0].family, cases[0].task) for _, _, cases, _ in jobs))

    def key(number: int) -> tuple[int, int, int]:
        name, agent, cases, _ = jobs[number]
        if _plans(name if agent is None else agent.base):
            return (0, groups.index((cases[0].family, cases[0].task)), number)
        return (1, 0, number)

    return sorted(range(len(jobs)), key=key)


def run_batches(jobs: Sequence[Job], processes: int, address: str | None) -> tuple[list[Episode], str, list[Job]]:
    """Every batch's episodes, in the order of ``jobs``, where they ran (for the report's header) and
    the agents' jobs that did not run, their cases being of other spaces than the agent was trained
    for (:func:`_fits`): on ``processes`` local worker processes, or with an ``address`` as Ray tasks
    on that cluster (:func:`~training.comparison.cluster.ray_cluster`), handed out in
    :func:`dispatch_order`.

    SIGTERM or SIGINT (whatever disposition was inherited) leaves the run as
    :class:`~actuator_env.cli.Stopped`, so the pool's exit terminates its workers instead of leaving
    them to die on a broken pipe, and a cluster's pending tasks are cancelled."""
    numbered = [(number, jobs[number]) for number in dispatch_order(jobs)]
    batches: dict[int, list[Episode] | None] = {}
    with stop_signals():
        if address is None:
            with get_context("spawn").Pool(processes, initializer=_init_worker) as pool:
                for number, batch in progress(pool.imap_unordered(_run_numbered, numbered), len(jobs), "batches"):
                    batches[number] = batch
            where = f"{processes} processes"
        else:
            with ray_cluster(address) as cluster:
                where = cluster.description()
                for number, batch in progress(
                    cluster.imap_unordered(_run_numbered_on_ray, numbered), len(jobs), "batches"
                ):
                    batches[number] = batch
    episodes = [e for number in range(len(jobs)) for e in batches[number] or ()]
    return episodes, where, [jobs[number] for number in range(len(jobs)) if batches[number] is None]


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
