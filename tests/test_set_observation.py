"""The set observation (``observation="set"``): analytic values, shapes, order and errors."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env.errors import ConfigError
from actuator_env.physics.dynamics import PAPER_STRENGTH
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.observation import SET_FEATURES

# Element at (50, 50), goal at (80, 50) in sight; a square obstacle whose left edge is at x = 60,
# left of the goal but below the line of sight (so the goal is the waypoint); actuator 0 straight
# left of the element pushes it right, toward the goal and the wall above the obstacle.
SCENARIO = Scenario(
    actuators=np.array([[20.0, 50.0], [50.0, 80.0], [90.0, 10.0]]),
    start=np.array([50.0, 50.0]),
    goal=np.array([80.0, 50.0]),
    obstacles=(np.array([[60.0, 20.0], [70.0, 20.0], [70.0, 45.0], [60.0, 45.0]]),),
)


def first_observation(scenario: Scenario = SCENARIO) -> np.ndarray:
    env = gym.make("ActuatorNet-v0", scenario=scenario, observation="set", noise=0.0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.shape == (scenario.num_actuators + 1, SET_FEATURES)
    assert env.observation_space.contains(obs)
    return np.asarray(obs, dtype=np.float64)


def test_element_row_matches_the_geometry() -> None:
    row = first_observation()[0]
    np.testing.assert_allclose(row[:2], [0.0, 0.0], atol=1e-6)  # the centre of the workspace
    np.testing.assert_allclose(row[2:6], [0.3, 0.0, 0.3, 0.0], atol=1e-6)  # goal = waypoint, 30 units right
    assert row[6] == pytest.approx(math.log10(30.0) / 2.0, abs=1e-6)  # 30 units to the waypoint (the goal)
    assert row[7] == pytest.approx(0.3, abs=1e-6)  # in sight: the path distance is the straight line
    assert row[8] == 0.0
    assert row[9] == 0.0


def test_actuator_rows_match_the_field_and_the_obstacle() -> None:
    rows = first_observation()[1:]
    dt = 5.0
    for i, actuator in enumerate(SCENARIO.actuators):
        offset = actuator - SCENARIO.start
        r = float(np.hypot(*offset))
        u = -offset / r
        step = 2.0 * PAPER_STRENGTH / r**3 * dt
        np.testing.assert_allclose(rows[i, 0:2], offset / 100.0, atol=1e-6)
        np.testing.assert_allclose(rows[i, 2:4], u, atol=1e-6)
        assert rows[i, 4] == pytest.approx(min(1.0, math.log10(step) / 3.0), abs=1e-6)
        assert rows[i, 5] == pytest.approx(u[0], abs=1e-6)  # the waypoint lies along +x
        np.testing.assert_allclose(rows[i, 6:8], (actuator - SCENARIO.goal) / 100.0, atol=1e-6)
        assert rows[i, 9] == 1.0
    # Actuator 0 pushes along +x: free to the right edge of the workspace (the obstacle is below).
    assert rows[0, 8] == pytest.approx(0.5, abs=1e-6)
    # Actuator 1 pushes along -y: the bottom bound, 50 units away.
    assert rows[1, 8] == pytest.approx(0.5, abs=1e-6)
    # Actuator 2 at (90, 10) pushes toward (-40, 40)/|.|: up-left, to the top bound after 50*sqrt(2).
    assert rows[2, 8] == pytest.approx(min(1.0, 50.0 * math.sqrt(2.0) / 100.0), abs=1e-6)


def test_an_obstacle_in_the_way_stops_the_free_run() -> None:
    scenario = Scenario(
        actuators=np.array([[40.0, 30.0], [20.0, 80.0], [90.0, 90.0]]),
        start=np.array([50.0, 30.0]),
        goal=np.array([20.0, 60.0]),
        obstacles=SCENARIO.obstacles,
    )
    rows = first_observation(scenario)[1:]
    assert rows[0, 8] == pytest.approx(10.0 / 100.0, abs=1e-6)  # pushed along +x into the edge x = 60
    # Actuator 1 at (20, 80) pushes along (30, -50)/|.|: down-right, it meets the edge x = 60 at
    # y = 30 - 10 * 50/30 = 13.3, below the obstacle (y >= 20), and the bottom bound after 30 in y.
    u = np.array([30.0, -50.0]) / math.hypot(30.0, 50.0)
    assert rows[1, 8] == pytest.approx((30.0 / -u[1]) / 100.0, abs=1e-6)


def test_permuting_the_actuators_permutes_the_rows() -> None:
    order = [2, 0, 1]
    permuted = Scenario(
        actuators=SCENARIO.actuators[order], start=SCENARIO.start, goal=SCENARIO.goal, obstacles=SCENARIO.obstacles
    )
    base, other = first_observation(), first_observation(permuted)
    np.testing.assert_array_equal(other[0], base[0])
    np.testing.assert_array_equal(other[1:], base[1:][order])


def test_vector_env_rows_equal_single_envs_over_steps() -> None:
    vector = gym.make_vec("ActuatorNet-v0", num_envs=3, scenario="random", observation="set")
    single = [gym.make("ActuatorNet-v0", scenario="random", observation="set") for _ in range(3)]
    obs, _ = vector.reset(seed=10)
    singles = [env.reset(seed=10 + i)[0] for i, env in enumerate(single)]
    rng = np.random.default_rng(0)
    for _ in range(20):
        np.testing.assert_array_equal(obs, np.stack(singles))
        actions = rng.uniform(-1, 1, size=(3, 8)).astype(np.float32)
        obs, _, terminated, truncated, _ = vector.step(actions)
        singles = []
        for i, env in enumerate(single):
            o, _, term, trunc, _ = env.step(actions[i])
            singles.append(o)
            assert not (term or trunc) or (terminated[i] or truncated[i])
        if (terminated | truncated).any():
            break


def test_set_observation_errors_name_the_argument() -> None:
    with pytest.raises(ConfigError, match="observation must be one of"):
        gym.make("ActuatorNet-v0", observation="rows")
    with pytest.raises(ConfigError, match="goal-conditioned environment supports observation='vector' only"):
        gym.make("ActuatorNetGoal-v0", observation="set")


def test_any_actuator_and_obstacle_count_has_the_same_columns() -> None:
    from actuator_env.scenarios.generators import RandomScenarioGenerator

    scenario = RandomScenarioGenerator(num_actuators=20, num_obstacles=3, min_spacing=10.0, obstacle_size=(5.0, 15.0))(
        np.random.default_rng(1)
    )
    obs = first_observation(scenario)
    assert obs.shape == (21, SET_FEATURES)


def test_the_set_squeeze_rows_carry_the_goals_squeeze_in_their_last_column() -> None:
    from actuator_env.physics.holdability import holdability

    for seed in range(4):
        plain = gym.make("ActuatorNetHold-v0", scenario="random", observation="set")
        squeeze = gym.make("ActuatorNetHold-v0", scenario="random", observation="set-squeeze")
        first, _ = plain.reset(seed=seed)
        second, _ = squeeze.reset(seed=seed)
        scenario = squeeze.unwrapped.scenario  # type: ignore[attr-defined]
        held = holdability(scenario.goal, scenario.actuators, squeeze.unwrapped.params.dynamics.strength)  # type: ignore[attr-defined]
        assert held.holdable  # the hold task draws holdable goals
        np.testing.assert_array_equal(second[:, :9], first[:, :9])
        np.testing.assert_array_equal(first[1:, 9], 1.0)
        assert second[0, 9] == first[0, 9] == 0.0
        np.testing.assert_allclose(second[1:, 9], held.amplitudes, atol=1e-7)  # float32
        action = squeeze.action_space.sample()
        np.testing.assert_array_equal(squeeze.step(action)[0][1:, 9], second[1:, 9])  # static in the episode


def test_an_unholdable_goal_has_an_all_zero_squeeze_column() -> None:
    scenario = Scenario(
        actuators=np.array([[30.0, 30.0], [70.0, 30.0], [50.0, 75.0]]),
        start=np.array([50.0, 45.0]),
        goal=np.array([50.0, 10.0]),  # below the actuators' hull: no amplitudes hold it
    )
    obs, _ = gym.make("ActuatorNet-v0", scenario=scenario, observation="set-squeeze").reset(seed=0)
    np.testing.assert_array_equal(obs[1:, 9], 0.0)
