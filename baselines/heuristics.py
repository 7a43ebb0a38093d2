"""Simple reference policies with the Stable-Baselines3 ``predict`` interface.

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
from actuator_env.physics.dynamics import integrate
from baselines.policy import ScriptedPolicy


class RandomPolicy(ScriptedPolicy):
    """Uniform random actions from the action space, seeded."""

    def __init__(self, env: Any, seed: int = 0) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(seed)

    def act(self, observation: Any, episode_start: bool) -> NDArray[np.float32]:
        """The policy's action; it reads the environment, not the observation."""
        space = self.env.action_space
        return np.asarray(self._rng.uniform(space.low, space.high), dtype=np.float32)


class AllOffPolicy(ScriptedPolicy):
    """All amplitudes zero."""

    def act(self, observation: Any, episode_start: bool) -> NDArray[np.float32]:
        """The policy's action; it reads the environment, not the observation."""
        unwrapped = self.env.unwrapped
        return to_actions(np.zeros(unwrapped.scenario.num_actuators), unwrapped.amplitude_mode)


class GreedyPusher(ScriptedPolicy):
    """One actuator at a time, chosen by a one-step noise-free look-ahead of the path distance."""

    def act(self, observation: Any, episode_start: bool) -> NDArray[np.float32]:
        """The policy's action; it reads the environment, not the observation."""
        unwrapped = self.env.unwrapped
        position, actuators, bounds, starts, ends = unwrapped.physics_state()  # the env's own arrays
        n = actuators.shape[0]

        def tile(array: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.repeat(array[None], n, axis=0)

        result = integrate(
            tile(position), tile(actuators), np.eye(n), unwrapped.dynamics, tile(bounds), tile(starts), tile(ends)
        )  # row i: only actuator i on, at full amplitude
        distance = unwrapped.path_distance(result.positions)
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, distance)
        best = int(np.argmin(distance))
        amplitudes = np.zeros(n)
        if distance[best] < unwrapped.path_distance(position[None])[0]:
            amplitudes[best] = 1.0
        return to_actions(amplitudes, unwrapped.amplitude_mode)
