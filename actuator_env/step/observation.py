"""The observation: layout, normalization and batched encoding.

Four kinds. ``"vector"`` (the default): one flat vector whose layout is fixed per environment (``n``
actuators and ``max_obstacles`` obstacle slots of ``max_vertices`` vertices each); positions are
mapped from the workspace bounds to [-1, 1], actuator offsets divided by the full workspace extent.
``"set"``: ``(n + 1, SET_FEATURES)`` rows, one for the element and one per actuator, with the same
columns whatever ``n`` and the obstacles are, so that a network that treats the rows as a set runs
on layouts of any size; ``"set-squeeze"``: the same rows, with each actuator's amplitude in the
goal's stiffest squeeze (:func:`~actuator_env.physics.holdability.holdability`, 0 for every actuator
where the goal cannot be held) as its last column instead of the constant 1. ``"blind"``: the
setting of the unmonitored element (Schiff et al., CASE 2008), where the element's position is never
observed: the start, the goal, the elapsed steps and the layout, the same at every step of an
episode but for the elapsed steps. Every entry lies in [-1, 1].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.config import require_int
from actuator_env.errors import ConfigError, ScenarioError
from actuator_env.physics import kernel
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
ObservationKind = Literal["vector", "set", "set-squeeze", "blind"]
OBSERVATION_KINDS: tuple[ObservationKind, ...] = ("vector", "set", "set-squeeze", "blind")
# The kinds with per-actuator rows; "set-squeeze" differs from "set" in the actuator rows' last column.
SET_KINDS: tuple[ObservationKind, ...] = ("set", "set-squeeze")
# The blind observation's elapsed-steps entry is 2 min(t / BLIND_ELAPSED_STEPS, 1) - 1: twice the
# hold task's episode, so the entry still changes at every step of every registered task.
BLIND_ELAPSED_STEPS = 1000
SET_FEATURES = kernel.SET_FEATURES
# The set rows' last column: 1 in every actuator row of "set"; the squeeze amplitude in "set-squeeze".
SQUEEZE_COLUMN = SET_FEATURES - 1
GENERATOR = "python -m actuator_env.envs.reference"  # writes the tables of this declaration

Repeat = Literal["once", "actuator", "slot", "vertex"]


@dataclass(frozen=True)
class Block:
    """A block of a flat observation (the vector and blind kinds): ``width`` entries per ``repeat``.

    ``repeat`` is ``"once"``, ``"actuator"`` (``n`` times), ``"slot"`` (``M`` obstacle slots) or
    ``"vertex"`` (``M V`` slot vertices). The blocks of a kind, in order, are the observation.
    """

    name: str
    width: int
    repeat: Repeat
    content: str
    scale: str  # how the block is mapped into [-1, 1]
    needs_goal: bool = False  # omitted when the goal is passed apart (the goal-conditioned env)
    static: bool = False  # fixed for an episode (written once per reset, see ObservationLayout.static_block)

    def size(self, num_actuators: int, max_obstacles: int, max_vertices: int) -> int:
        """Number of entries for ``n`` actuators, ``M`` slots of ``V`` vertices."""
        repeats = {"once": 1, "actuator": num_actuators, "slot": max_obstacles, "vertex": max_obstacles * max_vertices}
        return self.width * repeats[self.repeat]

    @property
    def size_formula(self) -> str:
        """The size in ``n``, ``M``, ``V`` (``"2 n"``), as the tables print it."""
        symbol = {"once": "", "actuator": "n", "slot": "M", "vertex": "M V"}[self.repeat]
        if not symbol:
            return str(self.width)
        return symbol if self.width == 1 else f"{self.width} {symbol}"


@dataclass(frozen=True)
class SetColumn:
    """A column of the set observation: what it holds in the element's row and in an actuator's."""

    element: str
    actuator: str


BOUNDS_SCALE = "bounds to [-1, 1]"
OBSTACLE_BLOCKS = (
    Block(
        "obstacles", 2, "vertex", "vertices, M slots of V (a short polygon repeats its last)",
        f"{BOUNDS_SCALE}; 0 if empty", static=True,
    ),
    Block("obstacle_mask", 1, "slot", "obstacle slot mask", "1 occupied, 0 empty", static=True),
)  # fmt: skip
# The declaration of every observation: the kernel (physics/kernel.py: encode_row, encode_set_row,
# encode_blind_row) writes these entries in this order; the tables of the env card, of
# ObservationLayout and of docs/environment.md are generated from it (GENERATOR; a test checks them).
VECTOR_BLOCKS = (
    Block("position", 2, "once", "element position x, y", BOUNDS_SCALE),
    Block("goal", 2, "once", "goal position", BOUNDS_SCALE, needs_goal=True),
    Block(
        "waypoint", 2, "once", "next corner of the shortest path to the goal (the goal if in sight)",
        BOUNDS_SCALE, needs_goal=True,
    ),
    Block(
        "actuators", 2, "actuator", "offsets x_i - x, y_i - y, in scenario order",
        "/ width, / height of the workspace",
    ),
    *OBSTACLE_BLOCKS,
)  # fmt: skip
BLIND_BLOCKS = (
    Block("start", 2, "once", "the episode's start", BOUNDS_SCALE, static=True),
    Block("goal", 2, "once", "goal position", BOUNDS_SCALE, static=True),
    Block("actuators", 2, "actuator", "actuator positions x_i, y_i, in scenario order", BOUNDS_SCALE, static=True),
    *OBSTACLE_BLOCKS,
    Block("elapsed", 1, "once", "steps t since the reset", f"2 min(t / {BLIND_ELAPSED_STEPS}, 1) - 1"),
)  # fmt: skip
# L is the larger side of the workspace; u_i the unit vector from actuator i to the element (the
# direction it pushes); w the waypoint; s_i = 2 k dt / r_i^3 the step length [units] at amplitude 1.
SET_COLUMNS = (
    SetColumn("position x, normalized", "offset (x_i - x) / L"),
    SetColumn("position y, normalized", "offset (y_i - y) / L"),
    SetColumn("goal offset (g_x - x) / L", "u_i x"),
    SetColumn("goal offset (g_y - y) / L", "u_i y"),
    SetColumn("waypoint offset (w_x - x) / L", f"log10(s_i) / {kernel.LOG_STEP_DECADES:g}"),
    SetColumn("waypoint offset (w_y - y) / L", "u_i . (unit vector toward w)"),
    SetColumn(f"log10 abs(w - x) / {kernel.LOG_DISTANCE_DECADES:g}", "(x_i - g_x) / L"),
    SetColumn("obstacle-aware path distance / L", "(y_i - g_y) / L"),
    SetColumn("1 within the goal tolerance, else 0", "free run along u_i to an obstacle or the bounds / L"),
    SetColumn("0", "1 (tells actuator rows from the element's); `set-squeeze`: a_i of the goal's stiffest squeeze"),
)
if len(SET_COLUMNS) != SET_FEATURES:  # the kernel's width and this declaration must agree
    raise ImportError(f"SET_COLUMNS declares {len(SET_COLUMNS)} columns, the kernel writes {SET_FEATURES}")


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
    """Where each quantity sits in the observation, declared once (``VECTOR_BLOCKS``, ``SET_COLUMNS``,
    ``BLIND_BLOCKS``); the tables below are generated from those declarations.

    The vector observation (``kind="vector"``), its blocks in order (``layout.slices[name]``):

    <!-- generated: vector blocks -->
    | block | size | content | normalization |
    |---|---|---|---|
    | `position` | 2 | element position x, y | bounds to [-1, 1] |
    | `goal` | 2 | goal position | bounds to [-1, 1] |
    | `waypoint` | 2 | next corner of the shortest path to the goal (the goal if in sight) | bounds to [-1, 1] |
    | `actuators` | 2 n | offsets x_i - x, y_i - y, in scenario order | / width, / height of the workspace |
    | `obstacles` | 2 M V | vertices, M slots of V (a short polygon repeats its last) | bounds to [-1, 1]; 0 if empty |
    | `obstacle_mask` | M | obstacle slot mask | 1 occupied, 0 empty |

    The goal-conditioned env passes the goal apart: its observation omits `goal`, `waypoint`.
    <!-- end generated -->

    The set observation (``kind="set"``), ``(n + 1, SET_FEATURES)``:

    <!-- generated: set columns -->
    | col | row 0: the element | rows 1..n: actuator i |
    |---|---|---|
    | 0 | position x, normalized | offset (x_i - x) / L |
    | 1 | position y, normalized | offset (y_i - y) / L |
    | 2 | goal offset (g_x - x) / L | u_i x |
    | 3 | goal offset (g_y - y) / L | u_i y |
    | 4 | waypoint offset (w_x - x) / L | log10(s_i) / 3 |
    | 5 | waypoint offset (w_y - y) / L | u_i . (unit vector toward w) |
    | 6 | log10 abs(w - x) / 2 | (x_i - g_x) / L |
    | 7 | obstacle-aware path distance / L | (y_i - g_y) / L |
    | 8 | 1 within the goal tolerance, else 0 | free run along u_i to an obstacle or the bounds / L |
    | 9 | 0 | 1 (tells actuator rows from the element's); `set-squeeze`: a_i of the goal's stiffest squeeze |
    <!-- end generated -->

    The blind observation (``kind="blind"``), its blocks in order; nothing in it depends on where
    the element is:

    <!-- generated: blind blocks -->
    | block | size | content | normalization |
    |---|---|---|---|
    | `start` | 2 | the episode's start | bounds to [-1, 1] |
    | `goal` | 2 | goal position | bounds to [-1, 1] |
    | `actuators` | 2 n | actuator positions x_i, y_i, in scenario order | bounds to [-1, 1] |
    | `obstacles` | 2 M V | vertices, M slots of V (a short polygon repeats its last) | bounds to [-1, 1]; 0 if empty |
    | `obstacle_mask` | M | obstacle slot mask | 1 occupied, 0 empty |
    | `elapsed` | 1 | steps t since the reset | 2 min(t / 1000, 1) - 1 |
    <!-- end generated -->

    In the set kind the obstacles enter through the waypoint (the shortest path around them) and the
    free runs; no column depends on ``n`` or the obstacle count. Distances that matter at every scale (the
    waypoint's, the step length) are logarithmic: a tenth of a unit near the goal is as visible as
    ten units far away. All entries are clipped to [-1, 1].

    Attributes:
        num_actuators: ``n``.
        max_obstacles: ``M``, obstacle slots (vector kind only).
        max_vertices: ``V``, vertices per slot (vector kind only).
        include_goal: Whether ``goal`` and ``waypoint`` are part of the vector (the goal-conditioned
            environment passes the goal separately; the set kind always includes them).
        kind: ``"vector"``, ``"set"``, ``"set-squeeze"`` or ``"blind"``.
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
        if self.is_set and not self.include_goal:
            raise ConfigError(
                f"observation={self.kind!r} needs the goal in the observation (its columns are relative to it); "
                "the goal-conditioned environment supports observation='vector' only"
            )
        if self.kind == "blind" and not self.include_goal:
            raise ConfigError(
                "observation='blind' is not offered by the goal-conditioned environment: its achieved_goal "
                "is the element's position, which a blind policy must never see; use ActuatorNet-v0 or "
                "ActuatorNetHold-v0 with observation='blind'"
            )

    @property
    def is_set(self) -> bool:
        """Whether the observation is per-actuator rows (the ``"set"`` and ``"set-squeeze"`` kinds)."""
        return self.kind in SET_KINDS

    @cached_property
    def blocks(self) -> tuple[Block, ...]:
        """The blocks of a flat observation in order (empty for the set kind)."""
        if self.is_set:
            return ()
        if self.kind == "blind":
            return BLIND_BLOCKS
        return tuple(block for block in VECTOR_BLOCKS if self.include_goal or not block.needs_goal)

    def _block_size(self, block: Block) -> int:
        return block.size(self.num_actuators, self.max_obstacles, self.max_vertices)

    @property
    def slices(self) -> dict[str, slice]:
        """Where each block of a flat observation sits: ``{name: slice}`` into the vector."""
        if self.is_set:
            raise TypeError("the set observation has rows and columns (SET_COLUMNS), not blocks")
        out: dict[str, slice] = {}
        start = 0
        for block in self.blocks:
            out[block.name] = slice(start, start + self._block_size(block))
            start = out[block.name].stop
        return out

    @cached_property  # read at every step: computed once per (frozen) layout
    def size(self) -> int:
        """Number of entries of one observation (the vector's length, or rows x columns)."""
        if self.is_set:
            return (self.num_actuators + 1) * SET_FEATURES
        return sum(self._block_size(block) for block in self.blocks)

    @cached_property
    def shape(self) -> tuple[int, ...]:
        """Shape of one observation: ``(size,)``, or ``(n + 1, SET_FEATURES)`` for the set kind."""
        if self.is_set:
            return (self.num_actuators + 1, SET_FEATURES)
        return (self.size,)

    @cached_property
    def obstacle_size(self) -> int:
        """Length of the obstacle block ``M (2 V + 1)`` (0 for the set kind)."""
        return sum(self._block_size(block) for block in self.blocks if block in OBSTACLE_BLOCKS)

    @cached_property
    def static_size(self) -> int:
        """Length of the part of the observation fixed for an episode: the obstacle block (vector),
        everything but the elapsed steps (blind), nothing (set)."""
        return sum(self._block_size(block) for block in self.blocks if block.static)

    def check(self, scenario: Scenario) -> None:
        """Raise :class:`ScenarioError` if ``scenario`` does not fit this layout."""
        if scenario.num_actuators != self.num_actuators:
            raise ScenarioError(
                f"scenario {scenario.name!r} has {scenario.num_actuators} actuators but this environment "
                f"was built for {self.num_actuators} (its action space has that size)"
            )
        if self.is_set:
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
        if self.is_set:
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
