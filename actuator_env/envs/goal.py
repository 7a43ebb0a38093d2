"""``ActuatorNetGoal-v0``: the goal-conditioned variant for hindsight experience replay."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.step.observation import denormalize, normalize
from actuator_env.step.params import EnvParams
from actuator_env.step.transition import Rows

SUCCESS_REWARD = 0.0
FAILURE_REWARD = -1.0


def goal_space(params: EnvParams) -> spaces.Dict:
    """The Dict observation space of the goal-conditioned envs (one row)."""
    goal_box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return spaces.Dict(
        {
            "observation": spaces.Box(-1.0, 1.0, shape=(params.layout.size,), dtype=np.float32),
            "achieved_goal": goal_box,
            "desired_goal": goal_box,
        }
    )


def goal_observations(rows: Rows) -> dict[str, NDArray[np.float32]]:
    """The Dict observations of all B rows: vectors ``(B, D)`` and normalized goals ``(B, 2)``."""
    bounds = rows.arrays.bounds
    return {
        "observation": rows.observations.copy(),
        "achieved_goal": normalize(rows.positions, bounds).astype(np.float32),
        "desired_goal": normalize(rows.arrays.goals, bounds).astype(np.float32),
    }


def sparse_goal_reward(
    achieved_goal: ArrayLike, desired_goal: ArrayLike, bounds: ArrayLike, tolerance: float
) -> NDArray[np.float64]:
    """0 where the normalized goals ``(..., 2)`` are within ``tolerance`` [units] of each other, else -1.

    Depends on the goals only (and the workspace ``bounds (4,)``), so HER may relabel them.
    """
    box = np.asarray(bounds, dtype=np.float64)
    achieved = denormalize(np.asarray(achieved_goal, dtype=np.float64), box)
    desired = denormalize(np.asarray(desired_goal, dtype=np.float64), box)
    close = np.linalg.norm(achieved - desired, axis=-1) <= tolerance
    return np.where(close, SUCCESS_REWARD, FAILURE_REWARD)


class ActuatorNetGoalEnv(ActuatorNetEnv):
    """``ActuatorNet-v0`` with Dict observations and a sparse, goal-only reward (for SB3's HER).

    ## Observation Space
    ``Dict`` with

    - ``observation``: the ``ActuatorNet-v0`` vector without the goal and the waypoint (element
      position, actuator offsets, obstacle slots), ``Box(-1, 1)``;
    - ``achieved_goal``: the element's normalized position, ``Box(-1, 1, (2,))``;
    - ``desired_goal``: the goal's normalized position, ``Box(-1, 1, (2,))``.

    ## Rewards
    ``compute_reward(achieved_goal, desired_goal, info)``: 0 when the two are within
    ``goal_tolerance`` (in workspace units), else -1; it works on batches ``(..., 2)`` and depends on
    the goals only, so HER may relabel them. ``info["reward_terms"]`` still reports the dense terms of
    ``ActuatorNet-v0`` for diagnostics.

    ## Tasks
    ``task="reach"`` (default) and ``task="hold"`` are both supported: the reward above is the same
    in both (each step within the tolerance earns 0 instead of -1, which is also the hold task's
    dwell signal); the task decides only success and termination (``info["is_success"]``). A hold's
    success needs the history of the episode, which HER's relabelling cannot recompute from two
    goals: relabelled transitions therefore get the per-step reward above, never a hold bonus.

    ## Episode End
    ``terminated`` on success. Walls and bounds stop the element without ending the episode
    (``terminate_on_collision=False`` by default): with a -1-per-step reward, ending on a crash would
    reward crashing. Everything else is as in :class:`ActuatorNetEnv`.

    ## Vectorized use
    ``gymnasium.make_vec("ActuatorNetGoal-v0", num_envs=N)`` gives
    :class:`~actuator_env.envs.vector.ActuatorNetGoalVectorEnv` (one transition for all N rows).

    ## Checking with SB3
    Stable-Baselines3's ``check_env`` calls ``compute_reward`` on the object it is given, and the
    wrappers that ``gymnasium.make`` adds (``OrderEnforcing``, ``PassiveEnvChecker``) forward no
    attributes in Gymnasium 1.x: ``check_env(gymnasium.make("ActuatorNetGoal-v0"))`` fails with
    ``'OrderEnforcing' object has no attribute 'compute_reward'``. Check the env itself::

        import gymnasium
        from stable_baselines3.common.env_checker import check_env

        import actuator_env  # noqa: F401  (registers the environments)

        check_env(gymnasium.make("ActuatorNetGoal-v0").unwrapped)

    SB3's HER needs no unwrapping: it finds ``compute_reward`` through the wrappers
    (``get_wrapper_attr``).

    ## Version History
    - v0 (1.0.0): the first public release: the rules of ``ActuatorNet-v0`` 1.0.0 (its reward is
      the -1-per-step sparse reward, unchanged). Development snapshots 0.1.0-0.6.0 (ids
      ``ActuatorNetGoal-v0``, then ``-v1``) drew their noise otherwise (before 0.6.0) or integrated
      by Euler (0.1.0): their figures are not comparable.
    """

    _include_goal: ClassVar[bool] = False
    # A -1-per-step reward must not end on a crash (Episode End, above).
    ARGUMENT_DEFAULTS: ClassVar[Mapping[str, Any]] = {"terminate_on_collision": False}

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**{**self.ARGUMENT_DEFAULTS, **kwargs})

    def _make_observation_space(self) -> spaces.Space[Any]:
        return goal_space(self.params)

    def _observation(self) -> dict[str, NDArray[np.float32]]:
        return {key: value[0] for key, value in goal_observations(self._rows).items()}

    def _reward(self, reward: float, obs: Any, info: dict[str, Any]) -> float:
        return float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))

    def compute_reward(self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any) -> NDArray[np.float64]:
        """Sparse reward ``(...)``: 0 within ``goal_tolerance`` of the desired goal, else -1."""
        return sparse_goal_reward(achieved_goal, desired_goal, self._rows.arrays.bounds[0], self.params.goal_tolerance)
