"""Holdability: the LP over all actuators against the closed form, the field and the hull; the generators'
goal filter against a witness and a proof of absence computed here."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from scipy.optimize import linprog

from actuator_env import RandomScenarioGenerator, paper_scenario
from actuator_env.control.simulate import RepeatedLayout
from actuator_env.physics.dynamics import PAPER_STRENGTH, DynamicsParams
from actuator_env.physics.field import gradient, hessian
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios import generators
from actuator_env.scenarios.generators import RandomEndpointsGenerator, ScenarioGenerator, family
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


# The generators' goal filter, checked without the function it calls: a goal counts as holdable with
# rate r when amplitudes a in [0, 1]^n (the model's range) make grad U(g) = 0 and lambda_min(H(a)) >= r.
# Both sides are computed here from the compiled field (actuator_env.physics.field), not from the
# holdability module's own NumPy terms, by a scipy LP over many more directions than its 16:
# - a witness: the LP's amplitudes, whose exact Hessian eigenvalue is a lower bound on the best rate;
# - a proof of absence: the LP's optimum bounds v^T H v >= t over 180 directions, a relaxation of
#   lambda_min(H) >= t, so it is an upper bound on the best rate (below r: no amplitudes reach r).
PROOF_DIRECTIONS = 180
GOAL_RATE = 0.02
GENERATORS: dict[str, Callable[[], ScenarioGenerator]] = {
    "random": lambda: RandomScenarioGenerator(min_goal_rate=GOAL_RATE),
    "paper-random": lambda: RandomEndpointsGenerator(paper_scenario(), min_goal_rate=GOAL_RATE),
    "hull-10": lambda: family("hull-10"),  # HULL_GOAL_RATE = 0.02 whatever is asked
}


def _unit_terms(goal: np.ndarray, actuators: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-actuator gradient ``(2, n)`` and Hessian ``(n, 2, 2)`` at ``goal`` for unit amplitudes, from the
    compiled field one actuator at a time."""
    unit = np.eye(actuators.shape[0])
    point = goal[None]
    grads = np.stack([gradient(point, actuators, unit[i], K)[0] for i in range(len(unit))], axis=1)
    hessians = np.stack([hessian(point, actuators, unit[i], K)[0] for i in range(len(unit))])
    return grads, hessians


def _best_rate_bound(goal: np.ndarray, actuators: np.ndarray) -> tuple[float, np.ndarray]:
    """The LP's optimum (an upper bound on the best rate [1/time]) and its amplitudes ``(n,)``."""
    grads, hessians = _unit_terms(goal, actuators)
    n = actuators.shape[0]
    angles = np.linspace(0.0, math.pi, PROOF_DIRECTIONS, endpoint=False)
    v = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    curvature = np.einsum("kj,ijl,kl->ki", v, hessians, v)  # (K, n)
    scale = float(np.abs(curvature).max())
    # Variables (a, t): maximize t with t <= v_k^T H(a) v_k / scale, grad U(g) = 0, 0 <= a <= 1.
    result = linprog(
        np.r_[np.zeros(n), -1.0], A_ub=np.hstack([-curvature / scale, np.ones((PROOF_DIRECTIONS, 1))]),
        b_ub=np.zeros(PROOF_DIRECTIONS), A_eq=np.hstack([grads / np.abs(grads).max(), np.zeros((2, 1))]),
        b_eq=np.zeros(2), bounds=[(0.0, 1.0)] * n + [(None, None)], method="highs",
    )  # fmt: skip
    assert result.status == 0, result.message  # a = 0, t = 0 is always feasible
    return float(result.x[-1]) * scale, np.asarray(result.x[:n])


Check = tuple[np.ndarray, np.ndarray]  # (goal candidate, the actuators of its layout)


@pytest.fixture
def goal_checks(monkeypatch: pytest.MonkeyPatch) -> list[tuple[list[Check], np.ndarray | None]]:
    """Records every goal candidate the generators' filter looks at: one entry per call of
    ``sample_endpoints``, (the candidates it checked with their layouts, the goal it returned or None)."""
    calls: list[tuple[list[Check], np.ndarray | None]] = []
    check, sample = holdability, generators.sample_endpoints

    def recorded_check(point: Any, actuators: Any, strength: float, *args: Any, **kwargs: Any) -> Any:
        calls[-1][0].append((np.array(point, dtype=np.float64), np.array(actuators, dtype=np.float64)))
        return check(point, actuators, strength, *args, **kwargs)

    def recorded_sample(*args: Any, **kwargs: Any) -> Any:
        calls.append(([], None))
        endpoints = sample(*args, **kwargs)
        calls[-1] = (calls[-1][0], None if endpoints is None else np.array(endpoints[1]))
        return endpoints

    monkeypatch.setattr(generators, "holdability", recorded_check)
    monkeypatch.setattr(generators, "sample_endpoints", recorded_sample)
    return calls


@pytest.mark.parametrize("generator", sorted(GENERATORS))
def test_the_goals_a_generator_draws_are_minima_with_the_rate(generator: str) -> None:
    """Every goal drawn has a witness: amplitudes in [0, 1] with zero gradient and a Hessian whose
    smallest eigenvalue is at least the rate, and the noise-free element, pushed 0.5 units off the
    goal in eight directions, returns to it under them (the environments' own integrator)."""
    draw = GENERATORS[generator]()
    angles = np.arange(8) * math.pi / 4
    offsets = 0.5 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    for seed in range(10):
        scenario = draw(np.random.default_rng(seed))
        _, amplitudes = _best_rate_bound(scenario.goal, scenario.actuators)
        assert np.all((amplitudes >= 0.0) & (amplitudes <= 1.0))
        point = scenario.goal[None]
        push = np.abs(_unit_terms(scenario.goal, scenario.actuators)[0]).max()  # the largest one-actuator gradient
        np.testing.assert_allclose(gradient(point, scenario.actuators, amplitudes, K)[0], 0.0, atol=1e-9 * push)
        rate = np.linalg.eigvalsh(hessian(point, scenario.actuators, amplitudes, K)[0])[0]
        assert rate >= GOAL_RATE, f"{generator} seed {seed}: goal {scenario.goal} holds at rate {rate:.4g} at best"
        layout = RepeatedLayout(scenario)
        positions = scenario.goal + offsets
        fields = np.repeat(amplitudes[None], len(offsets), axis=0)
        for _ in range(100):  # 500 time units: at rate >= 0.02 the offset shrinks by e^-10 or more
            step = layout.step(positions, fields, DynamicsParams())
            assert not (step.collided | step.hit_actuator | step.exited).any()
            positions = step.positions
        assert np.linalg.norm(positions - scenario.goal, axis=1).max() < 0.01


@pytest.mark.parametrize("generator", sorted(GENERATORS))
def test_the_goals_a_generator_rejects_have_no_amplitudes_with_the_rate(
    generator: str, goal_checks: list[tuple[list[Check], np.ndarray | None]]
) -> None:
    """Every candidate the filter passed over (all it checked but the goal it returned) has an upper
    bound on its best rate below the rate: no amplitudes in [0, 1] make it a minimum that strong."""
    draw = GENERATORS[generator]()
    drawn = [draw(np.random.default_rng(seed)).goal for seed in range(10)]
    returned = [chosen for _, chosen in goal_checks if chosen is not None]
    assert len(returned) >= len(drawn)  # the recording saw the filter's calls (an attempt may fail later)
    rejected = [
        (goal, actuators)
        for checked, chosen in goal_checks
        for goal, actuators in checked
        if chosen is None or not np.array_equal(goal, chosen)
    ]
    assert len(rejected) >= 10, f"{generator}: the filter rejected only {len(rejected)} goals; nothing to check"
    bounds = np.array([_best_rate_bound(goal, actuators)[0] for goal, actuators in rejected])
    assert bounds.max() < GOAL_RATE, f"{generator}: a rejected goal can be held at rate up to {bounds.max():.4g}"
    assert np.sum(bounds < 1e-9) >= 1  # some are no minimum at all (outside the hull or near its edge)


def test_a_subset_of_the_suite_holds_the_same_cases_as_the_whole() -> None:
    from training.comparison.suite import build_suite

    whole = {(c.family, c.task, c.index): c for c in build_suite(2)}
    part = build_suite(2, tasks=("hold",), families=("random",))
    assert all(whole[(c.family, c.task, c.index)].scenario == c.scenario for c in part)
    for case in part:  # the recorded rate is the holdability LP's; the witness is this file's
        _, amplitudes = _best_rate_bound(case.scenario.goal, case.scenario.actuators)
        witness = np.linalg.eigvalsh(hessian(case.scenario.goal[None], case.scenario.actuators, amplitudes, K)[0])[0]
        assert witness >= GOAL_RATE
        assert witness >= case.goal_rate * (1 - 1e-3)  # the recorded rate is no more than the field gives


def test_the_lp_solved_through_highspy_equals_scipys_linprog_bit_for_bit() -> None:
    """holdability's LP goes to HiGHS directly; linprog(method="highs") on the same LP (the path
    before, and what the published results were planned with) gives the same solutions exactly, on
    points all over random layouts of 3 to 20 actuators; an LP without an optimum is None."""
    from actuator_env.physics.holdability import DIRECTIONS, field_terms, max_last_variable, rate_lp

    rng = np.random.default_rng(7)
    compared = 0
    for count in (3, 4, 8, 12, 20):
        for _ in range(6):
            actuators = rng.uniform(0.0, 100.0, size=(count, 2))
            for point in rng.uniform(5.0, 95.0, size=(20, 2)):
                if np.min(np.linalg.norm(actuators - point, axis=1)) < 1.0:
                    continue
                upper, equality = rate_lp(*field_terms(point, actuators, K))
                objective = np.r_[np.zeros(count), -1.0]
                expected = linprog(objective, A_ub=upper, b_ub=np.zeros(DIRECTIONS), A_eq=equality, b_eq=np.zeros(2),
                                   bounds=[(0.0, 1.0)] * count + [(None, None)], method="highs")  # fmt: skip
                solution = max_last_variable(upper, equality)
                assert expected.status == 0
                assert solution is not None
                np.testing.assert_array_equal(solution, expected.x)
                compared += 1
    assert compared > 500
    # The bound on t left out: t grows without bound (linprog's status 3), so no optimum.
    unbounded = np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]])
    assert linprog(np.array([0.0, -1.0]), A_ub=unbounded[0], b_ub=[0.0], A_eq=unbounded[1], b_eq=[0.0],
                   bounds=[(0.0, 1.0), (None, None)], method="highs").status == 3  # fmt: skip
    assert max_last_variable(*unbounded) is None
