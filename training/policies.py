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

from actuator_env.errors import ModelFileError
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

    path = Path(file)
    if algo not in ALGORITHMS:
        raise ModelFileError(f"model {file}: algo must be one of {sorted(ALGORITHMS)}, got {algo!r}")
    if not path.is_file():
        raise ModelFileError(f"model file {file} does not exist")
    try:
        return ALGORITHMS[algo].load(path, device="cpu")
    except Exception as error:  # SB3 raises whatever zipfile, pickle or torch raise on a bad file
        raise ModelFileError(
            f"model file {file} is not a readable {algo.upper()} model ({type(error).__name__}: {error})"
        ) from error


def load_agent(algo: str, file: str | Path, env: gym.Env[Any, Any]) -> Any:
    """Load an SB3 model for ``env``, checking that it was trained for the same spaces.

    Model files are pickles: load only files from trusted sources.

    Raises:
        ModelFileError: the file is missing or unreadable, or its observation or action space differs
            from ``env``'s (a model for another environment, scenario family or layout size).
    """
    model = _load_model(algo, str(file))
    for name in ("observation_space", "action_space"):
        expected, found = getattr(env, name), getattr(model, name)
        if expected != found:
            raise ModelFileError(
                f"model file {file} was trained with {name} {found}, but the environment has {expected}"
            )
    return model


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
        return ModelPolicy(load_agent(agent.algo, agent.file, env))
    if name == "pcs":
        return PCSPolicy(env)
    if name == "greedy":
        return GreedyPusher(env)
    if name == "random":
        return RandomPolicy(env, seed=0)
    if name == "all-off":
        return AllOffPolicy(env)
    raise ValueError(f"unknown policy {name!r}; known: {list(SCRIPTED)} and the agents in the manifest")
