"""Property test of the shaping terms over drawn schedules of the hold task (hypothesis).

Every shaping term (``progress``, ``proximity``, ``dwell``) is ``discount * Phi(s') - Phi(s)`` with
``Phi(s') = 0`` on termination, so over an episode of ``T`` steps its discounted sum is exactly
``discount^T * Phi(s_T) * [not terminated] - Phi(s_0)``, whatever the schedule. The schedules are
those of ``tests/test_hold_reward.py``, exact at noise 0: two actuators on a line through the goal push
the element out of the tolerance and back in one step each (a lone actuator's radial flow
``r^4 = r0^4 + 8 k a t`` is closed-form), all off keeps it still; an obstacle beyond the leave position
lets a schedule end in a collision. Each example draws a discount, the stays before each leave and an
ending (complete the hold, crash, or keep leaving until the time limit), and checks the telescoping of
each term, the return of a completed hold and the returns' order.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from actuator_env import ActuatorNetEnv, Scenario
from actuator_env.physics.dynamics import DynamicsParams
from actuator_env.step.params import DEFAULT_HOLD_TIME
from actuator_env.step.rewards import RewardParams

GOAL = np.array([50.0, 50.0])
ARM = 30.0  # [units] from the goal to each of the two pushing actuators (0 at -x, 1 at +x)
INSIDE = 0.2  # [units] the element's offset from the goal along +x while it stays
STEP_OUT = 1.6  # [units] a leave: from INSIDE out of the 1-unit tolerance, short of the obstacle
WALL_NEAR, WALL_FAR, WALL_HALF_HEIGHT = 3.0, 5.0, 2.0  # [units] the obstacle's box, offsets from the goal
CRASH_STEP = 4.0  # [units] a push from INSIDE that would end past the obstacle's near face
TOLERANCE = 1.0  # [units] the env's goal_tolerance (its default)
HOLD_STEPS = round(DEFAULT_HOLD_TIME / DynamicsParams().dt)  # 40 consecutive step ends inside
MAX_LEAVES = 3  # leaves drawn before the ending; (MAX_LEAVES + 1) * (HOLD_STEPS + 1) + HOLD_STEPS < LIMIT
LIMIT = 250  # [steps] the time limit: a completing schedule ends before it, a leaving one at it
PROXIMITY_WEIGHT = 2.0  # the proximity term is off by default: on here, so its telescoping is checked
REWARDS = RewardParams(proximity_weight=PROXIMITY_WEIGHT)
EXACT = 1e-9  # the identities hold to round-off (returns of order 1, sums of a few hundred terms)
SHAPING = ("progress", "proximity", "dwell")

Ending = Literal["complete", "crash", "limit"]


def _scenario() -> Scenario:
    offsets = np.array([[-ARM, 0.0], [ARM, 0.0], [0.0, 40.0]])
    wall = GOAL + np.array(
        [[WALL_NEAR, -WALL_HALF_HEIGHT], [WALL_FAR, -WALL_HALF_HEIGHT], [WALL_FAR, WALL_HALF_HEIGHT],
         [WALL_NEAR, WALL_HALF_HEIGHT]]
    )  # fmt: skip
    return Scenario(actuators=GOAL + offsets, obstacles=(wall,), start=GOAL + np.array([INSIDE, 0.0]), goal=GOAL)


SCENARIO = _scenario()


def _push_action(r0: float, step: float) -> float:
    """The action of a lone actuator that moves the element from ``r0`` to ``r0 + step`` in one step."""
    dyn = DynamicsParams()
    return 2.0 * ((r0 + step) ** 4 - r0**4) / (8.0 * dyn.strength * dyn.dt) - 1.0


@dataclass(frozen=True)
class Episode:
    """What one schedule's episode did, step by step (index 0: the reset)."""

    discount: float
    rewards: list[float]
    terms: list[dict[str, float]]
    distance: list[float]  # [units], T + 1 entries
    held: list[int]  # consecutive step ends inside, T + 1 entries
    terminated: bool
    success: bool
    collided: bool

    def discounted(self, values: list[float]) -> float:
        """``sum_t discount^t values[t]``."""
        return sum(self.discount**t * value for t, value in enumerate(values))

    @property
    def ret(self) -> float:
        """The discounted return."""
        return self.discounted(self.rewards)

    def term(self, name: str) -> list[float]:
        """Every step's term ``name``."""
        return [terms[name] for terms in self.terms]

    def potential(self, name: str, t: int) -> float:
        """``Phi`` of shaping term ``name`` at step end ``t`` (RewardParams' definitions)."""
        if name == "progress":
            return -REWARDS.progress_weight * self.distance[t]
        if name == "proximity":
            return -REWARDS.proximity_weight * math.log1p(self.distance[t])
        return REWARDS.dwell_weight * self.held[t]

    @property
    def leaves(self) -> int:
        """How many times a run inside ended by leaving."""
        return sum(1 for before, after in zip(self.held, self.held[1:], strict=False) if before > 0 and after == 0)


def run(discount: float, stays: tuple[int, ...], ending: Ending) -> Episode:
    """The episode that leaves after ``stays[i]`` consecutive step ends inside (the i-th time), comes back
    at once, and then completes the hold, crashes into the obstacle, or (``"limit"``) keeps leaving
    after the same stays, in a cycle, until the time limit."""
    env = ActuatorNetEnv(
        scenario=SCENARIO, noise=0.0, task="hold", max_steps=LIMIT,
        rewards={**vars(REWARDS), "discount": discount},
    )  # fmt: skip
    _, info = env.reset(seed=0)
    distance, held = [info["distance"]], [0]
    rewards: list[float] = []
    terms: list[dict[str, float]] = []
    pending = list(stays)
    off = -np.ones(3, dtype=np.float32)
    while True:
        action = off.copy()
        x = float(env.position[0] - GOAL[0])  # the element stays on the line, at x >= 0
        if x > TOLERANCE:  # come back: actuator 1 pushes it back to INSIDE
            action[1] = _push_action(ARM - x, x - INSIDE)
        elif pending and held[-1] == pending[0]:  # leave: actuator 0 pushes it out
            action[0] = _push_action(ARM + x, STEP_OUT)
            stay = pending.pop(0)
            if ending == "limit":
                pending.append(stay)
        elif not pending and ending == "crash":
            action[0] = _push_action(ARM + x, CRASH_STEP)
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        terms.append(dict(info["reward_terms"]))
        distance.append(info["distance"])
        held.append(round(info["held_time"] / env.dt))
        if terminated or truncated:
            return Episode(discount, rewards, terms, distance, held, terminated, info["is_success"], info["collision"])


@functools.cache
def at_once(discount: float) -> Episode:
    """The schedule that completes the hold at once (all off: it never leaves)."""
    return run(discount, (), "complete")


def check_telescoping(episode: Episode) -> None:
    """Each shaping term's discounted sum is ``discount^T Phi(s_T) [not terminated] - Phi(s_0)``."""
    steps = len(episode.rewards)
    for name in SHAPING:
        final = 0.0 if episode.terminated else episode.discount**steps * episode.potential(name, steps)
        expected = final - episode.potential(name, 0)
        assert abs(episode.discounted(episode.term(name)) - expected) < EXACT, name


discounts = st.floats(0.8, 0.999)
stay_lists = st.lists(st.integers(1, HOLD_STEPS - 1), max_size=MAX_LEAVES).map(tuple)
stays_one = st.integers(1, HOLD_STEPS - 1)
endings = st.sampled_from(("crash", "limit"))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(discount=discounts, stays=stay_lists, extra=stays_one, ending=endings)
def test_shaping_telescopes_and_completing_sooner_earns_more(
    discount: float, stays: tuple[int, ...], extra: int, ending: Ending
) -> None:
    once = at_once(discount)
    sooner = run(discount, stays, "complete")
    later = run(discount, (*stays, extra), "complete")
    other = run(discount, stays or (extra,), ending)

    # The schedules do what they say.
    assert [once.success, sooner.success, later.success, other.success] == [True, True, True, False]
    assert [once.leaves, sooner.leaves, later.leaves] == [0, len(stays), len(stays) + 1]
    assert len(once.rewards) == HOLD_STEPS
    if ending == "crash":
        assert (other.terminated, other.collided) == (True, True)
    else:
        assert (other.terminated, len(other.rewards)) == (False, LIMIT)

    for episode in (once, sooner, later, other):
        check_telescoping(episode)

    # A completed hold earns exactly -sum of the initial potentials (each term's, whatever the path),
    # the success bonus discounted to its step and the actuation it spent.
    for episode in (once, sooner, later):
        steps = len(episode.rewards)
        start = sum(episode.potential(name, 0) for name in SHAPING)
        expected = -start + discount ** (steps - 1) * REWARDS.success_bonus + episode.discounted(episode.term("energy"))
        assert abs(episode.ret - expected) < EXACT

    # No leave-and-return schedule earns more than completing at once; leaving once more earns less.
    assert sooner.ret <= once.ret
    assert later.ret < sooner.ret
    assert other.ret < once.ret
