"""Whether an agent's hold fails in the approach or at the goal: ``python -m training.diagnostics.endgame_probe``.

The agent's deterministic policy is run on the validation layouts
(:func:`training.rl.validation.validation_scenarios`, one episode each) twice per noise level: alone,
and with :class:`~baselines.heuristics.GreedySqueeze`'s endgame in its place within the capture
radius of the goal (the goal's stiffest squeeze with the hold feedback, where the goal has one).
If the second holds where the first does not, the agent brings the element to the goal but cannot
set the amplitudes that keep it there. One table row per noise level.
"""

from __future__ import annotations

import argparse

import torch as th

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.step.params import TASKS, TaskKind
from baselines.heuristics import SqueezeEndgame
from training.agents.entries import ModelPolicy
from training.agents.model_files import load_agent
from training.rl.finetune import recorded_amplitude_mode, recorded_set_observation
from training.rl.validation import validation_episodes, validation_scenarios


def probe(file: str, task: TaskKind, noise_levels: list[float], cases: int) -> list[tuple[float, float, float]]:
    """``[(noise, success alone, success with the endgame)]`` of the PPO set-policy model ``file``
    (its actions in the amplitude mode its record names: :func:`~training.rl.finetune.recorded_amplitude_mode`;
    its observation the set kind the record names: :func:`~training.rl.finetune.recorded_set_observation`)."""
    scenarios = validation_scenarios("random", task, cases)
    observation = recorded_set_observation(file)
    env = ActuatorNetVectorEnv(1, scenario=scenarios[0], task=task, observation=observation)
    agent = ModelPolicy(load_agent("ppo", file, env), recorded_amplitude_mode(file) or "repulsive")
    env.close()
    rows = []
    for noise in noise_levels:
        alone, _ = validation_episodes(agent, scenarios, task, noise, observation)
        helped, _ = validation_episodes(SqueezeEndgame(agent), scenarios, task, noise, observation)
        rows.append((noise, float(alone.mean()), float(helped.mean())))
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--agent", default="agents/dagger_hold_s0.zip", help="PPO model file (set policy)")
    parser.add_argument("--task", default="hold", choices=TASKS, help="task of the episodes")
    parser.add_argument("--noise", type=float, nargs="+", default=[0.0, 1.0, 2.0], help="noise levels")
    parser.add_argument("--cases", type=positive_int, default=64, help="validation layouts")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    print(f"{args.agent}, {args.task}, {args.cases} validation layouts")
    print("| noise | the agent alone | with GreedySqueeze's endgame |")
    print("|---|---|---|")
    for noise, alone, helped in probe(args.agent, args.task, args.noise, args.cases):
        print(f"| {noise:g} | {alone:.0%} | {helped:.0%} |", flush=True)


if __name__ == "__main__":
    run_cli(main)
