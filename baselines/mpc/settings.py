"""``MPCSettings``: the sampling planner's frozen tuning."""

from __future__ import annotations

from dataclasses import dataclass

from actuator_env.config import check_fields
from actuator_env.errors import ConfigError

# Amplitudes one actuator is set to in the goal phase's candidates (the continuation with one actuator
# changed): off, a few decades of pushes, full.
PUSH_LEVELS = (0.0, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0)
# The base's field scaled by these in the shield's candidates, strongest first.
SHIELD_SCALES = (0.7, 0.5, 0.3, 0.15, 0.0)


def _unit_levels(name: str, values: object) -> tuple[float, ...]:
    """``values`` as a tuple of floats in [0, 1] (an amplitude or a scale), naming ``name`` if not."""
    if isinstance(values, str | bytes) or not isinstance(values, tuple | list):
        raise ConfigError(f"mpc.{name} must be a tuple of numbers in [0, 1], got {values!r}")
    levels = tuple(float(v) for v in values)
    if any(not 0.0 <= v <= 1.0 for v in levels):
        raise ConfigError(f"mpc.{name} must lie in [0, 1], got {values!r}")
    return levels


@dataclass(frozen=True)
class MPCSettings:
    """How many candidates, how far ahead, under how many noise draws, and when to leave the base.

    Two regimes (:class:`~baselines.mpc.policy.MPCPolicy`). **At the goal** (within
    ``engage_radius`` of it, and in the base's final phase when the base has one): candidate
    sequences over the task's horizon under ``draws`` common noise draws, scored by the task's own
    criterion; the candidate whose paired advantage over the base has the largest lower confidence
    bound (mean less ``confidence`` standard errors) is applied, the base where that bound is not
    positive; ``temperature`` > 0 instead averages the first fields in log amplitude with weights
    ``exp((score - best) / temperature)`` (MPPI's rule). **On the way**, the shield: the base's field
    held for ``shield_horizon`` steps under ``shield_draws`` draws; where it fails (collides, hits an
    actuator, exits) under some, the strongest of its scaled copies (``shield_scales``) that fails
    least often; in the hold task only unless ``shield_reach``. **Where the base refuses the episode**
    (``take_refused``): the goal phase at every step.

    Attributes:
        horizon_reach: Look-ahead steps at the goal in the reach task [steps].
        horizon_hold: Look-ahead steps at the goal in the hold task [steps].
        draws: Noise draws per goal-phase decision, common to all candidates (common random numbers).
        push_levels: Amplitudes one actuator of the continuation field is set to, each a candidate.
        perturbations: Perturbed copies of the base's and of the continuation's field per decision.
        random: Random fields per decision.
        first_steps: Steps a candidate's own field is applied before the continuation [steps].
        sigma: Standard deviation of a perturbation in log amplitude (the ``"log"`` mode's action).
        confidence: Standard errors of the paired difference a candidate must beat the base by.
        temperature: 0: the lower-confidence-bound choice; > 0: MPPI's weighted average.
        replan_every: Goal-phase decisions every this many steps; in between the solution's next
            field is applied [steps].
        engage_radius: The goal phase begins within this distance of the goal [units].
        idle_radius: The goal phase also runs, whatever the base's phase, within this distance of the
            goal once the base has applied no field at all (PCS holding still for want of a move) for
            more than ``idle_after`` steps in a row [units]; 0: never.
        idle_after: Steps in a row of the base applying no field before ``idle_radius`` engages [steps].
        take_refused: Where the base refuses the episode (its ``reason(row)`` is not empty: PCS has no
            plan and keeps every actuator off), the goal phase runs at every step, wherever the
            element is (then a one-step greedy pusher under the task's score).
        final_only: With a staged base (one with ``final_phase(row)``, PCS), the goal phase also waits
            for the base's final phase (a push on its way through is not scored as a hold).
        open_weight: Score of a rollout still open at the horizon, times its progress, as a fraction
            of a success's (a success scores 1, a failure 0).
        earliness: Score a success loses per horizon of steps it takes.
        shield_draws: Noise draws of the shield per step (0: no shield).
        shield_reach: Whether the shield runs in the reach task too (in the hold task it runs
            whenever ``shield_draws`` > 0).
        shield_horizon: Steps the shield holds a field [steps].
        shield_scales: Factors of the base's field the shield tries, strongest first.
        shield_pushes: The shield also tries the base's field with one actuator set to each of
            ``push_levels`` (after the scaled copies, which win ties).
        shield_hull: The shield also counts as failed a rollout that ends outside the actuators'
            convex hull (less ``hull_margin``), where PCS finds no capture region and holds all
            actuators off; not while the base is in its final phase (a flyby may pass outside).
        hull_margin: Depth inside the hull a rollout of the hull criteria must end at [units].
        seed: Seed of the planner's own noise generator (keyed per episode by its scenario).
    """

    horizon_reach: int = 3
    horizon_hold: int = 1
    draws: int = 32
    push_levels: tuple[float, ...] = PUSH_LEVELS
    perturbations: int = 0
    random: int = 0
    first_steps: int = 1
    sigma: float = 0.3
    confidence: float = 0.0
    temperature: float = 0.0
    replan_every: int = 1
    engage_radius: float = 3.0
    idle_radius: float = 0.0
    idle_after: int = 0
    take_refused: bool = True
    final_only: bool = True
    open_weight: float = 0.5
    earliness: float = 0.1
    shield_draws: int = 8
    shield_reach: bool = False
    shield_horizon: int = 4
    shield_scales: tuple[float, ...] = SHIELD_SCALES
    shield_pushes: bool = False
    shield_hull: bool = False
    hull_margin: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_fields(
            self,
            "mpc",
            positive=("sigma", "engage_radius"),
            nonneg=("confidence", "temperature", "open_weight", "earliness", "hull_margin", "idle_radius"),
            integers={
                "horizon_reach": 1, "horizon_hold": 1, "draws": 2, "perturbations": 0, "random": 0,
                "first_steps": 1, "replan_every": 1, "shield_draws": 0, "shield_horizon": 1, "idle_after": 0,
                "seed": 0,
            },
        )  # fmt: skip
        object.__setattr__(self, "push_levels", _unit_levels("push_levels", self.push_levels))
        object.__setattr__(self, "shield_scales", _unit_levels("shield_scales", self.shield_scales))
        if self.open_weight >= 1.0:
            raise ConfigError(
                f"mpc.open_weight must be < 1 (an open rollout scores below a success), got {self.open_weight}"
            )
        for name in ("final_only", "take_refused", "shield_reach", "shield_pushes", "shield_hull"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"mpc.{name} must be a bool, got {getattr(self, name)!r}")

    def horizon(self, hold: bool) -> int:
        """The goal phase's look-ahead in the task (``hold``: the hold task) [steps]."""
        return self.horizon_hold if hold else self.horizon_reach

    def candidates(self, actuators: int) -> int:
        """Goal-phase candidate sequences per decision for a layout of ``actuators``."""
        return 3 + 2 * self.perturbations + self.random + actuators * len(self.push_levels)
