"""`pcs-paper` is the paper's Algorithm 1: the four closed-loop behaviours beyond it are named
settings, off in `PCSSettings.paper()`, each changing what the controller does when switched on;
what refuses the paper's method is counted by failure code."""

from __future__ import annotations

import collections
import functools
from typing import Any

import numpy as np
import pytest

from actuator_env import DynamicsParams, paper_scenario
from actuator_env.control.rollout import rollout
from actuator_env.envs.single import ActuatorNetEnv
from baselines.amplitudes import feasible_region
from baselines.pcs import PCSController, PCSPolicy, PCSSettings, plan
from baselines.pcs.settings import EXTENSIONS, reason_code, tagged_reason

NEW_SETTINGS = ("replan_on_deviation", "phase_timeouts", "push_cap", "deep_handover")
EXTRAS = ("replan", "timeout", "capped_push", "deep_handover")  # the events the paper's method never has
PAPER_PATH = (0, 4, 3, 2, 6)  # the paper preset's triangles from the start's to the goal's
OFF_PATH_TRIANGLE = 3  # on the path, but not in the corridor of the first push (0 -> 4)


def _controller(**overrides: object) -> PCSController:
    return PCSController(paper_scenario(), DynamicsParams(), PCSSettings.paper(**overrides))


def test_the_new_settings_are_extensions_off_in_the_paper_and_ablated_by_name() -> None:
    from training.agents.scripted import ABLATIONS, scripted_policy

    paper, default = PCSSettings.paper(), PCSSettings()
    for name in NEW_SETTINGS:
        assert name in EXTENSIONS
        assert getattr(default, name)
        assert not getattr(paper, name)
        policy = scripted_policy(f"pcs-without-{name}")
        assert f"pcs-without-{name}" in ABLATIONS
        assert isinstance(policy, PCSPolicy)
        assert not getattr(policy.settings, name)
        assert all(getattr(policy.settings, other) for other in EXTENSIONS if other != name)


def test_pcs_paper_plans_the_papers_four_cycles_at_full_amplitude_and_does_nothing_else() -> None:
    """Noise-free on the paper preset: push, cage, squeeze four times, then the final squeeze; every
    push one actuator at amplitude 1; no event beyond the plan. With the defaults the same preset has
    capped pushes and deep handovers (so the events are counted at all)."""
    result = plan(paper_scenario(), settings=PCSSettings.paper())
    assert result.reached, result.reason
    assert [s.kind for s in result.steps] == ["push", "cage", "squeeze"] * 4 + ["final"]
    assert result.triangles[-1] == PAPER_PATH[-1]
    for step in result.steps:
        if step.kind == "push":
            assert np.count_nonzero(step.amplitudes) == 1
            assert step.amplitudes.max() == 1.0
    assert dict(result.events) == {}
    default = plan(paper_scenario())
    assert default.events["capped_push"] > 0
    assert default.events["deep_handover"] > 0


def test_pcs_paper_in_closed_loop_never_replans_times_out_caps_or_hands_over_deep() -> None:
    """Paper preset at noise 1 and 2 (a few seeds): the paper's controller does none of the four
    things; the default controller on the same episodes re-plans when noise knocks the element off."""
    paper_events: collections.Counter[str] = collections.Counter()
    default_events: collections.Counter[str] = collections.Counter()
    for noise in (1.0, 2.0):
        for seed in range(3):
            for settings, events in ((PCSSettings.paper(), paper_events), (PCSSettings(), default_events)):
                env = ActuatorNetEnv(scenario="paper", noise=noise)
                policy = PCSPolicy(settings=settings)
                rollout(env, policy, seed=seed)
                events.update(policy.events(0))
    assert not any(paper_events[name] for name in EXTRAS), paper_events
    assert default_events["replan"] > 0
    assert default_events["capped_push"] > 0


def test_the_papers_push_hands_over_at_the_first_step_inside_the_capture_region() -> None:
    """Noise-free: every push -> cage switch of the paper's controller happens at the first position
    inside the cage's capture region; with deep_handover the pushes go on past it (and at the
    paper's full amplitude the third push then overshoots: the element leaves the workspace)."""
    for deep in (False, True):
        env = ActuatorNetEnv(scenario="paper", noise=0.0)
        policy = PCSPolicy(settings=PCSSettings.paper(deep_handover=deep))
        record = rollout(env, policy, seed=0)
        assert record.ending == ("exit" if deep else "success")
        controller = policy.controllers[0]
        assert controller is not None
        kinds = [kind for kind, _, _, _ in policy.traces[0]]
        triangles = [triangle for _, triangle, _, _ in policy.traces[0]]
        went_on = 0
        for i in range(1, len(kinds)):
            if kinds[i - 1] == "push":
                depth = controller.space.capture_depth(record.positions[i], triangles[i - 1])
                if kinds[i] == "push":
                    went_on += depth > 0.0  # the push went on although inside
                else:
                    assert depth > 0.0
        assert (went_on > 0) == deep
        assert (controller.events["deep_handover"] > 0) == deep


def test_push_cap_lowers_a_near_push_and_without_it_the_push_is_at_amplitude_one() -> None:
    dyn = DynamicsParams()
    for cap in (False, True):
        controller = _controller(push_cap=cap)
        actuator = 0
        x = controller.scenario.actuators[actuator] + np.array([20.0, 0.0])  # 20 units from the actuator
        r0, step = 20.0, controller.settings.push_step
        closed_form = ((r0 + step) ** 4 - r0**4) / (8.0 * dyn.strength * dyn.dt)
        assert closed_form < 1.0
        assert controller.space.push_field(actuator, x)[actuator] == pytest.approx(closed_form if cap else 1.0)
        # The smaller searched steps keep their own amplitude with or without the cap.
        assert controller.space.push_field(actuator, x, 0.5)[actuator] < closed_form
        # The paper preset's first push (by the vertex opposite the edge into triangle 4, near the start).
        kind, triangle, amplitudes = controller.act(controller.scenario.start)
        assert (kind, triangle) == ("push", PAPER_PATH[1])
        assert np.count_nonzero(amplitudes) == 1
        assert (amplitudes.max() < 1.0) == cap
        assert controller.events["capped_push"] == int(cap)


def test_on_the_paper_preset_the_cap_needs_the_deep_handover() -> None:
    """docs/pcs.md: a capped push creeps into triangle 4's capture region and its cage, begun on the
    region's edge, loses the element; with the deep handover too the capped pushes plan the preset."""
    capped = plan(paper_scenario(), settings=PCSSettings.paper(push_cap=True))
    assert capped.failure == "simulation"
    assert capped.events["off_path"] == 1
    both = plan(paper_scenario(), settings=PCSSettings.paper(push_cap=True, deep_handover=True))
    assert both.reached
    assert both.num_cycles == len(PAPER_PATH) - 1


@pytest.mark.parametrize("replan", [False, True])
def test_a_push_knocked_off_its_corridor_replans_only_with_replan_on_deviation(replan: bool) -> None:
    controller = _controller(replan_on_deviation=replan)
    scenario = controller.scenario
    kind, triangle, push = controller.act(scenario.start)
    assert (kind, triangle) == ("push", PAPER_PATH[1])
    away = controller.incenters[OFF_PATH_TRIANGLE]  # as if noise carried it two triangles on
    kind, triangle, amplitudes = controller.act(away)
    if replan:
        assert controller.events == {"replan": 1}
        assert controller.path[0] == OFF_PATH_TRIANGLE  # re-planned from where it is: on to the next push
        assert (kind, triangle) == ("push", PAPER_PATH[PAPER_PATH.index(OFF_PATH_TRIANGLE) + 1])
    else:
        assert controller.events == {"off_path": 1}
        assert (kind, triangle) == ("push", PAPER_PATH[1])
        np.testing.assert_array_equal(amplitudes, push)  # the paper's push goes on


def _inside_but_not_at_the_incenter(controller: PCSController, triangle: int) -> np.ndarray:
    """A point of ``triangle``'s capture region farther from its incenter than the cage tolerance."""
    centre = controller.incenters[triangle]
    corners = controller.triangulation.corners[triangle]
    for weight in np.linspace(0.6, 0.1, 11):
        point = centre + weight * (corners[0] - centre)
        far = np.linalg.norm(point - centre) > 2 * controller.space.cage_tolerance(triangle)
        if far and controller.space.capture_depth(point, triangle) > 0.0:
            return np.asarray(point)
    raise AssertionError("no captured point away from the incenter")


@pytest.mark.parametrize("replan", [False, True])
def test_a_cage_losing_the_element_replans_only_with_replan_on_deviation(replan: bool) -> None:
    controller = _controller(replan_on_deviation=replan)
    target = PAPER_PATH[1]
    controller.act(controller.scenario.start)
    kind, triangle, cage = controller.act(_inside_but_not_at_the_incenter(controller, target))
    assert kind in ("cage", "squeeze")
    assert triangle == target
    outside = controller.incenters[OFF_PATH_TRIANGLE]
    assert controller.space.capture_depth(outside, target) == 0.0
    kind, triangle, amplitudes = controller.act(outside)
    if replan:
        assert controller.events == {"replan": 1}
        assert controller.path[0] == OFF_PATH_TRIANGLE
    else:
        assert controller.events == {"off_path": 1}
        assert triangle == target
        np.testing.assert_array_equal(amplitudes, cage)  # the cage is held on


@pytest.mark.parametrize("timeouts", [False, True])
def test_a_cage_outlasting_max_phase_steps_times_out_only_with_phase_timeouts(timeouts: bool) -> None:
    limit = 5
    controller = _controller(phase_timeouts=timeouts, max_phase_steps=limit)
    target = PAPER_PATH[1]
    controller.act(controller.scenario.start)
    stuck = _inside_but_not_at_the_incenter(controller, target)  # as if the element never moved
    kinds = {controller.act(stuck)[0] for _ in range(3 * limit)}
    assert kinds <= {"cage", "squeeze"}
    assert controller.events["timeout"] == (2 if timeouts else 0)  # a fresh cage after each time-out


def test_a_refusal_note_leads_with_its_failure_code() -> None:
    assert tagged_reason("no_path", "no way") == "[no_path] no way"
    assert tagged_reason("", "") == ""
    assert reason_code("[final_squeeze] infeasible final squeeze: ...") == "final_squeeze"
    assert reason_code("[teleport] nowhere") is None
    assert reason_code("a reason without a code") is None


def _scripted(name: str, env: Any) -> Any:
    from training.agents.scripted import scripted_policy

    return scripted_policy(name)


def test_failure_counts_give_each_policys_refusals_by_code_and_its_endings() -> None:
    """Random layouts' reach cases run by pcs-paper and pcs: every refused episode is counted by the
    code its controller gives, every other by its ending."""
    from training.comparison.evaluation import run_cases
    from training.comparison.failures import ENDINGS, failure_counts, failure_table, outcome
    from training.comparison.suite import build_suite

    cases = build_suite(6, tasks=["reach"], families=["random"])
    episodes = [
        episode
        for name in ("pcs-paper", "pcs")
        for episode in run_cases(name, functools.partial(_scripted, name), cases, 0.0)
    ]
    counts = failure_counts(episodes)
    assert list(counts) == ["pcs-paper", "pcs"]
    expected: dict[str, collections.Counter[str]] = {"pcs-paper": collections.Counter(), "pcs": collections.Counter()}
    for episode, case in zip(episodes, cases + cases, strict=True):
        settings = PCSSettings.paper() if episode.policy == "pcs-paper" else PCSSettings()
        code = PCSController(case.scenario, DynamicsParams(), settings, flyby_tolerance=1.0).failure
        assert outcome(episode) == code if code else outcome(episode) in ENDINGS
        expected[episode.policy][code or outcome(episode)] += 1
    assert counts == expected
    assert sum(counts["pcs-paper"].values()) == len(cases)
    assert counts["pcs-paper"]["final_squeeze"] > 0  # what limits the paper's method here
    table = failure_table(counts)
    assert "| pcs-paper | 6 |" in table
    assert "final_squeeze" in table.splitlines()[0]


def test_paper_refusals_place_every_goal_and_plan_only_feasible_ones() -> None:
    """The counts without episodes: every layout's goal in one place, the feasible ones exactly those
    in a free triangle's closed-form feasible region (checked with feasible_region), and the paper's
    method plans no goal outside it."""
    from training.comparison.failures import FAILURE_SEED, GOAL_PLACES, PLANNED, paper_refusals
    from training.comparison.suite import family_generator

    layouts = 40
    refusals, places = paper_refusals("random", "reach", layouts)
    assert sum(refusals.values()) == layouts
    assert sum(places[p] for p in GOAL_PLACES) == layouts
    generator = family_generator("random", "reach")
    feasible = 0
    for k in range(layouts):
        scenario = generator(np.random.default_rng(FAILURE_SEED + k))
        controller = PCSController(scenario, DynamicsParams(), PCSSettings.paper())
        tri = controller.triangulation
        goal_t = int(tri.find(scenario.goal[None])[0])
        free = goal_t >= 0 and not tri.blocked[goal_t]
        feasible += bool(free and feasible_region(tri.corners[goal_t], scenario.goal[None])[0])
    assert places["feasible"] == feasible
    assert 0 < refusals[PLANNED] <= feasible
    assert refusals["final_squeeze"] == places["infeasible"]
