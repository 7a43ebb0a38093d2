"""Set agents on validation layouts no run chose on: ``python -m training.diagnostics.held_out``.

Imitation and fine-tuning keep the phase that validates best on the first ``--validation-cases``
(64) validation layouts, so those layouts flatter the kept model. This scores model files on the
layouts after them (validation seeds 3,000,000 + ``--skip`` + i, the random family as imitation draws
it), each at every ``--noise`` level, all files on the same episodes, so their differences are
paired. One row per file: success per level and their mean, and the difference to the first file.

Usage::

    python -m training.diagnostics.held_out --task reach agents/ppo-set-ft-log_reach_s0.zip \\
        agents/distill-mpc_reach_s0.zip
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th
from numpy.typing import NDArray

from actuator_env.cli import HelpFormatter, noise_level, positive_int, run_cli
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.step.params import TASKS, TaskKind
from training.agents.entries import ModelPolicy
from training.agents.model_files import load_agent
from training.imitation.args import RANDOM_ACTUATORS
from training.imitation.layouts import generator
from training.rl.finetune import recorded_amplitude_mode, recorded_set_observation
from training.rl.validation import validation_scenarios, validation_successes

IMITATION_VALIDATION_CASES = 64  # what training.imitate validates on by default: the layouts to skip


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def noise_levels(text: str) -> list[float]:
    """An argparse type: comma-separated noise levels (``1,2``)."""
    return [noise_level(part) for part in text.split(",")]


def held_out_successes(
    file: str,
    task: TaskKind,
    noise_levels: list[float],
    cases: int,
    skip: int = IMITATION_VALIDATION_CASES,
    scenario: str = "random",
) -> NDArray[np.bool_]:
    """Success ``(levels, cases)`` of the set-policy model ``file`` (its amplitude mode and set
    observation as its record names them) on ``scenario``'s validation layouts ``skip`` ..
    ``skip + cases - 1`` (as ``training.imitate --scenario`` draws them)."""
    layouts = generator(task, RANDOM_ACTUATORS, scenario)
    scenarios = validation_scenarios(layouts, task, skip + cases)[skip:]
    observation = recorded_set_observation(file)
    env = ActuatorNetVectorEnv(1, scenario=scenarios[0], task=task, observation=observation)
    agent = ModelPolicy(load_agent("ppo", file, env), recorded_amplitude_mode(file) or "repulsive")
    env.close()
    return np.array([validation_successes(agent, scenarios, task, noise, observation) for noise in noise_levels])


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("files", nargs="+", help="PPO model files of the set policy (the first: the reference)")
    parser.add_argument("--task", default="reach", choices=TASKS, help="task of the episodes")
    parser.add_argument("--noise", type=noise_levels, default="1,2", help="noise levels, comma-separated")
    parser.add_argument("--cases", type=positive_int, default=256, help="validation layouts scored")
    parser.add_argument("--scenario", default="random", help="their family or mixture (training.imitate --scenario)")
    parser.add_argument(
        "--skip", type=non_negative_int, default=IMITATION_VALIDATION_CASES, help="validation layouts left out first"
    )
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    levels = " | ".join(f"noise {noise:g}" for noise in args.noise)
    where = f"{args.scenario} validation layouts {args.skip}-{args.skip + args.cases - 1}"
    print(f"{args.task}, {where}, {args.cases} per level")
    print(f"| model file | {levels} | mean | vs the first [points] |")
    print("|---|" + "---|" * (len(args.noise) + 2))
    reference: NDArray[np.bool_] | None = None
    for file in args.files:
        successes = held_out_successes(file, args.task, args.noise, args.cases, args.skip, args.scenario)
        reference = successes if reference is None else reference
        rates = " | ".join(f"{rate:.1%}" for rate in successes.mean(axis=1))
        difference = 100 * (successes.mean() - reference.mean())
        print(f"| {file} | {rates} | {successes.mean():.1%} | {difference:+.1f} |", flush=True)


if __name__ == "__main__":
    run_cli(main)
