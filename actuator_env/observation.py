"""The observation vector: layout, normalization and batched encoding.

Every entry lies in [-1, 1]. Positions are mapped from the workspace bounds to [-1, 1]; actuator
offsets are divided by the full workspace extent. The layout is fixed per environment: ``n``
actuators and ``max_obstacles`` obstacle slots of ``max_vertices`` vertices each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.config import require_int
from actuator_env.errors import ScenarioError
from actuator_env.physics import kernel
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]


def normalize(points: FloatArray, bounds: FloatArray) -> FloatArray:
    """Map positions ``(..., 2)`` from the box ``bounds (..., 4)`` to [-1, 1]^2."""
    lo, hi = bounds[..., 0:2], bounds[..., 2:4]
    return (2.0 * points - (lo + hi)) / (hi - lo)


def denormalize(points: FloatArray, bounds: FloatArray) -> FloatArray:
    """Inverse of :func:`normalize`: [-1, 1]^2 back to workspace units."""
    lo, hi = bounds[..., 0:2], bounds[..., 2:4]
    return 0.5 * (points * (hi - lo) + (lo + hi))


@dataclass(frozen=True)
class ObservationLayout:
    """Where each quantity sits in the observation vector.

    ======================  ===========  ===============================================================
    slice                   size         content
    ======================  ===========  ===============================================================
    ``position``            2            element position, normalized to [-1, 1]
    ``goal``                2            goal position, normalized (omitted with ``include_goal=False``)
    ``waypoint``            2            first corner of the shortest path to the goal, normalized
                                         (the goal itself when in sight; omitted with the goal)
    ``actuators``           2 n          actuator offsets ``(x_i - x) / extent``
    ``obstacles``           2 M V        obstacle vertices, normalized; a polygon with fewer than V
                                         vertices repeats its last one; empty slots are 0
    ``obstacle_mask``       M            1 for an occupied obstacle slot, 0 for an empty one
    ======================  ===========  ===============================================================

    Attributes:
        num_actuators: ``n``.
        max_obstacles: ``M``, obstacle slots.
        max_vertices: ``V``, vertices per slot.
        include_goal: Whether ``goal`` and ``waypoint`` are part of the vector (the goal-conditioned
            environment passes the goal separately).
    """

    num_actuators: int
    max_obstacles: int
    max_vertices: int
    include_goal: bool = True

    def __post_init__(self) -> None:
        require_int("num_actuators", self.num_actuators, minimum=3)
        require_int("max_obstacles", self.max_obstacles, minimum=0)
        require_int("max_obstacle_vertices", self.max_vertices, minimum=3)

    @property
    def size(self) -> int:
        """Length of the observation vector."""
        goal = 4 if self.include_goal else 0
        return 2 + goal + 2 * self.num_actuators + self.max_obstacles * (2 * self.max_vertices + 1)

    def check(self, scenario: Scenario) -> None:
        """Raise :class:`ScenarioError` if ``scenario`` does not fit this layout."""
        if scenario.num_actuators != self.num_actuators:
            raise ScenarioError(
                f"scenario {scenario.name!r} has {scenario.num_actuators} actuators but this environment "
                f"was built for {self.num_actuators} (its action space has that size)"
            )
        if len(scenario.obstacles) > self.max_obstacles:
            raise ScenarioError(
                f"scenario {scenario.name!r} has {len(scenario.obstacles)} obstacles but the observation "
                f"has max_obstacles={self.max_obstacles} slots; pass max_obstacles to the environment"
            )
        for k, poly in enumerate(scenario.obstacles):
            if poly.shape[0] > self.max_vertices:
                raise ScenarioError(
                    f"scenario {scenario.name!r}: obstacles[{k}] has {poly.shape[0]} vertices but the "
                    f"observation has max_obstacle_vertices={self.max_vertices}; pass it to the environment"
                )

    def static_block(self, scenario: Scenario) -> FloatArray:
        """The obstacle part of the observation ``(2 M V + M,)``, fixed for an episode."""
        bounds = np.asarray(scenario.bounds)
        vertices = np.zeros((self.max_obstacles, self.max_vertices, 2))
        mask = np.zeros(self.max_obstacles)
        for k, poly in enumerate(scenario.obstacles):
            padded = np.concatenate([poly, np.repeat(poly[-1:], self.max_vertices - poly.shape[0], axis=0)])
            vertices[k] = normalize(padded, bounds)
            mask[k] = 1.0
        return np.concatenate([vertices.ravel(), mask])

    def encode(
        self,
        positions: FloatArray,
        actuators: FloatArray,
        bounds: FloatArray,
        static: FloatArray,
        goals: FloatArray | None = None,
        waypoints: FloatArray | None = None,
    ) -> NDArray[np.float32]:
        """Observations ``(B, size)`` float32 (computed by :func:`actuator_env.physics.kernel.encode_row`).

        Args:
            positions: ``(B, 2)`` element positions [units].
            actuators: ``(B, n, 2)`` actuator positions [units].
            bounds: ``(B, 4)`` workspace bounds.
            static: ``(B, 2 M V + M)`` from :meth:`static_block`.
            goals, waypoints: ``(B, 2)`` [units]; required when ``include_goal``.
        """
        batch = positions.shape[0]
        if self.include_goal and (goals is None or waypoints is None):
            raise TypeError("encode: goals and waypoints are required when include_goal is True")
        shown = np.zeros((batch, 2)) if goals is None else np.ascontiguousarray(goals, dtype=np.float64)
        path = shown if waypoints is None else np.ascontiguousarray(waypoints, dtype=np.float64)
        out = np.zeros((batch, self.size), dtype=np.float32)
        kernel.encode_batch(
            np.ascontiguousarray(positions, dtype=np.float64),
            np.ascontiguousarray(actuators, dtype=np.float64),
            np.ascontiguousarray(bounds, dtype=np.float64),
            np.ascontiguousarray(static, dtype=np.float64),
            shown,
            path,
            self.include_goal,
            np.arange(batch),
            out,
        )
        return out
