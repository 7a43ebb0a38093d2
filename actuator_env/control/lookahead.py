"""Noisy look-ahead from any state: candidate amplitude sequences rolled out by the env's own integrator.

A planner on the policy boundary (:class:`~actuator_env.control.interface.ScriptedPolicy`) may know the
model: the layout, the dynamics, the task's rule and the noise law, all in its
:class:`~actuator_env.control.interface.EnvView`. :class:`Lookahead` rolls out ``C`` candidate
sequences under ``K`` noise draws the planner samples itself (never the environment's own stream:
the episode's future noise is not observable) in one compiled call
(:func:`actuator_env.physics.kernel.lookahead_batch`): the integrator of every environment step, the
task's success rule, collisions, hits and exits, and nothing the score does not need (no
observation, no reward, no path distance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.errors import ConfigError
from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# Outcome codes of a rollout (LookaheadResult.outcome).
OPEN = kernel.LOOKAHEAD_OPEN
SUCCESS = kernel.LOOKAHEAD_SUCCESS
FAILED = kernel.LOOKAHEAD_FAILED
NOISE_COLUMNS = 3  # a step's draws: heading, drift x, drift y (the transition's order)


@dataclass(frozen=True)
class LookaheadResult:
    """``C`` candidates under ``K`` noise draws, each array ``(C, K)``.

    Attributes:
        outcome: :data:`OPEN`, :data:`SUCCESS` (the task's rule met) or :data:`FAILED` (collision,
            actuator hit or exit).
        steps: Steps taken until the outcome (the horizon when open).
        held: Consecutive step ends within the goal tolerance at the end.
        positions: ``(C, K, 2)`` final positions [units].
    """

    outcome: NDArray[np.int8]
    steps: IntArray
    held: IntArray
    positions: FloatArray


class Lookahead:
    """The look-ahead of one scenario's layout under fixed dynamics, a goal tolerance and a hold length.

    Args:
        scenario: The layout, bounds, obstacles and goal.
        dynamics: The environment's dynamics (its integrator constants).
        tolerance: Goal tolerance [units].
        hold_steps: Consecutive step ends within the tolerance that make a success (1: the reach task).
    """

    def __init__(self, scenario: Scenario, dynamics: DynamicsParams, tolerance: float, hold_steps: int) -> None:
        if not (math.isfinite(tolerance) and tolerance > 0.0):
            raise ConfigError(f"Lookahead: tolerance must be finite and > 0, got {tolerance!r}")
        if hold_steps < 1:
            raise ConfigError(f"Lookahead: hold_steps must be >= 1, got {hold_steps!r}")
        self.scenario = scenario
        self.dynamics = dynamics
        self.tolerance = float(tolerance)
        self.hold_steps = int(hold_steps)
        self._kernel_dynamics = dynamics.kernel()
        start, end = scenario.edges
        self._edges = (
            np.ascontiguousarray(start), np.ascontiguousarray(end), np.ones(start.shape[0], dtype=np.bool_),
        )  # fmt: skip
        self._bounds = np.asarray(scenario.bounds, dtype=np.float64)
        self._goal = np.asarray(scenario.goal, dtype=np.float64)

    def rollout(
        self,
        position: FloatArray,
        held: int,
        sequences: FloatArray,
        normals: FloatArray,
        noise: NoiseParams,
    ) -> LookaheadResult:
        """Roll out ``sequences`` ``(C, H, n)`` [amplitudes] from ``position`` ``(2,)`` with ``held``
        step ends already within the tolerance, under the standard normals ``normals`` ``(K, H, 3)``
        scaled by ``noise`` (heading [rad] and drift [units/time] per step, as the environment draws
        them: drift standard deviation ``sqrt(diffusion / dt)`` per axis)."""
        sequences = np.ascontiguousarray(sequences, dtype=np.float64)
        normals = np.ascontiguousarray(normals, dtype=np.float64)
        n = self.scenario.num_actuators
        if sequences.ndim != 3 or sequences.shape[2] != n or sequences.shape[1] < 1:
            raise ConfigError(f"Lookahead.rollout: sequences must be (C, H >= 1, {n}), got {sequences.shape}")
        if normals.shape[1:] != (sequences.shape[1], NOISE_COLUMNS) or normals.shape[0] < 1:
            raise ConfigError(
                f"Lookahead.rollout: normals must be (K >= 1, {sequences.shape[1]}, {NOISE_COLUMNS}) for a "
                f"horizon of {sequences.shape[1]}, got {normals.shape}"
            )
        if not np.all(np.isfinite(sequences)):
            raise ConfigError("Lookahead.rollout: sequences must be finite")
        drift_std = math.sqrt(noise.diffusion / self.dynamics.dt)
        start, end, mask = self._edges
        outcome, steps, held_end, x, y = kernel.lookahead_batch(
            float(position[0]), float(position[1]), int(held), sequences, normals, noise.heading_std, drift_std,
            self.scenario.actuators, self._bounds, start, end, mask, self._goal, self.tolerance, self.hold_steps,
            self._kernel_dynamics,
        )  # fmt: skip
        return LookaheadResult(outcome=outcome, steps=steps, held=held_end, positions=np.stack([x, y], axis=-1))
