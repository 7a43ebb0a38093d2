"""training.train links the agent's discount and the environments' shaping: ``rewards.discount`` is ``gamma``.

The env's shaping terms are potential-based at ``rewards.discount`` only (``RewardParams``), so a run
whose agent discounts at another ``gamma`` would be paid a shaping that is not policy-invariant.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm

import training.train
from actuator_env import ConfigError
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from training.rl.config import Hyperparams, load_hyperparams, training_rewards
from training.train import parse_args, parse_overrides, train

OTHER_GAMMA = 0.95  # not the hyperparameters' 0.99
OTHER_DISCOUNT = 0.9


class BuiltError(Exception):
    """Raised in place of building the model: the training environments are built, nothing is trained."""

    def __init__(self, env: Any) -> None:
        super().__init__("built")
        self.env = env


def _train_discount(tmp_path: Path, argv: list[str], overrides: dict[str, Any] | None = None) -> float:
    """The ``rewards.discount`` of the environments ``train`` builds for ``argv`` (nothing is trained)."""
    args = parse_args(["--out", str(tmp_path), "--run-name", "run", "--n-envs", "1", "--no-progress", *argv])

    def stop(args_: Any, env: Any, run_dir: Path, hp: Hyperparams) -> BaseAlgorithm:
        raise BuiltError(env)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(training.train, "make_model", stop)
        with pytest.raises(BuiltError) as built:
            train(args, parse_overrides(args.override) if overrides is None else overrides)
    batched = built.value.env.venv
    assert isinstance(batched, ActuatorNetSB3VecEnv)
    return float(batched.vector.params.rewards.discount)


def test_the_environments_discount_is_the_hyperparameters_gamma(tmp_path: Path) -> None:
    hp = load_hyperparams("ppo", "paper-random")
    assert _train_discount(tmp_path, []) == hp.gamma


def test_a_gamma_override_reaches_the_training_environments(tmp_path: Path) -> None:
    assert _train_discount(tmp_path, ["--override", f"gamma={OTHER_GAMMA}"]) == OTHER_GAMMA


def test_the_entrys_reward_weights_are_kept_beside_the_discount() -> None:
    hp = load_hyperparams("ppo", "paper-random")
    assert hp.rewards
    assert training_rewards(hp) == {**hp.rewards, "discount": hp.gamma}
    assert training_rewards(Hyperparams(gamma=OTHER_GAMMA)) == {"discount": OTHER_GAMMA}


def test_a_discount_that_is_not_gamma_is_refused_in_one_line_naming_both(tmp_path: Path) -> None:
    overrides = {"gamma": OTHER_GAMMA, "rewards": {"discount": OTHER_DISCOUNT}}
    with pytest.raises(ConfigError) as refused:
        _train_discount(tmp_path, [], overrides)
    message = str(refused.value)
    assert f"rewards.discount {OTHER_DISCOUNT} differs from gamma {OTHER_GAMMA}" in message
    assert "\n" not in message
    same = {"gamma": OTHER_GAMMA, "rewards": {"discount": OTHER_GAMMA}}
    assert _train_discount(tmp_path, [], same) == OTHER_GAMMA  # equal values are not a mismatch


def test_resuming_a_checkpoint_of_another_gamma_is_refused(tmp_path: Path) -> None:
    """A resumed model keeps its checkpoint's gamma; the environments are built from the hyperparameters'."""
    env = ActuatorNetSB3VecEnv(1, scenario="paper-random")
    checkpoint = tmp_path / "other.zip"
    PPO("MlpPolicy", env, gamma=OTHER_GAMMA, n_steps=64, batch_size=64, device="cpu").save(checkpoint)
    resume = ["--out", str(tmp_path), "--n-envs", "1", "--no-progress", "--eval-episodes", "1",
              "--resume", str(checkpoint)]  # fmt: skip
    refused = parse_args([*resume, "--run-name", "refused"])
    matched = parse_args([*resume, "--run-name", "matched", "--override", f"gamma={OTHER_GAMMA}"])
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(PPO, "learn", lambda self, *args, **kwargs: self)  # nothing is trained
        with pytest.raises(ConfigError, match=rf"gamma {OTHER_GAMMA} but the environments' rewards\.discount is 0\.99"):
            train(refused)
        train(matched, parse_overrides(matched.override))  # the same gamma: accepted
