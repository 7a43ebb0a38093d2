"""Training scripts and the benchmark harness (Stable-Baselines3 agents against PCS).

``from training import load_agent`` (:func:`training.agents.load_agent`): an agent and the env it
was trained for, in one call. It is imported on first use, so importing a light module of the
package (the recipes, the manifest) does not import SB3 and torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from training.agents import LoadedAgent, load_agent

__all__ = ["LoadedAgent", "load_agent"]


def __getattr__(name: str) -> Any:
    """``load_agent`` and ``LoadedAgent``, from :mod:`training.agents` on first use."""
    if name in __all__:
        from training.agents import loading as agents

        return getattr(agents, name)
    raise AttributeError(f"module 'training' has no attribute {name!r}")
