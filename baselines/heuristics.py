"""Simple reference policies on the policy boundary (:mod:`actuator_env.control.interface`).

- :class:`RandomPolicy`: uniform random actions.
- :class:`AllOffPolicy`: every actuator off (the element only drifts with the noise).
- :class:`GreedyPusher`: each step, the single actuator at full amplitude whose noise-free step most
  reduces the obstacle-aware shortest-path distance to the goal (all off if none does); with
  ``levels``, the best of each actuator at each of several amplitudes (``"greedy-levels"`` in the
  comparison: fine steps near the goal, so it can also hold).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.step.actions import amplitude_floor, to_actions

FloatArray = NDArray[np.float64]


class RandomPolicy(ScriptedPolicy):
    """Uniform random amplitudes over the amplitude range, seeded."""

    def __init__(self, env: Any = None, seed: int = 0) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(seed)

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Uniform amplitudes in [0, 1] (repulsive, log) or [-1, 1] (mixed)."""
        low = amplitude_floor(view.params.amplitude_mode)
        return self._rng.uniform(low, 1.0, size=view.params.num_actuators)


class AllOffPolicy(ScriptedPolicy):
    """All amplitudes zero."""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Zeros ``(n,)``."""
        return np.zeros(view.params.num_actuators)


# Amplitudes of the "greedy-levels" pusher: geometric, so that near the goal a step can be a
# fraction of a unit while far away the full push is still there.
FINE_LEVELS = (1.0, 0.3, 0.1, 0.03, 0.01)


class GreedyPusher(ScriptedPolicy):
    """One actuator at a time, chosen by a one-step noise-free look-ahead of the path distance.

    For a batch, every active row's ``n * len(levels)`` candidate pushes are simulated in one
    integration call.

    Args:
        env: Optional environment for ``predict``.
        levels: Amplitudes tried for every actuator (default: only 1, the full push).
    """

    def __init__(self, env: Any = None, levels: tuple[float, ...] = (1.0,)) -> None:
        super().__init__(env)
        if not levels or any(not 0.0 < level <= 1.0 for level in levels):
            raise ValueError(f"levels must be amplitudes in (0, 1], got {levels!r}")
        self.levels = np.asarray(levels, dtype=np.float64)

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: each active row's best single actuator at amplitude 1 (or all off)."""
        rows = np.flatnonzero(view.active)
        n = view.params.num_actuators
        # Candidate c of a row: actuator c % n alone at levels[c // n].
        candidates = (self.levels[:, None, None] * np.eye(n)[None]).reshape(-1, n)
        m = candidates.shape[0]
        amplitudes = np.zeros((view.batch, n))
        if rows.size:
            result = view.simulate(np.repeat(rows, m), np.tile(candidates, (rows.size, 1)))
            failed = (result.collided | result.exited | result.hit_actuator).reshape(rows.size, m)
            ends_at = result.positions.reshape(rows.size, m, 2)
            for k, r in enumerate(rows):
                path = view.paths[r]
                distance = np.where(failed[k], np.inf, path(ends_at[k]))
                best = int(np.argmin(distance))
                if distance[best] < path(view.positions[r][None])[0]:
                    amplitudes[r] = candidates[best]
        return to_actions(amplitudes, view.params.amplitude_mode)
