"""Property-based tests (hypothesis): invariants over generated scenarios and action sequences."""

from __future__ import annotations

import contextlib

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from actuator_env import ActuatorNetEnv, RandomScenarioGenerator, Scenario, ScenarioError
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.physics.geometry import points_in_any_polygon, polygon_edges, segment_hits

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def scenarios(draw: st.DrawFn) -> Scenario:
    """Valid random scenarios; some start right next to an actuator."""
    generator = RandomScenarioGenerator(
        num_actuators=draw(st.integers(3, 9)),
        num_obstacles=draw(st.integers(0, 2)),
        min_spacing=12.0,
        obstacle_size=(4.0, 20.0),
        min_start_goal_distance=20.0,
    )
    scenario = generator(np.random.default_rng(draw(st.integers(0, 2**32 - 1))))
    if draw(st.booleans()):
        angle = draw(st.floats(0.0, 2 * np.pi))
        radius = draw(st.floats(1.05, 3.0))  # just outside the 1-unit actuator radius
        start = scenario.actuators[0] + radius * np.array([np.cos(angle), np.sin(angle)])
        # Outside the bounds or inside an obstacle: keep the original start.
        with contextlib.suppress(ScenarioError):
            scenario = scenario.replace(start=start)
    return scenario


actions = st.lists(st.lists(st.floats(-1.5, 1.5, allow_nan=False), min_size=9, max_size=9), min_size=1, max_size=25)


def _run(scenario: Scenario, steps: list[list[float]], noise: float, seed: int) -> list[tuple[np.ndarray, float]]:
    env = ActuatorNetEnv(scenario=scenario, noise=noise, max_obstacles=2)
    obs, _ = env.reset(seed=seed)
    n = scenario.num_actuators
    out = [(np.concatenate([obs, env.position]), 0.0)]
    for raw in steps:
        obs, reward, terminated, _, _ = env.step(np.array(raw[:n], dtype=np.float32))
        out.append((np.concatenate([obs, env.position]), reward))
        if terminated:
            break
    return out


@SETTINGS
@given(scenario=scenarios(), steps=actions, seed=st.integers(0, 1000))
def test_observations_and_rewards_stay_finite_and_outside_obstacles(
    scenario: Scenario, steps: list[list[float]], seed: int
) -> None:
    trace = _run(scenario, steps, noise=1.0, seed=seed)
    positions = np.array([state[-2:] for state, _ in trace])
    for state, reward in trace:
        assert np.all(np.isfinite(state))
        assert np.isfinite(reward)
        # The observation's first entries are the element's and the goal's positions, the bounds mapped
        # to [-1, 1] (both lie inside the bounds, so no clipping hides an error here).
        low, extent = np.array(scenario.bounds[:2]), np.array(scenario.bounds[2:]) - np.array(scenario.bounds[:2])
        np.testing.assert_allclose(state[:2], 2.0 * (state[-2:] - low) / extent - 1.0, atol=1e-6)
        np.testing.assert_allclose(state[2:4], 2.0 * (scenario.goal - low) / extent - 1.0, atol=1e-6)
    assert not points_in_any_polygon(positions, scenario.obstacles).any()
    xmin, ymin, xmax, ymax = scenario.bounds
    assert np.all((positions >= [xmin, ymin]) & (positions <= [xmax, ymax]))


@SETTINGS
@given(scenario=scenarios(), steps=actions)
def test_noise_free_replay_is_identical(scenario: Scenario, steps: list[list[float]]) -> None:
    first = _run(scenario, steps, noise=0.0, seed=1)
    second = _run(scenario, steps, noise=0.0, seed=2)
    assert len(first) == len(second)
    for (a, ra), (b, rb) in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
        assert ra == rb


@SETTINGS
@given(scenario=scenarios(), steps=actions, seed=st.integers(0, 1000))
def test_short_steps_never_cross_an_obstacle_edge(scenario: Scenario, steps: list[list[float]], seed: int) -> None:
    # With a short step the motion between two observations is nearly straight, so the chord
    # between them must not cross an edge either (the integrator stops at walls).
    env = ActuatorNetEnv(scenario=scenario, noise=1.0, max_obstacles=2, dynamics={"dt": 0.05})
    env.reset(seed=seed)
    starts, ends = polygon_edges(scenario.obstacles)
    previous = env.position
    for raw in steps:
        _, _, terminated, _, _ = env.step(np.array(raw[: scenario.num_actuators], dtype=np.float32))
        current = env.position
        if np.linalg.norm(current - previous) < 0.5:
            assert not np.isfinite(segment_hits(previous[None], current[None], starts, ends)[0])
        previous = current
        if terminated:
            break


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=scenarios(), steps=actions, seed=st.integers(0, 1000), limit=st.integers(1, 8))
def test_vector_env_equals_single_envs(scenario: Scenario, steps: list[list[float]], seed: int, limit: int) -> None:
    count = 3
    vec = ActuatorNetVectorEnv(count, max_steps=limit, scenario=scenario, max_obstacles=2)
    singles = [ActuatorNetEnv(scenario=scenario, max_obstacles=2) for _ in range(count)]
    obs, _ = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seed=seed + i)[0])
    n = scenario.num_actuators
    elapsed, done = [0] * count, [False] * count
    for raw in steps:
        batch = np.tile(np.array(raw[:n], dtype=np.float32), (count, 1))
        obs, rewards, terminations, truncations, _ = vec.step(batch)
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset
                expected, reward, terminated, truncated = env.reset()[0], 0.0, False, False
                elapsed[i], done[i] = 0, False
            else:
                expected, reward, terminated, _, _ = env.step(batch[i])
                elapsed[i] += 1
                truncated = elapsed[i] >= limit
                done[i] = terminated or truncated
            np.testing.assert_array_equal(obs[i], expected)
            assert (rewards[i], terminations[i], truncations[i]) == (reward, terminated, truncated)
