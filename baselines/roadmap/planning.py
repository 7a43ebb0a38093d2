"""Planning on a roadmap: entries from the element's position, the likeliest path that fits the time
left (Dijkstra on -log p, with step costs), re-estimated on larger samples until stable."""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from baselines.roadmap.build import Rollouts, estimate_edges
from baselines.roadmap.graph import Edge, Roadmap, RoadmapPlan, RoadmapSettings

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
ENTRY_FACTOR = 4  # entries from a point: this many times the neighbours and the edge horizon
ENTRY_PUSH_STEPS = (2.0, 4.0)  # [units] an entry push moves the element in its first step
ENTRY_PUSH_DURATIONS = (3, 6, 12, 24)  # steps an entry push is held
# Costs per step [1/step] added to -log p to find faster paths when the likeliest does not fit the
# time left: 0.01 trades a 1% lower probability for one step less.
STEP_COSTS = (0.0, 0.002, 0.005, 0.01, 0.02, 0.05)


def _entries(
    roadmap: Roadmap,
    rollouts: Rollouts,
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
    rollouts: Rollouts,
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


def best_path(roadmap: Roadmap, entries: dict[int, Edge], step_cost: float = 0.0) -> list[Edge] | None:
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
    paths = [p for p in (best_path(roadmap, entries, c) for c in STEP_COSTS) if p is not None]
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
    rollouts = Rollouts(roadmap.scenario, dyn, noise)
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
            estimate_edges(roadmap, rollouts, stale, settings, settings.path_samples, rng)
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
    roadmap: Roadmap, rollouts: Rollouts, x: FloatArray, entry: Edge, settings: RoadmapSettings,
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
