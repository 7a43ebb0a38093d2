"""The batched vector environment equals N single environments, step by step."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env import ActionError, ConfigError
from actuator_env.envs.vector import ActuatorNetVectorEnv

N = 4
LIMIT = 40  # short episodes, so time-limit truncation and autoreset happen in the test


@pytest.mark.parametrize(
    ("scenario", "extra"),
    [
        ("random", {}),
        ("paper", {}),
        ("random", {"noise_range": (0.5, 2.5)}),
        ("random", {"observation": "set-squeeze"}),
    ],
)
def test_vector_env_equals_single_envs_with_autoreset(scenario: str, extra: dict[str, Any]) -> None:
    vec = gym.make_vec("ActuatorNet-v0", num_envs=N, scenario=scenario, noise=1.0, max_steps=LIMIT, **extra)
    assert isinstance(vec.unwrapped, ActuatorNetVectorEnv)
    singles = [gym.make("ActuatorNet-v0", scenario=scenario, noise=1.0, max_steps=LIMIT, **extra) for _ in range(N)]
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


def test_same_step_autoreset_returns_the_new_episode_and_the_final_observation() -> None:
    vec = ActuatorNetVectorEnv(N, max_steps=LIMIT, autoreset_mode="SameStep", scenario="paper-random")
    singles = [gym.make("ActuatorNet-v0", scenario="paper-random", max_steps=LIMIT) for _ in range(N)]
    vec.reset(seed=3)
    for i, env in enumerate(singles):
        env.reset(seed=3 + i)
    rng = np.random.default_rng(1)
    endings = 0
    for _ in range(2 * LIMIT):
        actions = rng.uniform(-1, 1, size=(N, 8)).astype(np.float32)
        obs, rewards, terminations, truncations, info = vec.step(actions)
        for i, env in enumerate(singles):
            expected_obs, reward, terminated, truncated, _ = env.step(actions[i])
            assert rewards[i] == reward
            assert (terminations[i], truncations[i]) == (terminated, truncated)
            if terminated or truncated:
                endings += 1
                np.testing.assert_array_equal(info["final_obs"][i], expected_obs)
                expected_obs, _ = env.reset()
            np.testing.assert_array_equal(obs[i], expected_obs)
    assert endings >= N


def test_sb3_adapter_steps_like_the_vector_env_and_trains_ppo() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv

    adapter = ActuatorNetSB3VecEnv(N, max_steps=LIMIT)
    reference = ActuatorNetVectorEnv(N, max_steps=LIMIT, autoreset_mode="SameStep")
    adapter.seed(5)
    obs = adapter.reset()
    np.testing.assert_array_equal(obs, reference.reset(seed=5)[0])
    rng = np.random.default_rng(2)
    for _ in range(LIMIT + 1):
        actions = rng.uniform(-1, 1, size=(N, 8)).astype(np.float32)
        step_obs, rewards, dones, infos = adapter.step(actions)
        ref_obs, ref_rewards, terminated, truncated, ref_info = reference.step(actions)
        np.testing.assert_array_equal(step_obs, ref_obs)
        np.testing.assert_allclose(rewards, ref_rewards.astype(np.float32))
        np.testing.assert_array_equal(dones, terminated | truncated)
        for i in map(int, np.flatnonzero(dones)):
            np.testing.assert_array_equal(infos[i]["terminal_observation"], ref_info["final_obs"][i])
            assert infos[i]["TimeLimit.truncated"] == bool(truncated[i] and not terminated[i])
    for j in range(N):
        np.testing.assert_array_equal(adapter.get_attr("scenario", j)[0].start, reference.scenario(j).start)
    assert adapter.get_attr("dynamics") == [reference.params.dynamics] * N
    model = PPO("MlpPolicy", VecMonitor(adapter), n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(2 * 64 * N)
    assert model.num_timesteps == 2 * 64 * N


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"num_envs": 0}, "num_envs must be >= 1, got 0"),
        ({"num_envs": 2, "autoreset_mode": "sometimes"}, "autoreset_mode must be one of"),
        ({"num_envs": 2, "max_steps": 0}, "max_steps must be >= 1, got 0"),
        ({"num_envs": 2, "render_mode": "human"}, "does not render"),
    ],
)
def test_vector_env_rejects_bad_arguments(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        ActuatorNetVectorEnv(**kwargs)  # type: ignore[arg-type]


def test_vector_env_rejects_non_finite_actions_naming_the_entry() -> None:
    vec = ActuatorNetVectorEnv(2)
    vec.reset(seed=0)
    actions = np.zeros((2, 8), dtype=np.float32)
    actions[1, 3] = np.nan
    with pytest.raises(ActionError, match=r"actions\[1, 3\] must be finite, got nan"):
        vec.step(actions)


def test_sb3_adapter_renders_for_vec_video_recorder(tmp_path: Path) -> None:
    from stable_baselines3.common.vec_env import VecVideoRecorder

    from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv

    env = ActuatorNetSB3VecEnv(2, render_mode="rgb_array", scenario="paper")
    env.reset()
    frames = env.get_images()
    assert len(frames) == 2
    assert frames[0] is not None
    assert frames[0].shape[2] == 3
    recorder = VecVideoRecorder(env, str(tmp_path), record_video_trigger=lambda step: step == 0, video_length=5)
    recorder.reset()
    for _ in range(6):
        recorder.step(np.zeros((2, 8), dtype=np.float32))
    recorder.close()
    assert list(tmp_path.glob("*.mp4"))


def test_the_view_simulates_what_a_noise_free_step_does() -> None:
    from actuator_env.step.actions import to_actions

    vec = ActuatorNetVectorEnv(3, scenario="random", noise=0.0)
    vec.reset(seed=11)
    view = vec.policy_view()
    rng = np.random.default_rng(0)
    amplitudes = rng.uniform(0.0, 1.0, size=(3, 8))
    predicted = view.simulate([0, 1, 2], amplitudes)
    vec.step(to_actions(amplitudes, view.params.amplitude_mode))
    np.testing.assert_allclose(vec.policy_view().positions, predicted.positions, rtol=0, atol=1e-5)
    # Candidates of one row from other positions: the same integrator, row 1's layout.
    starts = view.positions[[1, 1]] + np.array([[0.5, 0.0], [0.0, -0.5]])
    twice = view.simulate([1, 1], amplitudes[[1, 1]], positions=starts)
    assert twice.positions.shape == (2, 2)
    assert not np.allclose(twice.positions[0], twice.positions[1])
