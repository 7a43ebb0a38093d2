"""The batched vector environment equals N single environments, step by step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env import ActionError
from actuator_env.vector_env import ActuatorNetVectorEnv

N = 4
LIMIT = 40  # short episodes, so time-limit truncation and autoreset happen in the test


@pytest.mark.parametrize("scenario", ["random", "paper"])
def test_vector_env_equals_single_envs_with_autoreset(scenario: str) -> None:
    vec = gym.make_vec("ActuatorNet-v0", num_envs=N, scenario=scenario, noise=1.0, max_episode_steps=LIMIT)
    assert isinstance(vec.unwrapped, ActuatorNetVectorEnv)
    singles = [gym.make("ActuatorNet-v0", scenario=scenario, noise=1.0, max_episode_steps=LIMIT) for _ in range(N)]
    obs, _ = vec.reset(seed=10)
    expected = [env.reset(seed=10 + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(expected))
    rng = np.random.default_rng(0)
    n = singles[0].action_space.shape[0]  # type: ignore[index]
    done = [False] * N
    resets = 0
    for _ in range(120):
        actions = rng.uniform(-1, 1, size=(N, n)).astype(np.float32)
        obs, rewards, terminations, truncations, _ = vec.step(actions)
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: this step resets, ignoring the action
                expected_obs, _ = env.reset()
                np.testing.assert_array_equal(obs[i], expected_obs)
                assert rewards[i] == 0.0
                assert not terminations[i]
                assert not truncations[i]
                done[i] = False
                resets += 1
                continue
            expected_obs, reward, terminated, truncated, _ = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], expected_obs)
            assert rewards[i] == reward
            assert terminations[i] == terminated
            assert truncations[i] == truncated
            done[i] = terminated or truncated
    assert resets >= N  # every sub-environment went through at least one autoreset


def test_vector_env_rejects_wrongly_shaped_actions() -> None:
    vec = gym.make_vec("ActuatorNet-v0", num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ActionError, match=r"actions must have shape \(2, 8\), got shape \(8,\)"):
        vec.step(np.zeros(8, dtype=np.float32))
