"""The hold task's reward pays for completing the hold, not for leaving and coming back.

Two actuators on a line through the goal move the element out of the tolerance and back in one step
each (a lone actuator's radial flow ``r^4 = r0^4 + 8 k a t`` is closed-form), all off keeps it still
at noise 0: every schedule below is exact. The dwell term of 0.3.x (+0.25 per step inside) paid a
leave-and-return schedule ~111 over 500 steps against ~19 for completing; the potential-based term
must not, and its potential ends with the episode (``tests/test_shaping_properties.py`` draws many
schedules).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env import HOLD_MAX_EPISODE_STEPS, ActuatorNetEnv, Scenario
from actuator_env.physics.dynamics import DynamicsParams
from actuator_env.step.params import DEFAULT_HOLD_TIME
from actuator_env.step.rewards import RewardParams

GOAL = np.array([50.0, 50.0])
ARM = 30.0  # [units] from the goal to each of the two pushing actuators
STEP_OUT = 1.6  # [units] a push moves the element: out of the 1-unit tolerance from 0.2 inside it
GAMMA = RewardParams().discount  # the env's (0.99), at which the returns are discounted
DWELL_WEIGHT = RewardParams().dwell_weight
HOLD_STEPS = round(DEFAULT_HOLD_TIME / DynamicsParams().dt)  # ActuatorNetHold-v0's hold (40 steps)


def _scenario() -> Scenario:
    offsets = np.array([[-ARM, 0.0], [ARM, 0.0], [0.0, 40.0]])
    return Scenario(actuators=GOAL + offsets, obstacles=(), start=GOAL + np.array([0.2, 0.0]), goal=GOAL)


def _push(r0: float, step: float) -> float:
    """Amplitude of a lone actuator that moves the element from ``r0`` to ``r0 + step`` in one step."""
    dyn = DynamicsParams()
    return ((r0 + step) ** 4 - r0**4) / (8.0 * dyn.strength * dyn.dt)


def _episode(stay: int | None) -> tuple[list[float], list[dict[str, Any]], bool]:
    """(rewards, infos, terminated) of the schedule that stays ``stay`` consecutive step ends inside,
    leaves for one step and comes back, until the episode ends; ``stay=None``: stay until the hold
    completes."""
    env = gym.make("ActuatorNetHold-v0", scenario=_scenario(), noise=0.0)
    env.reset(seed=0)
    core: ActuatorNetEnv = env.unwrapped  # type: ignore[assignment]
    off = -np.ones(3, dtype=np.float32)
    rewards: list[float] = []
    infos: list[dict[str, Any]] = []
    held = 0
    while True:
        action = off.copy()
        x = float(core.position[0]) - GOAL[0]
        if stay is not None and held == stay:  # leave: push away from the goal along the line
            pusher, r0 = (0, ARM + x) if x >= 0 else (1, ARM - x)
            action[pusher] = 2.0 * _push(r0, STEP_OUT) - 1.0
        elif abs(x) > 1.0:  # come back: the other actuator pushes it back inside
            pusher, r0 = (1, ARM - x) if x > 0 else (0, ARM + x)
            action[pusher] = 2.0 * _push(r0, abs(x) - 0.2) - 1.0
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
        infos.append(info)
        held = round(info["held_time"] / core.dt)
        if terminated or truncated:
            env.close()
            return rewards, infos, bool(terminated)


def _returns(stay: int | None) -> tuple[float, float, bool, int]:
    """(undiscounted return, return at GAMMA, success, steps) of :func:`_episode`'s schedule."""
    rewards, infos, _ = _episode(stay)
    discounted = sum(GAMMA**t * reward for t, reward in enumerate(rewards))
    return sum(rewards), discounted, bool(infos[-1]["is_success"]), len(rewards)


def _dwell_terms(stay: int | None) -> tuple[list[float], dict[str, Any], bool]:
    """Every step's dwell term of :func:`_episode`'s schedule, its last info and whether it terminated."""
    _, infos, terminated = _episode(stay)
    return [float(info["reward_terms"]["dwell"]) for info in infos], infos[-1], terminated


def test_the_schedules_do_what_they_say() -> None:
    _, _, success, steps = _returns(None)
    assert success
    assert steps == 40  # every step end inside from the first
    _, _, success, steps = _returns(39)
    assert not success
    assert steps == HOLD_MAX_EPISODE_STEPS  # out and back in every cycle, never 40 in a row


@pytest.mark.parametrize("stay", [1, 10, 25, 38, 39])
def test_no_leave_and_return_schedule_earns_more_than_completing(stay: int) -> None:
    complete, complete_discounted, _, _ = _returns(None)
    farmed, farmed_discounted, success, _ = _returns(stay)
    assert not success
    assert farmed < complete
    assert farmed_discounted < complete_discounted


def test_dwell_shaping_of_a_completed_hold_sums_to_minus_the_initial_potential() -> None:
    """Potential-based with the potential ending at termination: the discounted dwell terms of a
    completed hold telescope to ``-Phi(s_0) = -w * held_0 = 0`` (the run is 0 at a reset)."""
    terms, info, terminated = _dwell_terms(None)
    assert terminated
    assert info["is_success"]
    assert len(terms) == HOLD_STEPS
    discounted = sum(GAMMA**t * term for t, term in enumerate(terms))
    assert discounted == pytest.approx(0.0, abs=1e-12)


def test_dwell_shaping_of_a_truncated_episode_sums_to_the_discounted_final_potential() -> None:
    """At the time limit the potential stays (the learner bootstraps): the discounted dwell terms
    telescope to ``gamma^T * w * held_T``."""
    terms, info, terminated = _dwell_terms(HOLD_STEPS - 1)
    assert not terminated
    held = round(info["held_time"] / DynamicsParams().dt)
    assert held > 0
    discounted = sum(GAMMA**t * term for t, term in enumerate(terms))
    assert discounted == pytest.approx(GAMMA ** len(terms) * DWELL_WEIGHT * held, rel=1e-9)


def test_the_success_step_gives_back_the_whole_dwell_potential() -> None:
    """The step that completes the hold pays ``-Phi(s) = -w * (hold_steps - 1)`` (0.25 * 39 = 9.75),
    not ``w (gamma * 40 - 39)`` (+0.15, which kept the potential past the episode's end)."""
    terms, info, _ = _dwell_terms(None)
    assert info["is_success"]
    assert terms[-1] == -DWELL_WEIGHT * (HOLD_STEPS - 1)
    assert terms[0] == GAMMA * DWELL_WEIGHT  # the first step end inside: 0 -> w, discounted


def test_the_reach_task_pays_no_dwell() -> None:
    env = gym.make("ActuatorNet-v0", scenario=_scenario(), noise=0.0)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(-np.ones(3, dtype=np.float32))
    assert terminated
    assert info["reward_terms"]["dwell"] == 0.0


def test_a_discount_above_one_is_refused() -> None:
    from actuator_env.errors import ConfigError

    with pytest.raises(ConfigError, match=r"rewards\.discount"):
        gym.make("ActuatorNetHold-v0", rewards={"discount": 1.5})
