"""The reward: named terms and their weights, reported in ``info["reward_terms"]``.

The terms themselves are computed in one place, the compiled transition
(:func:`actuator_env.physics.kernel.transition_row`), in the order of :data:`TERM_NAMES`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.config import check_fields
from actuator_env.errors import ConfigError

# Each term and the RewardParams field that weighs it, in the order of the kernel's term columns
# (T_PROGRESS ... T_ENERGY): a new term is an entry here, a field below and its arithmetic in the kernel.
TERM_WEIGHTS = {
    "progress": "progress_weight",
    "proximity": "proximity_weight",
    "dwell": "dwell_weight",
    "success": "success_bonus",
    "collision": "collision_penalty",
    "exit": "exit_penalty",
    "energy": "energy_weight",
}
# Keys of info["reward_terms"].
TERM_NAMES = tuple(TERM_WEIGHTS)


@dataclass(frozen=True)
class RewardParams:
    """Weights of the reward terms.

    Attributes:
        progress_weight: Reward per unit [1/units] of decrease in the obstacle-aware shortest-path
            distance to the goal.
        proximity_weight: Reward per unit decrease of ``log(1 + d)``, ``d`` the shortest-path distance
            [units]: a potential-based shaping term that grows near the goal, where the linear
            progress term gives little signal for the last units (0 by default).
        dwell_weight: Weight ``w`` of the hold task's potential-based dwell shaping
            ``F = w (discount * held' - held)``, ``held`` the run of consecutive step ends within the
            tolerance before the step and ``held'`` after it (Ng, Harada and Russell 1999: shaping of
            the form ``discount * Phi(s') - Phi(s)`` leaves the optimal policies unchanged). Staying
            earns about ``w`` a step; leaving gives back everything the run earned, so over an episode
            the term sums to ``discount^T * w * held_T`` whatever the schedule: it cannot be farmed by
            leaving and coming back. Never paid in the reach task (a run of one step is its success).
        discount: The learner's discount ``gamma`` for which the dwell shaping is potential-based
            (0.99, the default of Stable-Baselines3's algorithms and of this project's
            hyperparameters); in [0, 1].
        success_bonus: Reward on completing the task (reaching the goal, or completing the hold).
        collision_penalty: Subtracted on hitting an obstacle or entering an actuator.
        exit_penalty: Subtracted on reaching the workspace bounds.
        energy_weight: Cost per unit of actuation ``sum_i |a_i| * dt`` [1/(amplitude * time)].
    """

    progress_weight: float = 0.1
    proximity_weight: float = 0.0
    dwell_weight: float = 0.25
    discount: float = 0.99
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
                "dwell_weight",
                "success_bonus",
                "collision_penalty",
                "exit_penalty",
                "energy_weight",
                "discount",
            ),
        )
        if self.discount > 1.0:
            raise ConfigError(f"rewards.discount must be in [0, 1], got {self.discount!r}")

    @property
    def weights(self) -> NDArray[np.float64]:
        """``(len(TERM_NAMES),)`` each term's weight in the order of :data:`TERM_NAMES` (the array the
        compiled transition indexes by term column)."""
        return np.array([getattr(self, field) for field in TERM_WEIGHTS.values()], dtype=np.float64)
