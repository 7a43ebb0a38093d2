"""Delaunay triangulation of the actuators, blocked triangles, and paths of adjacent triangles."""

from __future__ import annotations

import heapq
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import Delaunay, QhullError

from actuator_env.blas_threads import one_blas_thread
from actuator_env.errors import ScenarioError
from actuator_env.physics.geometry import triangle_intersects_polygon
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
PathCost = Literal["cycles", "length"]
PATH_COSTS: tuple[PathCost, ...] = ("cycles", "length")


def incenters(corners: FloatArray) -> FloatArray:
    """Incenters ``(T, 2)`` of triangles ``(T, 3, 2)``: vertices weighted by opposite side lengths."""
    opposite = np.linalg.norm(np.roll(corners, -1, axis=1) - np.roll(corners, 1, axis=1), axis=2)  # (T, 3)
    return np.asarray(np.einsum("tk,tkj->tj", opposite, corners) / opposite.sum(axis=1, keepdims=True))


def barycentric_matrix(corners: FloatArray) -> FloatArray:
    """The ``(3, 3)`` matrix mapping ``(x, y, 1)`` to barycentric coordinates in ``corners (3, 2)``."""
    return np.asarray(np.linalg.inv(np.vstack([corners.T, np.ones(3)])))


def barycentric(corners: FloatArray, points: ArrayLike) -> FloatArray:
    """Barycentric coordinates ``(B, 3)`` of ``points (B, 2)`` in one triangle ``corners (3, 2)``."""
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    matrix = barycentric_matrix(corners)
    return np.asarray(pts @ matrix[:, :2].T + matrix[:, 2])


@dataclass(frozen=True)
class Triangulation:
    """Delaunay triangulation of a scenario's actuators, with the triangles obstacles touch.

    Attributes:
        actuators: ``(n, 2)`` actuator positions [units].
        simplices: ``(T, 3)`` actuator indices of each triangle, counter-clockwise.
        neighbors: ``(T, 3)`` triangle across the edge opposite each vertex, -1 on the hull.
        blocked: ``(T,)`` True where the closed triangle touches an obstacle.
    """

    actuators: FloatArray
    simplices: IntArray
    neighbors: IntArray
    blocked: NDArray[np.bool_]
    _delaunay: Delaunay

    @classmethod
    def of(cls, scenario: Scenario) -> Triangulation:
        """Triangulate ``scenario``'s actuators and mark the triangles touching its obstacles.

        Raises:
            ScenarioError: Qhull cannot triangulate the layout (it names Qhull's reason).
        """
        try:
            with one_blas_thread():  # its transforms now, for find (actuator_env.blas_threads)
                delaunay = Delaunay(scenario.actuators)
                delaunay.transform  # noqa: B018
        except QhullError as exc:  # validated scenarios avoid this; keep the message readable
            reason = str(exc).strip().splitlines()[0]
            raise ScenarioError(f"actuators cannot be triangulated: {reason}") from None
        simplices = np.asarray(delaunay.simplices, dtype=np.int64)
        corners = scenario.actuators[simplices]  # (T, 3, 2)
        low, high = corners.min(axis=1), corners.max(axis=1)
        blocked = np.zeros(simplices.shape[0], dtype=bool)
        for poly in scenario.obstacles:
            # Closed sets whose bounding boxes are disjoint cannot meet: only the rest get the exact test.
            near = np.all((low <= poly.max(axis=0)) & (high >= poly.min(axis=0)), axis=1)
            for t in np.flatnonzero(near & ~blocked):
                blocked[t] = triangle_intersects_polygon(corners[t], poly)
        return cls(
            actuators=scenario.actuators,
            simplices=simplices,
            neighbors=np.asarray(delaunay.neighbors, dtype=np.int64),
            blocked=blocked,
            _delaunay=delaunay,
        )

    @property
    def corners(self) -> FloatArray:
        """Triangle vertices ``(T, 3, 2)`` [units]."""
        return self.actuators[self.simplices]

    @property
    def incenters(self) -> FloatArray:
        """Triangle incenters ``(T, 2)`` [units]."""
        return incenters(self.corners)

    @property
    def num_triangles(self) -> int:
        """Number of triangles ``T``."""
        return int(self.simplices.shape[0])

    def find(self, points: ArrayLike) -> IntArray:
        """Triangle index of each point ``(B, 2)``, -1 outside the triangulation."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return np.asarray(self._delaunay.find_simplex(pts), dtype=np.int64)

    def opposite_vertex(self, triangle: int, neighbor: int) -> int:
        """Actuator index of ``triangle``'s vertex opposite the edge it shares with ``neighbor``."""
        slots = np.flatnonzero(self.neighbors[triangle] == neighbor)
        if slots.size == 0:
            raise ValueError(f"triangles {triangle} and {neighbor} are not adjacent")
        return int(self.simplices[triangle, slots[0]])

    def path(
        self,
        start: int,
        goal: int,
        cost: PathCost = "cycles",
        banned: frozenset[tuple[int, int]] = frozenset(),
    ) -> list[int] | None:
        """Triangles from ``start`` to ``goal`` through adjacent unblocked triangles, or ``None``.

        Args:
            start, goal: Triangle indices.
            cost: ``"cycles"``: fewest triangles (fewest PCS cycles); ``"length"``: shortest path
                through the incenters.
            banned: Directed moves ``(from, to)`` not to use (pushes known to fail).
        """
        if cost not in PATH_COSTS:
            raise ValueError(f"cost must be one of {list(PATH_COSTS)}, got {cost!r}")
        if self.blocked[start] or self.blocked[goal]:
            return None
        if cost == "cycles":
            return self._fewest_triangles(start, goal, banned)
        return self._shortest_incenter_path(start, goal, banned)

    def _edges_from(self, triangle: int, banned: frozenset[tuple[int, int]]) -> list[int]:
        return [
            int(t)
            for t in self.neighbors[triangle]
            if t >= 0 and not self.blocked[t] and (triangle, int(t)) not in banned
        ]

    def _fewest_triangles(self, start: int, goal: int, banned: frozenset[tuple[int, int]]) -> list[int] | None:
        previous = {start: -1}
        queue = deque([start])
        while queue:
            current = queue.popleft()
            if current == goal:
                return self._unwind(previous, goal)
            for nxt in self._edges_from(current, banned):
                if nxt not in previous:
                    previous[nxt] = current
                    queue.append(nxt)
        return None

    def _shortest_incenter_path(self, start: int, goal: int, banned: frozenset[tuple[int, int]]) -> list[int] | None:
        centres = self.incenters
        best = {start: 0.0}
        previous = {start: -1}
        heap = [(0.0, start)]
        while heap:
            dist, current = heapq.heappop(heap)
            if current == goal:
                return self._unwind(previous, goal)
            if dist > best[current]:
                continue
            for nxt in self._edges_from(current, banned):
                candidate = dist + float(np.linalg.norm(centres[nxt] - centres[current]))
                if candidate < best.get(nxt, np.inf):
                    best[nxt] = candidate
                    previous[nxt] = current
                    heapq.heappush(heap, (candidate, nxt))
        return None

    @staticmethod
    def _unwind(previous: dict[int, int], goal: int) -> list[int]:
        path = [goal]
        while previous[path[-1]] != -1:
            path.append(previous[path[-1]])
        return path[::-1]
