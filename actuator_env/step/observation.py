"""The observation: layout, normalization and batched encoding.

Two kinds. ``"vector"`` (the default): one flat vector whose layout is fixed per environment (``n``
actuators and ``max_obstacles`` obstacle slots of ``max_vertices`` vertices each); positions are
mapped from the workspace bounds to [-1, 1], actuator offsets divided by the full workspace extent.
``"set"``: ``(n + 1, SET_FEATURES)`` rows, one for the element and one per actuator, with the same
columns whatever ``n`` and the obstacles are, so that a network that treats the rows as a set runs
on layouts of any size. ``"blind"``: the setting of the unmonitored element (Schiff et al., CASE
2008), where the element's position is never observed: the start, the goal, the elapsed steps and
the layout, the same at every step of an episode but for the elapsed steps. Every entry lies in
[-1, 1].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.config import require_int
from actuator_env.errors import ConfigError, ScenarioError
from actuator_env.physics import kernel
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
ObservationKind = Literal["vector", "set", "blind"]
OBSERVATION_KINDS: tuple[ObservationKind, ...] = ("vector", "set", "blind")
# The blind observation's elapsed-steps entry is 2 min(t / BLIND_ELAPSED_STEPS, 1) - 1: twice the
# hold task's episode, so the entry still changes at every step of every registered task.
BLIND_ELAPSED_STEPS = 1000
SET_FEATURES = kernel.SET_FEATURES
# Column names of the set observation: row 0 (the element), rows 1..n (the actuators). L is the
# larger side of the workspace; u_i the unit push direction of actuator i at the element.
ELEMENT_COLUMNS = (
    "x (normalized)", "y (normalized)", "goal dx / L", "goal dy / L", "waypoint dx / L", "waypoint dy / L",
    "log10 |waypoint - x| / 2", "path distance / L", "within tolerance (0/1)", "is actuator (0)",
)  # fmt: skip
ACTUATOR_COLUMNS = (
    "(x_i - x) / L", "(y_i - y) / L", "u_i x", "u_i y", "log10 s_i / 3", "u_i . waypoint direction",
    "(x_i - goal x) / L", "(y_i - goal y) / L", "free run along u_i / L", "is actuator (1)",
)  # fmt: skip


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

    The set observation (``kind="set"``), ``(n + 1, 10)``; ``L`` is the larger side of the workspace,
    ``u_i`` the unit vector from actuator ``i`` to the element (the direction it pushes):

    ===  ==========================================  ==================================================
    col  row 0: the element                          rows 1..n: actuator i
    ===  ==========================================  ==================================================
    0-1  position, normalized                        offset ``(x_i - x) / L``
    2-3  goal offset ``(g - x) / L``                 ``u_i``
    4    waypoint offset x ``/ L``                   ``log10(s_i) / 3``, ``s_i = 2 k dt / r_i^3``: the
                                                     step length [units] at amplitude 1
    5    waypoint offset y ``/ L``                   ``u_i`` . (unit vector toward the waypoint)
    6    ``log10 |w - x| / 2`` (``w`` the waypoint)  ``(x_i - g_x) / L``
    7    path distance ``/ L``                       ``(y_i - g_y) / L``
    8    1 within the goal tolerance, else 0         free run along ``u_i`` to an obstacle or the
                                                     bounds ``/ L`` (clipped to 1)
    9    0                                           1 (tells actuator rows from the element's)
    ===  ==========================================  ==================================================

    The blind observation (``kind="blind"``), ``(2 + 2 + 1 + 2 n + M (2 V + 1),)``: the start
    position, the goal, the elapsed steps ``2 min(t / BLIND_ELAPSED_STEPS, 1) - 1``, the actuator
    positions (all normalized like the position) and the obstacle block of the vector kind. Nothing
    in it depends on where the element is.

    The obstacles enter through the waypoint (the shortest path around them) and the free runs; no
    column depends on ``n`` or the obstacle count. Distances that matter at every scale (the
    waypoint's, the step length) are logarithmic: a tenth of a unit near the goal is as visible as
    ten units far away. All entries are clipped to [-1, 1].

    Attributes:
        num_actuators: ``n``.
        max_obstacles: ``M``, obstacle slots (vector kind only).
        max_vertices: ``V``, vertices per slot (vector kind only).
        include_goal: Whether ``goal`` and ``waypoint`` are part of the vector (the goal-conditioned
            environment passes the goal separately; the set kind always includes them).
        kind: ``"vector"``, ``"set"`` or ``"blind"``.
    """

    num_actuators: int
    max_obstacles: int
    max_vertices: int
    include_goal: bool = True
    kind: ObservationKind = "vector"

    def __post_init__(self) -> None:
        require_int("num_actuators", self.num_actuators, minimum=3)
        require_int("max_obstacles", self.max_obstacles, minimum=0)
        require_int("max_obstacle_vertices", self.max_vertices, minimum=3)
        if self.kind not in OBSERVATION_KINDS:
            raise ConfigError(f"observation must be one of {list(OBSERVATION_KINDS)}, got {self.kind!r}")
        if self.kind == "set" and not self.include_goal:
            raise ConfigError(
                "observation='set' needs the goal in the observation (its columns are relative to it); "
                "the goal-conditioned environment supports observation='vector' only"
            )
        if self.kind == "blind" and not self.include_goal:
            raise ConfigError(
                "observation='blind' is not offered by the goal-conditioned environment: its achieved_goal "
                "is the element's position, which a blind policy must never see; use ActuatorNet-v1 or "
                "ActuatorNetHold-v1 with observation='blind'"
            )

    @property
    def size(self) -> int:
        """Number of entries of one observation (the vector's length, or rows x columns)."""
        if self.kind == "set":
            return (self.num_actuators + 1) * SET_FEATURES
        if self.kind == "blind":
            return self.static_size + 1
        goal = 4 if self.include_goal else 0
        return 2 + goal + 2 * self.num_actuators + self.obstacle_size

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of one observation: ``(size,)``, or ``(n + 1, SET_FEATURES)`` for the set kind."""
        if self.kind == "set":
            return (self.num_actuators + 1, SET_FEATURES)
        return (self.size,)

    @property
    def obstacle_size(self) -> int:
        """Length of the obstacle block ``M (2 V + 1)`` (0 for the set kind)."""
        return 0 if self.kind == "set" else self.max_obstacles * (2 * self.max_vertices + 1)

    @property
    def static_size(self) -> int:
        """Length of the part of the observation fixed for an episode: the obstacle block (vector),
        everything but the elapsed steps (blind), nothing (set)."""
        if self.kind == "blind":
            return 4 + 2 * self.num_actuators + self.obstacle_size
        return self.obstacle_size

    def check(self, scenario: Scenario) -> None:
        """Raise :class:`ScenarioError` if ``scenario`` does not fit this layout."""
        if scenario.num_actuators != self.num_actuators:
            raise ScenarioError(
                f"scenario {scenario.name!r} has {scenario.num_actuators} actuators but this environment "
                f"was built for {self.num_actuators} (its action space has that size)"
            )
        if self.kind == "set":
            return  # no obstacle slots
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
        """The part of the observation fixed for an episode ``(static_size,)``: the obstacle block
        ``(2 M V + M,)``; for the blind kind the start, the goal and the actuators before it."""
        if self.kind == "set":
            return np.zeros(0)
        bounds = np.asarray(scenario.bounds)
        if self.kind == "blind":
            known = np.concatenate([scenario.start[None], scenario.goal[None], scenario.actuators])
            return np.concatenate([normalize(known, bounds).ravel(), self._obstacle_block(scenario, bounds)])
        return self._obstacle_block(scenario, bounds)

    def _obstacle_block(self, scenario: Scenario, bounds: FloatArray) -> FloatArray:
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
            goals: ``(B, 2)`` [units]; required when ``include_goal``.
            waypoints: ``(B, 2)`` [units], the next waypoints of the shortest paths; required when
                ``include_goal``.
        """
        if self.kind != "vector":
            raise TypeError("encode computes the vector observation only; set and blind ones come from the transition")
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
