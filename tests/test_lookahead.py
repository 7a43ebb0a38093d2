"""The planners' look-ahead (actuator_env.control.lookahead): the env's own integrator and task rule."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from actuator_env import Scenario
from actuator_env.control.lookahead import FAILED, OPEN, SUCCESS, Lookahead
from actuator_env.control.simulate import RepeatedLayout
from actuator_env.errors import ConfigError
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.physics.holdability import holdability
from actuator_env.step.actions import amplitudes_of
from baselines.pcs import PCSPolicy

GOAL = np.array([50.0, 50.0])
SQUARE = GOAL + 6.0 * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
CAGE = Scenario(actuators=SQUARE, start=GOAL + np.array([3.0, 1.0]), goal=GOAL)


def test_a_recorded_noise_free_episode_is_reproduced_bit_for_bit() -> None:
    env = gym.make("ActuatorNet-v0", scenario="paper", noise=0.0, task="hold")
    observation, _ = env.reset(seed=3)
    policy = PCSPolicy(env)
    view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
    start = view.positions[0].copy()
    fields, positions = [], []
    for _ in range(40):
        action, _ = policy.predict(observation)
        observation, _, terminated, truncated, info = env.step(action)
        fields.append(info["amplitudes"])
        positions.append(env.unwrapped.policy_view().positions[0].copy())  # type: ignore[attr-defined]
        if terminated or truncated:
            break
    params = env.unwrapped.params  # type: ignore[attr-defined]
    lookahead = Lookahead(view.scenarios[0], params.dynamics, params.goal_tolerance, params.hold_steps)
    for steps in (1, 7, len(fields)):
        sequence = np.array(fields[:steps])[None]
        result = lookahead.rollout(start, 0, sequence, np.zeros((1, steps, 3)), params.noise)
        assert result.positions[0, 0].tolist() == positions[steps - 1].tolist()


def test_noise_draws_are_scaled_as_the_environment_draws_them() -> None:
    dynamics = DynamicsParams()
    noise = NoiseParams().scaled(2.0)
    normals = np.random.default_rng(0).standard_normal((5, 1, 3))
    field = np.full((1, 1, 4), 0.3)
    result = Lookahead(CAGE, dynamics, 1.0, 1).rollout(CAGE.start, 0, field, normals, noise)
    drift_std = np.sqrt(noise.diffusion / dynamics.dt)  # [units/time] per axis: variance diffusion * dt over a step
    expected = RepeatedLayout(CAGE).step(
        np.repeat(CAGE.start[None], 5, axis=0), np.repeat(field[0], 5, axis=0), dynamics,
        heading=noise.heading_std * normals[:, 0, 0], drift=drift_std * normals[:, 0, 1:],
    ).positions  # fmt: skip
    assert result.positions[0].tolist() == expected.tolist()


def test_the_hold_rule_counts_from_the_run_it_is_given_and_leaving_resets_it() -> None:
    squeeze = holdability(GOAL, SQUARE, DynamicsParams().strength).amplitudes
    lookahead = Lookahead(CAGE, DynamicsParams(), 1.0, 40)
    held = np.repeat(squeeze[None, None], 3, axis=1)  # (1, 3, n): the goal's squeeze, 3 steps
    quiet = np.zeros((1, 3, 3))
    at_goal = lookahead.rollout(GOAL, 38, held, quiet, NoiseParams())
    assert (at_goal.outcome[0, 0], at_goal.steps[0, 0], at_goal.held[0, 0]) == (SUCCESS, 2, 40)
    assert lookahead.rollout(GOAL, 0, held, quiet, NoiseParams()).outcome[0, 0] == OPEN
    off = np.zeros((1, 1, 4))  # no field: the element stays 3 units out
    away = lookahead.rollout(GOAL + np.array([3.0, 0.0]), 38, off, quiet[:, :1], NoiseParams())
    assert (away.outcome[0, 0], away.held[0, 0]) == (OPEN, 0)  # a step end outside: the run is 0


def test_an_exit_is_a_failure_at_its_step() -> None:
    edge = Scenario(actuators=SQUARE, start=np.array([50.0, 1.0]), goal=GOAL, bounds=(0.0, 0.0, 100.0, 100.0))
    push = np.zeros((1, 5, 4))
    push[0, :, 1] = 1.0  # the far-side actuators off, the upper-left on: pushes the element down and out
    push[0, :, 0] = 1.0
    result = Lookahead(edge, DynamicsParams(), 1.0, 1).rollout(edge.start, 0, push, np.zeros((1, 5, 3)), NoiseParams())
    assert result.outcome[0, 0] == FAILED
    assert 1 <= result.steps[0, 0] <= 5
    assert result.positions[0, 0, 1] == pytest.approx(0.0)  # stopped on the bound


@pytest.mark.parametrize(
    ("sequences", "normals", "match"),
    [
        (np.zeros((2, 3)), np.zeros((1, 3, 3)), r"sequences must be \(C, H >= 1, 4\)"),
        (np.zeros((2, 3, 5)), np.zeros((1, 3, 3)), r"sequences must be \(C, H >= 1, 4\)"),
        (np.zeros((2, 3, 4)), np.zeros((1, 2, 3)), r"normals must be \(K >= 1, 3, 3\)"),
        (np.full((2, 3, 4), np.nan), np.zeros((1, 3, 3)), "sequences must be finite"),
    ],
)
def test_malformed_rollouts_are_refused_by_name(sequences: np.ndarray, normals: np.ndarray, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        Lookahead(CAGE, DynamicsParams(), 1.0, 1).rollout(CAGE.start, 0, sequences, normals, NoiseParams())


def test_an_impossible_task_rule_is_refused() -> None:
    with pytest.raises(ConfigError, match="hold_steps must be >= 1"):
        Lookahead(CAGE, DynamicsParams(), 1.0, 0)
    with pytest.raises(ConfigError, match="tolerance must be finite and > 0"):
        Lookahead(CAGE, DynamicsParams(), 0.0, 1)


def test_amplitudes_of_the_log_mode_round_trip_exactly_off() -> None:
    assert amplitudes_of(np.array([-1.0]), "log")[0] == 0.0  # the candidates' "off" is exactly off
