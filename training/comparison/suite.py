"""The benchmark suite: scenario families x tasks, held out from training, each case described.

Two splits of the same families: ``dev`` (tuning, ablations, the tests) and ``test`` (what the
comparison reports). No tuning decision may quote a ``test`` figure.

Families:

- ``paper``: the paper preset (Fig. 6) with its fixed start and goal; the cases differ in their
  episode seed (the noise).
- ``paper-random``: the paper layout with random start and goal.
- ``random``: random 8-actuator layouts with one obstacle.
- ``random-12``: random 12-actuator layouts with one obstacle (agents trained on 8 actuators run
  there only if their policy does not depend on the count: the set policies).
- ``large``: random 20-actuator layouts with three obstacles (learned agents sized for 8 actuators
  do not run there).
- ``hull-10``: random 10-actuator layouts without obstacles and with holdable goals (so inside the
  actuators' hull) for both tasks: the setting of the follow-up paper on the unmonitored element
  (Schiff et al., CASE 2008: random destinations inside the convex hull of a 10-actuator network).
- ``paper-cone``: the paper preset under the paper's own noise model, the heading cone alone
  (:meth:`~actuator_env.physics.dynamics.NoiseParams.paper`; every other family adds this
  project's diffusion).

For the hold task every goal is holdable with a rate of at least the task's ``TaskSpec.goal_rate`` (the paper's
assumption that x_f is a feasible goal; the paper preset's own goal is kept as it is and its rate
recorded). Each case records its goal's holdability rate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from actuator_env.errors import ConfigError
from actuator_env.physics.dynamics import PAPER_STRENGTH, NoiseParams
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios.generators import ScenarioGenerator
from actuator_env.scenarios.generators import family as scenario_family
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind

NoiseModel = Literal["project", "paper"]
FAMILIES = ("paper", "paper-random", "random", "large", "random-12", "paper-cone", "hull-10")
# The noise model a family's noise levels scale: this project's (heading cone + diffusion) unless named
# here; "paper": the paper's heading cone alone (NoiseParams.paper()).
FAMILY_NOISE: dict[str, NoiseModel] = {"paper-cone": "paper"}
FAMILY_ORDER = {family: k for k, family in enumerate(FAMILIES)}  # the families' order in every table and figure
# Two disjoint streams of cases, far from the seeds training (small integers) and imitation's
# validation (3,000,000+) draw from, one block per family and task in each: ``dev`` for tuning and
# ablations (every seed PCS was ever tuned on is here), ``test`` for reporting, looked at by no tuning.
SPLITS = ("dev", "test")
SplitName = Literal["dev", "test"]
SPLIT_SEEDS: dict[str, int] = {"dev": 2_000_000, "test": 4_000_000}
FAMILY_STRIDE = 100_000
TASK_STRIDE = 10_000


@dataclass(frozen=True)
class Case:
    """One evaluation episode's set-up.

    Attributes:
        family, task, index: Which case this is.
        scenario: The layout, start and goal.
        seed: The episode's reset seed.
        goal_rate: The goal's holdability rate [1/time] over all actuators (0: not holdable).
        split: ``"dev"`` or ``"test"``.
        noise_model: ``"project"`` (heading cone and diffusion) or ``"paper"`` (the cone alone).
    """

    family: str
    task: TaskKind
    index: int
    scenario: Scenario
    seed: int
    goal_rate: float
    split: str = "dev"
    noise_model: NoiseModel = "project"

    def noise(self, level: float) -> NoiseParams:
        """The case's noise at ``level``: its family's noise model scaled."""
        base = NoiseParams.paper() if self.noise_model == "paper" else NoiseParams()
        return base.scaled(level)

    @property
    def holdable(self) -> bool:
        """Whether non-negative amplitudes can make the goal a strict minimum."""
        return self.goal_rate > 0.0


def family_generator(family: str, task: TaskKind) -> ScenarioGenerator:
    """The scenario generator of ``family`` for ``task`` (hold: holdable goals only)."""
    rate = TASK_SPECS[task].goal_rate
    if family == "paper-cone":  # the paper preset; its noise model is the family's difference
        return scenario_family("paper")
    if family not in FAMILIES:
        raise ConfigError(f"unknown family {family!r}; known: {list(FAMILIES)}")
    return scenario_family(family, rate)


def build_suite(
    cases_per_family: int,
    tasks: Sequence[TaskKind] = TASKS,
    families: Sequence[str] = FAMILIES,
    split: SplitName = "dev",
) -> list[Case]:
    """``cases_per_family`` cases for every family and task of ``split``, reproducible from
    :data:`SPLIT_SEEDS` (``"dev"`` by default: tuning never looks at ``"test"``)."""
    if split not in SPLIT_SEEDS:
        raise ConfigError(f"split must be one of {list(SPLITS)}, got {split!r}")
    cases = []
    for family in families:
        for task in tasks:
            generator = family_generator(family, task)
            for i in range(cases_per_family):
                # Seeds by the family's and task's place in FAMILIES and TASKS: a subset of the suite
                # holds the same cases as the whole.
                seed = SPLIT_SEEDS[split] + FAMILIES.index(family) * FAMILY_STRIDE + TASKS.index(task) * TASK_STRIDE + i
                scenario = generator(np.random.default_rng(seed))
                rate = holdability(scenario.goal, scenario.actuators, PAPER_STRENGTH).rate
                model = FAMILY_NOISE.get(family, "project")
                cases.append(Case(family, task, i, scenario, seed, max(rate, 0.0), split, model))
    return cases
