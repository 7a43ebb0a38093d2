"""``ScenarioBatch``: B scenarios as the padded arrays the compiled transition reads.

Every per-scenario array is padded to a common size and rows are rewritten at reset, so a batch of
one (the single environment) and a batch of N (the vector environments) are the same structure.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics import kernel
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.observation import ObservationLayout

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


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
        squeeze: ``(B, n)`` each actuator's amplitude in the goal's stiffest squeeze
            (:func:`~actuator_env.physics.holdability.holdability`; zeros where the goal cannot be held),
            written only for the ``"set-squeeze"`` observation (zeros otherwise).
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
    squeeze: FloatArray
    _bundle: tuple[FloatArray, FloatArray, kernel.Layouts] | None = field(default=None, repr=False, compare=False)

    @classmethod
    def empty(cls, batch: int, layout: ObservationLayout) -> ScenarioBatch:
        """A batch of ``batch`` rows with no edges and no nodes yet, to be filled by :meth:`set_row`."""
        n = layout.num_actuators
        static_size = layout.static_size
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
            squeeze=np.zeros((batch, n)),
        )

    def set_row(
        self,
        row: int,
        scenario: Scenario,
        path: PathDistance,
        layout: ObservationLayout,
        squeeze: FloatArray | None = None,
    ) -> None:
        """Write ``scenario`` (already checked against ``layout``) into ``row``; padding grows as needed.
        ``squeeze (n,)``: its goal's squeeze amplitudes (``None``: zeros)."""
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
        self.squeeze[row] = 0.0 if squeeze is None else squeeze

    def layouts(self) -> kernel.Layouts:
        """The arrays bundled for the compiled kernel (rebuilt only after :meth:`set_row` grew padding)."""
        bundle = self._bundle
        # Edge arrays grow together, and so do node arrays: their identity says whether padding grew.
        if bundle is not None and bundle[0] is self.edge_start and bundle[1] is self.nodes:
            return bundle[2]
        layouts = kernel.Layouts(
            self.actuators,
            self.bounds,
            self.goals,
            self.edge_start,
            self.edge_end,
            self.edge_mask,
            self.nodes,
            self.node_to_goal,
            self.static,
            self.squeeze,
        )
        self._bundle = (self.edge_start, self.nodes, layouts)
        return layouts
