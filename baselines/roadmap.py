"""A roadmap of static fields for an unmonitored element (Schiff, Kulkarni, Bazo, Duindam, Alterovitz,
Song, Goldberg, "Actuator Networks for Navigating an Unmonitored Mobile Robot", CASE 2008).

Every static field with a stable minimum is a node: here the stiffest minimum the actuators can hold
at a point (the holdability LP over all actuators, :func:`baselines.pcs.fields.stiffest_squeeze`), at
points of a grid over the actuators' hull and at the goal. Switching from node ``i``'s field to node
``j``'s is an edge, weighted by the probability that an element at rest in ``i``'s basin is within
``arrival_radius`` of ``j``'s minimum after holding ``j``'s field for the edge's duration. The
probabilities are estimated by noisy rollouts with the environment's own integrator and noise model
(:func:`actuator_env.physics.dynamics.integrate`, :meth:`NoiseParams.sample`), all edges of a layout in
one batch per step. The plan is the path of maximum probability product from the start to the goal
node, a shortest path on ``-log p`` (Dijkstra).

Samples: every candidate edge is screened with ``screen_samples`` rollouts (32: a 95% Wilson
interval of about +-0.1 at p = 0.9, enough to rank edges); the edges of the chosen path are then
re-estimated with ``path_samples`` (256: +-0.04) and the path re-planned until it is stable, so the
probability a plan reports rests on the larger samples. Each edge keeps its Wilson interval.

:class:`RoadmapPolicy` runs a plan on the policy boundary: open loop in the blind setting (it never
reads the element's position), or closed loop, re-planning from the observed position at the end of
every leg.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import Delaunay

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.params import TASK_SPECS
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams, integrate
from actuator_env.physics.geometry import points_in_any_polygon, polygon_edges
from actuator_env.scenarios.scenario import Scenario
from baselines.pcs.fields import Waypoint, stand_in, stiffest_squeeze
from baselines.statistics import wilson_interval

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
ENTRY_FACTOR = 4  # entries from a point: this many times the neighbours and the edge horizon
ENTRY_PUSH_STEPS = (2.0, 4.0)  # [units] an entry push moves the element in its first step
ENTRY_PUSH_DURATIONS = (3, 6, 12, 24)  # steps an entry push is held
# Costs per step [1/step] added to -log p to find faster paths when the likeliest does not fit the
# time left: 0.01 trades a 1% lower probability for one step less.
STEP_COSTS = (0.0, 0.002, 0.005, 0.01, 0.02, 0.05)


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


class _Rollouts:
    """Noisy rollouts of one layout: the environment's integrator and noise model, batched."""

    def __init__(self, scenario: Scenario, dynamics: DynamicsParams, noise: NoiseParams) -> None:
        self.scenario, self.dynamics, self.noise = scenario, dynamics, noise
        starts, ends = polygon_edges(scenario.obstacles)
        self._edges = (starts[None], ends[None])
        self._bounds = np.asarray(scenario.bounds, dtype=np.float64)[None]
        self._repeated: dict[int, tuple[FloatArray, FloatArray, FloatArray, FloatArray]] = {}

    def _layout(self, count: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The layout's arrays repeated for ``count`` rows (kept: arrival searches step one batch size
        many times)."""
        if count not in self._repeated:
            self._repeated[count] = (
                np.repeat(self.scenario.actuators[None], count, axis=0), np.repeat(self._bounds, count, axis=0),
                np.repeat(self._edges[0], count, axis=0), np.repeat(self._edges[1], count, axis=0),
            )  # fmt: skip
        return self._repeated[count]

    def run(
        self, positions: FloatArray, fields: FloatArray, steps: IntArray, rng: np.random.Generator | None
    ) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Hold ``fields (B, n)`` from ``positions (B, 2)`` for ``steps (B,)`` steps each (noise-free when
        ``rng`` is None): final positions ``(B, 2)`` and whether a row crashed or left the workspace."""
        count = positions.shape[0]
        pos = np.array(positions, dtype=np.float64)
        failed = np.zeros(count, dtype=bool)
        repeat = self._layout(count)
        for t in range(int(steps.max(initial=0))):
            active = (t < steps) & ~failed
            if not active.any():
                break
            heading = drift = None
            if rng is not None:
                heading, drift = self.noise.sample(rng, count, self.dynamics.dt)
            result = integrate(
                pos, repeat[0], fields, self.dynamics, repeat[1], repeat[2], repeat[3], heading=heading, drift=drift,
                active=active,
            )  # fmt: skip
            pos = result.positions
            failed |= active & (result.collided | result.exited | result.hit_actuator)
        return pos, failed

    def arrival_steps(self, starts: FloatArray, targets: Sequence[Waypoint], radius: float, limit: int) -> IntArray:
        """Noise-free steps ``(B,)`` from each start until within ``radius`` of its target's minimum
        under its field; 0 if not within ``limit`` or on a crash."""
        count = starts.shape[0]
        fields = np.stack([w.amplitudes for w in targets])
        points = np.stack([w.point for w in targets])
        pos = np.array(starts, dtype=np.float64)
        arrival = np.zeros(count, dtype=np.int64)
        running = np.ones(count, dtype=bool)
        for t in range(1, limit + 1):
            pos, failed = self.run(pos, fields, running.astype(np.int64), None)
            running &= ~failed
            near = running & (np.linalg.norm(pos - points, axis=1) <= radius)
            arrival[near] = t
            running &= ~near
            if not running.any():
                break
        return arrival


def _candidate_points(scenario: Scenario, settings: RoadmapSettings) -> FloatArray:
    """Grid points inside the actuators' convex hull, outside obstacles, clear of the actuators."""
    xmin, ymin, xmax, ymax = scenario.bounds
    xs = np.arange(xmin + settings.spacing / 2, xmax, settings.spacing)
    ys = np.arange(ymin + settings.spacing / 2, ymax, settings.spacing)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    inside = Delaunay(scenario.actuators).find_simplex(grid) >= 0
    clear = np.linalg.norm(grid[:, None] - scenario.actuators[None], axis=2).min(axis=1) >= settings.clearance
    free = ~points_in_any_polygon(grid, scenario.obstacles) if scenario.obstacles else np.ones(len(grid), bool)
    return np.asarray(grid[inside & clear & free], dtype=np.float64)


def build_roadmap(
    scenario: Scenario,
    dynamics: DynamicsParams | None = None,
    noise: NoiseParams | None = None,
    settings: RoadmapSettings | None = None,
    stand_in_tolerance: float | None = None,
) -> Roadmap:
    """The roadmap of ``scenario``'s layout and goal under ``noise`` (default: the env's level 1).

    ``stand_in_tolerance``: for the reach task, the goal tolerance [units]: where no minimum can sit
    at the goal, the stiffest holdable point within it stands in as the goal node.

    Raises:
        ValueError: no non-negative amplitudes hold a minimum at the goal (nor at a stand-in).
    """
    started = time.perf_counter()
    dyn, noise, settings = dynamics or DynamicsParams(), noise or NoiseParams(), settings or RoadmapSettings()
    goal = stiffest_squeeze(scenario, dyn.strength, scenario.goal)
    if goal is None and stand_in_tolerance is not None:
        goal = stand_in(scenario, dyn.strength, stand_in_tolerance)
    if goal is None:
        where = "" if stand_in_tolerance is None else f" or within {stand_in_tolerance} units of it"
        raise ValueError(f"no non-negative amplitudes hold a minimum at the goal {scenario.goal.tolist()}{where}")
    nodes = [goal]
    for point in _candidate_points(scenario, settings):
        node = stiffest_squeeze(scenario, dyn.strength, point)
        if node is not None and node.rate >= settings.min_rate:
            nodes.append(node)
    roadmap = Roadmap(scenario, nodes, goal=0)
    rollouts = _Rollouts(scenario, dyn, noise)
    points = roadmap.points
    distances = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(distances, np.inf)
    pairs = set()
    for i in range(len(nodes)):
        for j in np.argsort(distances[i])[: settings.neighbours]:
            pairs.add((i, int(j)))
            pairs.add((int(j), i))
    candidates = sorted(pairs)
    _estimate(roadmap, rollouts, candidates, settings, settings.screen_samples, np.random.default_rng(settings.seed))
    roadmap.build_seconds = time.perf_counter() - started
    return roadmap


def _durations(
    roadmap: Roadmap, rollouts: _Rollouts, pairs: Sequence[tuple[int, int]], settings: RoadmapSettings
) -> IntArray:
    """Each pair's duration [steps] from the noise-free arrival (0: the switch does not arrive)."""
    starts = np.array([roadmap.nodes[i].point for i, _ in pairs])
    targets = [roadmap.nodes[j] for _, j in pairs]
    arrival = rollouts.arrival_steps(starts, targets, settings.settle_radius, settings.max_edge_steps)
    steps = np.ceil(arrival * settings.slack).astype(np.int64) + 2
    return np.where((arrival > 0) & (steps <= settings.max_edge_steps), steps, 0)


def _estimate(
    roadmap: Roadmap,
    rollouts: _Rollouts,
    pairs: Sequence[tuple[int, int]],
    settings: RoadmapSettings,
    samples: int,
    rng: np.random.Generator,
) -> None:
    """(Re-)estimate the edges ``pairs`` with ``samples`` rollouts each, in one batch; pairs whose switch
    does not arrive noise-free get no edge."""
    known = {pair: roadmap.edges[pair].steps for pair in pairs if pair in roadmap.edges}
    fresh = [pair for pair in pairs if pair not in known]
    if fresh:
        for pair, steps in zip(fresh, _durations(roadmap, rollouts, fresh, settings), strict=True):
            known[pair] = int(steps)
    kept = [pair for pair in pairs if known[pair] > 0]
    if not kept:
        return
    sources = np.repeat([roadmap.nodes[i].point for i, _ in kept], samples, axis=0)
    source_fields = np.repeat([roadmap.nodes[i].amplitudes for i, _ in kept], samples, axis=0)
    target_fields = np.repeat([roadmap.nodes[j].amplitudes for _, j in kept], samples, axis=0)
    durations = np.repeat([known[pair] for pair in kept], samples)
    at_rest, crashed = rollouts.run(sources, source_fields, np.full(len(durations), settings.burn_in), rng)
    final, failed = rollouts.run(at_rest, target_fields, durations, rng)
    targets = np.repeat([roadmap.nodes[j].point for _, j in kept], samples, axis=0)
    hit = ~crashed & ~failed & (np.linalg.norm(final - targets, axis=1) <= settings.arrival_radius)
    for k, (i, j) in enumerate(kept):
        wins = int(hit[k * samples : (k + 1) * samples].sum())
        roadmap.edges[(i, j)] = Edge(i, j, known[(i, j)], wins, samples)


def _entries(
    roadmap: Roadmap,
    rollouts: _Rollouts,
    x: FloatArray,
    settings: RoadmapSettings,
    samples: int,
    rng: np.random.Generator,
) -> dict[int, Edge]:
    """Edges from the point ``x`` (the start, or an observed position; source -1) to nodes: straight
    switches to the nearest nodes whose field brings it there noise-free, else a push by one actuator
    first (first steps of :data:`ENTRY_PUSH_STEPS`, held :data:`ENTRY_PUSH_DURATIONS`) to a point from
    which one does."""
    points = roadmap.points
    # More candidates and a longer horizon than between nodes: a start need not lie near any node.
    near = [int(j) for j in np.argsort(np.linalg.norm(points - x, axis=1))[: ENTRY_FACTOR * settings.neighbours]]
    limit = ENTRY_FACTOR * settings.max_edge_steps
    options = _arrivals(roadmap, rollouts, x, near, settings, limit, None, 0)
    if not options:
        dyn, n = rollouts.dynamics, roadmap.scenario.num_actuators
        for a in range(n):
            r0 = float(np.linalg.norm(x - roadmap.scenario.actuators[a]))
            for first in ENTRY_PUSH_STEPS:  # a lone actuator's radial flow: r^4 = r0^4 + 8 k a t
                push = np.zeros(n)
                push[a] = min(1.0, ((r0 + first) ** 4 - r0**4) / (8.0 * dyn.strength * dyn.dt))
                for t in ENTRY_PUSH_DURATIONS:
                    options += _arrivals(roadmap, rollouts, x, near, settings, limit, push, t)
    if not options:
        return {}
    starts = np.repeat(x[None], len(options) * samples, axis=0)
    pushes = np.repeat(
        [np.zeros(roadmap.scenario.num_actuators) if p is None else p for _, _, p, _ in options], samples, 0
    )
    pushed, crashed = rollouts.run(starts, pushes, np.repeat([t for *_, t in options], samples), rng)
    fields = np.repeat([roadmap.nodes[j].amplitudes for j, _, _, _ in options], samples, axis=0)
    final, failed = rollouts.run(pushed, fields, np.repeat([s for _, s, _, _ in options], samples), rng)
    targets = np.repeat([roadmap.nodes[j].point for j, _, _, _ in options], samples, axis=0)
    hit = ~crashed & ~failed & (np.linalg.norm(final - targets, axis=1) <= settings.arrival_radius)
    best: dict[int, Edge] = {}
    for k, (j, steps, prefix, push_steps) in enumerate(options):
        edge = Edge(-1, j, steps, int(hit[k * samples : (k + 1) * samples].sum()), samples, prefix, push_steps)
        if j not in best or edge.probability > best[j].probability:
            best[j] = edge
    return best


def _arrivals(
    roadmap: Roadmap,
    rollouts: _Rollouts,
    x: FloatArray,
    near: list[int],
    settings: RoadmapSettings,
    limit: int,
    push: FloatArray | None,
    push_steps: int,
) -> list[tuple[int, int, FloatArray | None, int]]:
    """Entry options (node, steps, push, push steps) from ``x``: after the push (if any), the nodes of
    ``near`` whose field brings the element within the settle radius noise-free in ``limit`` steps."""
    start = x
    if push is not None:
        pushed, failed = rollouts.run(x[None], push[None], np.array([push_steps]), None)
        if failed[0]:
            return []
        start = pushed[0]
    arrival = rollouts.arrival_steps(
        np.repeat(start[None], len(near), axis=0), [roadmap.nodes[j] for j in near], settings.settle_radius, limit
    )
    steps = np.ceil(arrival * settings.slack).astype(np.int64) + 2
    return [(j, int(s), push, push_steps) for j, a, s in zip(near, arrival, steps, strict=True) if a > 0 and s <= limit]


def _steps(edge: Edge) -> int:
    """Environment steps an edge takes (its push, then its switch)."""
    return edge.push_steps + edge.steps


def _best_path(roadmap: Roadmap, entries: dict[int, Edge], step_cost: float = 0.0) -> list[Edge] | None:
    """The edges of the path from the entry point to the goal minimizing ``sum(-log p + step_cost *
    steps)`` (Dijkstra; ``step_cost = 0``: the maximum-probability path)."""
    outgoing: dict[int, list[Edge]] = {}
    for edge in roadmap.edges.values():
        outgoing.setdefault(edge.source, []).append(edge)
    cost = {j: -math.log(edge.probability) + step_cost * _steps(edge) for j, edge in entries.items()}
    came: dict[int, Edge] = dict(entries)
    heap = [(c, j) for j, c in cost.items()]
    heapq.heapify(heap)
    done: set[int] = set()
    while heap:
        c, i = heapq.heappop(heap)
        if i in done:
            continue
        done.add(i)
        if i == roadmap.goal:
            break
        for edge in outgoing.get(i, []):
            candidate = c - math.log(edge.probability) + step_cost * _steps(edge)
            if candidate < cost.get(edge.target, math.inf):
                cost[edge.target] = candidate
                came[edge.target] = edge
                heapq.heappush(heap, (candidate, edge.target))
    if roadmap.goal not in came:
        return None
    path = [came[roadmap.goal]]
    while path[-1].source != -1:
        path.append(came[path[-1].source])
    return path[::-1]


def _within_budget(
    roadmap: Roadmap, entries: dict[int, Edge], budget: int | None
) -> list[Edge] | None:  # fmt: skip
    """The maximum-probability path if it fits in ``budget`` steps; else, of the paths that trade
    probability for time (``STEP_COSTS``), the likeliest that fits; else the shortest of them."""
    paths = [p for p in (_best_path(roadmap, entries, c) for c in STEP_COSTS) if p is not None]
    if not paths:
        return None
    if budget is None:
        return paths[0]
    fitting = [p for p in paths if sum(_steps(e) for e in p) <= budget]
    if fitting:
        return max(fitting, key=lambda p: sum(math.log(e.probability) for e in p))
    return min(paths, key=lambda p: sum(_steps(e) for e in p))


def plan_roadmap(
    roadmap: Roadmap,
    start: FloatArray | None = None,
    dynamics: DynamicsParams | None = None,
    noise: NoiseParams | None = None,
    settings: RoadmapSettings | None = None,
    rng: np.random.Generator | None = None,
    budget: int | None = None,
) -> RoadmapPlan:
    """The maximum-probability schedule from ``start`` (default: the scenario's) to the goal node that
    arrives within ``budget`` steps (``None``: any time; a policy passes the steps its episode has
    left for the approach, so a likelier but slower path does not run into the time limit).

    The path's edges are re-estimated with ``path_samples`` rollouts and the path re-planned until it
    no longer changes (at most 4 rounds), so the reported probability rests on the larger samples.
    """
    dyn, noise, settings = dynamics or DynamicsParams(), noise or NoiseParams(), settings or RoadmapSettings()
    rng = rng or np.random.default_rng(settings.seed + 1)
    x = np.asarray(roadmap.scenario.start if start is None else start, dtype=np.float64)
    rollouts = _Rollouts(roadmap.scenario, dyn, noise)
    goal = roadmap.nodes[roadmap.goal]
    if np.linalg.norm(x - goal.point) <= settings.arrival_radius:
        return RoadmapPlan((roadmap.goal,), (goal.amplitudes,), (0,), 1.0)
    entries = _entries(roadmap, rollouts, x, settings, settings.screen_samples, rng)
    path = None
    for _ in range(4):
        path = _within_budget(roadmap, entries, budget)
        if path is None:
            return RoadmapPlan.empty("no push and switch sequence of the roadmap reaches the goal from here")
        stale = [(e.source, e.target) for e in path[1:] if e.samples < settings.path_samples]
        entry_stale = path[0].samples < settings.path_samples
        if not stale and not entry_stale:
            break
        if stale:
            _estimate(roadmap, rollouts, stale, settings, settings.path_samples, rng)
        if entry_stale:
            entries[path[0].target] = _refined_entry(roadmap, rollouts, x, path[0], settings, rng)
    assert path is not None
    probability = float(np.prod([edge.probability for edge in path]))
    nodes: list[int] = []
    fields: list[FloatArray] = []
    steps: list[int] = []
    for edge in path:
        if edge.push is not None:
            nodes.append(-1)
            fields.append(edge.push)
            steps.append(edge.push_steps)
        nodes.append(edge.target)
        fields.append(roadmap.nodes[edge.target].amplitudes)
        steps.append(edge.steps)
    return RoadmapPlan(tuple(nodes), tuple(fields), tuple(steps), probability)


def _refined_entry(
    roadmap: Roadmap, rollouts: _Rollouts, x: FloatArray, entry: Edge, settings: RoadmapSettings,
    rng: np.random.Generator,
) -> Edge:  # fmt: skip
    """``entry`` (its push, node and durations) re-estimated with ``path_samples`` rollouts from ``x``."""
    samples = settings.path_samples
    n = roadmap.scenario.num_actuators
    push = np.zeros(n) if entry.push is None else entry.push
    pushed, crashed = rollouts.run(
        np.repeat(x[None], samples, axis=0), np.repeat(push[None], samples, axis=0),
        np.full(samples, entry.push_steps), rng,
    )  # fmt: skip
    node = roadmap.nodes[entry.target]
    final, failed = rollouts.run(
        pushed, np.repeat(node.amplitudes[None], samples, axis=0), np.full(samples, entry.steps), rng
    )
    hit = ~crashed & ~failed & (np.linalg.norm(final - node.point, axis=1) <= settings.arrival_radius)
    return dataclasses.replace(entry, successes=int(hit.sum()), samples=samples)


class RoadmapPolicy(ScriptedPolicy):
    """The roadmap planner on the policy boundary, for one environment or a batch.

    Open loop (``closed_loop=False``, the blind setting): at each row's episode start the roadmap of
    its layout and goal (built once per layout and goal, cached) and the plan from the known start;
    then the scheduled fields in turn, the goal's to the end. It never reads the element's position.
    Closed loop: the same, re-planned from the observed position at the end of every leg (and the
    plan's first leg then starts where the element is).

    Args:
        env: Optional environment for SB3-style :meth:`predict`.
        closed_loop: Re-plan from the observed position (needs a non-blind observation's setting).
        settings: Roadmap settings.
        noise: The noise model the roadmap's probabilities assume (default: the environment's own,
            read from its parameters at the first episode).
    """

    def __init__(
        self,
        env: Any = None,
        closed_loop: bool = False,
        settings: RoadmapSettings | None = None,
        noise: NoiseParams | None = None,
    ) -> None:
        super().__init__(env)
        self.closed_loop = closed_loop
        self.settings = settings or RoadmapSettings()
        self.noise = noise
        self._cache: dict[bytes, Roadmap] = {}
        self.plans: list[RoadmapPlan | None] = []
        self._leg: list[tuple[int, int]] = []  # (leg index, steps into it), per row
        self._elapsed: list[int] = []  # steps taken in the row's episode
        self._rng = np.random.default_rng(self.settings.seed + 2)

    def roadmap(self, view: EnvView, row: int) -> Roadmap:
        """The roadmap of the row's layout, goal, dynamics and noise (built on first use)."""
        scenario = view.scenarios[row]
        noise = self.noise or view.params.noise
        # The probabilities depend on the noise and the dynamics as much as on the layout and goal.
        key = b"".join([
            scenario.actuators.tobytes(), scenario.goal.tobytes(), *(p.tobytes() for p in scenario.obstacles),
            repr((noise, view.params.dynamics, view.params.task, view.params.goal_tolerance)).encode(),
        ])  # fmt: skip
        if key not in self._cache:
            reach = view.params.task.kind == "reach"
            tolerance = view.params.goal_tolerance if reach else None  # a stand-in goal serves a reach only
            self._cache[key] = build_roadmap(scenario, view.params.dynamics, noise, self.settings, tolerance)
        return self._cache[key]

    def reason(self, row: int) -> str:
        """Why the row has no plan (``""`` if it has one)."""
        plan = self.plans[row] if row < len(self.plans) else None
        return "" if plan is None else plan.reason

    def start(self, view: EnvView, row: int) -> None:
        """A plan for the row's new episode, from its scenario's start."""
        while len(self.plans) < view.batch:
            self.plans.append(None)
            self._leg.append((0, 0))
            self._elapsed.append(0)
        try:
            roadmap = self.roadmap(view, row)
        except ValueError as error:
            self.plans[row] = RoadmapPlan.empty(str(error))
        else:
            self.plans[row] = self._plan(view, roadmap, roadmap.scenario.start)
        self._leg[row] = (0, 0)
        self._elapsed[row] = 0

    def _plan(self, view: EnvView, roadmap: Roadmap, x: FloatArray, elapsed: int = 0) -> RoadmapPlan:
        """A plan from ``x`` that arrives in time: the task's episode limit less the steps already
        taken and the hold (:data:`actuator_env.params.TASK_SPECS`)."""
        params = view.params
        noise = self.noise or params.noise
        budget = TASK_SPECS[params.task.kind].max_episode_steps - params.hold_steps - elapsed
        return plan_roadmap(roadmap, x, params.dynamics, noise, self.settings, self._rng, budget=max(budget, 1))

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The scheduled field of the row's current leg (all off without a plan)."""
        plan = self.plans[row]
        if plan is None or not plan:
            return np.zeros(view.params.num_actuators)
        leg, steps = self._leg[row]
        if leg < len(plan.nodes) - 1 and steps >= plan.steps[leg]:
            leg, steps = leg + 1, 0
            if self.closed_loop:  # re-plan from where the element is
                position = np.asarray(view.positions[row])
                replanned = self._plan(view, self.roadmap(view, row), position, self._elapsed[row])
                if replanned:
                    plan = self.plans[row] = replanned
                    leg = 0
        self._leg[row] = (leg, steps + 1)
        self._elapsed[row] += 1
        return np.asarray(plan.fields[leg])
