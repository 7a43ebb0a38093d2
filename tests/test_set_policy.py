"""Set policies: permutation equivariance, any actuator count, SB3 training and loading."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO, SAC

import actuator_env  # noqa: F401
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from training.agents.model_files import load_agent
from training.networks.set_policy import SetActorCriticPolicy, SetSACPolicy

PERMUTATION = np.array([3, 7, 0, 5, 1, 6, 2, 4])


def permuted(obs: np.ndarray) -> np.ndarray:
    out = obs.copy()
    out[:, 1:] = obs[:, 1:][:, PERMUTATION]
    return out


@pytest.fixture(scope="module")
def env() -> ActuatorNetSB3VecEnv:
    return ActuatorNetSB3VecEnv(num_envs=4, scenario="random", observation="set")


def test_ppo_actions_and_values_follow_a_permutation(env: ActuatorNetSB3VecEnv) -> None:
    model = PPO("SetPolicy", env, n_steps=32, batch_size=64, seed=0, device="cpu")
    assert isinstance(model.policy, SetActorCriticPolicy)
    model.learn(128)  # trained weights, not the near-zero initial action head
    obs = env.reset()
    actions, _ = model.predict(obs, deterministic=True)
    moved, _ = model.predict(permuted(obs), deterministic=True)
    np.testing.assert_allclose(moved, actions[:, PERMUTATION], atol=1e-5)
    assert np.abs(actions).max() > 1e-4  # not trivially equal
    with th.no_grad():
        values = model.policy.predict_values(th.as_tensor(obs)).numpy()
        moved_values = model.policy.predict_values(th.as_tensor(permuted(obs))).numpy()
    np.testing.assert_allclose(moved_values, values, atol=1e-5)
    assert model.policy.log_std.shape == (1,)  # one exploration scale, whatever n


def test_sac_actor_and_critic_follow_a_permutation(env: ActuatorNetSB3VecEnv) -> None:
    model = SAC("SetPolicy", env, learning_starts=16, batch_size=32, seed=0, device="cpu")
    assert isinstance(model.policy, SetSACPolicy)
    model.learn(64)
    obs = env.reset()
    actions, _ = model.predict(obs, deterministic=True)
    moved, _ = model.predict(permuted(obs), deterministic=True)
    np.testing.assert_allclose(moved, actions[:, PERMUTATION], atol=1e-5)
    q = model.critic(th.as_tensor(obs), th.as_tensor(actions))
    q_moved = model.critic(th.as_tensor(permuted(obs)), th.as_tensor(actions[:, PERMUTATION]))
    for a, b in zip(q, q_moved, strict=True):
        np.testing.assert_allclose(a.detach().numpy(), b.detach().numpy(), atol=1e-4)


def test_an_8_actuator_model_runs_12_actuators(env: ActuatorNetSB3VecEnv, tmp_path: Path) -> None:
    model = PPO("SetPolicy", env, n_steps=32, batch_size=64, seed=0, device="cpu")
    path = tmp_path / "model.zip"
    model.save(path)
    from actuator_env.scenarios.generators import RandomScenarioGenerator

    twelve = gym.make(
        "ActuatorNet-v0", scenario=RandomScenarioGenerator(num_actuators=12, min_spacing=15.0), observation="set"
    )
    loaded = load_agent("ppo", path, twelve)
    obs, _ = twelve.reset(seed=0)
    action, _ = loaded.predict(obs, deterministic=True)
    assert action.shape == (12,)
    # The same weights: on an 8-actuator observation both models agree.
    eight = env.reset()
    with th.no_grad():
        ours = loaded.policy.get_distribution(th.as_tensor(eight)).distribution
        theirs = model.policy.get_distribution(th.as_tensor(eight)).distribution
    np.testing.assert_allclose(ours.mean.numpy(), theirs.mean.numpy(), atol=1e-6)  # type: ignore[union-attr]


def test_set_policies_reject_the_vector_observation() -> None:
    vector = ActuatorNetSB3VecEnv(num_envs=2, scenario="random")
    with pytest.raises(ValueError, match="observation='set'"):
        PPO("SetPolicy", vector, device="cpu")
    with pytest.raises(ValueError, match="observation='set'"):
        SAC("SetPolicy", vector, device="cpu")
