"""Load an agent with everything it needs: one call, a policy and the env it was trained for.

:func:`load_agent` takes a shipped agent's name (``agents/manifest.json``), a name in a folder of
your own (``agents_dir``, what ``training.ship --agents DIR`` writes), a model file, or a run folder
(``training.train`` or ``training.imitate`` output: ``args.json`` and ``model.zip``), and returns a
:class:`LoadedAgent`: the policy, built as the comparison builds it
(:func:`training.agents.policies.make_policy`: a residual agent runs its scripted base inside it, a model of
another amplitude mode has its actions converted), and a ``gymnasium.make`` env configured as the
agent's record says: its task's env id, observation kind, amplitude mode, scenario family and noise.

``PPO.load(file, env=gym.make(...))`` alone builds nothing of this: an env in the defaults runs a
log-mode agent with the wrong amplitudes, silently, and refuses a residual agent with SB3's
``Observation spaces do not match``. Here a model that does not fit the env (an ``env_kwargs``
override of its observation, say) raises one :class:`~actuator_env.errors.ModelFileError` naming
both spaces and what to pass instead.

This module imports SB3 and torch (the models); model files are pickles: load only trusted ones.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import actuator_env
from actuator_env.control.interface import EnvView
from actuator_env.errors import ConfigError, ModelFileError
from actuator_env.step.params import TASK_SPECS, TASKS
from training.agents.manifest import MANIFEST, ManifestEntry, manifest_entries
from training.agents.policies import AGENTS_DIR, AgentEntry, agent_entry, load_manifest, make_policy
from training.recipes import migrate_entry, recipe_of_record

__all__ = ["AgentPolicy", "LoadedAgent", "entry_of_path", "env_kwargs_of", "find_agent", "load_agent", "run_entry"]

RUN_MODEL = "model.zip"  # a run folder's final model (training.train, training.imitate)


class AgentPolicy:
    """A loaded agent's policy: on the policy boundary (``act(observation, view)``, any batch, as the
    comparison runs it) and SB3-style (``predict(observation)``, one observation of its own env).

    Attributes:
        boundary: The policy as :func:`~training.agents.policies.make_policy` builds it.
        env: The single env ``predict`` reads the view of (the :class:`LoadedAgent`'s).
    """

    def __init__(self, boundary: Any, env: gym.Env[Any, Any]) -> None:
        self.boundary = boundary
        self.env = env

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)`` for the observation batch, in the env's amplitude mode."""
        return np.asarray(self.boundary.act(observation, view), dtype=np.float32)

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[NDArray[np.float32], None]:
        """``(action, None)`` for one observation of :attr:`env`, as SB3's ``model.predict`` returns.

        A scripted base (a residual agent's) reads the env's state as well as the observation, so the
        observation must be :attr:`env`'s latest.

        Raises:
            ConfigError: ``deterministic=False`` (agents are evaluated by their mean actions).
        """
        if not deterministic:
            raise ConfigError("a loaded agent acts deterministically (its mean action): pass deterministic=True")
        view: EnvView = self.env.unwrapped.policy_view()  # type: ignore[attr-defined]
        return self.act(np.asarray(observation)[None], view)[0], None


@dataclass(frozen=True)
class LoadedAgent:
    """What :func:`load_agent` returns.

    Attributes:
        policy: The agent's policy (:class:`AgentPolicy`).
        env: A ``gymnasium.make(env_id, **env_kwargs)`` env, configured as the agent was trained.
        entry: The agent's record, as the comparison reads it (its fields checked by the manifest's
            schema, :class:`~training.agents.manifest.ManifestEntry`).
        env_id: The Gymnasium id of :attr:`env` (the task's).
        env_kwargs: The arguments :attr:`env` was made with: its record's, then the caller's.
    """

    policy: AgentPolicy
    env: gym.Env[Any, Any]
    entry: AgentEntry
    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def env_kwargs_of(entry: AgentEntry) -> dict[str, Any]:
    """The env arguments an agent was trained with, from its record: observation kind, amplitude mode,
    noise level and scenario family (where recorded)."""
    m = ManifestEntry.of(entry.record, Path(entry.file).parent, check_file=False)
    kwargs: dict[str, Any] = {"observation": m.observation, "amplitude_mode": m.amplitude_mode, "noise": m.noise}
    return {**kwargs, "scenario": m.scenario} if m.scenario else kwargs


def find_agent(name: str, task: str | None = None, seed: int = 0, agents_dir: Path = AGENTS_DIR) -> AgentEntry:
    """The agent ``name`` of ``agents_dir``'s manifest for ``task`` and ``seed`` (``task=None``:
    ``"reach"`` where it runs on it, else the one task it runs on).

    Raises:
        ConfigError: no such name, or none of its entries for that task or seed (naming what there is).
    """
    agents = load_manifest(agents_dir)
    named = [a for a in agents if a.name == name]
    if not named:
        where = agents_dir / MANIFEST
        raise ConfigError(f"no agent {name!r} in {where}; its agents: {sorted({a.name for a in agents})}")
    tasks = [t for t in TASKS if any(a.runs_on(t) for a in named)]
    chosen = task or ("reach" if "reach" in tasks else tasks[0])
    if chosen not in tasks:
        raise ConfigError(f"agent {name!r} runs on task {tasks} only, got task={chosen!r}")
    seeds = sorted(a.seed for a in named if a.runs_on(chosen))
    for agent in named:
        if agent.runs_on(chosen) and agent.seed == seed:
            return agent
    raise ConfigError(f"agent {name!r} on task {chosen!r} has seeds {seeds}, got seed={seed!r}")


def run_entry(file: Path, args: dict[str, Any]) -> AgentEntry:
    """The record of a model ``file`` of a run whose ``args.json`` is ``args`` (the entry
    ``training.ship`` would write for it, without the results), checked by the manifest's schema."""
    recipe = recipe_of_record(args)
    task = str(args.get("task", "reach"))
    imitated = recipe.trained_by == "training.imitate"
    observation = str(args.get("observation", "set" if imitated else "vector"))
    record: dict[str, Any] = {
        "algo": args.get("algo", "ppo"), "seed": args.get("seed", 0), "file": file.name, "recipe": recipe.name,
        "recipe_params": recipe.params(args), "env_id": args.get("env_id") or _task_env_id(task),
        "package_version": str(args.get("package_version", actuator_env.__version__)), "task": task,
        "tasks": [] if observation == "vector" else [task], "observation": observation,
        "amplitude_mode": args.get("amplitude_mode", "repulsive"), "scenario": str(args.get("scenario", "random")),
        "noise": args.get("noise", 1.0),
    }  # fmt: skip
    try:
        record["name"] = recipe.default_name(record)
    except ConfigError:  # a kind of agent its recipe chose no name for: named by its algorithm
        record["name"] = record["algo"]
    return agent_entry(record, file.parent)


def _task_env_id(task: str) -> str:
    """``task``'s registered id (``""`` for an unknown task: the schema names it)."""
    return next((spec.env_id for name, spec in TASK_SPECS.items() if name == task), "")


def entry_of_path(path: Path) -> AgentEntry:
    """The record of a model file or a run folder: its entry in a ``manifest.json`` beside it, else
    its run's ``args.json`` (the file's folder or, for a checkpoint, its parent).

    Raises:
        ModelFileError: no such file, or no record of how it was trained.
    """
    if path.is_dir():
        if (path / MANIFEST).exists() and not (path / "args.json").exists():
            names = sorted({a.name for a in load_manifest(path)})
            raise ConfigError(f"{path} is a folder of agents {names}: pass load_agent(name, agents_dir={str(path)!r})")
        path = path / RUN_MODEL
    if not path.is_file():
        raise ModelFileError(f"model file {path} does not exist")
    for record in manifest_entries(path.parent):
        if record.get("file") == path.name:
            return agent_entry(migrate_entry(record), path.parent)
    for folder in (path.parent, path.parent.parent):
        if (folder / "args.json").exists():
            return run_entry(path, json.loads((folder / "args.json").read_text(encoding="utf-8")))
    raise ModelFileError(
        f"model file {path}: no manifest.json entry or args.json beside it says how it was trained "
        "(its observation, amplitude mode, task); ship it with training.ship, or keep it in its run folder"
    )


def _is_path(name_or_path: str | Path) -> bool:
    text = str(name_or_path)
    return isinstance(name_or_path, Path) or "/" in text or "\\" in text or text.endswith(".zip")


def load_agent(
    name_or_path: str | Path,
    task: str | None = None,
    seed: int = 0,
    agents_dir: str | Path = AGENTS_DIR,
    **env_kwargs: Any,
) -> LoadedAgent:
    """An agent and the env it was trained for, ready to run.

    Args:
        name_or_path: A policy name in ``agents_dir``'s manifest (``"ppo-set-ft-log"``), a model file
            (``agents/ppo-set_hold_s0.zip``, ``runs/x/model.zip``, a checkpoint) or a run folder.
        task: The task (``"reach"``, ``"hold"``); ``None``: a name's reach variant where it has one,
            else the task it runs on; a path's own task.
        seed: A name's training seed.
        agents_dir: The folder whose ``manifest.json`` names are looked up in (the shipped agents).
        **env_kwargs: Env arguments over the record's (a ``scenario``, a ``noise`` level, ...).

    Returns:
        The policy, the env and the record (:class:`LoadedAgent`).

    Raises:
        ConfigError: an unknown name, task or seed, or a record field of the wrong type or value.
        ModelFileError: the file is missing or unreadable, or it does not fit the env (an
            ``env_kwargs`` override of the spaces): both spaces and what to pass instead.
    """
    if _is_path(name_or_path):
        entry = entry_of_path(Path(name_or_path))
        chosen = task or entry.task or entry.record.get("task", "reach")
        if not entry.runs_on(chosen):
            raise ConfigError(f"{name_or_path}: agent {entry.name!r} runs on task {entry.task!r} only, got {chosen!r}")
    else:
        entry = find_agent(str(name_or_path), task, seed, Path(agents_dir))
        chosen = task or ("reach" if entry.runs_on("reach") else str(entry.task))
    trained = ManifestEntry.of(entry.record, Path(entry.file).parent, check_file=False)
    env_id = trained.env_id if chosen == trained.task else _task_env_id(chosen)
    recorded = env_kwargs_of(entry)
    kwargs = {**recorded, **env_kwargs}
    env = gym.make(env_id, **kwargs)
    try:
        boundary = make_policy(entry.name, env, entry)
    except (ModelFileError, ConfigError) as error:  # the model does not fit this env
        env.close()
        changed = [key for key, value in env_kwargs.items() if key in recorded and recorded[key] != value]
        says = ", ".join(f"{key}={recorded[key]!r}" for key in changed)
        passed = ", ".join(f"{key}={env_kwargs[key]!r}" for key in changed)
        also = f"; its record says {says}, you passed {passed}: drop them" if changed else ""
        raise ModelFileError(f"agent {entry.name!r} ({chosen}, seed {entry.seed}): {error}{also}") from error
    return LoadedAgent(AgentPolicy(boundary, env), env, entry, env_id, kwargs)
