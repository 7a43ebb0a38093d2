"""The roadmap's graph: its settings, edges (switches between static fields) and plans."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from actuator_env.scenarios.scenario import Scenario
from baselines.pcs.fields import Waypoint
from baselines.statistics import wilson_interval

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class RoadmapSettings:
    """How a roadmap is built.

    Attributes:
        spacing: Grid spacing [units] of the candidate node points over the actuators' hull.
        min_rate: Smallest rate [1/time] of a node's minimum (weaker ones crawl: 1/rate time units
            per e-fold).
        clearance: Candidate points closer than this [units] to an actuator are skipped.
        neighbours: Candidate edges per node: to its ``neighbours`` nearest nodes (and the goal's).
        arrival_radius: An edge succeeds when its rollout ends within this distance [units] of the
            target minimum (the goal tolerance by default).
        settle_radius: The noise-free arrival that sets an edge's duration [units].
        slack: Duration = noise-free arrival steps * ``slack`` + 2 (noise slows the approach).
        max_edge_steps: Longest edge [steps]; slower switches are not edges.
        burn_in: Steps an edge's rollouts hold the source field first, from its minimum (the
            element "at rest in the basin" includes its noise spread).
        screen_samples: Rollouts per candidate edge.
        path_samples: Rollouts per edge of the chosen path.
        seed: Seed of the rollouts' noise.
    """

    spacing: float = 5.0
    min_rate: float = 0.005
    clearance: float = 3.0
    neighbours: int = 8
    arrival_radius: float = 1.0
    settle_radius: float = 0.5
    slack: float = 1.3
    max_edge_steps: int = 120
    burn_in: int = 5
    screen_samples: int = 32
    path_samples: int = 256
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("spacing", "min_rate", "clearance", "arrival_radius", "settle_radius", "slack"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"RoadmapSettings.{name} must be a finite number > 0, got {value!r}")
        for name in ("neighbours", "max_edge_steps", "screen_samples", "path_samples"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"RoadmapSettings.{name} must be an integer >= 1, got {value!r}")
        if not (isinstance(self.burn_in, int) and self.burn_in >= 0):
            raise ValueError(f"RoadmapSettings.burn_in must be an integer >= 0, got {self.burn_in!r}")


@dataclass(frozen=True)
class Edge:
    """A switch from node ``source``'s field to node ``target``'s, held ``steps`` steps: ``successes``
    of ``samples`` rollouts ended within the arrival radius of the target's minimum.

    An entry (``source == -1``: from a known point, not a node) may open with a *push*: the field
    ``push`` ``(n,)`` held ``push_steps`` steps first, for a start outside every node's basin (near
    the hull's edge the stiffest fields carry the element out of the workspace)."""

    source: int
    target: int
    steps: int
    successes: int
    samples: int
    push: FloatArray | None = None
    push_steps: int = 0

    @property
    def probability(self) -> float:
        """The estimated success probability (Laplace-smoothed, so no edge is certain or impossible)."""
        return (self.successes + 1) / (self.samples + 2)

    @property
    def interval(self) -> tuple[float, float]:
        """95% Wilson interval of the success probability."""
        return wilson_interval(self.successes, self.samples)


@dataclass
class Roadmap:
    """Nodes (static fields with a stable minimum) and edges (switches) of one layout and goal.

    Attributes:
        scenario: The layout, start and goal it was built for (the start is not a node).
        nodes: The nodes' squeezes; ``nodes[goal]`` holds the goal.
        goal: Index of the goal's node.
        edges: ``(source, target) -> Edge``.
        build_seconds: Wall time of :func:`build_roadmap` [s].
    """

    scenario: Scenario
    nodes: list[Waypoint]
    goal: int
    edges: dict[tuple[int, int], Edge] = field(default_factory=dict)
    build_seconds: float = 0.0

    @property
    def points(self) -> FloatArray:
        """``(N, 2)`` the nodes' minima."""
        return np.array([node.point for node in self.nodes])


@dataclass(frozen=True)
class RoadmapPlan:
    """A schedule of fields: hold ``fields[k]`` ``(n,)`` for ``steps[k]`` steps, in turn; the last (the
    goal node's) is then held to the end of the episode.

    Attributes:
        nodes: The nodes the legs switch to, the goal's last (-1 for an entry push); empty without a plan.
        fields: Each leg's amplitudes.
        steps: Steps each leg is held.
        probability: The product of the edges' estimated probabilities.
        reason: ``""``, or why there is no plan.
    """

    nodes: tuple[int, ...]
    fields: tuple[FloatArray, ...]
    steps: tuple[int, ...]
    probability: float
    reason: str = ""

    def __bool__(self) -> bool:
        return bool(self.nodes) and not self.reason

    @classmethod
    def empty(cls, reason: str) -> RoadmapPlan:
        """No plan, and why."""
        return cls((), (), (), 0.0, reason)
