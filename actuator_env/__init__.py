"""ActuatorNet: guide a moving element with a network of inverse-square actuators (Gymnasium envs).

Importing this package registers ``ActuatorNet-v0`` and ``ActuatorNetGoal-v0`` and does nothing else.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from actuator_env.dynamics import DynamicsParams, NoiseParams
from actuator_env.env import ActuatorNetEnv
from actuator_env.errors import ActionError, ActuatorNetError, ConfigError, ScenarioError
from actuator_env.generators import RandomScenarioGenerator, paper_scenario
from actuator_env.goal_env import ActuatorNetGoalEnv
from actuator_env.rewards import RewardParams
from actuator_env.scenario import Scenario

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 400

for _env_id, _entry_point in (
    ("ActuatorNet-v0", "actuator_env.env:ActuatorNetEnv"),
    ("ActuatorNetGoal-v0", "actuator_env.goal_env:ActuatorNetGoalEnv"),
):
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point, max_episode_steps=MAX_EPISODE_STEPS)

__all__ = [
    "MAX_EPISODE_STEPS",
    "ActionError",
    "ActuatorNetEnv",
    "ActuatorNetError",
    "ActuatorNetGoalEnv",
    "ConfigError",
    "DynamicsParams",
    "NoiseParams",
    "RandomScenarioGenerator",
    "RewardParams",
    "Scenario",
    "ScenarioError",
    "paper_scenario",
]
