"""ActuatorNet: guide a moving element with a network of inverse-square actuators (Gymnasium envs).

Importing this package registers ``ActuatorNet-v0`` (reach the goal), ``ActuatorNetHold-v0`` (bring the
element to rest at the goal) and ``ActuatorNetGoal-v0`` (goal-conditioned, for HER), and does nothing
else.
"""

from __future__ import annotations

from actuator_env.envs.goal import ActuatorNetGoalEnv
from actuator_env.envs.registration import register_envs
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.errors import ActionError, ActuatorNetError, ConfigError, ModelFileError, ScenarioError
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.scenarios.generators import RandomScenarioGenerator, paper_scenario
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.params import TASK_SPECS, EnvParams, TaskParams
from actuator_env.step.rewards import RewardParams

__version__ = "1.0.0"

MAX_EPISODE_STEPS = TASK_SPECS["reach"].max_episode_steps
HOLD_MAX_EPISODE_STEPS = TASK_SPECS["hold"].max_episode_steps

register_envs()

__all__ = [
    "HOLD_MAX_EPISODE_STEPS",
    "MAX_EPISODE_STEPS",
    "ActionError",
    "ActuatorNetEnv",
    "ActuatorNetError",
    "ActuatorNetGoalEnv",
    "ConfigError",
    "DynamicsParams",
    "EnvParams",
    "ModelFileError",
    "NoiseParams",
    "RandomScenarioGenerator",
    "RewardParams",
    "Scenario",
    "ScenarioError",
    "TaskParams",
    "paper_scenario",
]
