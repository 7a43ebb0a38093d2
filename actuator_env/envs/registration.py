"""The Gymnasium ids: ``ActuatorNet-v0`` (reach), ``ActuatorNetHold-v0`` (hold), ``ActuatorNetGoal-v0``.

:func:`register_envs` is called by ``import actuator_env`` and by every process that builds the envs
by id without importing the package first (an RLlib worker).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from actuator_env.step.params import TASK_SPECS

GOAL_ENV_ID = "ActuatorNetGoal-v0"
# Every id register_envs registers, the tasks' first.
ENV_IDS = (*(spec.env_id for spec in TASK_SPECS.values()), GOAL_ENV_ID)


def register_envs() -> None:
    """Register the ids of :data:`~actuator_env.step.params.TASK_SPECS` and the goal env (once)."""
    for task, spec in TASK_SPECS.items():
        if spec.env_id not in registry:
            register(
                id=spec.env_id,
                # No max_episode_steps: the env truncates at its task's limit however the task is
                # chosen (its max_steps argument, as in Minigrid), not at one fixed per id.
                entry_point="actuator_env.envs.single:ActuatorNetEnv",
                vector_entry_point="actuator_env.envs.vector:ActuatorNetVectorEnv",
                kwargs={} if task == "reach" else {"task": task},
            )
    if GOAL_ENV_ID not in registry:
        register(
            id=GOAL_ENV_ID,
            entry_point="actuator_env.envs.goal:ActuatorNetGoalEnv",
            vector_entry_point="actuator_env.envs.vector:ActuatorNetGoalVectorEnv",
        )
