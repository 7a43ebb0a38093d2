"""Every policy the harness compares, by name, on the policy boundary (``act(observation, view)``).

Scripted (:data:`SCRIPTED_POLICIES`, name -> factory): ``pcs`` (the paper's method with this
project's extensions), ``pcs-paper`` (the paper's method alone), ``greedy``, ``greedy-levels``,
``random``, ``all-off``; for ablations, ``pcs-without-<extension>`` (:data:`ABLATIONS`), and the
unmonitored element's ``roadmap``, ``roadmap-blind`` and ``pcs-replay`` (:data:`ROADMAP_POLICIES`),
not run by default. Learned: the agents listed in ``agents/manifest.json``, named ``<algo>`` with one variant
per training seed.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.errors import ConfigError
from actuator_env.step.actions import AmplitudeMode, amplitudes_of, to_actions
from actuator_env.step.observation import ObservationKind
from baselines.heuristics import FINE_LEVELS, AllOffPolicy, GreedyPusher, GreedySqueeze, RandomPolicy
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
# The observation a scripted policy is evaluated with ("vector" unless named): the blind ones run
# on observation="blind", so nothing but the layout, start, goal and clock reaches them.
SCRIPTED_OBSERVATIONS: dict[str, ObservationKind] = {"roadmap-blind": "blind", "pcs-replay": "blind"}
SCRIPTED = tuple(SCRIPTED_POLICIES)  # run by default
OPTIONAL = {**ABLATIONS, **ROADMAP_POLICIES}  # known by name, run when asked for
AGENTS_DIR = Path(__file__).resolve().parent.parent / "agents"


@dataclass(frozen=True)
class AgentEntry:
    """One shipped model: its algorithm, seed, file and how it was made.

    Attributes:
        algo: The SB3 algorithm of the file (``ppo``, ``sac``, ``td3``).
        seed: The training seed.
        file: Path of the model file.
        record: The manifest entry as written.
        name: The policy name in the comparison (default: ``algo``).
        task: The only task the comparison runs it on (manifest ``"tasks": [task]``), or ``None``
            for every task.
        observation: The observation kind it reads (``"vector"`` or ``"set"``).
        amplitude_mode: The amplitude mode it was trained in: its actions are that mode's, and
            :class:`ModelPolicy` converts them for an env in another mode.
        base: A residual agent's scripted base (manifest ``"residual": {"base": ..., "scale": ...}``,
            :mod:`training.residual`), or ``None``.
        residual_scale: A residual agent's correction bound (action units).
    """

    algo: str
    seed: int
    file: str
    record: dict[str, Any]
    name: str = ""
    task: str | None = None
    observation: ObservationKind = "vector"
    amplitude_mode: AmplitudeMode = "repulsive"
    base: str | None = None
    residual_scale: float = 0.0

    def runs_on(self, task: str) -> bool:
        """Whether the comparison runs this agent on ``task``'s cases."""
        return self.task is None or self.task == task


def load_manifest(agents_dir: Path = AGENTS_DIR) -> list[AgentEntry]:
    """The agents of ``agents_dir/manifest.json`` (none if the file is absent)."""
    path = agents_dir / "manifest.json"
    if not path.exists():
        return []
    data = json.loads(path.read_text(encoding="utf-8"))
    return [
        AgentEntry(
            e["algo"], int(e["seed"]), str(agents_dir / e["file"]), e, name=e.get("name", e["algo"]),
            task=(e.get("tasks") or [None])[0], observation=e.get("observation", "vector"),
            amplitude_mode=e.get("amplitude_mode", "repulsive"),
            base=e.get("residual", {}).get("base"), residual_scale=float(e.get("residual", {}).get("scale", 0.0)),
        )
        for e in data["agents"]
    ]  # fmt: skip


class ModelPolicy:
    """An SB3 model, deterministic, on the policy boundary: it reads the observation only.

    ``amplitude_mode``: the mode the model's actions are in (``None``: the env's); in an env of
    another mode they are converted to the same amplitudes (``"log"`` agents in the comparison's
    repulsive envs).
    """

    def __init__(self, model: Any, amplitude_mode: AmplitudeMode | None = None) -> None:
        self.model = model
        self.amplitude_mode = amplitude_mode

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """The model's deterministic actions ``(B, n)`` for the observation batch."""
        action, _ = self.model.predict(observation, deterministic=True)
        actions = np.asarray(action, dtype=np.float32).reshape(view.batch, -1)
        target = view.params.amplitude_mode
        if self.amplitude_mode is None or self.amplitude_mode == target:
            return actions
        return to_actions(amplitudes_of(actions, self.amplitude_mode), target)


def make_policy(name: str, env: Any, agent: AgentEntry | None = None) -> Any:
    """The policy ``name`` for ``env``, a single or a vector env (``agent`` for learned ones)."""
    if agent is not None:
        from training.model_files import load_agent  # SB3 and torch are only imported for learned agents

        if agent.base is not None:
            from training.residual import load_residual

            return load_residual(agent.algo, agent.file, env, agent.base, agent.residual_scale, agent.amplitude_mode)
        return ModelPolicy(load_agent(agent.algo, agent.file, env), agent.amplitude_mode)
    if name not in SCRIPTED_POLICIES and name not in OPTIONAL:
        known = list(SCRIPTED_POLICIES) + list(OPTIONAL)
        raise ConfigError(f"unknown policy {name!r}; known: {known} and the agents in the manifest")
    return scripted_policy(name)


def scripted_policy(name: str) -> ScriptedPolicy:
    """A fresh scripted policy ``name`` (of :data:`SCRIPTED_POLICIES` or :data:`ABLATIONS`)."""
    factory = SCRIPTED_POLICIES.get(name) or OPTIONAL.get(name)
    if factory is None:
        raise ConfigError(f"unknown scripted policy {name!r}; known: {list(SCRIPTED_POLICIES) + list(OPTIONAL)}")
    return factory()
