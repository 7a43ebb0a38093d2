"""How the shipped agents' episodes end: ``python -m training.comparison.failures [--episodes 30] [--policy ppo]``.

Runs every agent of ``agents/manifest.json`` named ``--policy`` (that runs on ``--task``) on
``--episodes`` cases of ``--family`` (a suite family; generator seeds 500000, 500001, ...: apart
from training, validation and the comparison suite) at ``--noise``, and counts the endings
(success, exit, collision, time limit), split by whether the obstacle lies on the straight line
from start to goal (the shortest path around it is longer).
"""

from __future__ import annotations

import argparse
import collections
import functools

import numpy as np

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.errors import ConfigError
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.step.params import TASKS
from training.comparison.evaluation import Episode, run_episode
from training.comparison.suite import FAMILIES, Case, family_generator
from training.policies import load_manifest, make_policy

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
    parser.add_argument("--policy", default="ppo", help="a policy name of the manifest")
    parser.add_argument("--family", choices=FAMILIES, default="paper-random", help="scenario family of the layouts")
    parser.add_argument("--task", choices=TASKS, default="reach", help="task (the agent must run on it)")
    parser.add_argument("--episodes", type=positive_int, default=30, help="episodes per agent seed")
    parser.add_argument("--noise", type=float, default=1.0, help="noise level")
    args = parser.parse_args(argv)
    layouts = family_generator(args.family, args.task)
    counts: collections.Counter[tuple[str, bool]] = collections.Counter()
    agents = [a for a in load_manifest() if a.name == args.policy and a.runs_on(args.task)]
    if not agents:
        raise ConfigError(f"no agent named {args.policy!r} for the {args.task} task in the manifest")
    for agent in agents:
        for k in range(args.episodes):
            seed = FAILURE_SEED + k
            scenario = layouts(np.random.default_rng(seed))
            detour = PathDistance(scenario)(scenario.start)[0] - np.linalg.norm(scenario.goal - scenario.start)
            factory = functools.partial(make_policy, args.policy, agent=agent)
            case = Case(args.family, args.task, k, scenario, seed, goal_rate=0.0)
            episode = run_episode(args.policy, factory, case, args.noise, f"s{agent.seed}", agent.observation)
            counts[(ending(episode), bool(detour > DETOUR))] += 1
    total = sum(counts.values())
    print(
        f"{args.policy} on {args.family} ({args.task}): {len(agents)} agents x {args.episodes} episodes at noise "
        f"{args.noise:g} ({total} episodes)"
    )
    print("| ending | all | obstacle in the way |\n|---|---|---|")
    for end in ("success", "exit", "collision", "time limit"):
        both = counts[(end, True)] + counts[(end, False)]
        print(f"| {end} | {both} ({both / total:.0%}) | {counts[(end, True)]} |")
    return dict(counts)


if __name__ == "__main__":
    run_cli(main)
