"""The teachers of :mod:`training.imitate` by name (:data:`TEACHERS`): the scripted policies the
registry marks as teachers (``ScriptedSpec.teacher`` in :data:`baselines.registry.SCRIPTED_SPECS`:
``pcs``, the greedy pushers, ``mpc``), and the composite teachers made here
(:data:`COMPOSITE_TEACHERS`): PCS with the greedy pusher where it has no plan (``pcs+greedy``), a set
agent squeezed near a holdable goal (``agent+squeeze``), and the model-predictive planner around a
set agent (``agent+mpc``) or around that squeezed agent (``agent+squeeze+mpc``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.step.observation import SQUEEZE_COLUMN
from baselines.heuristics import GreedyPusher, SqueezeEndgame
from baselines.mpc import MPCPolicy, MPCSettings
from baselines.pcs import PCSPolicy
from training.agents.entries import ModelPolicy
from training.agents.model_files import load_agent
from training.agents.scripted import SCRIPTED_TEACHERS, scripted_policy
from training.imitation.args import is_planner_teacher
from training.rl.finetune import recorded_amplitude_mode, recorded_set_observation


class PlanOrGreedy(ScriptedPolicy):
    """PCS where it has a plan for the row's episode, the greedy pusher where it has none."""

    def __init__(self) -> None:
        super().__init__()
        self.pcs = PCSPolicy()
        self.greedy = GreedyPusher()

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """PCS's actions, with the greedy pusher's in the rows PCS has no plan for."""
        actions = self.pcs.act(observation, view)
        reasons = [c.reason if c is not None else "" for c in self.pcs.controllers]
        unplanned = view.active & np.array([bool(reasons[r]) if r < len(reasons) else False for r in range(view.batch)])
        if unplanned.any():
            fallback = self.greedy.act(observation, replace(view, active=unplanned))
            actions[unplanned] = fallback[unplanned]
        return actions


class SetAgent:
    """A set-policy model file on the policy boundary, in the amplitude mode and set observation its
    record names; a ``"set"`` agent in a ``"set-squeeze"`` env reads the constant column it was trained
    with."""

    def __init__(self, file: str) -> None:
        probe = ActuatorNetSB3VecEnv(num_envs=1, scenario="random", observation="set")
        self.policy = ModelPolicy(load_agent("ppo", file, probe), recorded_amplitude_mode(file) or "repulsive")
        probe.close()
        self.observation = recorded_set_observation(file)

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """The agent's actions ``(B, n)``."""
        if self.observation == "set" and view.params.layout.kind == "set-squeeze":
            observation = observation.copy()
            observation[:, 1:, SQUEEZE_COLUMN] = 1.0
        return self.policy.act(observation, view)


def _agent_squeeze(agent: str, settings: dict[str, Any]) -> Any:
    return SqueezeEndgame(SetAgent(agent))


def _agent_mpc(agent: str, settings: dict[str, Any]) -> Any:
    # The shield in both tasks: it lost in the reach task around PCS's full-amplitude pushes
    # (docs/mpc.md), but around ppo-set-ft-log_reach_s0 it lifts imitation's reach validation from
    # 73.4% to 81.2% (noise 1 and 2, 64 layouts; without it the planner validates as the agent).
    return MPCPolicy(base=SetAgent(agent), settings=MPCSettings(**{"shield_reach": True, **settings}))


def _agent_squeeze_mpc(agent: str, settings: dict[str, Any]) -> Any:
    # The planner's look-aheads around that teacher.
    return MPCPolicy(base=SqueezeEndgame(SetAgent(agent)), settings=MPCSettings(**settings))


# Teachers that are not plain scripted policies: name -> factory of the agent's model file ("" if
# unused) and the planner's MPCSettings fields (``--teacher-settings``; only the planner teachers read them).
COMPOSITE_TEACHERS: dict[str, Callable[[str, dict[str, Any]], Any]] = {
    "pcs+greedy": lambda agent, settings: PlanOrGreedy(),
    "agent+squeeze": _agent_squeeze,
    "agent+mpc": _agent_mpc,
    "agent+squeeze+mpc": _agent_squeeze_mpc,
}
TEACHERS = SCRIPTED_TEACHERS + tuple(COMPOSITE_TEACHERS)


def make_teacher(name: str, agent: str = "", settings: dict[str, Any] | None = None) -> Any:
    """The teacher ``name`` (one of :data:`TEACHERS`; ``agent``: the model file of the ``agent+``
    teachers; ``settings``: MPCSettings fields replacing a planner teacher's, as ``--teacher-settings``)."""
    if name not in TEACHERS:
        raise ConfigError(f"teacher must be one of {list(TEACHERS)}, got {name!r}")
    settings = settings or {}
    if settings and not is_planner_teacher(name):
        raise ConfigError(f"planner settings are for the planner teachers (…mpc), got teacher {name!r}")
    if name == "mpc" and settings:
        return MPCPolicy(settings=MPCSettings(**settings))
    composite = COMPOSITE_TEACHERS.get(name)
    return scripted_policy(name) if composite is None else composite(agent, settings)
