"""Speed of the planners' look-ahead and of ``mpc`` decisions, beside the vector env measured in the same run.

Usage::

    python benchmarks/mpc.py               # every row the median of 3 repeats
    python benchmarks/mpc.py --quick       # shorter timed loops (a smoke run)

Everything on one core (numba's threads set to 1). Rows:

- the look-ahead (:class:`actuator_env.control.lookahead.Lookahead`: integrator and task rule, no
  observation) in row-steps/s at 128 candidates x 32 steps x 2 noise draws, against the vector env's
  own env-steps/s at N = 128 (``ActuatorNetVectorEnv``: the whole transition, observation included)
  under the same random fields on the same layout;
- a default ``mpc`` step (PCS's own step, the shield and, at the goal, the goal phase) in ms over
  whole hold episodes at noise 2, against PCS's step on the same episodes.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numba
import numpy as np

import actuator_env  # noqa: F401  (registers the ids)
from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.control.interface import ScriptedPolicy
from actuator_env.control.lookahead import Lookahead
from actuator_env.control.rollout import rollout
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.physics.dynamics import NoiseParams
from actuator_env.scenarios.generators import family
from actuator_env.step.actions import amplitudes_of
from baselines.mpc import MPCPolicy
from baselines.pcs import PCSPolicy

CANDIDATES, HORIZON, DRAWS = 128, 32, 2  # the reference decision of the planner issue
VECTOR_ROWS = 128
NOISE_LEVEL = 2.0


def lookahead_rate(repeats: int) -> float:
    """Row-steps/s of one look-ahead call of ``CANDIDATES x DRAWS`` rollouts of ``HORIZON`` steps."""
    scenario = family("paper")(np.random.default_rng(0))
    rng = np.random.default_rng(1)
    fields = amplitudes_of(rng.uniform(-1.0, 1.0, (CANDIDATES, 1, scenario.num_actuators)), "log")
    sequences = np.repeat(fields, HORIZON, axis=1)
    normals = rng.standard_normal((DRAWS, HORIZON, 3))
    env = gym.make("ActuatorNet-v0", scenario=scenario, task="hold")
    params = env.unwrapped.params  # type: ignore[attr-defined]
    lookahead = Lookahead(scenario, params.dynamics, params.goal_tolerance, params.hold_steps)
    noise = NoiseParams().scaled(NOISE_LEVEL)
    lookahead.rollout(scenario.goal, 0, sequences[:2], normals, noise)  # compiled code loaded
    started = time.perf_counter()
    for _ in range(repeats):
        lookahead.rollout(scenario.goal, 0, sequences, normals, noise)
    return repeats * CANDIDATES * DRAWS * HORIZON / (time.perf_counter() - started)


def vector_rate(calls: int) -> float:
    """Env-steps/s of the vector env at ``VECTOR_ROWS`` rows under random log-amplitude fields."""
    env = ActuatorNetVectorEnv(VECTOR_ROWS, scenario="paper", task="hold", noise=NOISE_LEVEL, amplitude_mode="log")
    env.reset(seed=0)
    env.action_space.seed(0)
    pool = [env.action_space.sample() for _ in range(16)]
    for i in range(70):  # past the adaptive build's first probes
        env.step(pool[i % 16])
    started = time.perf_counter()
    for i in range(calls):
        env.step(pool[i % 16])
    return calls * VECTOR_ROWS / (time.perf_counter() - started)


def step_time(factory: Callable[[], ScriptedPolicy], episodes: int) -> float:
    """Mean wall time [ms] of one policy step over ``episodes`` hold episodes (paper-random, noise 2)."""
    generate = family("paper-random")
    steps = 0
    started = time.perf_counter()
    for seed in range(episodes):
        env = gym.make("ActuatorNet-v0", scenario=generate(np.random.default_rng(seed)), task="hold", noise=NOISE_LEVEL)
        steps += rollout(env, factory(), seed).steps
        env.close()
    return 1e3 * (time.perf_counter() - started) / steps


def main(argv: list[str] | None = None) -> None:
    """Print the rows (medians of ``--repeats`` runs with their range)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--repeats", type=positive_int, default=3, help="repeats of every row (median)")
    parser.add_argument("--quick", action="store_true", help="shorter timed loops")
    args = parser.parse_args(argv)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        _measure(args.repeats, *((2, 1) if args.quick else (20, 6)))
    finally:
        numba.set_num_threads(threads)  # a caller's process (the tests) keeps its threads


def _measure(repeats: int, calls: int, episodes: int) -> None:
    rows: list[tuple[str, list[float], str]] = []
    pairs = [(lookahead_rate(calls), vector_rate(calls * 8)) for _ in range(repeats)]
    rows.append((f"look-ahead, {CANDIDATES} x {HORIZON} x {DRAWS} [row-steps/s]", [a for a, _ in pairs], ",.0f"))
    rows.append((f"vector env, N = {VECTOR_ROWS} [env-steps/s]", [b for _, b in pairs], ",.0f"))
    rows.append(("look-ahead / vector env", [a / b for a, b in pairs], ".2f"))
    times = [(step_time(MPCPolicy, episodes), step_time(PCSPolicy, episodes)) for _ in range(repeats)]
    rows.append(("mpc step, hold, noise 2 [ms]", [a for a, _ in times], ".2f"))
    rows.append(("pcs step, same episodes [ms]", [b for _, b in times], ".2f"))
    rows.append(("mpc / pcs step time", [a / b for a, b in times], ".2f"))
    print(f"one core (numba threads {numba.get_num_threads()}), medians of {repeats} (min-max)")
    for label, values, form in rows:
        print(f"  {label:48s} {statistics.median(values):{form}} ({min(values):{form}}-{max(values):{form}})")


if __name__ == "__main__":
    run_cli(main)
