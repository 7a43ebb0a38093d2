"""Measure PCS on the paper preset and on random layouts: closed loop beside open loop.

Usage::

    python -m baselines.evaluate paper --episodes 100 --noise 1.0
    python -m baselines.evaluate paper --episodes 100 --task hold
    python -m baselines.evaluate random --plans 200 --noise 1.0

``paper`` runs seeded episodes of the preset. ``random`` walks the generator's seeds 0, 1, 2, ...
(8 actuators, 1 obstacle), keeps the first ``--plans`` layouts for which :func:`baselines.pcs.plan`
finds a plan, and runs one closed-loop and one open-loop episode on each (episode seed = generator
seed). It prints success rates with 95% Wilson intervals and why the other layouts had no plan.
"""

from __future__ import annotations

import argparse
import collections
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env import RandomScenarioGenerator, Scenario, paper_scenario
from actuator_env.cli import HelpFormatter, progress, run_cli
from actuator_env.control.rollout import rollout
from actuator_env.step.params import TASK_SPECS
from baselines.pcs import PCSPolicy, Plan, execute, plan
from baselines.statistics import wilson_interval


@dataclass(frozen=True)
class Outcome:
    """Result of one episode."""

    success: bool
    steps: int
    end: str


def closed_loop(env: gym.Env, seed: int) -> Outcome:
    """One episode of the closed-loop PCS policy."""
    record = rollout(env, PCSPolicy(), seed)
    return Outcome(record.success, record.steps, record.ending)


def open_loop(env: gym.Env, seed: int, plan_: Plan) -> Outcome:
    """One episode replaying the noise-free plan without feedback."""
    success, steps = execute(plan_, env, seed)
    return Outcome(success, steps, "success" if success else "failure")


def _cases(args: argparse.Namespace, reasons: collections.Counter[str]) -> Iterator[tuple[int, Scenario, Plan]]:
    if args.family == "paper":
        scenario = paper_scenario()
        plan_ = plan(scenario)
        for seed in range(args.episodes):
            yield seed, scenario, plan_
        return
    generator = RandomScenarioGenerator(num_actuators=8, num_obstacles=1)
    kept, seed = 0, 0
    while kept < args.plans:
        scenario = generator(np.random.default_rng(seed))
        plan_ = plan(scenario)
        if plan_:
            kept += 1
            yield seed, scenario, plan_
        else:
            reasons[plan_.failure] += 1
        seed += 1


def main(argv: list[str] | None = None) -> None:
    """Run the evaluation and print its summary."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("family", choices=["paper", "random"])
    parser.add_argument("--episodes", type=int, default=100, help="paper: seeded episodes")
    parser.add_argument("--plans", type=int, default=200, help="random: layouts with a plan to evaluate")
    parser.add_argument("--noise", type=float, default=1.0, help="noise level (1 = the environment's default)")
    parser.add_argument("--task", choices=["reach", "hold"], default="reach", help="hold: paper preset only")
    args = parser.parse_args(argv)
    if args.task == "hold" and args.family != "paper":
        parser.error("--task hold runs on the paper preset only (its goal is holdable; random goals need not be)")

    reasons: collections.Counter[str] = collections.Counter()
    results: dict[str, list[Outcome]] = {"closed loop": [], "open loop": []}
    total = args.episodes if args.family == "paper" else args.plans
    started = time.perf_counter()
    runners: dict[str, Callable[[gym.Env, int, Plan], Outcome]] = {
        "closed loop": lambda env, seed, _plan: closed_loop(env, seed),
    }
    if args.task == "reach":
        runners["open loop"] = open_loop
    else:
        del results["open loop"]
    env_id = TASK_SPECS[args.task].env_id
    last_seed = 0
    for seed, scenario, plan_ in progress(_cases(args, reasons), total, f"PCS on {args.family}"):
        last_seed = seed
        for name, run in runners.items():
            env = gym.make(env_id, scenario=scenario, noise=args.noise)
            results[name].append(run(env, seed, plan_))
    elapsed = time.perf_counter() - started

    print(f"\nPCS on {args.family!r}, {args.task} task, noise level {args.noise}, {total} episodes, {elapsed:.0f} s")
    if args.family == "random":
        print(f"generator seeds 0..{last_seed}: {total} with a plan, {sum(reasons.values())} without")
        for reason, count in reasons.most_common():
            print(f"  no plan ({count}): {reason}")
    for name, outcomes in results.items():
        wins = sum(o.success for o in outcomes)
        lo, hi = wilson_interval(wins, len(outcomes))
        ends = collections.Counter(o.end for o in outcomes)
        steps = [o.steps for o in outcomes if o.success]
        mean_steps = f"{np.mean(steps):.0f}" if steps else "-"
        print(
            f"{name:>11}: success {wins}/{len(outcomes)} = {wins / len(outcomes):.1%} "
            f"(95% CI {lo:.1%}-{hi:.1%}), mean steps on success {mean_steps}, ends {dict(ends)}"
        )


if __name__ == "__main__":
    run_cli(main)
