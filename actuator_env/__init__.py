"""ActuatorNet: guide a moving element with a network of inverse-square actuators (Gymnasium envs).

Importing this package registers ``ActuatorNet-v1`` (reach the goal), ``ActuatorNetHold-v1`` (bring the
element to rest at the goal) and ``ActuatorNetGoal-v1`` (goal-conditioned, for HER), and does nothing
else.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from actuator_env.envs.goal import ActuatorNetGoalEnv
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.errors import ActionError, ActuatorNetError, ConfigError, ModelFileError, ScenarioError
from actuator_env.params import TASK_SPECS, EnvParams, TaskParams
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.rewards import RewardParams
from actuator_env.scenarios.generators import RandomScenarioGenerator, paper_scenario
from actuator_env.scenarios.scenario import Scenario

__version__ = "0.6.0"

MAX_EPISODE_STEPS = TASK_SPECS["reach"].max_episode_steps
HOLD_MAX_EPISODE_STEPS = TASK_SPECS["hold"].max_episode_steps

for _task, _spec in TASK_SPECS.items():
    if _spec.env_id not in registry:
        register(
            id=_spec.env_id,
            # No max_episode_steps: the env truncates at its task's limit however the task is chosen
            # (its max_steps argument, as in Minigrid), not at one fixed per id.
            entry_point="actuator_env.envs.single:ActuatorNetEnv",
            vector_entry_point="actuator_env.envs.vector:ActuatorNetVectorEnv",
            kwargs={} if _task == "reach" else {"task": _task},
        )
if "ActuatorNetGoal-v1" not in registry:
    register(
        id="ActuatorNetGoal-v1",
        entry_point="actuator_env.envs.goal:ActuatorNetGoalEnv",
        vector_entry_point="actuator_env.envs.vector:ActuatorNetGoalVectorEnv",
    )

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
