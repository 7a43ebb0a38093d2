"""Loading saved agents: a missing, truncated or foreign model file raises ModelFileError."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest
from stable_baselines3 import PPO

import actuator_env  # noqa: F401
from actuator_env import ModelFileError
from training.agents.model_files import load_agent
from training.train import Args, train


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A valid (untrained) PPO model for ActuatorNet-v0."""
    path = tmp_path_factory.mktemp("models") / "ppo.zip"
    PPO("MlpPolicy", gym.make("ActuatorNet-v0"), n_steps=64, batch_size=64, device="cpu").save(path)
    return path


def test_a_valid_model_loads_for_its_environment(saved: Path) -> None:
    model = load_agent("ppo", saved, gym.make("ActuatorNet-v0"))
    assert model.observation_space == gym.make("ActuatorNet-v0").observation_space


def test_missing_model_file_is_named(tmp_path: Path) -> None:
    missing = tmp_path / "nope.zip"
    with pytest.raises(ModelFileError, match=f"model file {missing} does not exist"):
        load_agent("ppo", missing, gym.make("ActuatorNet-v0"))


def test_truncated_model_file_is_named(saved: Path, tmp_path: Path) -> None:
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(saved.read_bytes()[: saved.stat().st_size // 2])
    with pytest.raises(ModelFileError, match=f"model file {truncated} is not a readable PPO model"):
        load_agent("ppo", truncated, gym.make("ActuatorNet-v0"))


def test_a_file_that_is_not_a_model_is_named(tmp_path: Path) -> None:
    junk = tmp_path / "junk.zip"
    junk.write_text("not a zip file", encoding="utf-8")
    with pytest.raises(ModelFileError, match=r"is not a readable PPO model \(ValueError: .*wasn't a zip-file"):
        load_agent("ppo", junk, gym.make("ActuatorNet-v0"))


def test_model_for_another_environment_is_named(tmp_path: Path) -> None:
    foreign = tmp_path / "cartpole.zip"
    PPO("MlpPolicy", gym.make("CartPole-v1"), n_steps=64, batch_size=64, device="cpu").save(foreign)
    with pytest.raises(ModelFileError, match=r"was trained with observation_space Box\(.*\(4,\).*but the environment"):
        load_agent("ppo", foreign, gym.make("ActuatorNet-v0"))


def test_model_for_another_layout_size_is_named(saved: Path) -> None:
    other = gym.make("ActuatorNet-v0", scenario="random", max_obstacles=3)
    with pytest.raises(ModelFileError, match="was trained with observation_space"):
        load_agent("ppo", saved, other)


def test_resuming_from_a_missing_checkpoint_is_named(tmp_path: Path) -> None:
    args = Args(algo="ppo", timesteps=64, resume=str(tmp_path / "gone.zip"), out=str(tmp_path), progress=False)
    with pytest.raises(ModelFileError, match=r"gone\.zip does not exist"):
        train(args)
