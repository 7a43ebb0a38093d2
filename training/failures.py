"""How the shipped agents' episodes end: ``python -m training.failures [--episodes 30] [--algo ppo]``.

Runs every agent of ``agents/manifest.json`` for ``algo`` on ``--episodes`` paper-layout cases with
random start/goal pairs (generator seeds 500000, 500001, ...: apart from training and from the
comparison suite) at ``--noise``, and counts the endings (success, exit, collision, time limit),
split by whether the obstacle lies on the straight line from start to goal (the shortest path
around it is longer).
"""

from __future__ import annotations

import argparse
import collections
import functools

import numpy as np

from actuator_env.cli import HelpFormatter
from actuator_env.physics.path_distance import PathDistance
from actuator_env.scenarios.generators import RandomEndpointsGenerator, paper_scenario
from training.evaluation import Episode, run_episode
from training.policies import load_manifest, make_policy
from training.suite import Case

FAILURE_SEED = 500_000
DETOUR = 0.5  # [units] a shortest path longer than the straight line by more than this goes around the obstacle


def ending(episode: Episode) -> str:
    """How an episode ended (an actuator hit counts as a collision)."""
    return {"hit_actuator": "collision", "time_limit": "time limit", "stopped": "time limit"}.get(
        episode.ending, episode.ending
    )


def main(argv: list[str] | None = None) -> dict[tuple[str, bool], int]:
    """Run the episodes, print the counts and return them by (ending, detour)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--noise", type=float, default=1.0)
    args = parser.parse_args(argv)
    layouts = RandomEndpointsGenerator(paper_scenario())
    counts: collections.Counter[tuple[str, bool]] = collections.Counter()
    agents = [a for a in load_manifest() if a.algo == args.algo]
    for agent in agents:
        for k in range(args.episodes):
            seed = FAILURE_SEED + k
            scenario = layouts(np.random.default_rng(seed))
            detour = PathDistance(scenario)(scenario.start)[0] - np.linalg.norm(scenario.goal - scenario.start)
            factory = functools.partial(make_policy, args.algo, agent=agent)
            case = Case("paper-random", "reach", k, scenario, seed, goal_rate=0.0)
            episode = run_episode(args.algo, factory, case, args.noise, variant=f"s{agent.seed}")
            counts[(ending(episode), bool(detour > DETOUR))] += 1
    total = sum(counts.values())
    print(f"{args.algo}: {len(agents)} agents x {args.episodes} episodes at noise {args.noise:g} ({total} episodes)")
    print("| ending | all | obstacle in the way |\n|---|---|---|")
    for end in ("success", "exit", "collision", "time limit"):
        both = counts[(end, True)] + counts[(end, False)]
        print(f"| {end} | {both} ({both / total:.0%}) | {counts[(end, True)]} |")
    return dict(counts)


if __name__ == "__main__":
    main()
