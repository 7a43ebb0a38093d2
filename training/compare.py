"""The main job: PCS, the heuristic baselines and the shipped agents on the held-out suite.

Usage::

    python -m training.compare                      # default suite, writes results/
    python -m training.compare --episodes 20 --noise 0 0.5 1 2 --jobs 2

Prints a markdown table (success with a 95% Wilson interval, time to goal on successes, path length,
energy, collision and exit rates, final distance) per policy and noise level, and writes
``results/summary.csv``, ``results/summary.json``, ``results/episodes.json``,
``results/success_vs_noise.png`` and ``results/trajectories.png``. Learned agents pool the episodes
of all their training seeds; ``seed_spread`` is the standard deviation of their per-seed success.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import time
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from actuator_env.cli import HelpFormatter
from training.evaluation import (
    Case,
    Episode,
    default_suite,
    family_table,
    markdown_table,
    run_episode_reporting_errors,
    summarize,
)
from training.plots import success_vs_noise, trajectories
from training.policies import SCRIPTED, AgentEntry, load_manifest, make_policy

Job = tuple[str, AgentEntry | None, Case, float]


def _run(job: Job) -> tuple[str, Episode]:
    name, agent, case, noise = job
    variant = "" if agent is None else f"s{agent.seed}"
    # A crash comes back as a failed episode carrying its error: listed at the end, and the exit status
    # says so.
    return variant, run_episode_reporting_errors(name, lambda env: make_policy(name, env, agent), case, noise)


def _init_worker() -> None:
    import torch

    torch.set_num_threads(1)  # one process per core; torch's own threads would oversubscribe


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the comparison; returns the summary rows."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--episodes", type=int, default=8, help="cases per scenario family")
    parser.add_argument("--noise", type=float, nargs="+", default=[0.0, 1.0, 2.0], help="noise levels")
    parser.add_argument("--policies", nargs="+", default=None, help="subset of policies (default: all)")
    parser.add_argument("--agents", type=Path, default=None, help="folder with manifest.json (default: agents/)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), help="worker processes")
    args = parser.parse_args(argv)

    agents = load_manifest(args.agents) if args.agents else load_manifest()
    names = list(SCRIPTED) + list(dict.fromkeys(a.algo for a in agents))
    if args.policies:
        unknown = sorted(set(args.policies) - set(names))
        if unknown:
            parser.error(f"unknown policies {unknown}; known: {names}")
        names = [n for n in names if n in args.policies]
    suite = default_suite(args.episodes)
    jobs: list[Job] = []
    for name in names:
        variants: list[AgentEntry | None] = [a for a in agents if a.algo == name] or [None]
        jobs += [(name, agent, case, noise) for agent in variants for case in suite for noise in args.noise]

    started = time.perf_counter()
    results: list[tuple[str, Episode]] = []
    context = get_context("spawn")
    with context.Pool(args.jobs, initializer=_init_worker) as pool:
        for item in tqdm(pool.imap_unordered(_run, jobs, chunksize=4), total=len(jobs), desc="episodes"):
            results.append(item)
    elapsed = time.perf_counter() - started

    episodes = [ep for _, ep in results]
    rows = summarize(episodes)
    for row in rows:
        per_seed: dict[str, list[bool]] = {}
        for variant, ep in results:
            if ep.policy == row["policy"] and ep.noise == row["noise"] and variant:
                per_seed.setdefault(variant, []).append(ep.success)
        rates = [float(np.mean(v)) for v in per_seed.values()]
        row["seeds"] = len(rates) if rates else 0
        row["seed_spread"] = float(np.std(rates)) if len(rates) > 1 else float("nan")
    rows.sort(key=lambda r: (names.index(r["policy"]), r["noise"]))

    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / "summary.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (args.out / "summary.json").write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")
    (args.out / "by_family.json").write_text(
        json.dumps(summarize(episodes, by_family=True), indent=2) + "\n", encoding="utf-8"
    )
    (args.out / "episodes.json").write_text(json.dumps([vars(e) for e in episodes]) + "\n", encoding="utf-8")
    crashed = [e for e in episodes if e.error]
    for e in crashed:
        print(f"CRASHED: {e.policy} on {e.family} case {e.index} at noise {e.noise:g}: {e.error}")
    success_vs_noise(rows, args.out / "success_vs_noise.png")
    _plot_trajectories(suite, episodes, names, args)

    families = sorted({c.family for c in suite})
    print(
        f"\nActuatorNet comparison: {len(suite)} cases ({', '.join(families)}; {args.episodes} each), "
        f"noise levels {args.noise}, {len(jobs)} episodes in {elapsed:.0f} s"
    )
    print(markdown_table(rows))
    by_family = summarize(episodes, by_family=True)
    by_family.sort(key=lambda r: (names.index(r["policy"]), r["family"], r["noise"]))
    print("\nSuccess by scenario family:\n")
    print(family_table(by_family))
    learned = [r for r in rows if r["seeds"]]
    for r in learned:
        print(
            f"  {r['policy']} at noise {r['noise']:g}: {r['seeds']} seeds, per-seed success std {r['seed_spread']:.2f}"
        )
    print(
        f"\nwrote {args.out}/summary.csv, summary.json, by_family.json, episodes.json, success_vs_noise.png, "
        "trajectories.png"
    )
    if crashed:
        raise SystemExit(f"{len(crashed)} of {len(episodes)} episodes crashed (counted as failures; listed above)")
    return rows


def _plot_trajectories(suite: list[Case], episodes: list[Episode], names: list[str], args: argparse.Namespace) -> None:
    noise = 1.0 if 1.0 in args.noise else args.noise[0]
    shown = [suite[0], suite[len(suite) // 2]] if len(suite) > 1 else suite
    tracks: dict[str, list[tuple[list[list[float]], bool]]] = {}
    for name in names:
        tracks[name] = []
        for case in shown:
            match = next(
                e
                for e in episodes
                if e.policy == name and e.family == case.family and e.index == case.index and e.noise == noise
            )
            tracks[name].append((match.trajectory, match.success))
    trajectories([c.scenario for c in shown], tracks, args.out / "trajectories.png")


if __name__ == "__main__":
    main()
