"""Agent files: the manifest of shipped agents, their SB3 model files, and every policy by name.

- :mod:`training.agents.loading`: :func:`~training.agents.loading.load_agent`, an agent by name or
  path with the env it was trained for (``from training.agents import load_agent`` works too);
- :mod:`training.agents.manifest`: the one reader of ``manifest.json`` and its schema;
- :mod:`training.agents.model_files`: SB3 model files, checked against the env they are loaded into;
- :mod:`training.agents.policies`: every policy the harness compares, by name;
- :mod:`training.agents.scripted`: the scripted policies, as views of ``baselines.registry``.

The names of :mod:`~training.agents.loading` are imported on first use, so reading the manifest does
not import SB3 and torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from training.agents.loading import (
        AgentPolicy,
        LoadedAgent,
        entry_of_path,
        env_kwargs_of,
        find_agent,
        load_agent,
        run_entry,
    )

__all__ = ["AgentPolicy", "LoadedAgent", "entry_of_path", "env_kwargs_of", "find_agent", "load_agent", "run_entry"]


def __getattr__(name: str) -> Any:
    """The names of :mod:`training.agents.loading`, imported on first use."""
    if name in __all__:
        from training.agents import loading

        return getattr(loading, name)
    raise AttributeError(f"module 'training.agents' has no attribute {name!r}")
