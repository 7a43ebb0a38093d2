"""The compiled noise-free look-ahead of the planners (actuator_env.control.interface.follow_layout)
against the environment's own step, looped in Python the way the rule is documented."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from actuator_env import DynamicsParams, RandomScenarioGenerator, Scenario
from actuator_env.control.interface import RepeatedLayout, follow_layout
from actuator_env.physics.kernel import near_actuators_batch

DYNAMICS = DynamicsParams()
HANDOVER = 1.0  # [units]
RADIUS = 0.5  # [units]
CLEARANCE = 3.0 * DYNAMICS.actuator_radius  # [units]
STEPS = 40


Chains = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]


def chains(seed: int, count: int = 240, length: int = 3) -> tuple[Scenario, Chains]:
    """A random layout and ``count`` chains whose waypoints lie where their fields carry the element
    after a few noise-free steps (so that some arrive), from random starts (so that some collide,
    exit or pass near an actuator first)."""
    rng = np.random.default_rng(seed)
    scenario = RandomScenarioGenerator()(rng)
    layout = RepeatedLayout(scenario)
    low, high = np.array(scenario.bounds[:2]), np.array(scenario.bounds[2:])
    starts = low + rng.random((count, 2)) * (high - low)
    fields = rng.random((count, length, scenario.num_actuators)) ** 4
    points = np.zeros((count, length, 2))
    x = starts.copy()
    for i in range(length):
        for _ in range(int(rng.integers(2, 8))):
            x = layout.step(x, fields[:, i], DYNAMICS).positions
        points[:, i] = x
    lengths = rng.integers(1, length + 1, count).astype(np.int64)
    return scenario, (starts, fields, points, lengths)


def reference(scenario: Scenario, starts: NDArray[np.float64], fields: NDArray[np.float64],
              points: NDArray[np.float64], lengths: NDArray[np.int64]) -> NDArray[np.int64]:  # fmt: skip
    """The documented rule, all chains stepped together by the environment's integrator."""
    layout = RepeatedLayout(scenario)
    rows = np.arange(starts.shape[0])
    pos, index = starts.copy(), np.zeros(starts.shape[0], dtype=np.int64)
    arrival = np.zeros(starts.shape[0], dtype=np.int64)
    running = np.ones(starts.shape[0], dtype=bool)
    for step in range(1, STEPS + 1):
        result = layout.step(pos, fields[rows, index], DYNAMICS, active=running)
        pos = result.positions
        gaps = np.linalg.norm(pos[:, None] - scenario.actuators[None], axis=2).min(axis=1)
        running &= ~(result.collided | result.exited | result.hit_actuator | (gaps < CLEARANCE))
        distance = np.linalg.norm(pos - points[rows, index], axis=1)
        last = index == lengths - 1
        near = running & last & (distance <= RADIUS)
        arrival[near] = step
        running &= ~near
        index = np.where(running & ~last & (distance <= HANDOVER), index + 1, index)
    return arrival


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_chains_arrive_when_the_environments_steps_do(seed: int) -> None:
    scenario, arrays = chains(seed)
    expected = reference(scenario, *arrays)
    got = follow_layout(scenario, *arrays, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE)
    np.testing.assert_array_equal(got, expected)
    # Not vacuous: chains of every length arrive, and others do not.
    lengths = arrays[3]
    assert set(lengths[expected > 0]) == {1, 2, 3}
    assert (expected == 0).sum() > 10


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_first_and_soonest_choose_the_chain_and_steps_that_all_chooses(seed: int) -> None:
    scenario, arrays = chains(seed)
    every = follow_layout(scenario, *arrays, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE)
    first = follow_layout(scenario, *arrays, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE, until="first")
    soonest = follow_layout(scenario, *arrays, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE, until="soonest")
    arrived = np.flatnonzero(every)
    cut = int(arrived[0]) + 1
    np.testing.assert_array_equal(first[:cut], every[:cut])
    assert not first[cut:].any()
    best = int(np.argmin(np.where(every > 0, every, STEPS + 1)))
    assert int(np.argmin(np.where(soonest > 0, soonest, STEPS + 1))) == best
    assert soonest[best] == every[best]
    reported = soonest > 0
    np.testing.assert_array_equal(soonest[reported], every[reported])
    assert reported.sum() < arrived.size  # the chains that could not win were cut short


def test_follow_layout_refuses_bad_modes_and_shapes_naming_them() -> None:
    scenario, (starts, fields, points, lengths) = chains(0, count=4)
    with pytest.raises(ValueError, match=r"until must be one of .*'sooner'"):
        follow_layout(scenario, starts, fields, points, lengths, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE, "sooner")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"points \(4, 2, 2\)"):
        follow_layout(scenario, starts, fields, points[:, :2], lengths, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE)
    with pytest.raises(ValueError, match=r"lengths must be in \[1, 3\], got \[0"):
        follow_layout(scenario, starts, fields, points, lengths * 0, DYNAMICS, STEPS, RADIUS, HANDOVER, CLEARANCE)


def test_near_actuator_is_strictly_closer_than_the_clearance() -> None:
    scenario, (starts, _, _, _) = chains(3, count=400)
    actuators = scenario.actuators
    on_the_circle = actuators[:5] + np.array([CLEARANCE, 0.0])  # exactly the clearance away: not near
    points = np.concatenate([starts, on_the_circle, actuators[:3] + 0.5 * CLEARANCE])
    expected = np.linalg.norm(points[:, None] - actuators[None], axis=2).min(axis=1) < CLEARANCE
    np.testing.assert_array_equal(near_actuators_batch(points, actuators, CLEARANCE), expected)
    assert expected[-3:].all()
    assert not expected[-8:-3].any()
