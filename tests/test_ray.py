"""Ray: an RLlib training iteration on ActuatorNet-v0 by its id, and a Tune sweep of real trials.

Marked ``ray``: they need the ``ray`` extra and run in its own environment (``make test-ray``).
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ray, pytest.mark.integration]


@pytest.fixture
def local_ray() -> object:
    ray = pytest.importorskip("ray")  # the marker keeps this test out of environments without Ray
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.mark.parametrize("env_id", ["ActuatorNet-v0", "ActuatorNetGoal-v0"])
def test_rllib_trains_an_iteration_on_the_registered_id(local_ray: object, env_id: str) -> None:
    from ray.rllib.algorithms.ppo import PPOConfig

    from actuator_env.envs.rllib import register_rllib_envs

    register_rllib_envs()
    config = (
        PPOConfig()
        .environment(env_id, env_config={"scenario": "paper-random", "noise": 1.0})
        .env_runners(num_env_runners=1, rollout_fragment_length=128)
        .training(train_batch_size_per_learner=256, minibatch_size=64, num_epochs=1)
    )
    algo = config.build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 256


def test_the_sweep_runs_a_grid_of_real_trials_and_gathers_one_table(local_ray: object, tmp_path: Path) -> None:
    import ray

    from training.sweep import main as sweep

    ray.shutdown()  # the sweep starts its own local Ray
    rows = sweep(["--algo", "ppo", "--seeds", "0", "1", "--set", "learning_rate=1e-4,3e-4", "--timesteps", "1024",
                  "--n-envs", "4", "--eval-freq", "512", "--eval-episodes", "2", "--out", str(tmp_path)])  # fmt: skip
    assert sorted((r["seed"], r["overrides"]["learning_rate"]) for r in rows) == [
        (0, 1e-4), (0, 3e-4), (1, 1e-4), (1, 3e-4)
    ]  # fmt: skip
    assert all(r["timesteps"] >= 1024 for r in rows)
    with (tmp_path / "sweep.csv").open(encoding="utf-8") as f:
        assert len(list(csv.DictReader(f))) == 4
    assert len((tmp_path / "sweep.md").read_text(encoding="utf-8").splitlines()) == 2 + 4  # header + rows
