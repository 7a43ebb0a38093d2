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

from actuator_env.cli import HelpFormatter, non_negative_int, positive_int, run_cli
from actuator_env.step.params import TASKS, TaskKind
from training.imitation.args import RANDOM_ACTUATORS
from training.imitation.layouts import generator
from training.imitation.teachers import SetAgent
from training.rl.config import parse_levels
from training.rl.validation import validation_scenarios, validation_successes

IMITATION_VALIDATION_CASES = 64  # what training.imitate validates on by default: the layouts to skip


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
    agent = SetAgent(file)  # its amplitude mode and set observation as its record names them
    return np.array([validation_successes(agent, scenarios, task, noise, agent.observation) for noise in noise_levels])


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("files", nargs="+", help="PPO model files of the set policy (the first: the reference)")
    parser.add_argument("--task", default="reach", choices=TASKS, help="task of the episodes")
    parser.add_argument("--noise", default="1,2", help="noise levels, comma-separated")
    parser.add_argument("--cases", type=positive_int, default=256, help="validation layouts scored")
    parser.add_argument("--scenario", default="random", help="their family or mixture (training.imitate --scenario)")
    parser.add_argument(
        "--skip", type=non_negative_int, default=IMITATION_VALIDATION_CASES, help="validation layouts left out first"
    )
    args = parser.parse_args(argv)
    noise = parse_levels("--noise", args.noise)
    th.set_num_threads(1)
    levels = " | ".join(f"noise {level:g}" for level in noise)
    where = f"{args.scenario} validation layouts {args.skip}-{args.skip + args.cases - 1}"
    print(f"{args.task}, {where}, {args.cases} per level")
    print(f"| model file | {levels} | mean | vs the first [points] |")
    print("|---|" + "---|" * (len(noise) + 2))
    reference: NDArray[np.bool_] | None = None
    for file in args.files:
        successes = held_out_successes(file, args.task, noise, args.cases, args.skip, args.scenario)
        reference = successes if reference is None else reference
        rates = " | ".join(f"{rate:.1%}" for rate in successes.mean(axis=1))
        difference = 100 * (successes.mean() - reference.mean())
        print(f"| {file} | {rates} | {successes.mean():.1%} | {difference:+.1f} |", flush=True)


if __name__ == "__main__":
    run_cli(main)
