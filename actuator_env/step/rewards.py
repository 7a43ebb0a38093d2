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


@dataclass(frozen=True)
class RewardTerm:
    """A reward term, declared once: its key in ``info["reward_terms"]``, the :class:`RewardParams`
    field that weighs it and what it pays (the docs' reward tables are generated from it).

    Attributes:
        name: The key in ``info["reward_terms"]``.
        field: The :class:`RewardParams` field, the weight ``w`` of the term.
        pays: What a step pays, in terms of ``w`` (a table cell: no ``|``).
        shaping: Whether the term is potential-based shaping (:data:`SHAPING`) or the task's own.
        nonneg: Whether the weight must be >= 0 (the sign of the term is in ``pays``).
    """

    name: str
    field: str
    pays: str
    shaping: bool = False
    nonneg: bool = True


# The terms, in the order of the kernel's term columns (T_PROGRESS ... T_ENERGY): a new term is an
# entry here, a field of RewardParams and its arithmetic (and column) in the kernel.
REWARD_TERMS: tuple[RewardTerm, ...] = (
    RewardTerm(
        "progress",
        "progress_weight",
        "`Phi = -w d`, `d` the obstacle-aware shortest-path distance to the goal [units] (`d'` after "
        "the step): `w (d - discount d')` a step, `w d` on a terminating one",
        shaping=True,
    ),
    RewardTerm(
        "proximity",
        "proximity_weight",
        "`Phi = -w log(1 + d)`: `w (log(1 + d) - discount log(1 + d'))`; it grows near the goal, where "
        "`progress` gives little signal for the last units",
        shaping=True,
    ),
    RewardTerm(
        "dwell",
        "dwell_weight",
        "the hold task's: `Phi = w held`, `held` the run of consecutive step ends within the tolerance: "
        "about `+w` a step while the element stays; leaving gives back what the run earned, and so does "
        "completing the hold (`-w (hold_steps - 1)`), so a completed hold's dwell sums to 0 and no "
        "leave-and-return schedule earns more than completing; never paid in the reach task",
        shaping=True,
    ),
    RewardTerm("success", "success_bonus", "`+w` on completing the task (reaching the goal, or completing the hold)"),
    RewardTerm("collision", "collision_penalty", "`-w` on hitting an obstacle or entering an actuator's radius"),
    RewardTerm("exit", "exit_penalty", "`-w` on reaching the workspace bounds"),
    RewardTerm("energy", "energy_weight", "`-w sum_i abs(a_i) dt`, the step's actuation [`w`: 1/(amplitude time)]"),
)
# What every shaping term shares (printed above the generated reward table).
SHAPING = (
    "The shaping terms are each exactly potential-based (Ng, Harada and Russell 1999): a step from "
    "`s` to `s'` pays `discount * Phi(s') - Phi(s)`, `discount` the learner's gamma (`rewards.discount`, "
    "{discount} by default; `python -m training.train` sets it to the agent's), with `Phi(s') = 0` "
    "on a step that terminates (the episode's absorbing state) and kept at a truncation (where a "
    "learner bootstraps from `s'`). Over a terminated episode each sums, discounted, to `-Phi(s_0)` "
    "whatever the path, so at `gamma == discount` the optimal policies are those of the other terms."
)
# Each term's RewardParams field, by the term's name.
TERM_WEIGHTS = {term.name: term.field for term in REWARD_TERMS}
# Keys of info["reward_terms"].
TERM_NAMES = tuple(TERM_WEIGHTS)
# The RewardParams fields that must be finite and >= 0.
NONNEG_FIELDS = (*(term.field for term in REWARD_TERMS if term.nonneg), "discount")


@dataclass(frozen=True)
class RewardParams:
    """Weights of the reward terms, and the discount for which the shaping terms are potential-based.

    <!-- generated: reward terms -->
    | term | weight `w` | default `w` | kind |
    |---|---|---|---|
    | `progress` | `progress_weight` | 0.1 | shaping |
    | `proximity` | `proximity_weight` | 0 | shaping |
    | `dwell` | `dwell_weight` | 0.25 | shaping |
    | `success` | `success_bonus` | 10 | task |
    | `collision` | `collision_penalty` | 10 | task |
    | `exit` | `exit_penalty` | 10 | task |
    | `energy` | `energy_weight` | 0.001 | task |

    What a step pays:

    - `progress`: `Phi = -w d`, `d` the obstacle-aware shortest-path distance to the goal [units] (`d'`
      after the step): `w (d - discount d')` a step, `w d` on a terminating one.
    - `proximity`: `Phi = -w log(1 + d)`: `w (log(1 + d) - discount log(1 + d'))`; it grows near the
      goal, where `progress` gives little signal for the last units.
    - `dwell`: the hold task's: `Phi = w held`, `held` the run of consecutive step ends within the
      tolerance: about `+w` a step while the element stays; leaving gives back what the run earned, and
      so does completing the hold (`-w (hold_steps - 1)`), so a completed hold's dwell sums to 0 and no
      leave-and-return schedule earns more than completing; never paid in the reach task.
    - `success`: `+w` on completing the task (reaching the goal, or completing the hold).
    - `collision`: `-w` on hitting an obstacle or entering an actuator's radius.
    - `exit`: `-w` on reaching the workspace bounds.
    - `energy`: `-w sum_i abs(a_i) dt`, the step's actuation [`w`: 1/(amplitude time)].

    The shaping terms are each exactly potential-based (Ng, Harada and Russell 1999): a step from `s` to
    `s'` pays `discount * Phi(s') - Phi(s)`, `discount` the learner's gamma (`rewards.discount`, 0.99 by
    default; `python -m training.train` sets it to the agent's), with `Phi(s') = 0` on a step that
    terminates (the episode's absorbing state) and kept at a truncation (where a learner bootstraps from
    `s'`). Over a terminated episode each sums, discounted, to `-Phi(s_0)` whatever the path, so at
    `gamma == discount` the optimal policies are those of the other terms.
    <!-- end generated -->

    Attributes:
        progress_weight: Weight of ``progress`` [1/units] (the table above).
        proximity_weight: Weight of ``proximity``.
        dwell_weight: Weight of ``dwell``.
        discount: The discount ``gamma`` for which the shaping terms are potential-based; in [0, 1]. It
            must be the learner's: ``python -m training.train`` sets it to the agent's ``gamma``
            (0.99, the default of Stable-Baselines3's algorithms and of this project's
            hyperparameters). Changing it changes every shaping term's per-step value.
        success_bonus: Weight of ``success``.
        collision_penalty: Weight of ``collision``.
        exit_penalty: Weight of ``exit``.
        energy_weight: Weight of ``energy`` [1/(amplitude * time)].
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
            nonneg=NONNEG_FIELDS,
        )
        if self.discount > 1.0:
            raise ConfigError(f"rewards.discount must be in [0, 1], got {self.discount!r}")

    @property
    def weights(self) -> NDArray[np.float64]:
        """``(len(TERM_NAMES),)`` each term's weight in the order of :data:`TERM_NAMES` (the array the
        compiled transition indexes by term column)."""
        return np.array([getattr(self, field) for field in TERM_WEIGHTS.values()], dtype=np.float64)
