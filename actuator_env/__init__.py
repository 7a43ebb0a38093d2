"""ActuatorNet: guide a moving element with a network of inverse-square actuators (Gymnasium envs).

Importing this package registers ``ActuatorNet-v0`` and ``ActuatorNetGoal-v0`` and does nothing else.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.errors import ActionError, ActuatorNetError, ConfigError, ModelFileError, ScenarioError
from actuator_env.scenarios.generators import RandomScenarioGenerator, paper_scenario
from actuator_env.envs.goal import ActuatorNetGoalEnv
from actuator_env.rewards import RewardParams
from actuator_env.scenarios.scenario import Scenario

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 400

if "ActuatorNet-v0" not in registry:
    register(
        id="ActuatorNet-v0",
        entry_point="actuator_env.envs.single:ActuatorNetEnv",
        vector_entry_point="actuator_env.envs.vector:ActuatorNetVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
if "ActuatorNetGoal-v0" not in registry:
    register(
        id="ActuatorNetGoal-v0",
        entry_point="actuator_env.envs.goal:ActuatorNetGoalEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )

__all__ = [
    "MAX_EPISODE_STEPS",
    "ActionError",
    "ActuatorNetEnv",
    "ActuatorNetError",
    "ActuatorNetGoalEnv",
    "ConfigError",
    "DynamicsParams",
    "ModelFileError",
    "NoiseParams",
    "RandomScenarioGenerator",
    "RewardParams",
    "Scenario",
    "ScenarioError",
    "paper_scenario",
]
