"""The sampling model-predictive planner (baselines.mpc): its rules, its boundary, its errors."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from actuator_env import Scenario
from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.control.lookahead import FAILED, OPEN, SUCCESS, LookaheadResult
from actuator_env.control.rollout import rollout
from actuator_env.errors import ConfigError
from actuator_env.step.actions import amplitudes_of, to_actions
from baselines.mpc import MPCPolicy, MPCSettings, choose, score
from baselines.pcs import PCSPolicy
from training.agents.scripted import scripted_policy

GOAL = np.array([50.0, 50.0])
SQUARE = GOAL + 6.0 * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
NONE = MPCSettings(engage_radius=1e-9, shield_draws=0, take_refused=False)  # no look-ahead anywhere: the base alone


class Constant(ScriptedPolicy):
    """The same field every step."""

    def __init__(self, field: np.ndarray) -> None:
        super().__init__()
        self.field = field

    def amplitudes(self, view: EnvView, row: int) -> np.ndarray:
        return self.field


def _track(policy_factory, scenario: object = "paper", task: str = "hold", noise: float = 2.0, seed: int = 5):  # type: ignore[no-untyped-def]
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=noise, task=task)
    record = rollout(env, policy_factory(env), seed)
    env.close()
    return record


def test_without_a_look_ahead_the_planner_is_its_base_exactly() -> None:
    base = _track(lambda env: PCSPolicy())
    planner = _track(lambda env: MPCPolicy(settings=NONE))
    assert planner.steps == base.steps
    assert planner.positions.tolist() == base.positions.tolist()


def test_the_planner_is_deterministic_under_its_seed() -> None:
    first = _track(lambda env: MPCPolicy(settings=MPCSettings(seed=3)), task="reach", noise=2.0, seed=11)
    second = _track(lambda env: MPCPolicy(settings=MPCSettings(seed=3)), task="reach", noise=2.0, seed=11)
    assert first.positions.tolist() == second.positions.tolist()


def test_the_shield_weakens_a_push_that_would_leave_the_workspace() -> None:
    near_edge = Scenario(actuators=SQUARE, start=np.array([50.0, 2.0]), goal=GOAL)
    push = np.array([1.0, 1.0, 0.0, 0.0])  # the two upper actuators: the element is pushed down, out
    env = gym.make("ActuatorNet-v0", scenario=near_edge, noise=1.0, task="reach")
    env.reset(seed=0)
    planner = MPCPolicy(base=Constant(push), settings=MPCSettings(shield_draws=8, shield_horizon=4, shield_reach=True))
    view = env.unwrapped.policy_view()  # type: ignore[attr-defined]
    observation = np.zeros(1)  # the constant base reads none
    chosen = amplitudes_of(planner.act(observation, view)[0], "repulsive")
    scales = [s for s in MPCSettings().shield_scales if np.allclose(chosen, s * push, atol=1e-6)]
    assert scales  # a scaled copy of the push, not the push itself
    assert planner.statistics(0) == (1, 1)
    far = MPCPolicy(base=Constant(push * 1e-3), settings=MPCSettings(shield_reach=True))  # too weak to leave: kept
    assert np.array_equal(far.act(observation, view)[0], to_actions(push * 1e-3, "repulsive"))
    assert far.statistics(0) == (0, 0)


class OnTheWay(Constant):
    """A constant field from a staged base that is never in its final phase (PCS on its way)."""

    def final_phase(self, row: int = 0) -> bool:
        return False


class Refusing(OnTheWay):
    """A base that refuses its episodes (as PCS does without a plan): every actuator off."""

    def reason(self, row: int = 0) -> str:
        return "[no_path] no obstacle-free path"


def _near_edge_view(task: str, start: tuple[float, float] = (50.0, 2.0)) -> EnvView:
    scenario = Scenario(actuators=SQUARE, start=np.array(start), goal=GOAL)
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=1.0, task=task)
    env.reset(seed=0)
    return env.unwrapped.policy_view()  # type: ignore[attr-defined,no-any-return]


def test_the_shield_runs_in_the_reach_task_only_when_asked() -> None:
    push = np.array([1.0, 1.0, 0.0, 0.0])  # pushed down, out of the workspace
    observation = np.zeros(1)
    for task, settings, shielded in [
        ("reach", MPCSettings(), MPCSettings().shield_reach),
        ("reach", MPCSettings(shield_reach=True), True),
        ("hold", MPCSettings(shield_reach=False), True),
    ]:
        planner = MPCPolicy(base=Constant(push), settings=settings)
        planner.act(observation, _near_edge_view(task))
        assert planner.statistics(0) == ((1, 1) if shielded else (0, 0)), (task, settings)


def test_the_hull_shield_weakens_a_push_that_would_leave_the_actuators_hull() -> None:
    # Inside the square of actuators, 1 unit from its lower edge (y = 44), far from the workspace's.
    push = np.array([1.0, 1.0, 0.0, 0.0])  # down, out of the hull: no exit, no collision
    view = _near_edge_view("hold", start=(50.0, 45.0))
    observation = np.zeros(1)
    plain = MPCPolicy(base=OnTheWay(push), settings=MPCSettings())
    assert np.array_equal(plain.act(observation, view)[0], to_actions(push, "repulsive"))
    hull = MPCPolicy(base=OnTheWay(push), settings=MPCSettings(shield_hull=True))
    chosen = amplitudes_of(hull.act(observation, view)[0], "repulsive")
    assert hull.statistics(0) == (1, 1)
    assert any(np.allclose(chosen, s * push, atol=1e-6) for s in MPCSettings().shield_scales)


def test_an_idle_base_hands_over_to_the_goal_phase_after_idle_after_steps() -> None:
    view = _near_edge_view("reach", start=(50.0, 40.0))  # 10 units from the goal, the base idle
    observation = np.zeros(1)
    idle = MPCSettings(shield_draws=0, idle_radius=20.0, idle_after=2)
    planner = MPCPolicy(base=Constant(np.zeros(4)), settings=idle)
    decisions = []
    for _ in range(4):
        planner.act(observation, view)
        decisions.append(planner.statistics(0)[0])
        view = dataclasses.replace(view, episode_starts=np.zeros(1, dtype=bool))  # the same episode goes on
    assert decisions == [0, 0, 1, 2]  # idle for more than 2 steps in a row: a goal-phase decision
    near = MPCPolicy(base=Constant(np.zeros(4)), settings=MPCSettings(shield_draws=0, idle_radius=5.0))
    near.act(observation, view)
    assert near.statistics(0) == (0, 0)  # beyond idle_radius: the base


def test_an_episode_the_base_refuses_is_taken_by_the_goal_phase() -> None:
    view = _near_edge_view("reach", start=(46.0, 46.0))  # on the diagonal from the lower left actuator
    observation = np.zeros(1)
    taken = MPCPolicy(base=Refusing(np.zeros(4)), settings=MPCSettings(take_refused=True))
    chosen = amplitudes_of(taken.act(observation, view)[0], "repulsive")
    assert taken.statistics(0) == (1, 1)
    assert np.flatnonzero(chosen).tolist() == [2]  # the lower left actuator alone: pushed towards the goal
    assert taken.reason(0) == ""  # the planner guides it: no refusal to report
    left = MPCPolicy(base=Refusing(np.zeros(4)), settings=MPCSettings(take_refused=False, shield_draws=0))
    assert np.array_equal(left.act(observation, view)[0], to_actions(np.zeros(4), "repulsive"))
    assert left.statistics(0) == (0, 0)
    assert left.reason(0) == "[no_path] no obstacle-free path"


def test_choose_leaves_the_base_only_for_an_advantage_the_draws_support() -> None:
    base = np.array([0.5, 0.4, 0.6, 0.5])
    scores = np.stack([base, base + 0.2, base + np.array([1.0, -0.4, 1.0, -0.4])])
    assert choose(scores, 0.0) == 2  # the largest mean
    assert choose(scores, 1.0) == 1  # the largest lower bound: the steady advantage
    assert choose(np.stack([base, base]), 0.0) == 0  # no advantage: the base
    assert choose(np.stack([base, base - 0.1]), 0.0) == 0


def test_score_is_the_tasks_own() -> None:
    settings = MPCSettings(open_weight=0.5, earliness=0.1)
    result = LookaheadResult(
        outcome=np.array([[SUCCESS, FAILED, OPEN]], dtype=np.int8),
        steps=np.array([[5, 2, 10]]),
        held=np.array([[40, 0, 9]]),
        positions=np.array([[[50.0, 50.0], [0.0, 0.0], [50.0, 51.0]]]),
    )
    hold = score(result, 40, 1.0, GOAL, settings)[0]
    assert hold[0] == pytest.approx(1.0 - 0.1 * 5 / 10)
    assert hold[1] == 0.0
    assert hold[2] == pytest.approx(0.5 * (9 + 1.0 / 2.0) / 41)  # the run and closeness 1 / (1 + 1)
    reach = score(result, 1, 1.0, GOAL, settings)[0]
    assert reach[2] == pytest.approx(0.5 * 1.0 / 2.0)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("draws", 1, "mpc.draws"),
        ("horizon_hold", 0, "mpc.horizon_hold"),
        ("push_levels", (0.5, 1.5), r"mpc.push_levels must lie in \[0, 1\]"),
        ("shield_scales", "0.5", "mpc.shield_scales must be a tuple"),
        ("open_weight", 1.0, "mpc.open_weight must be < 1"),
        ("engage_radius", -1.0, "mpc.engage_radius"),
        ("final_only", "yes", "mpc.final_only must be a bool"),
        ("shield_reach", 1, "mpc.shield_reach must be a bool, got 1"),
        ("shield_hull", "no", "mpc.shield_hull must be a bool, got 'no'"),
        ("hull_margin", -0.5, "mpc.hull_margin must be >= 0, got -0.5"),
        ("idle_radius", -1.0, "mpc.idle_radius must be >= 0, got -1.0"),
        ("idle_after", 1.5, "mpc.idle_after"),
        ("take_refused", None, "mpc.take_refused must be a bool, got None"),
        ("shield_pushes", 0, "mpc.shield_pushes must be a bool, got 0"),
    ],
)
def test_impossible_settings_are_refused_by_name(field: str, value: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        MPCSettings(**{field: value})  # type: ignore[arg-type]


def test_the_planner_is_known_by_name() -> None:
    policy = scripted_policy("mpc")
    assert isinstance(policy, MPCPolicy)
    assert isinstance(policy.base, PCSPolicy)


def test_the_noise_figure_reads_the_roadmaps_cells_and_refuses_a_missing_row(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from training.comparison.noise_figure import ROOT, markdown_pooled

    page = tmp_path / "page.md"
    page.write_text(
        "Reach:\n\n| policy | a, noise 0 | b, noise 0 | a, noise 2 |\n|---|---|---|---|\n"
        "| roadmap | 100% [93%–100%] | 50% [1%–2%] | 20% [1%–2%] |\n\nHold:\n\n| policy | a, noise 0 |\n|---|---|\n"
        "| roadmap | 10% [1%–2%] |\n",
        encoding="utf-8",
    )
    assert markdown_pooled(page, "roadmap") == {"reach": [(0.0, 0.75), (2.0, 0.2)], "hold": [(0.0, 0.1)]}
    with pytest.raises(ConfigError, match="no row 'pcs'"):
        markdown_pooled(page, "pcs")
    published = markdown_pooled(ROOT / "docs" / "roadmap.md", "roadmap")  # the page the figure reads
    assert [level for level, _ in published["hold"]] == [0.0, 1.0, 2.0]


def test_the_tuning_runs_compare_on_the_dev_split_and_check_every_variant_first(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from training.comparison.variants import main

    lines = main(["--task", "reach", "--noise", "0", "--cases", "1", "--jobs", "1",
                  "--variant", "none", '{"shield_draws": 0, "engage_radius": 1e-9}'])  # fmt: skip
    assert lines[0].startswith("pcs: ")
    assert lines[1].startswith("none: ")
    assert "+0.0 points (better on 0, worse on 0)" in lines[1]
    with pytest.raises(ConfigError, match=r"--variant bad: unknown key\(s\) \['horizon'\]"):
        main(["--cases", "1", "--variant", "bad", '{"horizon": 3}'])
    with pytest.raises(SystemExit):
        main(["--cases", "1", "--variant", "x", "not json"])
    assert "--variant: not JSON" in capsys.readouterr().err
