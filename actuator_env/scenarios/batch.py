"""Array state shared by the single and the vector environment: B scenarios, their noise, one step.

The single environment is a batch of one; the vector environment a batch of N. Both keep their
scenarios in a :class:`ScenarioBatch` (every per-scenario array padded to a common size, rows
rewritten at reset), draw their noise through a :class:`NoiseBuffer`, and step with
:func:`env_step`, so the two run exactly the same arithmetic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams, StepResult
from actuator_env.observation import ObservationLayout
from actuator_env.physics.path_distance import PathDistance
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# Steps of noise drawn from a sub-environment's generator at once. Blocks keep the number of
# generator calls per step small for large batches; an episode's first step starts a fresh block,
# so a seeded reset always gives the same episode.
NOISE_BLOCK = 64


def _grown(array: FloatArray | BoolArray, axis: int, size: int, fill: float) -> FloatArray | BoolArray:
    """``array`` padded with ``fill`` along ``axis`` to ``size`` (unchanged when already that long)."""
    extra = size - array.shape[axis]
    if extra <= 0:
        return array
    shape = list(array.shape)
    shape[axis] = extra
    return np.concatenate([array, np.full(shape, fill, dtype=array.dtype)], axis=axis)


@dataclass
class ScenarioBatch:
    """Per-row arrays of ``B`` scenarios with ``n`` actuators each, padded to common sizes.

    Attributes:
        actuators: ``(B, n, 2)`` [units].
        bounds: ``(B, 4)`` ``(xmin, ymin, xmax, ymax)``.
        goals: ``(B, 2)`` [units].
        edge_start, edge_end: ``(B, E, 2)`` obstacle edges; ``edge_mask (B, E)`` False for padding.
        nodes: ``(B, V, 2)`` visibility-graph nodes; ``node_to_goal (B, V)`` their distance to the goal
            [units], ``inf`` for padding.
        static: ``(B, S)`` the obstacle block of the observation.
    """

    actuators: FloatArray
    bounds: FloatArray
    goals: FloatArray
    edge_start: FloatArray
    edge_end: FloatArray
    edge_mask: BoolArray
    nodes: FloatArray
    node_to_goal: FloatArray
    static: FloatArray

    @classmethod
    def empty(cls, batch: int, layout: ObservationLayout) -> ScenarioBatch:
        """A batch of ``batch`` rows with no edges and no nodes yet, to be filled by :meth:`set_row`."""
        n = layout.num_actuators
        static_size = layout.max_obstacles * (2 * layout.max_vertices + 1)
        return cls(
            actuators=np.zeros((batch, n, 2)),
            bounds=np.zeros((batch, 4)),
            goals=np.zeros((batch, 2)),
            edge_start=np.zeros((batch, 0, 2)),
            edge_end=np.zeros((batch, 0, 2)),
            edge_mask=np.zeros((batch, 0), dtype=bool),
            nodes=np.zeros((batch, 0, 2)),
            node_to_goal=np.zeros((batch, 0)),
            static=np.zeros((batch, static_size)),
        )

    def set_row(self, row: int, scenario: Scenario, path: PathDistance, layout: ObservationLayout) -> None:
        """Write ``scenario`` (already checked against ``layout``) into ``row``; padding grows as needed."""
        starts, ends = path.edges
        edges, nodes = starts.shape[0], path.nodes.shape[0]
        self.edge_start = np.asarray(_grown(self.edge_start, 1, edges, 0.0))
        self.edge_end = np.asarray(_grown(self.edge_end, 1, edges, 0.0))
        self.edge_mask = np.asarray(_grown(self.edge_mask, 1, edges, False))
        self.nodes = np.asarray(_grown(self.nodes, 1, nodes, 0.0))
        self.node_to_goal = np.asarray(_grown(self.node_to_goal, 1, nodes, np.inf))
        self.actuators[row] = scenario.actuators
        self.bounds[row] = scenario.bounds
        self.goals[row] = path.goal
        self.edge_start[row] = 0.0
        self.edge_end[row] = 0.0
        self.edge_mask[row] = False
        self.edge_start[row, :edges], self.edge_end[row, :edges], self.edge_mask[row, :edges] = starts, ends, True
        self.nodes[row] = 0.0
        self.node_to_goal[row] = np.inf
        self.nodes[row, :nodes], self.node_to_goal[row, :nodes] = path.nodes, path.node_to_goal
        self.static[row] = layout.static_block(scenario)

    def observe(self, layout: ObservationLayout, positions: FloatArray, waypoints: FloatArray) -> NDArray[np.float32]:
        """Observation vectors ``(B, layout.size)`` of elements at ``positions (B, 2)``."""
        goals = self.goals if layout.include_goal else None
        path = waypoints if layout.include_goal else None
        return layout.encode(positions, self.actuators, self.bounds, self.static, goals=goals, waypoints=path)

    def observe_rows(
        self,
        layout: ObservationLayout,
        positions: FloatArray,
        waypoints: FloatArray,
        rows: NDArray[np.int64],
        out: NDArray[np.float32],
    ) -> None:
        """Write the observations of ``rows`` into ``out (B, layout.size)`` in place (other rows kept)."""
        goals = self.goals if layout.include_goal else self.goals[:0]
        kernel.encode_batch(positions, self.actuators, self.bounds, self.static, goals, waypoints, rows, out)

    def path_to_goal(self, positions: FloatArray, active: BoolArray) -> tuple[FloatArray, FloatArray]:
        """Shortest-path distance ``(B,)`` to each row's goal and the first waypoint ``(B, 2)``.

        Rows that are not ``active`` get ``inf`` and their goal.
        """
        return kernel.path_query_batch(  # type: ignore[no-any-return]
            positions, self.nodes, self.node_to_goal, self.edge_start, self.edge_end, self.edge_mask, self.goals, active
        )


@dataclass(frozen=True)
class BatchStep:
    """What one step did to ``B`` rows (see :func:`env_step`).

    Attributes:
        motion: Positions and events of the integration.
        distance: ``(B,)`` shortest-path distance to the goal [units] (``inf`` for inactive rows).
        waypoints: ``(B, 2)`` first waypoint of that path [units].
        success: ``(B,)`` within the goal tolerance.
        observations: ``(B, layout.size)`` float32 (unspecified for inactive rows).
    """

    motion: StepResult
    distance: FloatArray
    waypoints: FloatArray
    success: BoolArray
    observations: NDArray[np.float32]


def env_step(
    scenarios: ScenarioBatch,
    layout: ObservationLayout,
    positions: FloatArray,
    amplitudes: FloatArray,
    params: DynamicsParams,
    heading: FloatArray,
    drift: FloatArray,
    active: BoolArray,
    goal_tolerance: float,
) -> BatchStep:
    """The pure step of the ``active`` rows: motion, path distance, success and observation in one
    compiled call (:func:`actuator_env.physics.kernel.env_step`).

    Args:
        scenarios: The rows' layouts, bounds, obstacles and goals.
        layout: The observation layout.
        positions: ``(B, 2)`` [units].
        amplitudes: ``(B, n)`` held over the step.
        params: Dynamics constants.
        heading, drift: ``(B,)`` [rad] and ``(B, 2)`` [units/time] noise of this step.
        active: ``(B,)`` rows to move; the others keep their positions.
        goal_tolerance: Success radius [units].
    """
    moved, flags, substeps, distance, waypoint, success, observations = kernel.env_step(
        positions,
        scenarios.actuators,
        amplitudes,
        scenarios.bounds,
        scenarios.edge_start,
        scenarios.edge_end,
        scenarios.edge_mask,
        heading,
        drift,
        active,
        scenarios.nodes,
        scenarios.node_to_goal,
        scenarios.goals,
        scenarios.static,
        layout.include_goal,
        layout.size,
        goal_tolerance,
        *params.kernel_constants(),
    )
    motion = StepResult(moved, flags[:, 0], flags[:, 1], flags[:, 2], substeps, flags[:, 3])
    return BatchStep(motion, distance, waypoint, success, observations)


class NoiseBuffer:
    """Per-row blocks of noise drawn from each row's own generator, :data:`NOISE_BLOCK` steps at a time.

    Args:
        noise: The noise levels.
        dt: Step length [time] (the drift's variance depends on it).
        batch: Number of rows ``B``.
    """

    def __init__(self, noise: NoiseParams, dt: float, batch: int) -> None:
        self.noise = noise
        self.dt = dt
        self._heading = np.zeros((batch, NOISE_BLOCK))
        self._drift = np.zeros((batch, NOISE_BLOCK, 2))
        self._cursor = np.full(batch, NOISE_BLOCK, dtype=np.int64)
        self._rows = np.arange(batch)

    def discard(self, row: int) -> None:
        """Drop ``row``'s unused noise (at a reset), so its next step draws a fresh block."""
        self._cursor[row] = NOISE_BLOCK

    def take(self, generators: Sequence[np.random.Generator], active: BoolArray) -> tuple[FloatArray, FloatArray]:
        """This step's heading ``(B,)`` and drift ``(B, 2)``; the values of inactive rows are unspecified.

        Args:
            generators: Row ``i`` draws from ``generators[i]`` when its block is used up.
            active: ``(B,)`` rows that step (only they use up noise).
        """
        if self.noise.is_deterministic:
            return self._heading[:, 0], self._drift[:, 0]  # zeros: nothing is ever drawn
        refill = active & (self._cursor >= NOISE_BLOCK)
        if refill.any():
            for row in refill.nonzero()[0]:
                self._heading[row], self._drift[row] = self.noise.sample(generators[int(row)], NOISE_BLOCK, self.dt)
                self._cursor[row] = 0
        cursor = np.minimum(self._cursor, NOISE_BLOCK - 1)
        self._cursor += active
        return self._heading[self._rows, cursor], self._drift[self._rows, cursor]
