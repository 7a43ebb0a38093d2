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
  families both ran (:func:`~training.comparison.evaluation.aggregate_rows`): the difference with
  its family-stratified paired bootstrap interval, the probability of improvement, the
  permutation test's p, Holm's adjusted p over all the rows, and the verdict;
- ``paired.json``: the same per (task, family, noise) cell
  (:func:`~training.comparison.evaluation.paired_rows`), Holm over each (task, noise) table's cells;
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

import argparse
import csv
import io
import json
import os
import time
from collections.abc import Sequence
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from actuator_env import __version__
from actuator_env.cli import HelpFormatter, noise_level, positive_int, progress, run_cli, stop_signals
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.errors import ConfigError, ModelFileError
from actuator_env.step.params import TASKS
from training.agents.policies import (
    AGENTS_DIR,
    OPTIONAL,
    SCRIPTED,
    SCRIPTED_OBSERVATIONS,
    AgentEntry,
    load_manifest,
    make_policy,
)
from training.atomic import atomic_write_text
from training.comparison.cluster import check_address, ray_cluster
from training.comparison.evaluation import Episode, aggregate_rows, episode_record, paired_rows, run_cases, summarize
from training.comparison.report.document import Skipped, skipped_lines, write_report
from training.comparison.report.leaderboard import leaderboard, terminal_text
from training.comparison.report.plots import layouts_grid, success_grid, trajectory_grid
from training.comparison.suite import FAMILIES, SPLITS, Case, build_suite

DEFAULT_CASES = 50
QUICK_CASES = 3
LAYOUT_POLICIES = ("pcs", "greedy-levels", "dagger")  # drawn side by side on unseen random layouts
LAYOUT_CASES = 4
Job = tuple[str, AgentEntry | None, tuple[Case, ...], float]
LOCAL_JOBS = min(2, os.cpu_count() or 1)  # the local pool's default size


def _run(job: Job) -> list[Episode]:
    name, agent, cases, noise = job
    variant = "" if agent is None else f"s{agent.seed}"
    observation = SCRIPTED_OBSERVATIONS.get(name, "vector") if agent is None else agent.observation
    return run_cases(name, lambda env: make_policy(name, env, agent), cases, noise, variant, observation)


def _run_numbered(item: tuple[int, Job]) -> tuple[int, list[Episode]]:
    """A numbered batch's episodes, with its number: the episodes are put back in the jobs' order."""
    number, job = item
    return number, _run(job)


def _run_numbered_on_ray(item: tuple[int, Job]) -> tuple[int, list[Episode]]:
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


PROG = "python -m training.comparison"


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the comparison; returns the summary rows."""
    # --agents is read first: the agents of its folders are policies the choices below must know.
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--agents", type=Path, nargs="+", default=[])
    shipped = load_manifest()
    agents = shipped + [a for folder in pre.parse_known_args(argv)[0].agents for a in user_agents(folder, shipped)]
    default = list(SCRIPTED) + list(dict.fromkeys(a.name for a in agents))
    known = default + list(OPTIONAL)
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--split", choices=SPLITS, default="test",
                        help="suite split: test (reporting, the default) or dev (tuning)")  # fmt: skip
    parser.add_argument("--cases", type=positive_int, default=DEFAULT_CASES, help="cases per family and task")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_CASES} cases per family and task")
    parser.add_argument("--noise", type=noise_level, nargs="+", default=[0.0, 1.0, 2.0], help="noise levels (>= 0)")
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS), help="tasks")
    parser.add_argument("--families", nargs="+", choices=FAMILIES, default=list(FAMILIES), help="scenario families")
    parser.add_argument("--policies", nargs="+", choices=known, default=default, metavar="POLICY",
                        help=f"policies to compare (known besides the default: {list(OPTIONAL)})")  # fmt: skip
    parser.add_argument("--agents", type=Path, nargs="+", default=[], metavar="DIR",
                        help="folders of your own agents, each with the manifest.json that training.ship "
                        "--agents DIR writes: run beside the shipped ones")  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    parser.add_argument("--jobs", type=positive_int, default=argparse.SUPPRESS,
                        help=f"worker processes of the local pool (default: min(2, the cores), {LOCAL_JOBS} here); "
                        "not with --address")  # fmt: skip
    parser.add_argument("--address", default=None, metavar="ADDRESS",
                        help="run the batches as Ray tasks on the running Ray cluster at ADDRESS instead of on "
                        "local processes: auto (the cluster `ray start --head` started on this machine) or "
                        "HOST:PORT; needs the ray extra")  # fmt: skip
    parser.add_argument("--merge", type=Path, nargs="+", default=[], metavar="DIR",
                        help="earlier runs' output folders on the same suite: their episodes of policies not run "
                        "now join this report (e.g. one policy re-run after a change)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.address is not None and hasattr(args, "jobs"):
        raise ConfigError(
            f"--jobs {args.jobs} with --address {args.address}: the cluster's CPUs run the batches; give one of the two"
        )
    args.jobs = getattr(args, "jobs", LOCAL_JOBS)
    if args.address is not None:
        check_address(args.address)
    cases_per_family = QUICK_CASES if args.quick else args.cases

    started = time.perf_counter()
    suite = build_suite(cases_per_family, tasks=args.tasks, families=args.families, split=args.split)
    groups: dict[tuple[str, str], tuple[Case, ...]] = {}
    for case in suite:
        groups.setdefault((case.family, case.task), ())
        groups[(case.family, case.task)] += (case,)
    jobs: list[Job] = []
    skipped: list[Skipped] = []
    for name in args.policies:
        variants: list[AgentEntry | None] = [a for a in agents if a.name == name] or [None]
        for cases in groups.values():
            for agent in variants:
                if agent is not None and not _fits(agent, cases):
                    if agent.runs_on(cases[0].task):  # an agent of the other task is not news
                        skipped.append(Skipped(name, agent.seed, cases[0].family, cases[0].task))
                    continue
                jobs += [(name, agent, cases, noise) for noise in args.noise]

    episodes, where = run_batches(jobs, args.jobs, args.address)
    elapsed = time.perf_counter() - started
    merged = [e for folder in args.merge for e in merged_episodes(folder, suite, args.policies)]
    # The tables keep the default order whichever run a policy came from; other names go last.
    policies = sorted(
        dict.fromkeys([*args.policies, *(e.policy for e in merged)]),
        key=lambda name: known.index(name) if name in known else len(known),
    )
    episodes += merged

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
    _write(args.out, rows, episodes, suite)
    atomic_write_text(args.out / "paired.json", json.dumps(paired, indent=2) + "\n")
    atomic_write_text(args.out / "aggregate.json", json.dumps(aggregate, indent=2) + "\n")
    figures = {"success": args.out / "success_vs_noise.png"}
    success_grid(rows, figures["success"])
    for task in args.tasks:
        figures[f"trajectories_{task}"] = args.out / f"trajectories_{task}.png"
        trajectory_grid(suite, episodes, policies, task, figures[f"trajectories_{task}"])
    shown = [p for p in LAYOUT_POLICIES if p in policies]
    if "random" in args.families and 1.0 in args.noise and shown:
        figures["layouts"] = args.out / "layouts_random.png"
        layouts_grid(
            suite, episodes, shown, "random", 1.0, range(min(LAYOUT_CASES, cases_per_family)), figures["layouts"]
        )
    header = (
        f"{args.split} split, {len(suite)} cases ({cases_per_family} per family and task; "
        f"families {', '.join(args.families)}), "
        f"noise levels {args.noise}, {len(episodes) - len(merged)} episodes in {elapsed:.0f} s on {where}"
        + merge_note(merged, args.merge, policies)
    )
    snapshots = snapshot_note([a for a in agents if a.name in policies])
    board = leaderboard(rows, aggregate, run=header)
    atomic_write_text(args.out / "leaderboard.json", json.dumps(board, indent=2) + "\n")
    write_report(
        args.out / "report.md", header, rows, suite, episodes, figures, skipped, paired, aggregate, snapshots, board
    )

    print(terminal_text(board, args.out / "report.md"))
    print(f"\nActuatorNet comparison: {header}")
    for line in skipped_lines(skipped):
        print(line)
    crashed = [e for e in episodes if e.error]
    for e in crashed[:20]:
        print(f"CRASHED: {e.policy} {e.variant} on {e.family}/{e.task} case {e.index} at noise {e.noise:g}: {e.error}")
    print(
        f"wrote {args.out}/report.md, leaderboard.json, aggregate.json, paired.json, summary.json, summary.csv, "
        "episodes.json, cases.json and the figures"
    )
    if crashed:
        raise SystemExit(f"{len(crashed)} of {len(episodes)} episodes crashed (counted as failures; listed above)")
    return rows


def run_batches(jobs: Sequence[Job], processes: int, address: str | None) -> tuple[list[Episode], str]:
    """Every batch's episodes, in the order of ``jobs``, and where they ran (for the report's header):
    on ``processes`` local worker processes, or with an ``address`` as Ray tasks on that cluster
    (:func:`~training.comparison.cluster.ray_cluster`).

    SIGTERM or SIGINT (whatever disposition was inherited) leaves the run as
    :class:`~actuator_env.cli.Stopped`, so the pool's exit terminates its workers instead of leaving
    them to die on a broken pipe, and a cluster's pending tasks are cancelled."""
    numbered = list(enumerate(jobs))
    batches: dict[int, list[Episode]] = {}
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
    return [e for number in range(len(jobs)) for e in batches[number]], where


def user_agents(folder: Path, shipped: Sequence[AgentEntry]) -> list[AgentEntry]:
    """The agents of ``folder/manifest.json``, to run beside the ``shipped`` ones.

    Raises:
        ConfigError: there is no manifest, or one of its names is a shipped policy's or a scripted
            one's (the comparison would pool their seeds as one policy).
    """
    if folder.resolve() == AGENTS_DIR.resolve():
        return []  # the shipped agents are always there
    if not (folder / "manifest.json").exists():
        raise ConfigError(f"--agents {folder}: no manifest.json there (training.ship --agents {folder} writes one)")
    taken = set(SCRIPTED) | set(OPTIONAL) | {a.name for a in shipped}
    mine = load_manifest(folder)
    clashes = sorted({a.name for a in mine} & taken)
    if clashes:
        raise ConfigError(
            f"--agents {folder}: {clashes} also name shipped or scripted policies; ship yours under another name "
            f"(python -m training.ship --name ...)"
        )
    return mine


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
