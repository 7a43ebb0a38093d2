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

    ``progress``, ``proximity`` and ``dwell`` are shaping terms, each exactly potential-based (Ng,
    Harada and Russell 1999): a step from ``s`` to ``s'`` pays ``F = discount * Phi(s') - Phi(s)``,
    with ``Phi(s') = 0`` when the step terminates (success, collision, actuator hit, exit: the
    episode's absorbing state) and ``Phi(s')`` kept when it is truncated at the time limit (where a
    learner bootstraps from ``s'``). Over an episode of ``T`` steps the discounted sum of each telescopes
    to ``discount^T * Phi(s_T) * [not terminated] - Phi(s_0)``: every terminated episode gets the same
    ``-Phi(s_0)`` from it, whatever its path, so at the learner's ``gamma == discount`` the optimal
    policies are those of the other terms alone (success, collision, exit, energy). ``d`` below is the
    obstacle-aware shortest-path distance to the goal [units] before the step, ``d'`` after it.

    Attributes:
        progress_weight: Weight ``w`` [1/units] of the progress shaping, ``Phi = -w d``: a step pays
            ``w (d - discount * d')`` (the decrease ``w (d - d')`` plus ``(1 - discount) w d'``), and a
            terminating step ``w d``.
        proximity_weight: Weight ``w`` of the proximity shaping, ``Phi = -w log(1 + d)``:
            ``w (log(1 + d) - discount * log(1 + d'))``, ``w log(1 + d)`` on a terminating step. It
            grows near the goal, where the linear progress term gives little signal for the last
            units (0 by default).
        dwell_weight: Weight ``w`` of the hold task's dwell shaping, ``Phi = w * held``, ``held`` the run
            of consecutive step ends within the tolerance: a step pays ``w (discount * held' - held)``
            (about ``w`` while staying), leaving pays ``-w * held`` (it gives back what the run
            earned) and so does the step that completes the hold (``-w * (hold_steps - 1)``: the
            potential ends with the episode). A completed hold's dwell terms sum to 0 at the
            learner's discount: they cannot be farmed by leaving and coming back. Never paid in the
            reach task (a run of one step is its success).
        discount: The discount ``gamma`` for which the shaping terms are potential-based; in [0, 1]. It
            must be the learner's: ``python -m training.train`` sets it to the agent's ``gamma``
            (0.99, the default of Stable-Baselines3's algorithms and of this project's
            hyperparameters). Changing it changes every shaping term's per-step value.
        success_bonus: Reward on completing the task (reaching the goal, or completing the hold); a
            term of its own, not shaping.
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
