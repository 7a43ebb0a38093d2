"""``python -m training.datasets``: Minari datasets of the teachers' episodes, loaded back and replayed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


def test_a_quick_dataset_loads_back_and_its_actions_replay_its_observations(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import minari

    from actuator_env.errors import ConfigError
    from training.datasets import QUICK_EPISODES, main

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    ids = main(["--quick", "--teachers", "greedy-levels", "--tasks", "hold", "--observations", "set"])
    assert ids == ["actuatornet/random/greedy-levels-hold-set-v0"]
    dataset = minari.load_dataset(ids[0])
    assert dataset.total_episodes == QUICK_EPISODES
    env = dataset.recover_environment()
    assert env.spec is not None
    assert env.spec.id == "ActuatorNetHold-v0"
    assert dataset.observation_space == env.observation_space
    assert dataset.action_space == env.action_space
    assert dataset.observation_space.shape == (9, 10)  # the set observation of 8 actuators
    for episode in dataset.iterate_episodes():
        observation, _ = env.reset(seed=int(episode.id) + 5_000_000)
        np.testing.assert_array_equal(observation, episode.observations[0])
        for t, action in enumerate(episode.actions):
            observation, reward, terminated, truncated, _ = env.step(action)
            np.testing.assert_array_equal(observation, episode.observations[t + 1])
            assert reward == pytest.approx(episode.rewards[t], abs=1e-12)
            assert terminated == bool(episode.terminations[t])
            assert truncated == bool(episode.truncations[t])
        assert terminated or truncated
    with pytest.raises(ConfigError, match=r"datasets exist: \['actuatornet/random/greedy-levels-hold-set-v0'\]"):
        main(["--quick", "--teachers", "greedy-levels", "--tasks", "hold", "--observations", "set"])
    with pytest.raises(ConfigError, match="noise"):  # refused before --force deletes the dataset
        main(["--quick", "--force", "--noise", "-1", "--teachers", "greedy-levels", "--tasks", "hold",
              "--observations", "set"])  # fmt: skip
    assert minari.load_dataset(ids[0]).total_episodes == QUICK_EPISODES


def test_imitation_clones_a_dataset_and_refuses_one_of_another_observation(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import csv

    from actuator_env.errors import ConfigError
    from training.datasets import main as datasets
    from training.imitate import main as imitate

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    datasets(["--quick", "--teachers", "greedy-levels", "--tasks", "reach"])  # a vector and a set dataset
    common = ["--task", "reach", "--rounds", "0", "--validation-cases", "2", "--num-envs", "2", "--epochs", "1"]
    run = imitate([*common, "--dataset", "actuatornet/random/greedy-levels-reach-set-v0", "--out", str(tmp_path)])
    with (run / "progress.csv").open(encoding="utf-8") as f:
        phases = [row["phase"] for row in csv.DictReader(f)]
    assert phases == ["teacher", "dataset"]
    assert (run / "model.zip").exists()
    shapes = r"has observations of shape \(\d+,\), this run's set observation is \(9, 10\)"
    with pytest.raises(ConfigError, match=shapes):
        imitate([*common, "--dataset", "actuatornet/random/greedy-levels-reach-v0", "--out", str(tmp_path / "b")])
