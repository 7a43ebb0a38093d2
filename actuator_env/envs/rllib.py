"""RLlib: the environments registered by their ids, in the driver and every worker (needs ``ray[rllib]``).

Usage::

    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from actuator_env.envs.rllib import register_rllib_envs

    ray.init()
    register_rllib_envs()  # once, in the driver: Ray's registry hands the creators to every worker
    config = PPOConfig().environment("ActuatorNet-v0", env_config={"scenario": "paper-random"})
    algo = config.build_algo()
    algo.train()

The creators are plain picklable objects that import :mod:`actuator_env` where they run, so a worker
needs nothing but the package installed. ``ActuatorNetGoal-v0`` is registered with its Dict
observation flattened to one Box (``gymnasium.wrappers.FlattenObservation``: ``achieved_goal``,
``desired_goal`` and ``observation`` concatenated, in that key order): RLlib's default models take
Box observations, and HER-style relabelling is not what RLlib offers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

RLLIB_IDS = ("ActuatorNet-v0", "ActuatorNetHold-v0", "ActuatorNetGoal-v0")


@dataclass(frozen=True)
class EnvCreator:
    """``config -> env`` for one registered id (what ``ray.tune.registry.register_env`` needs)."""

    env_id: str

    def __call__(self, config: Mapping[str, Any] | None = None) -> gym.Env[Any, Any]:
        """The environment ``gymnasium.make(env_id, **config)``; the goal env flattened."""
        from actuator_env.envs.registration import register_envs

        register_envs()  # the ids in this process, a worker included

        env = gym.make(self.env_id, **dict(config or {}))
        if isinstance(env.observation_space, gym.spaces.Dict):
            return gym.wrappers.FlattenObservation(env)
        return env


def register_rllib_envs() -> None:
    """Register :data:`RLLIB_IDS` with Ray's registry (call once in the driver, after ``ray.init``)."""
    from ray.tune.registry import register_env

    for env_id in RLLIB_IDS:
        register_env(env_id, EnvCreator(env_id))
