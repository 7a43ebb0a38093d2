"""Plain RL: PPO, SAC or TD3 from scratch on the vector or a set observation (the default recipe)."""

from __future__ import annotations

from typing import Any, ClassVar

from training.recipes.base import Recipe, Record


class PlainRL(Recipe):
    """A fresh model of the run's algorithm and observation; nothing before or around it."""

    name: ClassVar[str] = "rl"
    how_to_select: ClassVar[str] = "it is the recipe of a run that names no other"
    default_names: ClassVar[dict[tuple[Any, ...], str]] = {
        ("ppo", "vector", "repulsive"): "ppo",
        ("sac", "vector", "repulsive"): "sac",
        ("td3", "vector", "repulsive"): "td3",
        ("ppo", "set", "repulsive"): "ppo-set",
        ("sac", "set", "repulsive"): "sac-set",
    }

    def selected(self, record: Record) -> bool:
        """The fallback: a run without another recipe's options."""
        return True


RECIPE = PlainRL()
