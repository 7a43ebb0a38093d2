"""Learnability: PPO learns an easy cage within a fixed budget (integration: `make test-integration`, CI)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import actuator_env  # noqa: F401
from actuator_env import Scenario
from baselines.triangulation import incenters

CORNERS = np.array([[10.0, 10.0], [90.0, 20.0], [30.0, 80.0]])
GOAL = incenters(CORNERS[None])[0]
# Equal amplitudes put the minimum elsewhere, so the agent must learn the amplitude ratios.
EASY = Scenario(name="easy-cage", actuators=CORNERS, start=GOAL + np.array([4.0, 3.0]), goal=GOAL)
BUDGET = 60_000  # environment steps
THRESHOLD = 0.8  # success rate over 20 evaluation episodes at noise level 0.5


@pytest.mark.integration
def test_ppo_learns_an_easy_cage_within_budget() -> None:
    kwargs: dict[str, Any] = {"scenario": EASY, "noise": 0.5, "max_steps": 50}
    env = make_vec_env("ActuatorNet-v0", n_envs=8, seed=0, env_kwargs=kwargs)
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=256, seed=0, device="cpu", verbose=0)
    model.learn(BUDGET)
    evaluation = gym.make("ActuatorNet-v0", **kwargs)
    successes = 0
    for seed in range(20):
        obs, _ = evaluation.reset(seed=1000 + seed)
        done, info = False, {"is_success": False}
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = evaluation.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
    assert successes / 20 >= THRESHOLD
