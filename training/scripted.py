"""The scripted policies by name: what the comparison, imitation and residual agents build them from.

:data:`SCRIPTED_POLICIES` (name -> factory, run by default): ``pcs`` (the paper's method with this
project's extensions), ``pcs-paper`` (the paper's method alone), ``greedy``, ``greedy-levels``,
``greedy-squeeze``, ``random``, ``all-off``; for ablations, ``pcs-without-<extension>``
(:data:`ABLATIONS`), and the unmonitored element's ``roadmap``, ``roadmap-blind`` and ``pcs-replay``
(:data:`ROADMAP_POLICIES`), run when asked for.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.errors import ConfigError
from actuator_env.step.observation import ObservationKind
from baselines.heuristics import FINE_LEVELS, AllOffPolicy, GreedyPusher, GreedySqueeze, RandomPolicy
from baselines.mpc import MPCPolicy
from baselines.pcs import PCSPolicy, PCSReplayPolicy, PCSSettings
from baselines.pcs.settings import EXTENSIONS
from baselines.roadmap import RoadmapPolicy

SCRIPTED_POLICIES: dict[str, Callable[[], ScriptedPolicy]] = {
    "pcs": PCSPolicy,
    "pcs-paper": lambda: PCSPolicy(settings=PCSSettings.paper()),
    "greedy": GreedyPusher,
    "greedy-levels": lambda: GreedyPusher(levels=FINE_LEVELS),
    "greedy-squeeze": GreedySqueeze,
    "random": lambda: RandomPolicy(seed=0),
    "all-off": AllOffPolicy,
}


# pcs with one extension switched off: the ablation table's rows (python -m training.comparison --split dev ...).
def _pcs_without(extension: str) -> ScriptedPolicy:
    return PCSPolicy(settings=PCSSettings().without(extension))


ABLATIONS: dict[str, Callable[[], ScriptedPolicy]] = {
    f"pcs-without-{name}": functools.partial(_pcs_without, name) for name in EXTENSIONS
}
# The roadmap planner of the unmonitored element (not run by default: a roadmap per layout costs
# ~2 s; `python -m training.comparison --policies pcs roadmap roadmap-blind pcs-replay all-off ...`).
ROADMAP_POLICIES: dict[str, Callable[[], ScriptedPolicy]] = {
    "roadmap": lambda: RoadmapPolicy(closed_loop=True),
    "roadmap-blind": RoadmapPolicy,
    "pcs-replay": PCSReplayPolicy,
}
# The sampling model-predictive planner around PCS (not run by default: it plans at every step near the
# goal; `python -m training.comparison --policies pcs mpc ...`).
MPC_POLICIES: dict[str, Callable[[], ScriptedPolicy]] = {"mpc": MPCPolicy}
# The observation a scripted policy is evaluated with ("vector" unless named): the blind ones run
# on observation="blind", so nothing but the layout, start, goal and clock reaches them.
SCRIPTED_OBSERVATIONS: dict[str, ObservationKind] = {"roadmap-blind": "blind", "pcs-replay": "blind"}
SCRIPTED = tuple(SCRIPTED_POLICIES)  # run by default
OPTIONAL = {**ABLATIONS, **ROADMAP_POLICIES, **MPC_POLICIES}  # known by name, run when asked for


def scripted_policy(name: str) -> ScriptedPolicy:
    """A fresh scripted policy ``name`` (of :data:`SCRIPTED_POLICIES` or :data:`ABLATIONS`)."""
    factory = SCRIPTED_POLICIES.get(name) or OPTIONAL.get(name)
    if factory is None:
        raise ConfigError(f"unknown scripted policy {name!r}; known: {list(SCRIPTED_POLICIES) + list(OPTIONAL)}")
    return factory()
