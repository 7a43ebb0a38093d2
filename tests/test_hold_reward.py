"""The hold task's reward pays for completing the hold, not for leaving and coming back.

Two actuators on a line through the goal move the element out of the tolerance and back in one step
each (a lone actuator's radial flow ``r^4 = r0^4 + 8 k a t`` is closed-form), all off keeps it still
at noise 0: every schedule below is exact. The dwell term of 0.3.x (+0.25 per step inside) paid a
leave-and-return schedule ~111 over 500 steps against ~19 for completing; the potential-based term
must not.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env import HOLD_MAX_EPISODE_STEPS, ActuatorNetEnv, Scenario
from actuator_env.physics.dynamics import DynamicsParams

GOAL = np.array([50.0, 50.0])
ARM = 30.0  # [units] from the goal to each of the two pushing actuators
STEP_OUT = 1.6  # [units] a push moves the element: out of the 1-unit tolerance from 0.2 inside it
GAMMA = 0.99


def _scenario() -> Scenario:
    offsets = np.array([[-ARM, 0.0], [ARM, 0.0], [0.0, 40.0]])
    return Scenario(actuators=GOAL + offsets, obstacles=(), start=GOAL + np.array([0.2, 0.0]), goal=GOAL)


def _push(r0: float, step: float) -> float:
    """Amplitude of a lone actuator that moves the element from ``r0`` to ``r0 + step`` in one step."""
    dyn = DynamicsParams()
    return ((r0 + step) ** 4 - r0**4) / (8.0 * dyn.strength * dyn.dt)


def _returns(stay: int | None) -> tuple[float, float, bool, int]:
    """(undiscounted return, return at GAMMA, success, steps) of the schedule that stays ``stay``
    consecutive step ends inside, leaves for one step and comes back, until the episode ends;
    ``stay=None``: stay until the hold completes."""
    env = gym.make("ActuatorNetHold-v0", scenario=_scenario(), noise=0.0)
    env.reset(seed=0)
    core: ActuatorNetEnv = env.unwrapped  # type: ignore[assignment]
    off = -np.ones(3, dtype=np.float32)
    total, discounted, held, t = 0.0, 0.0, 0, 0
    success = False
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
        total += float(reward)
        discounted += GAMMA**t * float(reward)
        held = round(info["held_time"] / core.dt)
        t += 1
        if terminated or truncated:
            success = bool(info["is_success"])
            break
    env.close()
    return total, discounted, success, t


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


def test_dwell_shaping_sums_to_the_final_potential() -> None:
    """Potential-based: the discounted dwell terms of an episode telescope to gamma^T * w * held_T."""
    env = gym.make("ActuatorNetHold-v0", scenario=_scenario(), noise=0.0)
    env.reset(seed=0)
    dwell, t = 0.0, 0
    while True:
        _, _, terminated, truncated, info = env.step(-np.ones(3, dtype=np.float32))
        dwell += GAMMA**t * info["reward_terms"]["dwell"]
        t += 1
        if terminated or truncated:
            break
    held = round(info["held_time"] / DynamicsParams().dt)
    assert held == 40
    assert dwell == pytest.approx(GAMMA**t * 0.25 * held, rel=1e-12)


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
