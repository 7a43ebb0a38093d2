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
from actuator_env.dynamics import integrate
from actuator_env.geometry import polygon_edges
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
        scenario = unwrapped.scenario
        n = scenario.num_actuators
        position = unwrapped.position
        candidates = np.eye(n)  # row i: only actuator i on
        starts, ends = polygon_edges(scenario.obstacles)
        result = integrate(
            np.repeat(position[None], n, axis=0),
            np.repeat(scenario.actuators[None], n, axis=0),
            candidates,
            unwrapped.dynamics,
            np.repeat(np.asarray(scenario.bounds)[None], n, axis=0),
            np.repeat(starts[None], n, axis=0),
            np.repeat(ends[None], n, axis=0),
        )
        distance = unwrapped.path_distance(result.positions)
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, distance)
        best = int(np.argmin(distance))
        amplitudes = np.zeros(n)
        if distance[best] < unwrapped.path_distance(position[None])[0]:
            amplitudes[best] = 1.0
        return to_actions(amplitudes, unwrapped.amplitude_mode)
