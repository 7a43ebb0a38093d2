"""``MPCSettings``: the sampling planner's frozen tuning."""

from __future__ import annotations

from dataclasses import dataclass

from actuator_env.config import check_fields
from actuator_env.errors import ConfigError


@dataclass(frozen=True)
class MPCSettings:
    """How many candidates, how far ahead, under how many noise draws, and when to leave the base.

    At a decision the planner rolls out ``1 + 2 * perturbations + random + 1`` candidate sequences
    (the base policy's field held; each perturbation for the first ``first_steps`` steps then the
    base's field, and held; random fields held; the last solution shifted one step) over ``horizon``
    steps under ``draws`` common noise draws, and applies the first field of the candidate whose mean
    score beats the base's by the most at the lower confidence bound (mean paired difference less
    ``confidence`` standard errors); none beating it there, the base's. ``temperature`` > 0 instead
    averages the candidates' first fields in log amplitude with the weights
    ``exp((score - best) / temperature)`` (MPPI's rule).

    Attributes:
        horizon_reach: Look-ahead steps in the reach task [steps].
        horizon_hold: Look-ahead steps in the hold task [steps] (the hold needs 40: a shorter one
            cannot see a success from a standing start).
        draws: Noise draws per decision, common to all candidates (common random numbers).
        perturbations: Perturbed copies of the base field per decision.
        random: Random held fields per decision.
        first_steps: Steps a perturbation is applied before the base field takes over [steps].
        sigma: Standard deviation of a perturbation in log amplitude (the action of the ``"log"`` mode,
            in [-1, 1]).
        confidence: Standard errors of the paired difference a candidate must beat the base by.
        temperature: 0: the lower-confidence-bound choice; > 0: MPPI's weighted average.
        replan_every: Decisions are taken every this many steps; in between the solution's next field
            is applied [steps].
        engage_radius: Plan only within this distance of the goal [units]; elsewhere the base acts
            (its success needs the goal in reach of a horizon; far away every candidate scores alike).
        open_weight: Score of a rollout still open at the horizon per unit of its run within the
            tolerance, as a fraction of the hold length (a success scores 1, a failure 0).
        earliness: Score a success loses per step it takes, as a fraction of the horizon.
        seed: Seed of the planner's own noise generator (keyed per episode by its scenario).
    """

    horizon_reach: int = 12
    horizon_hold: int = 44
    draws: int = 8
    perturbations: int = 16
    random: int = 4
    first_steps: int = 2
    sigma: float = 0.3
    confidence: float = 1.0
    temperature: float = 0.0
    replan_every: int = 1
    engage_radius: float = 3.0
    open_weight: float = 0.5
    earliness: float = 0.1
    seed: int = 0

    def __post_init__(self) -> None:
        check_fields(
            self,
            "mpc",
            positive=("sigma", "engage_radius"),
            nonneg=("confidence", "temperature", "open_weight", "earliness"),
            integers={
                "horizon_reach": 1, "horizon_hold": 1, "draws": 2, "perturbations": 0, "random": 0,
                "first_steps": 1, "replan_every": 1, "seed": 0,
            },
        )  # fmt: skip
        if self.open_weight >= 1.0:
            raise ConfigError(
                f"mpc.open_weight must be < 1 (an open rollout scores below a success), got {self.open_weight}"
            )

    @property
    def candidates(self) -> int:
        """Candidate sequences per decision."""
        return 3 + 2 * self.perturbations + self.random

    def horizon(self, hold: bool) -> int:
        """The look-ahead of the task (``hold``: the hold task)."""
        return self.horizon_hold if hold else self.horizon_reach
