"""PCS's planning time per episode start, and its share of a whole episode.

Usage::

    python benchmarks/pcs_planning.py                 # reach and hold, 40 random layouts, noise 1
    python benchmarks/pcs_planning.py --layouts 10 --repeats 5
    python benchmarks/pcs_planning.py --quick      # a smoke run: 2 layouts, 1 pass

For each task: random 8-actuator layouts (reset seeds 100, 101, ...), the median over ``--repeats``
passes (with min and max) of :meth:`baselines.pcs.PCSPolicy.start` per layout (the plan: pushes,
the final squeeze, and on the reach task the flyby search), and one pass of whole episodes with
the same layouts, PCS acting on every step. A warm-up plan first (numba loads its kernels).
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
from smoke import parse_args  # the sibling module's (benchmarks/ is the script's own sys.path entry)

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.cli import HelpFormatter, noise_level, positive_int, run_cli
from baselines.pcs import PCSPolicy

ENV_ID = "ActuatorNet-v0"
SEED = 100
QUICK = {"layouts": 2, "repeats": 1}


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--layouts", type=positive_int, default=40, help="layouts per task")
    parser.add_argument("--repeats", type=positive_int, default=3, help="timed passes of the plans")
    parser.add_argument("--noise", type=noise_level, default=1.0, help="noise level")
    args = parse_args(parser, argv, **QUICK)
    print("| task | plan per episode [ms] median (min-max) | episode [ms] | steps per episode | plan share |")
    print("|---|---|---|---|---|")
    for task in ("reach", "hold"):
        env = gym.make(ENV_ID, scenario="random", task=task, noise=args.noise)
        policy = PCSPolicy(env)
        views = []
        for k in range(args.layouts):
            env.reset(seed=SEED + k)
            views.append(env.unwrapped.policy_view())  # type: ignore[attr-defined]
        policy.start(views[0], 0)
        passes = []
        for _ in range(args.repeats):
            started = time.perf_counter()
            for view in views:
                policy.start(view, 0)
            passes.append((time.perf_counter() - started) / len(views))
        steps = 0
        started = time.perf_counter()
        for k in range(args.layouts):
            observation, _ = env.reset(seed=SEED + k)
            done = False
            while not done:
                action, _ = policy.predict(observation)
                observation, _, terminated, truncated, _ = env.step(action)
                done = terminated or truncated
                steps += 1
        episode = (time.perf_counter() - started) / args.layouts
        plan = statistics.median(passes)
        print(
            f"| {task} | {1e3 * plan:.1f} ({1e3 * min(passes):.1f}-{1e3 * max(passes):.1f}) | {1e3 * episode:.0f} "
            f"| {steps / args.layouts:.0f} | {plan / episode:.0%} |"
        )
        env.close()


if __name__ == "__main__":
    run_cli(main)
