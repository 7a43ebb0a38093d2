"""The reward: named terms, defined in one place and reported in ``info["reward_terms"]``."""

from __future__ import annotations

from dataclasses import dataclass

from actuator_env.config import check_fields

TERM_NAMES = ("progress", "success", "collision", "exit", "energy")  # keys of info["reward_terms"]


@dataclass(frozen=True)
class RewardParams:
    """Weights of the reward terms.

    Attributes:
        progress_weight: Reward per unit [1/units] of decrease in the obstacle-aware shortest-path
            distance to the goal.
        success_bonus: Reward on reaching the goal.
        collision_penalty: Subtracted on hitting an obstacle or entering an actuator.
        exit_penalty: Subtracted on reaching the workspace bounds.
        energy_weight: Cost per unit of actuation ``sum_i |a_i| * dt`` [1/(amplitude * time)].
    """

    progress_weight: float = 0.1
    success_bonus: float = 10.0
    collision_penalty: float = 10.0
    exit_penalty: float = 10.0
    energy_weight: float = 1e-3

    def __post_init__(self) -> None:
        check_fields(
            self,
            "rewards",
            nonneg=("progress_weight", "success_bonus", "collision_penalty", "exit_penalty", "energy_weight"),
        )

    def terms(
        self,
        *,
        previous_distance: float,
        distance: float,
        success: bool,
        collided: bool,
        exited: bool,
        energy: float,
    ) -> dict[str, float]:
        """The reward terms of one step; the reward is their sum.

        Args:
            previous_distance, distance: Shortest-path distance to the goal before and after [units].
            success, collided, exited: Events of the step.
            energy: ``sum_i |a_i| * dt`` of the step [amplitude * time].
        """
        values = (
            self.progress_weight * (previous_distance - distance),
            self.success_bonus if success else 0.0,
            -self.collision_penalty if collided else 0.0,
            -self.exit_penalty if exited else 0.0,
            -self.energy_weight * energy,
        )
        return dict(zip(TERM_NAMES, values, strict=True))
