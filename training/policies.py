"""Every policy the harness compares, by name, behind one ``predict`` interface.

Scripted: ``pcs``, ``greedy``, ``random``, ``all-off``. Learned: the agents listed in
``agents/manifest.json``, named ``<algo>`` with one variant per training seed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import gymnasium as gym

from baselines.heuristics import AllOffPolicy, GreedyPusher, RandomPolicy
from baselines.pcs import PCSPolicy

SCRIPTED = ("pcs", "greedy", "random", "all-off")
AGENTS_DIR = Path(__file__).resolve().parent.parent / "agents"


@dataclass(frozen=True)
class AgentEntry:
    """One shipped model: its algorithm, seed, file and how it was made."""

    algo: str
    seed: int
    file: str
    record: dict[str, Any]


def load_manifest(agents_dir: Path = AGENTS_DIR) -> list[AgentEntry]:
    """The agents of ``agents_dir/manifest.json`` (none if the file is absent)."""
    path = agents_dir / "manifest.json"
    if not path.exists():
        return []
    data = json.loads(path.read_text(encoding="utf-8"))
    return [AgentEntry(e["algo"], int(e["seed"]), str(agents_dir / e["file"]), e) for e in data["agents"]]


@cache
def _load_model(algo: str, file: str) -> Any:
    from training.train import ALGORITHMS  # SB3 and torch are only imported for learned agents

    return ALGORITHMS[algo].load(file, device="cpu")


class ModelPolicy:
    """An SB3 model, deterministic, behind the harness's interface."""

    def __init__(self, model: Any) -> None:
        self.model = model

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        """Delegate to the model's own ``predict``."""
        return self.model.predict(observation, state=state, episode_start=episode_start, deterministic=True)


def make_policy(name: str, env: gym.Env, agent: AgentEntry | None = None) -> Any:
    """The policy ``name`` for ``env`` (``agent`` for learned ones)."""
    if agent is not None:
        return ModelPolicy(_load_model(agent.algo, agent.file))
    if name == "pcs":
        return PCSPolicy(env)
    if name == "greedy":
        return GreedyPusher(env)
    if name == "random":
        return RandomPolicy(env, seed=0)
    if name == "all-off":
        return AllOffPolicy(env)
    raise ValueError(f"unknown policy {name!r}; known: {list(SCRIPTED)} and the agents in the manifest")
