"""Obstacle-aware shortest-path distance to the goal (visibility graph).

The shortest path from a point to the goal around polygonal obstacles runs straight between convex
obstacle corners. The graph of mutually visible corners is built once per scenario, with the distance
from every corner to the goal; a query then only tests which corners (and whether the goal) a point
sees. The environment's progress reward, its waypoint observation and the greedy baseline use it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from actuator_env.physics import kernel
from actuator_env.physics.geometry import points_in_any_polygon, polygon_edges, segment_hits, signed_area
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]

# Corners are moved this fraction of the workspace size outside their obstacle, so a path through
# them does not graze the obstacle's own edges.
CORNER_OFFSET = 1e-6


def _convex_corners(polygon: FloatArray, offset: float) -> FloatArray:
    """The polygon's convex vertices, each pushed ``offset`` outward along its angle bisector."""
    poly = polygon if signed_area(polygon) > 0 else polygon[::-1]  # counter-clockwise
    prev, nxt = np.roll(poly, 1, axis=0), np.roll(poly, -1, axis=0)
    e_in = poly - prev
    e_out = nxt - poly
    turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    convex = turn > 0.0  # left turn on a counter-clockwise polygon
    u_in = e_in / np.linalg.norm(e_in, axis=1, keepdims=True)
    u_out = e_out / np.linalg.norm(e_out, axis=1, keepdims=True)
    outward = u_in - u_out  # points away from the interior at a convex corner
    outward /= np.linalg.norm(outward, axis=1, keepdims=True)
    return np.asarray((poly + offset * outward)[convex])


class PathDistance:
    """Shortest obstacle-avoiding distance from points to a scenario's goal.

    Args:
        scenario: Supplies the obstacles, bounds and goal.
        goal: Overrides the scenario's goal ``(2,)`` [units] when given.
    """

    def __init__(self, scenario: Scenario, goal: ArrayLike | None = None) -> None:
        self.goal = np.asarray(scenario.goal if goal is None else goal, dtype=np.float64)
        self._edges = polygon_edges(scenario.obstacles)
        offset = CORNER_OFFSET * scenario.size
        corners = (
            np.concatenate([_convex_corners(p, offset) for p in scenario.obstacles])
            if scenario.obstacles
            else np.zeros((0, 2))
        )
        xmin, ymin, xmax, ymax = scenario.bounds
        keep = (
            (corners[:, 0] >= xmin)
            & (corners[:, 0] <= xmax)
            & (corners[:, 1] >= ymin)
            & (corners[:, 1] <= ymax)
            & ~points_in_any_polygon(corners, scenario.obstacles)
        )
        self.nodes = np.concatenate([corners[keep], self.goal[None, :]])  # (V, 2); goal last
        pairwise = self._visible_lengths(self.nodes)  # (V, V), inf where blocked
        self._node_to_goal = np.asarray(kernel.dense_dijkstra(pairwise, self.nodes.shape[0] - 1))

    @property
    def node_to_goal(self) -> FloatArray:
        """Graph distance ``(V,)`` [units] from each node to the goal (``inf``: unreachable)."""
        return self._node_to_goal

    @property
    def edges(self) -> tuple[FloatArray, FloatArray]:
        """Obstacle edges ``(E, 2)`` start and end points."""
        return self._edges

    def _visible_lengths(self, points: FloatArray) -> FloatArray:
        """``(B, V)`` straight-line lengths from each point to each node, inf where an edge blocks."""
        b, v = points.shape[0], self.nodes.shape[0]
        p = np.repeat(points, v, axis=0)
        q = np.tile(self.nodes, (b, 1))
        blocked = np.isfinite(segment_hits(p, q, *self._edges)).reshape(b, v)
        lengths = np.linalg.norm(points[:, None, :] - self.nodes[None, :, :], axis=2)
        return np.where(blocked, np.inf, lengths)

    def distance_and_waypoint(self, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Distances ``(B,)`` [units] to the goal and the first waypoint ``(B, 2)`` of each path.

        The waypoint is the goal itself when it is in sight. Unreachable points get ``inf`` and the
        goal as waypoint.
        """
        pts = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=np.float64)))
        batch = pts.shape[0]
        starts, ends = self._edges
        dist, waypoint = kernel.path_query_batch(
            pts,
            np.broadcast_to(self.nodes, (batch, *self.nodes.shape)),
            np.broadcast_to(self._node_to_goal, (batch, self._node_to_goal.shape[0])),
            np.broadcast_to(starts, (batch, *starts.shape)),
            np.broadcast_to(ends, (batch, *ends.shape)),
            np.ones((batch, starts.shape[0]), dtype=bool),
            np.repeat(self.goal[None], batch, axis=0),
            np.ones(batch, dtype=bool),
        )
        return dist, waypoint

    def __call__(self, points: ArrayLike) -> FloatArray:
        """Distances ``(B,)`` [units] from each point to the goal around the obstacles."""
        return self.distance_and_waypoint(points)[0]
