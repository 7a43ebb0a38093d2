"""training/rlzoo/*.yml are the shipped agents' recipes, generated (``python -m training.rl.zoo_config``)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.errors import ConfigError
from training.rl import zoo_config
from training.rl.config import load_hyperparams, training_rewards


def test_the_files_are_what_the_generator_writes() -> None:
    zoo_config.main(["--check"])  # raises, naming the stale files, when one was edited by hand


def test_a_file_edited_by_hand_is_caught(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for file in zoo_config.ZOO_FILES:
        (tmp_path / file).write_text(zoo_config.render(file), encoding="utf-8")
    edited = tmp_path / "ppo_set.yml"
    edited.write_text(edited.read_text(encoding="utf-8").replace("n_envs: 64", "n_envs: 16"), encoding="utf-8")
    monkeypatch.setattr(zoo_config, "ZOO_DIR", tmp_path)
    with pytest.raises(ConfigError, match=r"ppo_set\.yml.*run it"):
        zoo_config.main(["--check"])


@pytest.mark.parametrize(("file", "algo", "scenario", "observation"), [
    ("ppo.yml", "ppo", "paper-random", "vector"), ("ppo_set.yml", "ppo", "random", "set"),
    ("sac.yml", "sac", "paper-random", "vector"),
])  # fmt: skip
def test_each_file_holds_the_shipped_recipes_hyperparameters_and_rewards(
    file: str, algo: str, scenario: str, observation: str
) -> None:
    (entry,) = yaml.safe_load((zoo_config.ZOO_DIR / file).read_text(encoding="utf-8")).values()
    hp = load_hyperparams(algo, scenario, observation=observation)  # type: ignore[arg-type]
    assert entry["n_envs"] == hp.n_envs
    assert entry["learning_rate"] == hp.learning_rate
    assert entry.get("n_steps") == hp.n_steps  # the set policy's 64, not the hand-written file's 128
    assert entry["env_kwargs"]["rewards"] == training_rewards(hp)  # the training reward weights
    env = gym.make(zoo_config.ENV_ID, **entry["env_kwargs"])
    weights = env.unwrapped.params.rewards  # type: ignore[attr-defined]
    assert weights.proximity_weight == training_rewards(hp)["proximity_weight"]
    env.close()
