"""The greedy pushers: the one-step look-ahead, and amplitude levels that let it hold."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env.control.rollout import rollout
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios.scenario import Scenario
from baselines.amplitudes import corrections
from baselines.heuristics import FINE_LEVELS, GreedyPusher, GreedySqueeze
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
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=0.0)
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
    env = gym.make("ActuatorNetHold-v0", scenario=case.scenario, noise=1.0)
    record = rollout(env, GreedyPusher(env, levels=FINE_LEVELS), case.seed)
    episode = run_cases("greedy-levels", lambda e: GreedyPusher(levels=FINE_LEVELS), [case], 1.0)[0]
    np.testing.assert_allclose(np.asarray(episode.trajectory), record.positions.round(3), atol=1e-9)


def _triangle(offset: tuple[float, float], goal: tuple[float, float] = (50.0, 45.0)) -> gym.Env:
    """Noise-free hold env, reset: three actuators around the goal, the element at ``goal + offset``."""
    scenario = Scenario(
        actuators=np.array([[30.0, 30.0], [70.0, 30.0], [50.0, 75.0]]),
        start=np.array(goal) + np.array(offset),
        goal=np.array(goal),
    )
    env = gym.make("ActuatorNetHold-v0", scenario=scenario, noise=0.0)
    env.reset(seed=0)
    return env


def test_greedy_squeeze_holds_the_goals_stiffest_squeeze_near_the_goal() -> None:
    env = _triangle((0.3, 0.0))  # within CORRECTION_FRACTION of the 1-unit tolerance
    view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
    held = holdability(view.scenarios[0].goal, view.scenarios[0].actuators, view.params.dynamics.strength)
    assert held.holdable
    action = GreedySqueeze().act(None, view)
    np.testing.assert_allclose(action[0], (2.0 * held.amplitudes - 1.0).astype(np.float32))


def test_greedy_squeeze_corrects_a_drift_beyond_half_the_tolerance() -> None:
    env = _triangle((1.5, 0.0))  # within the capture radius (2 tolerances), beyond half of one
    view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
    goal = view.scenarios[0].goal
    squeeze = GreedySqueeze().squeeze(view.scenarios[0], view.params.dynamics.strength)
    assert squeeze is not None
    amplitudes = (GreedySqueeze().act(None, view)[0].astype(np.float64) + 1.0) / 2.0
    assert any(np.allclose(amplitudes, c, atol=1e-6) for c in corrections(squeeze))
    assert not np.allclose(amplitudes, squeeze, atol=1e-6)  # a correction, not the plain squeeze
    ends = view.simulate([0, 0], np.stack([amplitudes, squeeze])).positions
    assert np.linalg.norm(ends[0] - goal) < np.linalg.norm(ends[1] - goal)
    record = rollout(env, GreedySqueeze(), seed=0)
    assert record.success  # noise-free, it brings the element in and holds it for the 40 steps


def test_greedy_squeeze_pushes_like_greedy_levels_far_from_the_goal_or_where_nothing_holds() -> None:
    for env in (_triangle((10.0, 5.0)), _triangle((0.3, 0.0), goal=(50.0, 20.0))):  # the second: below the hull
        view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
        expected = GreedyPusher(levels=FINE_LEVELS).act(None, view)
        np.testing.assert_array_equal(GreedySqueeze().act(None, view), expected)
    assert GreedySqueeze().squeeze(view.scenarios[0], view.params.dynamics.strength) is None


def test_corrections_raise_then_lower_one_actuator_by_each_level() -> None:
    squeeze = np.array([1.0, 0.5, 0.0])
    candidates = corrections(squeeze, levels=(0.3, 0.1))
    assert candidates.shape == (1 + 2 * 3 * 2, 3)
    np.testing.assert_array_equal(candidates[0], squeeze)
    np.testing.assert_allclose(candidates[1], [1.0, 0.5, 0.0])  # +0.3 on actuator 0, clipped at 1
    np.testing.assert_allclose(candidates[2], [1.0, 0.8, 0.0])
    np.testing.assert_allclose(candidates[6], [1.0, 0.5, 0.1])  # +0.1 on actuator 2
    np.testing.assert_allclose(candidates[7], [0.7, 0.5, 0.0])  # -0.3 on actuator 0
    np.testing.assert_allclose(candidates[12], [1.0, 0.5, 0.0])  # -0.1 on actuator 2, clipped at 0
    with pytest.raises(ValueError, match="capture must be > 0"):
        GreedySqueeze(capture=0.0)


def test_the_squeeze_endgame_replaces_a_policy_only_near_a_holdable_goal() -> None:
    from baselines.heuristics import AllOffPolicy, SqueezeEndgame

    for offset, near in (((1.5, 0.0), True), ((10.0, 5.0), False)):
        env = _triangle(offset)
        view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
        actions = SqueezeEndgame(AllOffPolicy()).act(None, view)
        expected = GreedySqueeze().act(None, view) if near else AllOffPolicy().act(None, view)
        np.testing.assert_array_equal(actions, expected)
    env = _triangle((0.3, 0.0), goal=(50.0, 20.0))  # no squeeze holds this goal: the policy's own action
    view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
    np.testing.assert_array_equal(SqueezeEndgame(AllOffPolicy()).act(None, view), AllOffPolicy().act(None, view))


def test_the_endgame_probe_runs_a_log_mode_agent_in_its_own_mode_alone_and_with_the_endgame() -> None:
    from actuator_env.envs.vector import ActuatorNetVectorEnv
    from baselines.heuristics import SqueezeEndgame
    from training.agents.model_files import load_agent
    from training.agents.policies import ModelPolicy
    from training.diagnostics.endgame_probe import probe
    from training.rl.validation import validation_episodes, validation_scenarios

    file = "agents/ppo-set-ft-log_hold_s0.zip"  # log mode, by its manifest entry
    [(noise, alone, helped)] = probe(file, "hold", [1.0], cases=4)
    scenarios = validation_scenarios("random", "hold", 4)
    agent = ModelPolicy(load_agent("ppo", file, ActuatorNetVectorEnv(1, scenario="random", observation="set")), "log")
    assert noise == 1.0
    assert alone == validation_episodes(agent, scenarios, "hold", 1.0, "set")[0].mean()
    assert helped == validation_episodes(SqueezeEndgame(agent), scenarios, "hold", 1.0, "set")[0].mean()
