"""The roadmap planner of the unmonitored element: its estimates, its search, its blind policy."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.control.rollout import EpisodeRecord, rollout, rollout_batch
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.scenarios.generators import RandomScenarioGenerator
from actuator_env.scenarios.scenario import Scenario
from baselines.pcs.fields import Waypoint
from baselines.roadmap import (
    Edge,
    Roadmap,
    RoadmapPolicy,
    RoadmapSettings,
    Rollouts,
    best_path,
    build_roadmap,
    estimate_edges,
    plan_roadmap,
)

HULL_10 = RandomScenarioGenerator(num_actuators=10, num_obstacles=0, min_goal_rate=0.02, min_spacing=15.0)


def _layout(seed: int = 201) -> Scenario:
    return HULL_10(np.random.default_rng(seed))


def test_settings_are_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"RoadmapSettings\.spacing must be a finite number > 0, got -1"):
        RoadmapSettings(spacing=-1)
    with pytest.raises(ValueError, match=r"RoadmapSettings\.screen_samples must be an integer >= 1, got 0"):
        RoadmapSettings(screen_samples=0)


def test_a_goal_no_field_holds_has_no_roadmap() -> None:
    scenario = Scenario(
        actuators=np.array([[10.0, 10.0], [20.0, 12.0], [30.0, 9.0]]), start=np.array([20.0, 60.0]),
        goal=np.array([20.0, 40.0]),
    )  # fmt: skip
    with pytest.raises(ValueError, match="no non-negative amplitudes hold a minimum at the goal"):
        build_roadmap(scenario)


def test_an_edges_estimate_is_the_environments_frequency() -> None:
    """The roadmap's rollouts against the vector env stepping the same switch on 600 rows: the two
    frequencies agree within 4 standard errors (the env's integrator and noise model are the ones
    the roadmap samples)."""
    scenario = _layout()
    roadmap = build_roadmap(scenario, settings=RoadmapSettings(screen_samples=4))
    edge = max(roadmap.edges.values(), key=lambda e: e.steps)  # the longest switch: the noise matters most
    settings = RoadmapSettings(screen_samples=600)
    rollouts = Rollouts(scenario, DynamicsParams(), NoiseParams())
    fresh = Roadmap(scenario, roadmap.nodes, roadmap.goal)
    estimate_edges(fresh, rollouts, [(edge.source, edge.target)], settings, 600, np.random.default_rng(5))
    ours = fresh.edges[(edge.source, edge.target)].successes / 600
    source, target = roadmap.nodes[edge.source], roadmap.nodes[edge.target]

    class Switch(ScriptedPolicy):
        """The source's field for the burn-in, then the target's."""

        steps: dict[int, int] = {}  # noqa: RUF012

        def start(self, view: EnvView, row: int) -> None:
            self.steps[row] = 0

        def amplitudes(self, view: EnvView, row: int) -> np.ndarray:
            held = self.steps[row]
            self.steps[row] = held + 1
            return np.asarray(source.amplitudes if held < settings.burn_in else target.amplitudes)

    rows = 600
    env = ActuatorNetVectorEnv(
        rows, scenario=scenario.replace(start=source.point), task="hold", hold_time=1e6, max_obstacles=0,
        max_steps=settings.burn_in + edge.steps,
    )  # fmt: skip
    records = rollout_batch(env, Switch(), seed=11)
    final = np.array([r.positions[-1] for r in records])
    crashed = np.array([r.ending in ("collision", "hit_actuator", "exit") for r in records])
    theirs = float(np.mean(~crashed & (np.linalg.norm(final - target.point, axis=1) <= settings.arrival_radius)))
    p = 0.5 * (ours + theirs)
    assert 0.05 < p < 0.95  # a switch whose outcome the noise decides, so the comparison can fail
    assert abs(ours - theirs) < 4 * math.sqrt(2 * p * (1 - p) / rows)


def test_the_search_maximizes_the_probability_product() -> None:
    """Two legs at 0.9 each (0.81) beat one at 0.7; Dijkstra on -log p finds them."""
    nodes = [Waypoint(np.array([float(k), 0.0]), np.zeros(3), 0.1) for k in range(3)]  # goal = node 0
    roadmap = Roadmap(Scenario(np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 9.0]]), np.array([5.0, 3.0]),
                               np.array([5.0, 2.0])), nodes, goal=0)  # fmt: skip

    def edge(source: int, target: int, p: float) -> Edge:
        return Edge(source, target, 5, round(p * 1000) - 1, 998)  # Laplace-smoothed to exactly p

    roadmap.edges = {(1, 2): edge(1, 2, 0.9), (2, 0): edge(2, 0, 0.9), (1, 0): edge(1, 0, 0.7)}
    path = best_path(roadmap, {1: edge(-1, 1, 1.0 - 1e-3)})
    assert path is not None
    assert [(e.source, e.target) for e in path] == [(-1, 1), (1, 2), (2, 0)]
    roadmap.edges[(1, 0)] = edge(1, 0, 0.85)
    path = best_path(roadmap, {1: edge(-1, 1, 1.0 - 1e-3)})
    assert path is not None
    assert [(e.source, e.target) for e in path] == [(-1, 1), (1, 0)]


def test_noise_free_the_blind_plan_is_certain_and_reaches_and_holds_the_goal() -> None:
    scenario = _layout()
    roadmap = build_roadmap(scenario, noise=NoiseParams(heading_std=0.0, diffusion=0.0))
    plan = plan_roadmap(roadmap, noise=NoiseParams(heading_std=0.0, diffusion=0.0))
    assert plan, plan.reason
    assert plan.probability > 0.9  # every edge succeeded in every rollout (Laplace: 257/258 each)
    assert plan.nodes[-1] == roadmap.goal
    env = ActuatorNetEnv(scenario=scenario, noise=0.0, task="hold", observation="blind", max_obstacles=0)
    assert rollout(env, RoadmapPolicy(), seed=0, max_steps=500).success


class Misled:
    """A policy shown a view that lies about the element: it is always at the goal and has never been
    there long (finite lies, so a policy that reads them acts on them rather than failing)."""

    def __init__(self, policy: RoadmapPolicy) -> None:
        self.policy = policy

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        goals = np.array([s.goal for s in view.scenarios])
        lie = dataclasses.replace(view, positions=goals, held_time=np.zeros_like(view.held_time))
        return self.policy.act(observation, lie)


def test_the_blind_policy_acts_the_same_whatever_the_noise_did() -> None:
    """Open loop: two noisy episodes (seeds 1, 2) and the noise-free run of the same plan take the element
    to different places, while their blind observations and the policy's actions stay identical; and
    the policy, told a false position, acts the same. A policy that read the position (or an
    observation that carried it) would tell these runs apart."""
    scenario = _layout()
    noisy = NoiseParams().scaled(2.0)

    def run(noise: float, seed: int, misled: bool = False) -> EpisodeRecord:
        env = ActuatorNetEnv(scenario=scenario, noise=noise, task="hold", observation="blind", max_obstacles=0)
        policy = RoadmapPolicy(noise=noisy)  # the noise-2 roadmap and plan in every run
        return rollout(env, Misled(policy) if misled else policy, seed=seed, max_steps=60, keep_observations=True)

    reference = run(2.0, 1)
    for name, record in (("seed 2", run(2.0, 2)), ("noise-free", run(0.0, 1)), ("misled", run(2.0, 1, True))):
        steps = min(record.steps, reference.steps)
        assert steps > 20
        if name != "misled":  # the same seed as the reference: the same trajectory if the actions are the same
            gap = np.linalg.norm(record.positions[: steps + 1] - reference.positions[: steps + 1], axis=1)
            assert gap.max() > 1.0, f"{name}: the element went where seed 1 took it; the test shows nothing"
        assert record.observations is not None
        assert reference.observations is not None
        for k in range(steps + 1):
            np.testing.assert_array_equal(record.observations[k], reference.observations[k], err_msg=f"{name} {k}")
        np.testing.assert_array_equal(record.actions[:steps], reference.actions[:steps], err_msg=name)


def test_a_reach_roadmap_ends_at_a_stand_in_where_no_minimum_holds_the_goal() -> None:
    """Dev random reach case 44 (the goal is unholdable; PCS's stand-in test uses it too): with the
    reach tolerance the goal node is the stiffest holdable point within it; without, no roadmap."""
    from actuator_env.physics.holdability import holdability
    from training.comparison.suite import build_suite

    scenario = build_suite(45, tasks=["reach"], families=["random"])[44].scenario
    strength = DynamicsParams().strength
    assert not holdability(scenario.goal, scenario.actuators, strength).holdable
    with pytest.raises(ValueError, match="no non-negative amplitudes hold a minimum at the goal"):
        build_roadmap(scenario, settings=RoadmapSettings(screen_samples=2))
    roadmap = build_roadmap(scenario, settings=RoadmapSettings(screen_samples=2), stand_in_tolerance=1.0)
    goal = roadmap.nodes[roadmap.goal]
    assert 0.5 - 1e-9 <= np.linalg.norm(goal.point - scenario.goal) <= 0.75 + 1e-9
    assert holdability(goal.point, scenario.actuators, strength).holdable
