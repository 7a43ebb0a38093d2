"""The scripted policies by name, as the training side names them: views of the one table,
:data:`baselines.registry.SCRIPTED_SPECS` (add a policy there, not here).

:data:`SCRIPTED_POLICIES` (name -> factory) holds those the comparison runs by default (``pcs``,
``pcs-paper``, the greedy pushers, ``random``, ``all-off``; also the residual agents' bases),
:data:`OPTIONAL` those it runs when asked for: the ablations (:data:`ABLATIONS`), the roadmap
policies (:data:`ROADMAP_POLICIES`) and ``mpc`` (:data:`MPC_POLICIES`). :data:`SCRIPTED_OBSERVATIONS`
names the policies evaluated with another observation than ``"vector"``; :data:`SCRIPTED_TEACHERS`
those imitation and the Minari datasets may take as teachers.
"""

from __future__ import annotations

from collections.abc import Callable

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.step.observation import ObservationKind
from baselines.registry import SCRIPTED_SPECS, Group, scripted_names, scripted_policy


def _factories(names: tuple[str, ...]) -> dict[str, Callable[[], ScriptedPolicy]]:
    return {name: SCRIPTED_SPECS[name].factory for name in names}


def _group(group: Group) -> dict[str, Callable[[], ScriptedPolicy]]:
    return _factories(scripted_names(default=False, group=group))


SCRIPTED_POLICIES: dict[str, Callable[[], ScriptedPolicy]] = _factories(scripted_names(default=True))
ABLATIONS = _group("ablation")
ROADMAP_POLICIES = _group("roadmap")
MPC_POLICIES = _group("mpc")
# The observation a scripted policy is evaluated with ("vector" unless named).
SCRIPTED_OBSERVATIONS: dict[str, ObservationKind] = {
    name: spec.observation for name, spec in SCRIPTED_SPECS.items() if spec.observation != "vector"
}
SCRIPTED = tuple(SCRIPTED_POLICIES)  # run by default
OPTIONAL = _factories(scripted_names(default=False))  # known by name, run when asked for
SCRIPTED_TEACHERS = scripted_names(teacher=True)  # imitation's and the datasets' scripted teachers

__all__ = [
    "ABLATIONS", "MPC_POLICIES", "OPTIONAL", "ROADMAP_POLICIES", "SCRIPTED", "SCRIPTED_OBSERVATIONS",
    "SCRIPTED_POLICIES", "SCRIPTED_TEACHERS", "scripted_policy",
]  # fmt: skip
