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
    """One actuator at a time, chosen by a one-step noise-free look-ahead of the path distance."""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The best single actuator at amplitude 1, or all off when none brings the element closer."""
        scenario, path = view.scenarios[row], view.paths[row]
        position = view.positions[row]
        n = scenario.num_actuators
        starts, ends = path.edges

        def tile(array: FloatArray) -> FloatArray:
            return np.repeat(np.asarray(array, dtype=np.float64)[None], n, axis=0)

        result = integrate(
            tile(position),
            tile(scenario.actuators),
            np.eye(n),
            view.params.dynamics,
            tile(np.asarray(scenario.bounds)),
            tile(starts),
            tile(ends),
        )  # row i: only actuator i on, at full amplitude
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, path(result.positions))
        best = int(np.argmin(distance))
        amplitudes = np.zeros(n)
        if distance[best] < path(position[None])[0]:
            amplitudes[best] = 1.0
        return amplitudes
