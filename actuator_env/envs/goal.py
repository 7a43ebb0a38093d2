"""``ActuatorNetGoal-v0``: the goal-conditioned variant for hindsight experience replay."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.observation import denormalize, normalize

SUCCESS_REWARD = 0.0
FAILURE_REWARD = -1.0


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

    ## Episode End
    ``terminated`` on success. Walls and bounds stop the element without ending the episode
    (``terminate_on_collision=False`` by default): with a -1-per-step reward, ending on a crash would
    reward crashing. Everything else is as in :class:`ActuatorNetEnv`.

    ## Version History
    - v0: initial release.
    """

    _include_goal: ClassVar[bool] = False

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("terminate_on_collision", False)
        super().__init__(**kwargs)

    def _make_observation_space(self) -> spaces.Space[Any]:
        goal_box = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        return spaces.Dict(
            {
                "observation": spaces.Box(-1.0, 1.0, shape=(self.layout.size,), dtype=np.float32),
                "achieved_goal": goal_box,
                "desired_goal": goal_box,
            }
        )

    def _observation(self) -> dict[str, NDArray[np.float32]]:
        arrays = self._arrays
        return {
            "observation": self._vector,
            "achieved_goal": normalize(self._positions[0], arrays.bounds[0]).astype(np.float32),
            "desired_goal": normalize(self._scenario.goal, arrays.bounds[0]).astype(np.float32),
        }

    def _reward(self, terms: dict[str, float], info: dict[str, Any]) -> float:
        obs = self._observation()
        return float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))

    def compute_reward(self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any) -> NDArray[np.float64]:
        """Sparse reward ``(...)``: 0 within ``goal_tolerance`` of the desired goal, else -1."""
        bounds = self._arrays.bounds[0]
        achieved = denormalize(np.asarray(achieved_goal, dtype=np.float64), bounds)
        desired = denormalize(np.asarray(desired_goal, dtype=np.float64), bounds)
        close = np.linalg.norm(achieved - desired, axis=-1) <= self.goal_tolerance
        return np.where(close, SUCCESS_REWARD, FAILURE_REWARD)
