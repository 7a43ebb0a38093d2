"""The benchmark suite: scenario families x tasks, held out from training, each case described.

Two splits of the same families: ``dev`` (tuning, ablations, the tests) and ``test`` (what the
comparison reports). No tuning decision may quote a ``test`` figure.

Families (:data:`SUITE_FAMILIES`, one row each: the scenario family drawn from, the seed block, the
noise model):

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
from actuator_env.scenarios.generators import FAMILY_NAMES, ScenarioGenerator
from actuator_env.scenarios.generators import family as scenario_family
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind

NoiseModel = Literal["project", "paper"]
NOISE_MODELS: tuple[NoiseModel, ...] = ("project", "paper")
# Two disjoint streams of cases, far from the seeds training (small integers) and imitation's
# validation (3,000,000+) draw from, one block per family and task in each: ``dev`` for tuning and
# ablations (every seed PCS was ever tuned on is here), ``test`` for reporting, looked at by no tuning.
SPLITS = ("dev", "test")
SplitName = Literal["dev", "test"]
SPLIT_SEEDS: dict[str, int] = {"dev": 2_000_000, "test": 4_000_000}
FAMILY_STRIDE = 100_000
TASK_STRIDE = 10_000
SEED_BLOCKS = 10  # family blocks a split holds: dev's last seed stays below validation's 3,000,000


@dataclass(frozen=True)
class SuiteFamily:
    """One family of the suite (:data:`SUITE_FAMILIES`).

    Attributes:
        name: Its name in the suite, ``--families`` and every table.
        scenario_family: The scenario family its layouts are drawn from
            (:data:`~actuator_env.scenarios.generators.FAMILY_SPECS`).
        seed_block: Its block of seeds: case ``i`` of task ``t`` in a split has the seed
            ``SPLIT_SEEDS[split] + seed_block * FAMILY_STRIDE + TASKS.index(t) * TASK_STRIDE + i``.
            Given here, not taken from the table's order, so a new family takes a free block and no
            other family's cases move.
        noise_model: The noise model its noise levels scale: ``"project"`` (this project's heading
            cone and diffusion) or ``"paper"`` (the paper's heading cone alone, ``NoiseParams.paper()``).
    """

    name: str
    scenario_family: str
    seed_block: int
    noise_model: NoiseModel = "project"

    def __post_init__(self) -> None:
        if self.scenario_family not in FAMILY_NAMES:
            raise ConfigError(
                f"suite family {self.name!r}: unknown scenario family {self.scenario_family!r}; "
                f"known: {list(FAMILY_NAMES)}"
            )
        if not 0 <= self.seed_block < SEED_BLOCKS:
            raise ConfigError(
                f"suite family {self.name!r}: seed_block must be in [0, {SEED_BLOCKS}), got {self.seed_block}"
            )
        if self.noise_model not in NOISE_MODELS:
            raise ConfigError(
                f"suite family {self.name!r}: noise_model must be one of {list(NOISE_MODELS)}, got {self.noise_model!r}"
            )


def suite_table(*families: SuiteFamily) -> dict[str, SuiteFamily]:
    """The families by name, in the order given (the order of every table and figure).

    Raises:
        ConfigError: two families with one name or one seed block.
    """
    table: dict[str, SuiteFamily] = {}
    blocks: dict[int, str] = {}
    for f in families:
        if f.name in table:
            raise ConfigError(f"suite family {f.name!r} is listed twice")
        if f.seed_block in blocks:
            raise ConfigError(f"suite families {blocks[f.seed_block]!r} and {f.name!r} share seed block {f.seed_block}")
        table[f.name], blocks[f.seed_block] = f, f.name
    return table


# The suite's families, in the order of every table and figure; each keeps its seed block.
SUITE_FAMILIES = suite_table(
    SuiteFamily("paper", "paper", seed_block=0),
    SuiteFamily("paper-random", "paper-random", seed_block=1),
    SuiteFamily("random", "random", seed_block=2),
    SuiteFamily("large", "large", seed_block=3),
    SuiteFamily("random-12", "random-12", seed_block=4),
    SuiteFamily("paper-cone", "paper", seed_block=5, noise_model="paper"),  # the paper preset, the paper's noise
    SuiteFamily("hull-10", "hull-10", seed_block=6),
)
FAMILIES = tuple(SUITE_FAMILIES)
# The noise model of the families that do not run under this project's.
FAMILY_NOISE: dict[str, NoiseModel] = {
    n: f.noise_model for n, f in SUITE_FAMILIES.items() if f.noise_model != "project"
}
FAMILY_ORDER = {family: k for k, family in enumerate(FAMILIES)}  # the families' order in every table and figure


def suite_family(name: str) -> SuiteFamily:
    """The suite family ``name``.

    Raises:
        ConfigError: an unknown name, listing the known ones.
    """
    if name not in SUITE_FAMILIES:
        raise ConfigError(f"unknown family {name!r}; known: {list(FAMILIES)}")
    return SUITE_FAMILIES[name]


def case_seed(split: SplitName, family: str, task: TaskKind, index: int) -> int:
    """The reset seed of case ``index`` of ``family`` and ``task`` in ``split``: the family's seed
    block and the task's place in ``TASKS`` (a subset of the suite holds the same cases as the whole)."""
    block = suite_family(family).seed_block
    return SPLIT_SEEDS[split] + block * FAMILY_STRIDE + TASKS.index(task) * TASK_STRIDE + index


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
    """The scenario generator of the suite family ``family`` for ``task`` (hold: holdable goals only)."""
    return scenario_family(suite_family(family).scenario_family, TASK_SPECS[task].goal_rate)


def build_suite(
    cases_per_family: int,
    tasks: Sequence[TaskKind] = TASKS,
    families: Sequence[str] = FAMILIES,
    split: SplitName = "dev",
) -> list[Case]:
    """``cases_per_family`` cases for every family and task of ``split``, reproducible from
    :data:`SPLIT_SEEDS` and the families' seed blocks (``"dev"`` by default: tuning never looks at ``"test"``)."""
    if split not in SPLIT_SEEDS:
        raise ConfigError(f"split must be one of {list(SPLITS)}, got {split!r}")
    cases = []
    for family in families:
        model = suite_family(family).noise_model
        for task in tasks:
            generator = family_generator(family, task)
            for i in range(cases_per_family):
                seed = case_seed(split, family, task, i)
                scenario = generator(np.random.default_rng(seed))
                rate = holdability(scenario.goal, scenario.actuators, PAPER_STRENGTH).rate
                cases.append(Case(family, task, i, scenario, seed, max(rate, 0.0), split, model))
    return cases
