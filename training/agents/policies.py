"""Every policy the harness compares, by name, on the policy boundary (``act(observation, view)``).

Scripted: the rows of :data:`baselines.registry.SCRIPTED_SPECS` (``pcs``, ``pcs-paper``, the greedy
pushers, the ablations, the roadmap policies, ``mpc``), through the views of :mod:`training.agents.scripted`
(re-exported here). Learned: the agents listed in
``agents/manifest.json``, by their names, one variant per training seed, each loaded by the recipe it
names (:mod:`training.recipes`; a residual agent runs its scripted base inside it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from actuator_env.errors import ConfigError
from training.agents.entries import AGENTS_DIR, AgentEntry, ModelPolicy
from training.agents.manifest import ManifestEntry, manifest_entries
from training.agents.scripted import (
    ABLATIONS,
    OPTIONAL,
    ROADMAP_POLICIES,
    SCRIPTED,
    SCRIPTED_OBSERVATIONS,
    SCRIPTED_POLICIES,
    scripted_policy,
)
from training.recipes import migrate_entry, recipe_named

__all__ = [  # the scripted tables, re-exported: callers name policies through this module
    "ABLATIONS", "AGENTS_DIR", "OPTIONAL", "ROADMAP_POLICIES", "SCRIPTED", "SCRIPTED_OBSERVATIONS",
    "SCRIPTED_POLICIES", "AgentEntry", "ModelPolicy", "load_manifest", "make_policy", "scripted_policy",
]  # fmt: skip


def load_manifest(agents_dir: Path = AGENTS_DIR) -> list[AgentEntry]:
    """The agents of ``agents_dir/manifest.json`` (none if the file is absent); entries written before
    recipes were recorded are read in the new form (:func:`training.recipes.migrate_entry`)."""
    return [agent_entry(migrate_entry(e), agents_dir) for e in manifest_entries(agents_dir)]


def agent_entry(e: dict[str, Any], agents_dir: Path) -> AgentEntry:
    """The :class:`AgentEntry` of a manifest entry ``e`` (with ``"recipe"``) in ``agents_dir``, every
    field checked by the manifest's schema (:class:`training.agents.manifest.ManifestEntry`).

    Raises:
        ConfigError: a field of the wrong type or value, an unknown or a missing one (naming it).
        ModelFileError: the entry's file is not in ``agents_dir``.
    """
    m = ManifestEntry.of(e, agents_dir)
    where = f"manifest entry {e.get('file')!r} in {agents_dir} (agent {m.name!r})"
    recipe_named(m.recipe, f"{where}: recipe").check_params(m.recipe_params, where)
    return AgentEntry(
        m.algo, m.seed, str(agents_dir / m.file), e, name=m.name, task=m.tasks[0] if m.tasks else None,
        observation=m.observation, amplitude_mode=m.amplitude_mode, recipe=m.recipe,
        recipe_params=dict(m.recipe_params), package_version=m.package_version,
    )  # fmt: skip


def make_policy(name: str, env: Any, agent: AgentEntry | None = None) -> Any:
    """The policy ``name`` for ``env``, a single or a vector env (``agent`` for learned ones)."""
    if agent is not None:  # its recipe loads it (SB3 and torch are only imported for learned agents)
        return recipe_named(agent.recipe, f"agent {agent.name!r}: recipe").load(agent, env)
    if name not in SCRIPTED_POLICIES and name not in OPTIONAL:
        known = list(SCRIPTED_POLICIES) + list(OPTIONAL)
        raise ConfigError(f"unknown policy {name!r}; known: {known} and the agents in the manifest")
    return scripted_policy(name)
