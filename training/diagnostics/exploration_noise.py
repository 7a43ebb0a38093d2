"""How much exploration noise a policy survives: ``python -m training.diagnostics.exploration_noise``.

PPO explores with a Gaussian on its actions. An agent's deterministic policy is run on the
validation layouts (:func:`training.rl.validation.validation_scenarios`, one episode each, noise level
``--noise``, default 1; in the set observation the agent's record names) with a Gaussian of
standard deviation ``sigma`` added to its action in two spaces:

* ``repulsive``: the action of the default amplitude mode, ``a = (x + 1) / 2``: the noise changes an
  amplitude by an amount, and every actuator that is off (``x = -1``) is on half the time;
* ``log``: the action of ``amplitude_mode="log"`` (:mod:`actuator_env.step.actions`): the same
  amplitudes before the noise, which then changes each by a factor.

The success rates tell which exploration a fine-tuning from that policy can start with: a rollout
that never succeeds gives PPO nothing to improve on. One table row per ``sigma``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np
import torch as th
from numpy.typing import NDArray

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.control.interface import EnvView
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.step.actions import AmplitudeMode, amplitudes_of, to_actions
from actuator_env.step.params import TASKS, TaskKind
from training.agents.model_files import load_agent
from training.rl.finetune import recorded_set_observation
from training.rl.validation import validation_episodes, validation_scenarios

SPACES: tuple[AmplitudeMode, ...] = ("repulsive", "log")
DEFAULT_SIGMAS = (0.0, 0.01, 0.05, 0.1, 0.2, 0.37)  # 0.37 = exp(-1), the hyperparameters' initial std


class NoisyPolicy:
    """A model's deterministic actions (repulsive mode) with Gaussian noise in ``space``'s action.

    Args:
        model: An SB3 model trained in the repulsive mode.
        sigma: The noise's standard deviation [action units].
        space: ``"repulsive"`` or ``"log"``.
        seed: The noise's generator seed.
    """

    def __init__(self, model: object, sigma: float, space: AmplitudeMode, seed: int = 0) -> None:
        self.model = model
        self.sigma = sigma
        self.space = space
        self.rng = np.random.default_rng(seed)

    def act(self, observation: NDArray[np.float32], view: EnvView) -> NDArray[np.float32]:
        """Repulsive-mode actions ``(B, n)``: the model's, with the noise added in ``space``."""
        action, _ = self.model.predict(observation, deterministic=True)  # type: ignore[attr-defined]
        amplitudes = amplitudes_of(np.asarray(action).reshape(view.batch, -1), "repulsive")
        x = to_actions(amplitudes, self.space).astype(np.float64)
        x = x + self.sigma * self.rng.standard_normal(x.shape)
        return to_actions(amplitudes_of(x, self.space), "repulsive")


def success_table(
    file: str, task: TaskKind, sigmas: Sequence[float], cases: int, scenario: str = "random", noise: float = 1.0
) -> list[tuple[float, dict[str, float]]]:
    """``[(sigma, {space: success rate})]`` of the PPO model ``file`` on ``cases`` validation layouts at
    noise level ``noise``, in the set observation its record names."""
    scenarios = validation_scenarios(scenario, task, cases)
    observation = recorded_set_observation(file)
    probe = ActuatorNetVectorEnv(1, scenario=scenarios[0], task=task, observation=observation)
    model = load_agent("ppo", file, probe)
    probe.close()
    rows = []
    for sigma in sigmas:
        rates: dict[str, float] = {}
        for space in SPACES:
            success, _ = validation_episodes(NoisyPolicy(model, sigma, space), scenarios, task, noise, observation)
            rates[space] = float(success.mean())
        rows.append((sigma, rates))
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--agent", default="agents/dagger_hold_s0.zip", help="PPO model file (set policy)")
    parser.add_argument("--task", default="hold", choices=TASKS, help="task of the agent and the episodes")
    parser.add_argument("--sigmas", type=float, nargs="+", default=list(DEFAULT_SIGMAS), help="noise std")
    parser.add_argument("--cases", type=positive_int, default=64, help="validation layouts")
    parser.add_argument("--noise", type=float, default=1.0, help="the episodes' noise level")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    where = f"{args.cases} validation layouts, noise {args.noise:g}"
    print(f"{args.agent}, {args.task}, {where}: success with exploration noise")
    print("| sigma | noise on the repulsive action | noise on the log action |")
    print("|---|---|---|")
    for sigma, rates in success_table(args.agent, args.task, args.sigmas, args.cases, noise=args.noise):
        print(f"| {sigma:g} | {rates['repulsive']:.0%} | {rates['log']:.0%} |", flush=True)


if __name__ == "__main__":
    run_cli(main)
