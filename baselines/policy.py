"""The base of scripted policies: Stable-Baselines3's ``predict`` interface over one environment."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


class ScriptedPolicy:
    """A policy that reads one environment; subclasses implement :meth:`act`.

    ``predict`` accepts an observation ``(D,)``, a batch of one ``(1, D)`` (what SB3's vectorized
    evaluation passes) or a Dict observation, and answers in the same shape.
    """

    def __init__(self, env: Any) -> None:
        self.env = env

    def act(self, observation: Any, episode_start: bool) -> NDArray[np.float32]:
        """The action ``(n,)`` for one unbatched observation."""
        raise NotImplementedError

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """``(action, state)`` like an SB3 model's ``predict``; ``state`` is passed through."""
        leading = np.asarray(observation["achieved_goal"] if isinstance(observation, dict) else observation)
        batched = leading.ndim == 2
        if batched and leading.shape[0] != 1:
            raise ValueError("scripted policies drive one environment: pass one observation or a batch of one")
        if not batched:
            single = observation
        elif isinstance(observation, dict):
            single = {key: np.asarray(value)[0] for key, value in observation.items()}
        else:
            single = leading[0]
        start = episode_start is not None and bool(np.any(episode_start))
        action = self.act(single, start)
        return (action[None] if batched else action), state
