"""The greedy pushers: the one-step look-ahead, and amplitude levels that let it hold."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env.control.rollout import rollout
from actuator_env.scenarios.scenario import Scenario
from baselines.heuristics import FINE_LEVELS, GreedyPusher
from training.comparison.evaluation import run_cases
from training.comparison.suite import build_suite


def test_levels_are_amplitudes() -> None:
    for bad in ((), (0.0,), (1.5,), (0.5, -0.1)):
        with pytest.raises(ValueError, match="levels must be amplitudes in"):
            GreedyPusher(levels=bad)


def _three_actuators(goal_x: float) -> gym.Env:
    """Noise-free, reset: actuator 0 is 30 units behind the element at (40, 50); goal on that line."""
    scenario = Scenario(
        actuators=np.array([[10.0, 50.0], [50.0, 90.0], [90.0, 10.0]]),
        start=np.array([40.0, 50.0]),
        goal=np.array([goal_x, 50.0]),
    )
    env = gym.make("ActuatorNet-v1", scenario=scenario, noise=0.0)
    env.reset(seed=0)
    return env


def test_greedy_picks_the_actuator_behind_the_element() -> None:
    env = _three_actuators(80.0)
    action = GreedyPusher().act(None, env.unwrapped.policy_view())  # type: ignore[attr-defined]
    np.testing.assert_array_equal(action, [[1.0, -1.0, -1.0]])  # actuator 0, full amplitude, others off


def test_a_smaller_level_when_the_full_push_overshoots() -> None:
    # Actuator 0 is 30 units behind the element: a full push moves it 5 units (2 k dt / 30^3), ten
    # times past a goal 0.5 units away; amplitude 0.1 moves it about 0.5 units.
    env = _three_actuators(40.5)
    action = GreedyPusher(levels=FINE_LEVELS).act(None, env.unwrapped.policy_view())  # type: ignore[attr-defined]
    amplitudes = (action[0] + 1.0) / 2.0
    assert amplitudes[0] == pytest.approx(0.1)
    assert amplitudes[1] == amplitudes[2] == 0.0
    _, _, _, _, info = env.step(action[0])
    assert info["distance"] < 0.05  # from 0.5 units to within a twentieth of a unit


def test_levels_hold_where_the_full_push_cannot() -> None:
    """Suite hold case 2 of the random family, noise 0: the full-push greedy never ends a step within
    the tolerance (it jumps over the goal); with levels it holds for the 40 steps."""
    case = next(c for c in build_suite(3, tasks=["hold"], families=["random"]) if c.index == 2)
    full = run_cases("greedy", lambda env: GreedyPusher(), [case], 0.0)[0]
    fine = run_cases("greedy-levels", lambda env: GreedyPusher(levels=FINE_LEVELS), [case], 0.0)[0]
    assert not full.success
    assert full.held_time == 0.0
    assert fine.success
    assert fine.held_time == 200.0


def test_levels_on_a_single_env_equal_its_vector_row() -> None:
    case = next(c for c in build_suite(2, tasks=["hold"], families=["random"]) if c.index == 1)
    env = gym.make("ActuatorNetHold-v1", scenario=case.scenario, noise=1.0)
    record = rollout(env, GreedyPusher(env, levels=FINE_LEVELS), case.seed)
    episode = run_cases("greedy-levels", lambda e: GreedyPusher(levels=FINE_LEVELS), [case], 1.0)[0]
    np.testing.assert_allclose(np.asarray(episode.trajectory), record.positions.round(3), atol=1e-9)
