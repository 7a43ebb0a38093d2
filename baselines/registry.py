"""The scripted policies by name: one table (:data:`SCRIPTED_SPECS`) of what the comparison, imitation,
the Minari datasets and residual agents build them from.

Each :class:`ScriptedSpec` names a policy, how to make a fresh one, the observation it is evaluated
with, whether the comparison runs it by default, whether imitation may use it as a teacher and
whether ``python -m training.datasets`` writes its dataset by default. The rows, in the comparison's
order: ``pcs`` (the paper's method with this project's extensions), ``pcs-paper`` (the paper's method
alone), ``greedy``, ``greedy-levels``, ``greedy-squeeze``, ``random``, ``all-off`` (run by default);
for ablations, ``pcs-without-<extension>`` (one per :data:`~baselines.pcs.settings.EXTENSIONS`); the
unmonitored element's ``roadmap``, ``roadmap-blind`` and ``pcs-replay``; and the sampling
model-predictive planner ``mpc`` (run when asked for).

Adding a scripted policy is its module in ``baselines/``, its tests, and one :class:`ScriptedSpec`
line here (docs/architecture.md, "Adding things").
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.errors import ConfigError
from actuator_env.step.observation import OBSERVATION_KINDS, ObservationKind
from baselines.heuristics import FINE_LEVELS, AllOffPolicy, GreedyPusher, GreedySqueeze, RandomPolicy
from baselines.mpc import MPCPolicy
from baselines.pcs import PCSPolicy, PCSReplayPolicy, PCSSettings
from baselines.pcs.settings import EXTENSIONS
from baselines.roadmap import RoadmapPolicy

Group = Literal["pcs", "heuristic", "ablation", "roadmap", "mpc"]
GROUPS: tuple[Group, ...] = ("pcs", "heuristic", "ablation", "roadmap", "mpc")


@dataclass(frozen=True)
class ScriptedSpec:
    """One scripted policy of the table.

    Attributes:
        name: Its name in the comparison, the CLIs and the manifest (``--policies``, ``--teacher``,
            ``--residual-base``).
        factory: Makes a fresh policy (a class or a function without arguments: a picklable,
            module-level callable, so batches can run in other processes).
        group: ``"pcs"``, ``"heuristic"``, ``"ablation"``, ``"roadmap"`` or ``"mpc"``: what kind of
            policy it is (the docs' and the ablation table's grouping).
        observation: The observation it is evaluated with: ``"vector"``, or ``"blind"`` for the
            policies that must see nothing but the layout, start, goal and clock.
        default: Whether the comparison runs it when no ``--policies`` are given (and so whether it
            may be a residual agent's base).
        teacher: Whether imitation (``python -m training.imitate --teacher``) may use it as a teacher.
        dataset: Whether ``python -m training.datasets`` writes its Minari datasets by default
            (any teacher can be asked for).
    """

    name: str
    factory: Callable[[], ScriptedPolicy]
    group: Group
    observation: ObservationKind = "vector"
    default: bool = False
    teacher: bool = False
    dataset: bool = False

    def __post_init__(self) -> None:
        if self.group not in GROUPS:
            raise ConfigError(f"scripted policy {self.name!r}: group must be one of {list(GROUPS)}, got {self.group!r}")
        if self.observation not in OBSERVATION_KINDS:
            raise ConfigError(
                f"scripted policy {self.name!r}: observation must be one of {list(OBSERVATION_KINDS)}, "
                f"got {self.observation!r}"
            )
        if self.dataset and not self.teacher:
            raise ConfigError(f"scripted policy {self.name!r}: a dataset teacher must be a teacher (teacher=True)")


def _pcs_paper() -> ScriptedPolicy:
    return PCSPolicy(settings=PCSSettings.paper())


def _greedy_levels() -> ScriptedPolicy:
    return GreedyPusher(levels=FINE_LEVELS)


def _random() -> ScriptedPolicy:
    return RandomPolicy(seed=0)


def _pcs_without(extension: str) -> ScriptedPolicy:
    """PCS with one extension switched off: the ablation table's rows."""
    return PCSPolicy(settings=PCSSettings().without(extension))


def _roadmap_closed_loop() -> ScriptedPolicy:
    return RoadmapPolicy(closed_loop=True)


SCRIPTED_SPECS: dict[str, ScriptedSpec] = {
    spec.name: spec
    for spec in (
        ScriptedSpec("pcs", PCSPolicy, "pcs", default=True, teacher=True, dataset=True),
        ScriptedSpec("pcs-paper", _pcs_paper, "pcs", default=True),
        ScriptedSpec("greedy", GreedyPusher, "heuristic", default=True, teacher=True),
        ScriptedSpec("greedy-levels", _greedy_levels, "heuristic", default=True, teacher=True, dataset=True),
        ScriptedSpec("greedy-squeeze", GreedySqueeze, "heuristic", default=True, teacher=True),
        ScriptedSpec("random", _random, "heuristic", default=True),
        ScriptedSpec("all-off", AllOffPolicy, "heuristic", default=True),
        # pcs with one extension switched off (python -m training.comparison --split dev --policies ...).
        *(ScriptedSpec(f"pcs-without-{e}", functools.partial(_pcs_without, e), "ablation") for e in EXTENSIONS),
        # The roadmap planner of the unmonitored element (not run by default: a roadmap per layout costs ~2 s);
        # the blind ones see nothing but the layout, start, goal and clock.
        ScriptedSpec("roadmap", _roadmap_closed_loop, "roadmap"),
        ScriptedSpec("roadmap-blind", RoadmapPolicy, "roadmap", observation="blind"),
        ScriptedSpec("pcs-replay", PCSReplayPolicy, "roadmap", observation="blind"),
        # The sampling model-predictive planner around PCS (not run by default: it plans at every step near the goal).
        ScriptedSpec("mpc", MPCPolicy, "mpc", teacher=True),
    )
}


def scripted_spec(name: str) -> ScriptedSpec:
    """The row of :data:`SCRIPTED_SPECS` named ``name``.

    Raises:
        ConfigError: an unknown name, listing the known ones.
    """
    spec = SCRIPTED_SPECS.get(name)
    if spec is None:
        raise ConfigError(f"unknown scripted policy {name!r}; known: {list(SCRIPTED_SPECS)}")
    return spec


def scripted_policy(name: str) -> ScriptedPolicy:
    """A fresh scripted policy ``name`` (a row of :data:`SCRIPTED_SPECS`)."""
    return scripted_spec(name).factory()


def scripted_names(
    *, default: bool | None = None, teacher: bool | None = None, dataset: bool | None = None, group: Group | None = None
) -> tuple[str, ...]:
    """The names of the rows with the given attributes (``None``: any), in the table's order."""
    return tuple(
        spec.name
        for spec in SCRIPTED_SPECS.values()
        if (default is None or spec.default == default)
        and (teacher is None or spec.teacher == teacher)
        and (dataset is None or spec.dataset == dataset)
        and (group is None or spec.group == group)
    )


__all__ = ["GROUPS", "SCRIPTED_SPECS", "Group", "ScriptedSpec", "scripted_names", "scripted_policy", "scripted_spec"]
