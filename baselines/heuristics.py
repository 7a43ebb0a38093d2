"""Simple reference policies on the policy boundary (:mod:`actuator_env.control.interface`).

- :class:`RandomPolicy`: uniform random actions.
- :class:`AllOffPolicy`: every actuator off (the element only drifts with the noise).
- :class:`GreedyPusher`: each step, the single actuator at full amplitude whose noise-free step most
  reduces the obstacle-aware shortest-path distance to the goal (all off if none does).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.actions import to_actions
from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.physics.dynamics import integrate

FloatArray = NDArray[np.float64]


class RandomPolicy(ScriptedPolicy):
    """Uniform random amplitudes over the amplitude range, seeded."""

    def __init__(self, env: Any = None, seed: int = 0) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(seed)

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Uniform in [0, 1] (repulsive) or [-1, 1] (mixed)."""
        low = 0.0 if view.params.amplitude_mode == "repulsive" else -1.0
        return self._rng.uniform(low, 1.0, size=view.params.num_actuators)


class AllOffPolicy(ScriptedPolicy):
    """All amplitudes zero."""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Zeros ``(n,)``."""
        return np.zeros(view.params.num_actuators)


class GreedyPusher(ScriptedPolicy):
    """One actuator at a time, chosen by a one-step noise-free look-ahead of the path distance.

    For a batch, every active row's ``n`` candidate pushes are simulated in one integration call.
    """

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: each active row's best single actuator at amplitude 1 (or all off)."""
        rows = np.flatnonzero(view.active)
        n = view.params.num_actuators
        amplitudes = np.zeros((view.batch, n))
        if rows.size:
            edges = max(view.paths[r].edges[0].shape[0] for r in rows)
            starts = np.zeros((rows.size * n, edges, 2))
            ends = np.zeros((rows.size * n, edges, 2))
            mask = np.zeros((rows.size * n, edges), dtype=bool)
            for k, r in enumerate(rows):
                e_start, e_end = view.paths[r].edges
                block = slice(k * n, (k + 1) * n)
                starts[block, : e_start.shape[0]] = e_start
                ends[block, : e_end.shape[0]] = e_end
                mask[block, : e_start.shape[0]] = True
            result = integrate(
                np.repeat(view.positions[rows], n, axis=0),
                np.repeat(np.stack([view.scenarios[r].actuators for r in rows]), n, axis=0),
                np.tile(np.eye(n), (rows.size, 1)),  # candidate i of a row: only actuator i, at 1
                view.params.dynamics,
                np.repeat(np.array([view.scenarios[r].bounds for r in rows], dtype=np.float64), n, axis=0),
                starts,
                ends,
                mask,
            )
            failed = (result.collided | result.exited | result.hit_actuator).reshape(rows.size, n)
            ends_at = result.positions.reshape(rows.size, n, 2)
            for k, r in enumerate(rows):
                path = view.paths[r]
                distance = np.where(failed[k], np.inf, path(ends_at[k]))
                best = int(np.argmin(distance))
                if distance[best] < path(view.positions[r][None])[0]:
                    amplitudes[r, best] = 1.0
        return to_actions(amplitudes, view.params.amplitude_mode)
