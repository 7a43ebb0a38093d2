"""Soak run: many random steps on random scenarios; reports speed, field evaluations, non-finite values, memory.

Usage::

    python benchmarks/soak.py --steps 1000000      # the full soak (about an hour on 2 cores)
    python benchmarks/soak.py --steps 100000
    python benchmarks/soak.py --quick              # a smoke run: 2,000 steps, a line every 1,000

Each episode draws a random layout (3-10 actuators, 0-2 obstacles); every other episode starts the
element just outside an actuator's radius. Actions are uniform in [-1.5, 1.5] (so clipping is
exercised), noise levels vary per episode in [0, 3]. Any non-finite observation, reward or position
is counted and the first one is printed. Exit status 1 if any was found.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time

import numpy as np
from smoke import parse_args  # the sibling module's (benchmarks/ is the script's own sys.path entry)

from actuator_env import ActuatorNetEnv, RandomScenarioGenerator, ScenarioError
from actuator_env.cli import HelpFormatter, positive_int, run_cli

REPORT_EVERY = 100_000  # steps between progress lines
QUICK = {"steps": 2_000, "report_every": 1_000}
PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def rss_mb() -> float:
    """Resident memory of this process [MB] (Linux /proc; NaN elsewhere)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * PAGE / 1e6
    except OSError:
        return float("nan")


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print its report."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--steps", type=positive_int, default=1_000_000, help="random steps in all")
    parser.add_argument("--seed", type=int, default=0, help="seed of the layouts, noise levels and actions")
    parser.add_argument("--report-every", type=positive_int, default=REPORT_EVERY, help="steps between progress lines")
    args = parse_args(parser, argv, **QUICK)
    rng = np.random.default_rng(args.seed)
    steps = episodes = bad = max_substeps = truncated = 0
    started = time.perf_counter()
    print(f"{'steps':>9} {'steps/s':>8} {'episodes':>8} {'max evals':>12} {'non-finite':>10} {'RSS MB':>7}")
    while steps < args.steps:
        generator = RandomScenarioGenerator(
            num_actuators=int(rng.integers(3, 11)), num_obstacles=int(rng.integers(0, 3)), min_spacing=12.0,
            obstacle_size=(4.0, 20.0), min_start_goal_distance=20.0,
        )  # fmt: skip
        scenario = generator(rng)
        if episodes % 2:
            angle, radius = rng.uniform(0, 2 * np.pi), rng.uniform(1.05, 3.0)
            start = scenario.actuators[0] + radius * np.array([np.cos(angle), np.sin(angle)])
            with contextlib.suppress(ScenarioError):  # outside the bounds or in an obstacle: keep it
                scenario = scenario.replace(start=start)
        env = ActuatorNetEnv(scenario=scenario, noise=float(rng.uniform(0, 3)), max_obstacles=2)
        obs, _ = env.reset(seed=int(rng.integers(2**31)))
        episodes += 1
        for _ in range(400):
            action = rng.uniform(-1.5, 1.5, size=scenario.num_actuators).astype(np.float32)
            obs, reward, terminated, _, info = env.step(action)
            steps += 1
            max_substeps = max(max_substeps, int(info["field_evaluations"]))
            truncated += bool(info["integration_truncated"])
            if not (np.all(np.isfinite(obs)) and np.isfinite(reward) and np.all(np.isfinite(env.position))):
                if bad == 0:
                    print(f"non-finite value at step {steps}: scenario {scenario.to_json()}", file=sys.stderr)
                bad += 1
            if steps % args.report_every == 0 or steps == args.steps:
                rate = steps / (time.perf_counter() - started)
                print(
                    f"{steps:>9} {rate:>8.0f} {episodes:>8} {max_substeps:>12} {bad:>10} {rss_mb():>7.1f}", flush=True
                )
            if terminated or steps >= args.steps:
                break
    print(f"done: {steps} steps, {episodes} episodes, largest field-evaluation count of a step {max_substeps}, "
          f"{truncated} steps ran out of substeps, {bad} non-finite values")  # fmt: skip
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
