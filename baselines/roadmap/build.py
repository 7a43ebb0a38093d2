"""Building a roadmap: candidate minima and their edges' probabilities, estimated by batched noisy
rollouts with the environment's own integrator and noise model."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import Delaunay

from actuator_env.blas_threads import one_blas_thread
from actuator_env.control.simulate import RepeatedLayout
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.physics.geometry import points_in_any_polygon
from actuator_env.scenarios.scenario import Scenario
from baselines.pcs.fields import Waypoint, stand_in, stiffest_squeeze
from baselines.roadmap.graph import Edge, Roadmap, RoadmapSettings

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class Rollouts:
    """Noisy rollouts of one layout: the environment's integrator and noise model, batched."""

    def __init__(self, scenario: Scenario, dynamics: DynamicsParams, noise: NoiseParams) -> None:
        self.scenario, self.dynamics, self.noise = scenario, dynamics, noise
        self._layout = RepeatedLayout(scenario)

    def run(
        self, positions: FloatArray, fields: FloatArray, steps: IntArray, rng: np.random.Generator | None
    ) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Hold ``fields (B, n)`` from ``positions (B, 2)`` for ``steps (B,)`` steps each (noise-free when
        ``rng`` is None): final positions ``(B, 2)`` and whether a row crashed or left the workspace."""
        count = positions.shape[0]
        pos = np.array(positions, dtype=np.float64)
        failed = np.zeros(count, dtype=bool)
        for t in range(int(steps.max(initial=0))):
            active = (t < steps) & ~failed
            if not active.any():
                break
            heading = drift = None
            if rng is not None:
                heading, drift = self.noise.sample(rng, count, self.dynamics.dt)
            result = self._layout.step(pos, fields, self.dynamics, active=active, heading=heading, drift=drift)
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
    with one_blas_thread():  # the first find computes the transforms (actuator_env.blas_threads)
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
    rollouts = Rollouts(scenario, dyn, noise)
    points = roadmap.points
    distances = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(distances, np.inf)
    pairs = set()
    for i in range(len(nodes)):
        for j in np.argsort(distances[i])[: settings.neighbours]:
            pairs.add((i, int(j)))
            pairs.add((int(j), i))
    candidates = sorted(pairs)
    estimate_edges(
        roadmap, rollouts, candidates, settings, settings.screen_samples, np.random.default_rng(settings.seed)
    )
    roadmap.build_seconds = time.perf_counter() - started
    return roadmap


def _durations(
    roadmap: Roadmap, rollouts: Rollouts, pairs: Sequence[tuple[int, int]], settings: RoadmapSettings
) -> IntArray:
    """Each pair's duration [steps] from the noise-free arrival (0: the switch does not arrive)."""
    starts = np.array([roadmap.nodes[i].point for i, _ in pairs])
    targets = [roadmap.nodes[j] for _, j in pairs]
    arrival = rollouts.arrival_steps(starts, targets, settings.settle_radius, settings.max_edge_steps)
    steps = np.ceil(arrival * settings.slack).astype(np.int64) + 2
    return np.where((arrival > 0) & (steps <= settings.max_edge_steps), steps, 0)


def estimate_edges(
    roadmap: Roadmap,
    rollouts: Rollouts,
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
