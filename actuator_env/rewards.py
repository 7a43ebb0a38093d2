"""The reward: named terms, defined in one place and reported in ``info["reward_terms"]``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.config import check_fields

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

TERM_NAMES = ("progress", "proximity", "success", "collision", "exit", "energy")  # keys of info["reward_terms"]


@dataclass(frozen=True)
class RewardParams:
    """Weights of the reward terms.

    Attributes:
        progress_weight: Reward per unit [1/units] of decrease in the obstacle-aware shortest-path
            distance to the goal.
        proximity_weight: Reward per unit decrease of ``log(1 + d)``, ``d`` the shortest-path distance
            [units]: a potential-based shaping term that grows near the goal, where the linear
            progress term gives little signal for the last units (0 by default).
        success_bonus: Reward on reaching the goal.
        collision_penalty: Subtracted on hitting an obstacle or entering an actuator.
        exit_penalty: Subtracted on reaching the workspace bounds.
        energy_weight: Cost per unit of actuation ``sum_i |a_i| * dt`` [1/(amplitude * time)].
    """

    progress_weight: float = 0.1
    proximity_weight: float = 0.0
    success_bonus: float = 10.0
    collision_penalty: float = 10.0
    exit_penalty: float = 10.0
    energy_weight: float = 1e-3

    def __post_init__(self) -> None:
        check_fields(
            self,
            "rewards",
            nonneg=(
                "progress_weight",
                "proximity_weight",
                "success_bonus",
                "collision_penalty",
                "exit_penalty",
                "energy_weight",
            ),
        )

    def terms(
        self,
        *,
        previous_distance: FloatArray,
        distance: FloatArray,
        success: BoolArray,
        collided: BoolArray,
        exited: BoolArray,
        energy: FloatArray,
    ) -> dict[str, FloatArray]:
        """The reward terms of one step for ``B`` elements, each ``(B,)``; the reward is their sum.

        Args:
            previous_distance, distance: ``(B,)`` shortest-path distance to the goal before and after
                [units].
            success, collided, exited: ``(B,)`` events of the step.
            energy: ``(B,)`` ``sum_i |a_i| * dt`` of the step [amplitude * time].
        """
        values = (
            self.progress_weight * (previous_distance - distance),
            self.proximity_weight * (np.log1p(previous_distance) - np.log1p(distance)),
            np.where(success, self.success_bonus, 0.0),
            np.where(collided, -self.collision_penalty, 0.0),
            np.where(exited, -self.exit_penalty, 0.0),
            -self.energy_weight * energy,
        )
        return dict(zip(TERM_NAMES, values, strict=True))
