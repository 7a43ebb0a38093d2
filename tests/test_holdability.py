"""Holdability: the LP over all actuators against the closed form, the field, and the hull."""

from __future__ import annotations

import math

import numpy as np
import pytest

from actuator_env import RandomScenarioGenerator, paper_scenario
from actuator_env.physics.dynamics import PAPER_STRENGTH
from actuator_env.physics.field import gradient, hessian
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios.generators import RandomEndpointsGenerator
from baselines.amplitudes import cage_amplitudes
from baselines.triangulation import Triangulation

K = PAPER_STRENGTH


def test_the_rate_is_the_hessian_eigenvalue_of_amplitudes_that_make_a_critical_point() -> None:
    scenario = paper_scenario()
    held = holdability((50.0, 70.0), scenario.actuators, K)
    assert held.holdable
    assert np.all((held.amplitudes >= 0.0) & (held.amplitudes <= 1.0))
    point = np.array([[50.0, 70.0]])
    np.testing.assert_allclose(gradient(point, scenario.actuators, held.amplitudes, K)[0], 0.0, atol=1e-9)
    eigenvalues = np.linalg.eigvalsh(hessian(point, scenario.actuators, held.amplitudes, K)[0])
    assert eigenvalues[0] == pytest.approx(held.rate, rel=1e-9)
    assert held.time_constant == pytest.approx(1.0 / held.rate)
    assert held.settling_time(10.0, 1.0) == pytest.approx(math.log(10.0) / held.rate)


def test_all_actuators_hold_at_least_as_stiffly_as_the_three_actuator_cage_at_an_incenter() -> None:
    scenario = paper_scenario()
    tri = Triangulation.of(scenario)
    for t in range(tri.num_triangles):
        incenter = tri.incenters[t]
        cage = np.zeros(8)
        cage[tri.simplices[t]] = cage_amplitudes(tri.corners[t], incenter)  # max amplitude 1
        cage_rate = np.linalg.eigvalsh(hessian(incenter[None], scenario.actuators, cage, K)[0])[0]
        # The LP's eigenvalue bound over 16 directions may cost it a little against the exact optimum.
        assert holdability(incenter, scenario.actuators, K).rate >= cage_rate * 0.98


def test_points_outside_the_hull_or_at_an_actuator_cannot_be_held() -> None:
    actuators = np.array([[20.0, 20.0], [80.0, 20.0], [50.0, 80.0]])
    assert not holdability((50.0, 5.0), actuators, K).holdable  # below the hull's bottom edge
    assert not holdability((20.5, 20.0), actuators, K).holdable  # within 1 unit of an actuator
    inside = holdability((50.0, 40.0), actuators, K)
    assert inside.holdable
    assert inside.settling_time(0.5, 1.0) == 0.0
    assert not holdability((50.0, 5.0), actuators, K).settling_time(5.0, 1.0) < math.inf


@pytest.mark.parametrize("generator", ["random", "paper-random"])
def test_generators_draw_goals_only_where_a_minimum_with_the_rate_exists(generator: str) -> None:
    rate = 0.02
    draw = (
        RandomScenarioGenerator(min_goal_rate=rate)
        if generator == "random"
        else RandomEndpointsGenerator(paper_scenario(), min_goal_rate=rate)
    )
    for seed in range(10):
        scenario = draw(np.random.default_rng(seed))
        assert holdability(scenario.goal, scenario.actuators, K).rate >= rate


def test_a_subset_of_the_suite_holds_the_same_cases_as_the_whole() -> None:
    from training.comparison.suite import build_suite

    whole = {(c.family, c.task, c.index): c for c in build_suite(2)}
    part = build_suite(2, tasks=("hold",), families=("random",))
    assert all(whole[(c.family, c.task, c.index)].scenario == c.scenario for c in part)
    assert all(c.goal_rate >= 0.02 for c in part)
