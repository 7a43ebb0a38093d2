"""The Push-Cage-Squeeze planner: closed forms, capture regions, paths, plans and the policy."""

from __future__ import annotations

import itertools
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env import DynamicsParams, RandomScenarioGenerator, Scenario, paper_scenario
from actuator_env.physics.field import gradient, hessian
from actuator_env.physics.geometry import cross2, triangle_intersects_polygon
from baselines.amplitudes import cage_amplitudes, feasible_region, general_squeeze, minimum_margin, minimum_matrix
from baselines.capture import CAPTURED, ESCAPED, CaptureMap, DescentSettings, descend
from baselines.pcs import FEEDBACK_LEVELS, PCSController, PCSPolicy, PCSSettings, execute, plan
from baselines.triangulation import PathCost, Triangulation, barycentric, incenters

K = 13_500.0


def random_triangles(count: int, seed: int) -> np.ndarray:
    """Random triangles ``(count, 3, 2)``, thin ones included (no shape filter)."""
    return np.random.default_rng(seed).uniform(0, 100, size=(count, 3, 2))


def random_interior_points(corners: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    weights = rng.dirichlet(np.ones(3), size=count)
    return np.asarray(weights @ corners)


def test_cage_amplitudes_span_the_null_space_of_eq6() -> None:
    rng = np.random.default_rng(0)
    for corners in random_triangles(50, 1):
        goal = random_interior_points(corners, 1, rng)[0]
        d = np.linalg.norm(goal - corners, axis=1)
        eq6 = (-2.0 * (goal - corners) / d[:, None] ** 4).T  # (2, 3), the paper's Eq. 6
        null = np.linalg.svd(eq6)[2][-1]
        null = null / null[np.argmax(np.abs(null))]
        np.testing.assert_allclose(cage_amplitudes(corners, goal), null / null.max(), rtol=1e-7, atol=1e-9)


def test_every_feasible_goal_is_a_strict_minimum_and_infeasible_ones_are_not() -> None:
    rng = np.random.default_rng(2)
    checked = {True: 0, False: 0}
    for corners in random_triangles(60, 3):
        goals = random_interior_points(corners, 20, rng)
        margins = minimum_margin(corners, goals)
        for goal, margin in zip(goals, margins, strict=True):
            if abs(margin) < 1e-6:
                continue
            amplitudes = cage_amplitudes(corners, goal)
            grad = gradient(goal[None], corners, amplitudes, K)[0]
            terms = 2 * K * amplitudes / np.linalg.norm(goal - corners, axis=1) ** 3
            assert np.linalg.norm(grad) <= 1e-9 * terms.max()
            eigenvalues = np.linalg.eigvalsh(hessian(goal[None], corners, amplitudes, K)[0])
            assert (eigenvalues.min() > 0) == (margin > 0)
            checked[bool(margin > 0)] += 1
    assert checked[True] > 100
    assert checked[False] > 100  # infeasible goals exist and are detected


def test_hessian_equals_2ck_times_4M_minus_identity() -> None:
    corners = np.array([[0.0, 0.0], [60.0, 5.0], [20.0, 50.0]])
    goal = np.array([25.0, 18.0])
    amplitudes = cage_amplitudes(corners, goal)
    lam = barycentric(corners, goal)[0]
    c = amplitudes[0] / (lam[0] * np.linalg.norm(goal - corners[0]) ** 4)
    expected = 2 * c * K * (4 * minimum_matrix(corners, goal)[0] - np.eye(2))
    np.testing.assert_allclose(hessian(goal[None], corners, amplitudes, K)[0], expected, rtol=1e-10)


def test_incenter_gives_M_equal_half_identity_on_random_triangles() -> None:
    corners = random_triangles(20_000, 4)
    areas = 0.5 * np.abs(cross2(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]))
    corners = corners[areas > 1e-3]  # skip numerically degenerate ones; thin ones stay
    centres = incenters(corners)
    for tri, centre in zip(corners[:2000], centres[:2000], strict=True):
        np.testing.assert_allclose(minimum_matrix(tri, centre)[0], 0.5 * np.eye(2), atol=1e-9)
    assert np.all(feasible_region(corners[0], centres[:1]))


def test_general_squeeze_holds_a_goal_three_actuators_cannot() -> None:
    actuators = np.array([[10.0, 10.0], [90.0, 10.0], [50.0, 90.0], [50.0, -60.0]])
    actuators[3, 1] = 2.0
    actuators = np.array([[10.0, 10.0], [90.0, 10.0], [50.0, 90.0], [50.0, 2.0]])
    scenario_goal = np.array([50.0, 14.0])
    corners = actuators[:3]
    assert minimum_margin(corners, scenario_goal[None])[0] < 0  # infeasible for the big triangle
    squeeze = general_squeeze(actuators, scenario_goal, K)
    assert squeeze is not None
    grad = gradient(scenario_goal[None], actuators, squeeze.amplitudes, K)[0]
    assert np.linalg.norm(grad) < 1e-6 * np.max(2 * K / np.linalg.norm(scenario_goal - actuators, axis=1) ** 3)
    assert np.linalg.eigvalsh(hessian(scenario_goal[None], actuators, squeeze.amplitudes, K)[0]).min() > 0
    assert squeeze.amplitudes.min() >= 0
    assert squeeze.amplitudes.max() == pytest.approx(1.0)


def test_general_squeeze_reports_when_no_minimum_exists() -> None:
    # Collinear-ish: all actuators on one side of the goal; repulsion can only push it away.
    actuators = np.array([[10.0, 10.0], [20.0, 12.0], [30.0, 9.0]])
    assert general_squeeze(actuators, np.array([20.0, 40.0]), K) is None


def test_capture_region_contains_the_incenter_and_excludes_outside_points() -> None:
    corners = np.array([[0.0, 0.0], [45.0, 0.0], [22.5, 39.0]])
    centre = incenters(corners[None])[0]
    amplitudes = cage_amplitudes(corners, centre)
    points = np.array([centre + np.array([3.0, 2.0]), [22.5, -5.0], centre])
    status = descend(points, corners, amplitudes, centre, K, corners)
    np.testing.assert_array_equal(status, [CAPTURED, ESCAPED, CAPTURED])
    cmap = CaptureMap.build(corners, amplitudes, centre, K)
    assert cmap.depth_at(centre[None])[0] > 5.0
    # The map's fraction against an independent estimate: random points in the triangle run with
    # the environment's integrator (not the map's descent); captured = never left the triangle and
    # ended within the descent's tolerance of the incenter. Monte Carlo sd ~0.011 on 1,500 points,
    # plus the 1-unit grid's boundary cells: 0.04.
    from actuator_env.physics.dynamics import integrate

    rng = np.random.default_rng(0)
    u, v = rng.uniform(size=(2, 1500))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    x = corners[0] + u[:, None] * (corners[1] - corners[0]) + v[:, None] * (corners[2] - corners[0])
    count = x.shape[0]
    inside = np.ones(count, dtype=bool)
    fields = (np.repeat(corners[None], count, axis=0), np.repeat(amplitudes[None], count, axis=0))
    bounds = np.repeat(np.array([[-50.0, -50.0, 100.0, 100.0]]), count, axis=0)
    no_edges = np.zeros((count, 0, 2))
    for _ in range(400):
        x = integrate(x, *fields, DynamicsParams(), bounds, no_edges, no_edges).positions
        inside &= (barycentric(corners, x) > 0).all(axis=1)
    captured = inside & (np.linalg.norm(x - centre, axis=1) <= DescentSettings().tolerance)
    assert abs(float(captured.mean()) - cmap.fraction) < 0.04
    assert 0.0 < cmap.fraction < 1.0  # not the whole triangle (docs/design.md, fact 5)


def test_paper_triangulation_blocks_obstacle_triangles_and_the_path_avoids_them() -> None:
    scenario = paper_scenario()
    tri = Triangulation.of(scenario)
    for corners, blocked in zip(tri.corners, tri.blocked, strict=True):
        assert blocked == triangle_intersects_polygon(corners, scenario.obstacles[0])
    assert tri.blocked.sum() >= 2
    start_t, goal_t = (int(t) for t in tri.find(np.stack([scenario.start, scenario.goal])))
    costs: tuple[PathCost, ...] = ("cycles", "length")
    for cost in costs:
        path = tri.path(start_t, goal_t, cost)
        assert path is not None
        assert path[0] == start_t
        assert path[-1] == goal_t
        assert not tri.blocked[path].any()
        for a, b in itertools.pairwise(path):
            assert b in tri.neighbors[a]  # adjacent


def test_triangle_polygon_intersection_is_exact() -> None:
    triangle = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    touching = np.array([[5.0, 5.0], [8.0, 5.0], [8.0, 8.0], [5.0, 8.0]])  # corner on the hypotenuse
    apart = touching + 0.01
    inside = np.array([[1.0, 1.0], [2.0, 1.0], [1.0, 2.0]])
    around = np.array([[-5.0, -5.0], [20.0, -5.0], [-5.0, 20.0]])
    assert triangle_intersects_polygon(triangle, touching)
    assert not triangle_intersects_polygon(triangle, apart)
    assert triangle_intersects_polygon(triangle, inside)
    assert triangle_intersects_polygon(triangle, around)


def test_push_by_the_opposite_vertex_enters_the_next_triangle() -> None:
    scenario = paper_scenario()
    tri = Triangulation.of(scenario)
    controller = PCSController(scenario, DynamicsParams())
    for t in range(tri.num_triangles):
        for nxt in tri.neighbors[t]:
            if nxt < 0 or tri.blocked[t] or tri.blocked[nxt]:
                continue
            vertex = tri.opposite_vertex(t, int(nxt))
            x = tri.incenters[t]
            amplitudes = np.zeros(scenario.num_actuators)
            amplitudes[vertex] = 1.0
            entered = False
            for _ in range(40):
                x = controller.simulate(x, amplitudes).positions[0]
                if tri.find(x[None])[0] == nxt:
                    entered = True
                    break
            assert entered, (t, int(nxt))


def base_scenario(**changes: object) -> Scenario:
    scenario = Scenario(
        actuators=np.array([[10.0, 10.0], [90.0, 10.0], [90.0, 90.0], [10.0, 90.0]]),
        start=np.array([30.0, 40.0]),
        goal=np.array([65.0, 55.0]),
    )
    return scenario.replace(**changes)


@pytest.mark.parametrize(
    ("changes", "reason"),
    [
        ({"start": np.array([5.0, 50.0])}, "start lies outside the triangulation"),
        ({"goal": np.array([95.0, 50.0])}, "goal lies outside the triangulation"),
        (
            {  # both triangles touch an obstacle: nothing to push into, no cage to start a squeeze from
                "obstacles": (
                    np.array([[25.0, 35.0], [28.0, 35.0], [28.0, 38.0]]),
                    np.array([[70.0, 70.0], [72.0, 70.0], [72.0, 72.0]]),
                ),
            },
            "every triangle touches an obstacle",
        ),
        (
            {  # start and goal triangles meet only at the central actuator; no push or chain crosses it
                "actuators": np.array([[10.0, 10.0], [90.0, 10.0], [90.0, 90.0], [10.0, 90.0], [50.0, 50.0]]),
                "start": np.array([50.0, 25.0]),
                "goal": np.array([50.0, 75.0]),
                "obstacles": (
                    np.array([[20.0, 48.0], [22.0, 48.0], [22.0, 52.0], [20.0, 52.0]]),
                    np.array([[78.0, 48.0], [80.0, 48.0], [80.0, 52.0], [78.0, 52.0]]),
                ),
            },
            "has no obstacle-free path to the goal's",
        ),
        ({"goal": np.array([50.0, 11.5])}, "no non-negative amplitudes of the actuators hold a minimum at the goal"),
    ],
    ids=["start_outside", "goal_outside", "goal_blocked", "no_path", "final_squeeze"],
)
def test_impossible_cases_give_an_empty_plan_with_the_reason(
    changes: dict[str, object], reason: str, request: pytest.FixtureRequest
) -> None:
    result = plan(base_scenario(**changes))
    assert not result
    assert result.steps == ()
    assert reason in result.reason
    assert result.failure == request.node.callspec.id


def test_paper_plan_reaches_the_goal_open_loop_at_noise_zero() -> None:
    scenario = paper_scenario()
    result = plan(scenario)
    assert result, result.reason
    assert result.reached
    assert result.num_cycles >= 4  # around the obstacle through five triangles
    kinds = [step.kind for step in result.steps]
    assert kinds[-1] == "lp_final"  # the stiffest squeeze over all actuators beats the closed form here
    assert {"push", "cage", "squeeze"} <= set(kinds)
    for step in result.steps:
        assert step.amplitudes.min() >= 0
        assert step.amplitudes.max() <= 1
        assert step.duration == pytest.approx(step.steps * DynamicsParams().dt)
    env = gym.make("ActuatorNet-v0", noise=0.0, max_steps=1000)
    env.reset(seed=0)
    success, steps = execute(result, env)
    assert success
    assert steps == sum(step.steps for step in result.steps)


@pytest.mark.parametrize("seed", [5, 6, 9])
def test_random_plans_reach_the_goal_open_loop_at_noise_zero(seed: int) -> None:
    scenario = RandomScenarioGenerator()(np.random.default_rng(seed))
    result = plan(scenario)
    assert result, result.reason
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=0.0, max_steps=2000)
    env.reset(seed=0)
    assert execute(result, env)[0]


def test_policy_follows_the_sb3_predict_interface_and_reaches_the_goal() -> None:
    env = gym.make("ActuatorNet-v0", noise=0.0)
    policy = PCSPolicy(env)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
    assert action.shape == env.action_space.shape
    assert action.dtype == np.float32
    assert state is None
    batched, _ = policy.predict(obs[None])
    assert batched.shape == (1, *env.action_space.shape)
    done = False
    info: dict[str, Any] = {}
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    assert info["is_success"]


def test_policy_works_on_the_goal_env_and_notices_new_episodes() -> None:
    env = gym.make("ActuatorNetGoal-v0", noise=0.0, scenario="random")
    policy = PCSPolicy(env)
    layouts = []
    for seed in (0, 3):
        obs, _ = env.reset(seed=seed)
        action, _ = policy.predict(obs)
        controller = policy.controllers[0]
        assert controller is not None
        assert controller.scenario is env.unwrapped.scenario  # type: ignore[attr-defined]
        layouts.append(controller.scenario.actuators)
        # The goal env's first action is a fresh controller's on this episode's scenario.
        fresh = PCSController(controller.scenario, DynamicsParams(), flyby_tolerance=1.0)
        _, _, amplitudes = fresh.act(controller.scenario.start)
        np.testing.assert_allclose(action, 2.0 * amplitudes - 1.0, atol=1e-6)
    assert not np.array_equal(layouts[0], layouts[1])  # a new random layout: a new controller


def test_property_two_as_stated_a_fan_finds_captured_starts_where_the_bisector_escapes() -> None:
    from baselines.conjectures import fan_starts, random_triangles

    triangles, _ = random_triangles(np.random.default_rng(0), 300)
    escaped = 0
    for tri in triangles:
        centre = incenters(tri[None])[0]
        amplitudes = cage_amplitudes(tri, centre)
        bisector = tri + 0.05 * (centre - tri)  # the old check: one start per vertex, on the bisector
        status = descend(bisector, tri, amplitudes, centre, K, tri)
        for vertex in np.flatnonzero(status != CAPTURED):
            escaped += 1
            radii = (0.2, 0.1, 0.05, 0.02, 0.01)
            fan = fan_starts(tri, int(vertex), radii, 15)
            inside = np.all(barycentric(tri, fan.reshape(-1, 2)) > 0, axis=1)
            assert inside.all()  # every fan start lies inside the triangle, inside the vertex's angle
            captured = descend(fan.reshape(-1, 2), tri, amplitudes, centre, K, tri) == CAPTURED
            assert captured.reshape(len(radii), 15).any(axis=1).all()  # some start at every radius
    assert escaped >= 10  # the sample holds slivers whose bisector start escapes


def test_reach_plans_end_with_a_labelled_flyby_where_no_squeeze_holds_the_goal() -> None:

    scenario = RandomScenarioGenerator()(np.random.default_rng(37))  # a goal no squeeze can hold
    held = PCSController(scenario, DynamicsParams())  # the hold task: no flyby, no plan
    assert held.failure == "final_squeeze"
    assert held.flyby is None
    result = plan(scenario)  # plan() runs the reach task
    assert result.reached
    assert result.steps[-1].kind == "flyby"
    assert np.count_nonzero(result.steps[-1].amplitudes) == 1  # a single-actuator push
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=0.0)
    assert execute(result, env, seed=0)[0]  # the noise-free replay touches the goal


def test_hold_feedback_keeps_the_paper_preset_where_the_static_squeeze_loses_it() -> None:
    """Paper preset, hold task, noise 1, the dev split's first 10 cases: the static final squeeze (the
    stiffest the actuators allow) holds fewer than the squeeze with the labelled feedback extension,
    which keeps every case the static one holds. Noise-free both hold."""
    from training.comparison.evaluation import run_cases
    from training.comparison.suite import build_suite

    cases = build_suite(10, tasks=["hold"], families=["paper"])
    static = run_cases("pcs", lambda env: PCSPolicy(settings=PCSSettings(hold_feedback=False)), cases, 1.0)
    feedback = run_cases("pcs", lambda env: PCSPolicy(), cases, 1.0)
    # Paired on the same cases and noise: feedback never loses a case the static squeeze holds, and
    # holds more of them.
    assert all(f.success for s, f in zip(static, feedback, strict=True) if s.success)
    assert sum(e.success for e in feedback) > sum(e.success for e in static)
    quiet = run_cases("pcs", lambda env: PCSPolicy(), cases[:1], 0.0)[0]
    quiet_static = run_cases("pcs", lambda env: PCSPolicy(settings=PCSSettings(hold_feedback=False)), cases[:1], 0.0)[0]
    assert quiet.success
    assert quiet_static.success
    assert quiet.steps <= quiet_static.steps  # noise-free, feedback can only shorten the approach


def test_hold_feedback_steps_change_one_actuator_of_the_squeeze() -> None:
    env = gym.make("ActuatorNetHold-v0", scenario="paper", noise=1.0)
    policy = PCSPolicy(env)
    obs, _ = env.reset(seed=2_000_000 + 10_000)  # hold case 0 of the paper family
    for _ in range(500):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert info["is_success"]
    kinds = [kind for kind, _, _, _ in policy.traces[0]]
    first = min(kinds.index(k) for k in ("final", "lp_final", "correct") if k in kinds)
    assert set(kinds[first:]) <= {"final", "lp_final", "correct"}  # with feedback the final phase never re-plans
    controller = policy.controllers[0]
    assert controller is not None
    squeeze = controller.chain[-1].amplitudes
    corrections = [(target, amplitudes) for kind, _, target, amplitudes in policy.traces[0] if kind == "correct"]
    assert corrections
    levels = {0.0, *FEEDBACK_LEVELS}
    for target, amplitudes in corrections:
        np.testing.assert_array_equal(target, env.unwrapped.scenario.goal)  # type: ignore[attr-defined]
        change = amplitudes - squeeze
        assert np.count_nonzero(np.abs(change) > 1e-12) <= 1  # at most one actuator differs
        i = int(np.argmax(np.abs(change)))
        # by one of the levels, or clipped at 0 or 1
        assert any(np.isclose(abs(change[i]), level) for level in levels) or amplitudes[i] in (0.0, 1.0)


def test_a_start_in_a_blocked_triangle_leaves_it_by_a_searched_push() -> None:
    from training.comparison.suite import build_suite

    scenario = build_suite(6, tasks=["reach"], families=["paper-random"])[5].scenario
    tri = Triangulation.of(scenario)
    assert tri.blocked[tri.find(scenario.start[None])[0]]  # the paper's method refuses this start
    result = plan(scenario)
    assert result.reached  # the noise-free run touched the goal without a collision
    assert result.steps[0].kind in ("search_push", "pair_push", "convey")  # a searched move, labelled so
    assert result.steps[-1].kind in ("final", "lp_final")


def test_a_goal_in_a_blocked_triangle_is_squeezed_to_from_a_free_neighbour() -> None:
    scenario = base_scenario(obstacles=(np.array([[70.0, 70.0], [72.0, 70.0], [72.0, 72.0]]),))
    controller = PCSController(scenario, DynamicsParams())
    goal_t = int(controller.triangulation.find(scenario.goal[None])[0])
    assert controller.triangulation.blocked[goal_t]
    assert not controller.reason
    assert controller.approach != goal_t
    assert not controller.triangulation.blocked[controller.approach]
    result = plan(scenario)
    assert result.reached
    assert result.steps[-1].kind == "lp_final"  # a goal in a blocked triangle: no closed form of its own
    np.testing.assert_array_equal(result.steps[-1].target, scenario.goal)


def test_a_chain_of_squeezes_conveys_to_a_goal_no_incenter_reaches_directly() -> None:
    """Paper layout, hold case 3 of the suite: the goal's triangle touches the obstacle; the plan
    ends with a chain of squeezes, each a strict minimum at its waypoint, waypoints at most the chain
    spacing apart plus the diagonal of the lattice they are rounded to."""
    from baselines.pcs import CHAIN_SPACING, WAYPOINT_LATTICE
    from training.comparison.suite import build_suite

    case = build_suite(4, tasks=["hold"], families=["paper-random"])[3]
    scenario = case.scenario
    env = gym.make("ActuatorNetHold-v0", scenario=scenario, noise=0.0)
    policy = PCSPolicy(env)
    obs, _ = env.reset(seed=case.seed)
    for _ in range(500):
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    assert info["is_success"]
    controller = policy.controllers[0]
    assert controller is not None
    tri = controller.triangulation
    assert tri.blocked[tri.find(scenario.goal[None])[0]]
    chain = controller.chain
    assert len(chain) > 1
    np.testing.assert_array_equal(chain[-1].point, scenario.goal)
    points = np.stack([w.point for w in chain])
    assert np.all(np.linalg.norm(np.diff(points, axis=0), axis=1) <= CHAIN_SPACING + np.sqrt(2) * WAYPOINT_LATTICE)
    for waypoint in chain:
        grad = gradient(waypoint.point[None], scenario.actuators, waypoint.amplitudes, K)[0]
        eig = np.linalg.eigvalsh(hessian(waypoint.point[None], scenario.actuators, waypoint.amplitudes, K)[0])
        assert np.linalg.norm(grad) < 1e-6 * np.abs(waypoint.amplitudes).max() * K / 1e4
        assert eig[0] > 0
        np.testing.assert_allclose(eig[0], waypoint.rate, rtol=1e-9)
    kinds = [kind for kind, _, _, _ in policy.traces[0]]
    first_convey = kinds.index("convey")
    assert "lp_final" in kinds[first_convey:]
    assert "push" not in kinds[first_convey:]


def test_the_final_squeeze_must_settle_within_its_time_budget() -> None:
    from baselines.pcs import PCSSettings

    scenario = paper_scenario()
    assert not PCSController(scenario, DynamicsParams()).reason
    hurried = PCSController(scenario, DynamicsParams(), PCSSettings(final_steps=10))
    assert hurried.failure == "final_squeeze"
    assert "final_steps=10" in hurried.reason
    assert "linearized settling time" in hurried.reason


@pytest.mark.parametrize(
    ("field", "value"),
    [("final_steps", 0), ("push_step", float("nan")), ("path_cost", "shortest"), ("search_steps", 2.5)],
)
def test_pcs_settings_reject_bad_values_by_name(field: str, value: object) -> None:
    from baselines.pcs import PCSSettings

    with pytest.raises(ValueError, match=f"PCSSettings.{field}.*{value}"):
        PCSSettings(**{field: value})  # type: ignore[arg-type]


def _reach_case(index: int) -> Scenario:
    from training.comparison.suite import build_suite

    return build_suite(index + 1, tasks=["reach"], families=["random"])[index].scenario


def test_a_flyby_mixing_two_actuators_passes_a_goal_no_single_ray_meets() -> None:
    scenario = _reach_case(2)  # a goal no minimum can hold
    held = PCSController(scenario, DynamicsParams())  # the hold task: no flyby, no plan
    assert held.failure == "final_squeeze"
    result = plan(scenario)
    assert result.reached
    assert result.steps[-1].kind == "flyby"
    assert np.count_nonzero(result.steps[-1].amplitudes) == 2
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=0.0)
    assert execute(result, env, seed=0)[0]  # the noise-free replay touches the goal


def test_a_flyby_can_start_from_a_launch_point_conveyed_to_on_an_actuators_ray() -> None:
    scenario = _reach_case(8)
    controller = PCSController(scenario, DynamicsParams(), flyby_tolerance=1.0)
    assert controller.flyby is not None
    assert len(controller.chain) > 1
    pusher = int(np.argmax(controller.flyby))
    assert np.count_nonzero(controller.flyby) == 1
    launch = controller.chain[-1].point
    ray = scenario.goal - scenario.actuators[pusher]
    away = launch - scenario.actuators[pusher]
    assert abs(float(cross2(ray, away))) < 1e-9 * np.linalg.norm(ray) * np.linalg.norm(away)  # on the ray
    assert np.linalg.norm(away) < np.linalg.norm(ray)  # between the actuator and the goal
    kinds = [step.kind for step in plan(scenario).steps]
    assert kinds[-1] == "flyby"
    assert "convey" in kinds


def test_a_holdable_point_within_the_tolerance_stands_in_for_an_unholdable_reach_goal() -> None:
    from actuator_env.physics.holdability import holdability

    scenario = _reach_case(44)
    assert not holdability(scenario.goal, scenario.actuators, K).holdable
    controller = PCSController(scenario, DynamicsParams(), flyby_tolerance=1.0)
    assert controller.flyby is None
    stand_in = controller.chain[-1].point
    assert 0.0 < np.linalg.norm(stand_in - scenario.goal) <= 0.75 + 1e-9
    assert holdability(stand_in, scenario.actuators, K).holdable
    result = plan(scenario)
    assert result.reached
    assert result.steps[-1].kind == "stand_in"


def test_a_recovery_passes_nearer_an_actuator_only_when_nothing_else_leaves(monkeypatch: pytest.MonkeyPatch) -> None:
    """Random hold case 13: from its second triangle every push keeping 3 actuator radii away fails;
    the closed loop takes one keeping 1.5 and holds the goal noise-free. Without that fallback it
    stalls there."""
    import baselines.pcs.replanning as replanning
    from actuator_env.control.rollout import rollout
    from actuator_env.envs.single import ActuatorNetEnv
    from baselines.pcs.simulation import ACTUATOR_CLEARANCE
    from training.comparison.suite import build_suite

    case = build_suite(14, tasks=["hold"], families=["random"])[13]

    def run() -> str:
        env = ActuatorNetEnv(scenario=case.scenario, noise=0.0, task="hold")
        return rollout(env, PCSPolicy(), case.seed).ending

    assert run() == "success"
    monkeypatch.setattr(replanning, "TIGHT_CLEARANCE", ACTUATOR_CLEARANCE)
    assert run() == "time_limit"  # stalled until the hold episode's 500 steps ran out


def _closed_form(corners: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The paper's Eq. 6 null space in closed form (DESIGN fact 1): a_i ~ lambda_i d_i^4, max 1."""
    lam = barycentric(corners, goal[None])[0]
    a = lam * np.linalg.norm(corners - goal, axis=1) ** 4
    return np.asarray(a / a.max())


def _pushed_by(step: Any) -> int:
    nonzero = np.flatnonzero(step.amplitudes)
    assert nonzero.size == 1, f"{step.kind} with actuators {nonzero.tolist()}"
    return int(nonzero[0])


def test_the_papers_method_alone_runs_the_paper_preset_as_the_paper_does() -> None:
    """PCSSettings.paper(): four PCS cycles and a final squeeze (paper Sec. V), every push a single
    actuator at the vertex opposite the edge it crosses, every cage, squeeze and the final squeeze
    three actuators of their triangle, the final one the closed form of the goal's triangle."""
    scenario = paper_scenario()
    tri = Triangulation.of(scenario)
    result = plan(scenario, settings=PCSSettings.paper())
    assert result.reached, result.reason
    assert {s.kind for s in result.steps} <= {"push", "cage", "squeeze", "final"}
    assert result.num_cycles == 4
    here = int(tri.find(scenario.start[None])[0])
    for step in result.steps:
        if step.kind == "push":  # the step's triangle is the one pushed into
            assert _pushed_by(step) == tri.opposite_vertex(here, step.triangle)
            here = step.triangle
        else:
            assert step.triangle == here
            assert set(np.flatnonzero(step.amplitudes)) <= set(tri.simplices[here].tolist())
    final = result.steps[-1]
    goal_t = int(tri.find(scenario.goal[None])[0])
    assert final.kind == "final"
    assert final.triangle == goal_t
    expected = np.zeros(scenario.num_actuators)
    expected[tri.simplices[goal_t]] = _closed_form(tri.corners[goal_t], scenario.goal)
    np.testing.assert_allclose(final.amplitudes, expected, rtol=1e-9, atol=1e-12)


def test_every_step_is_labelled_by_the_rule_that_made_it() -> None:
    """With the extensions on: a "push" is one actuator at the opposite vertex, a "search_push" one
    actuator, a "pair_push" two; a "final" is the closed form of its triangle and an "lp_final" holds
    the goal with more than three actuators or other amplitudes (the paper preset's stiffest squeeze)."""
    from training.comparison.suite import build_suite

    cases = [paper_scenario()] + [c.scenario for c in build_suite(6, tasks=["reach"], families=["random"])]
    seen: set[str] = set()
    for scenario in cases:
        tri = Triangulation.of(scenario)
        result = plan(scenario)
        if not result:
            continue
        here = int(tri.find(scenario.start[None])[0])
        for step in result.steps:
            seen.add(step.kind)
            if step.kind == "push":
                assert _pushed_by(step) == tri.opposite_vertex(here, step.triangle)
            elif step.kind == "search_push":
                _pushed_by(step)
            elif step.kind == "pair_push":
                assert np.count_nonzero(step.amplitudes) == 2
            elif step.kind == "final":
                expected = np.zeros(scenario.num_actuators)
                expected[tri.simplices[step.triangle]] = _closed_form(tri.corners[step.triangle], scenario.goal)
                np.testing.assert_allclose(step.amplitudes, expected, rtol=1e-9, atol=1e-12)
            elif step.kind == "lp_final":
                goal_t = int(tri.find(scenario.goal[None])[0])
                paper = np.zeros(scenario.num_actuators)
                if not tri.blocked[goal_t]:
                    paper[tri.simplices[goal_t]] = _closed_form(tri.corners[goal_t], scenario.goal)
                assert not np.allclose(step.amplitudes, paper)
            if step.kind in ("push", "search_push", "pair_push"):
                here = step.triangle
    assert {"push", "pair_push", "lp_final"} <= seen  # the paper preset's plan has each (its first push is a pair)


def test_pcs_settings_switch_extensions_by_name() -> None:
    from baselines.pcs.settings import EXTENSIONS

    paper = PCSSettings.paper()
    assert not any(getattr(paper, name) for name in EXTENSIONS)
    assert all(getattr(PCSSettings(), name) for name in EXTENSIONS)
    without = PCSSettings().without("flyby")
    assert not without.flyby
    assert all(getattr(without, name) for name in EXTENSIONS if name != "flyby")
    with pytest.raises(ValueError, match="unknown PCS extension 'teleport'"):
        PCSSettings().without("teleport")
    with pytest.raises(ValueError, match=r"PCSSettings\.flyby must be True or False, got 1"):
        PCSSettings(flyby=1)  # type: ignore[arg-type]


def test_the_descent_kernel_is_not_disk_cached() -> None:
    """It calls the env kernel's field_at from another file; numba's disk cache is keyed by the
    caller's file only and would keep an old field law after actuator_env/physics/kernel.py changed."""
    from actuator_env.physics.kernel import transition_serial
    from baselines.descent_kernel import descend_batch

    assert type(descend_batch._cache).__name__ == "NullCache"  # type: ignore[attr-defined]
    assert type(transition_serial._cache).__name__ == "FunctionCache"  # type: ignore[attr-defined]  # the env kernel: cached


def test_the_papers_method_refuses_a_goal_outside_its_triangles_feasible_region() -> None:
    """A hold goal the LP over all actuators holds but the goal's triangle's closed form does not
    (lambda_min(M) <= 1/4, DESIGN fact 2): pcs plans it, pcs-paper says why it cannot."""
    from baselines.amplitudes import feasible_region
    from training.comparison.suite import build_suite

    case = build_suite(1, tasks=["hold"], families=["random"])[0]
    tri = Triangulation.of(case.scenario)
    goal_t = int(tri.find(case.scenario.goal[None])[0])
    assert not feasible_region(tri.corners[goal_t], case.scenario.goal[None])[0]
    assert case.holdable
    assert plan(case.scenario)
    paper = plan(case.scenario, settings=PCSSettings.paper())
    assert not paper
    assert paper.failure == "final_squeeze"
    assert "closed-form squeeze of its triangle" in paper.reason


def test_the_replay_is_blind_and_holds_its_last_field() -> None:
    """PCSReplayPolicy: the same actions whatever the noise did (it never reads the position), and on
    the paper preset noise-free it reaches the goal and keeps its final squeeze there (hold task)."""
    from actuator_env.control.rollout import rollout
    from actuator_env.envs.single import ActuatorNetEnv
    from baselines.pcs import PCSReplayPolicy

    actions = []
    for seed in (1, 2):
        # Collisions do not end the episode, so both runs last the 80 steps whatever the noise does.
        env = ActuatorNetEnv(
            scenario="paper", noise=2.0, task="hold", observation="blind", terminate_on_collision=False
        )
        record = rollout(env, PCSReplayPolicy(), seed=seed, max_steps=80)
        actions.append(np.array([info["amplitudes"] for info in record.infos]))
    steps = min(len(a) for a in actions)
    assert steps > 40
    np.testing.assert_array_equal(actions[0][:steps], actions[1][:steps])
    quiet = ActuatorNetEnv(scenario="paper", noise=0.0, task="hold", observation="blind")
    policy = PCSReplayPolicy()
    record = rollout(quiet, policy, seed=0, max_steps=500)
    assert record.success
    assert policy.reason(0) == ""
    final = plan(paper_scenario()).steps[-1].amplitudes
    np.testing.assert_allclose(record.infos[-1]["amplitudes"], final, atol=1e-6)  # the last field (float32 actions)


def _pcs_rows(policy: PCSPolicy, cases: list[Any], noise: float) -> list[tuple[Any, ...]]:
    """Each row's episode as exactly as it can be compared: positions, amplitudes, ending, the
    policy's reason and events, for ``cases`` (one family and task) as the rows of one vector env."""
    from actuator_env.control.rollout import rollout_batch
    from actuator_env.envs.vector import ActuatorNetVectorEnv

    env = ActuatorNetVectorEnv(
        len(cases), scenario=cases[0].scenario, noise=cases[0].noise(noise), task=cases[0].task,
        max_obstacles=max(len(c.scenario.obstacles) for c in cases),
    )  # fmt: skip
    records = rollout_batch(
        env, policy, seed=[c.seed for c in cases], options={"scenarios": [c.scenario for c in cases]}
    )
    return [
        (r.positions.tobytes(), np.array([info["amplitudes"] for info in r.infos]).tobytes(), r.ending, r.steps,
         policy.reason(row), dict(policy.events(row)))
        for row, r in enumerate(records)
    ]  # fmt: skip


def test_the_plan_cache_gives_the_episodes_of_controllers_built_anew() -> None:
    """PCSPolicy's cache of plans (PCSController.planned) changes no episode: with it, every row's
    positions and amplitudes are bit-identical to a controller built anew for every episode, when the
    same layouts come back at another noise level and under the paper's settings (cache hits, kept
    apart by the settings), and within one batch (the paper preset's rows share one layout). The
    cases cover refusals, a start left by a searched push, a flyby and a conveyed final squeeze."""
    from baselines.pcs import controller as pcs_controller
    from training.comparison.suite import build_suite

    suite = build_suite(4, families=["paper", "paper-random"], split="dev")
    groups: dict[tuple[str, str], list[Any]] = {}
    for case in suite:
        groups.setdefault((case.family, case.task), []).append(case)
    pcs_controller._plan.cache_clear()
    kinds = set()
    for settings in (PCSSettings(), PCSSettings.paper()):
        for noise in (0.0, 2.0):
            for cases in groups.values():
                cached = PCSPolicy(settings=settings)
                assert _pcs_rows(cached, cases, noise) == _pcs_rows(
                    PCSPolicy(settings=settings, plan_cache=False), cases, noise
                )
                for controller in cached.controllers:
                    assert controller is not None
                    kinds |= {f"refused {controller.failure}"} if controller.reason else set()
                    kinds |= {"flyby"} if controller.flyby is not None else set()
                    kinds |= {"conveyed"} if len(controller.chain) > 1 else set()
    info = pcs_controller._plan.cache_info()
    assert info.misses == 2 * (2 + 8)  # per settings: the paper preset once per task, paper-random's 8 layouts
    assert info.hits + info.misses == 2 * 2 * len(suite)  # every episode's start went through the cache
    assert {"refused start_blocked", "refused final_squeeze", "flyby", "conveyed"} <= kinds


def test_a_fork_of_a_controller_goes_on_alone() -> None:
    """What an episode changes in a forked controller (its phase, its banned moves, its event counts)
    leaves the controller it was forked from as it was; the capture maps are shared."""
    scenario = paper_scenario()
    original = PCSController(scenario, DynamicsParams())
    fork = original.fork()
    position = scenario.start.copy()
    for _ in range(30):
        _, _, amplitudes = fork.act(position)
        position = fork.simulate(position, amplitudes).positions[0]
    fork.space.ban((0, 1))
    fork.events["replan"] += 1
    assert original._phase is None or original._phase.steps == 0
    assert fork._phase is not None
    assert fork._phase.steps > 0
    assert original.space.banned == frozenset()
    assert (0, 1) in fork.space.banned
    assert not original.events
    assert fork.space._maps is original.space._maps
    again = original.fork()
    assert (
        again.act(scenario.start)[2].tolist()
        == PCSController(scenario, DynamicsParams()).act(scenario.start)[2].tolist()
    )
