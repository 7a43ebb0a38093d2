"""The observation declared once: the blocks' slices hold what the declaration names, and every table
of the docs (and every generated page) is what the declarations generate now."""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import actuator_env  # noqa: F401
from actuator_env.envs import reference
from actuator_env.envs.goal import ActuatorNetGoalEnv
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step import observation_tables
from actuator_env.step.observation import BLIND_ELAPSED_STEPS, ObservationLayout, normalize

# Bounds (0, 0)-(100, 100) (the default); 3 actuators, one 5-vertex obstacle, goal in sight.
SCENARIO = Scenario(
    actuators=np.array([[10.0, 50.0], [40.0, 90.0], [90.0, 10.0]]),
    start=np.array([20.0, 30.0]),
    goal=np.array([35.0, 30.0]),
    obstacles=(np.array([[60.0, 40.0], [80.0, 40.0], [85.0, 55.0], [70.0, 70.0], [60.0, 60.0]]),),
)


def test_the_vector_blocks_hold_what_they_are_declared_to_hold() -> None:
    env = ActuatorNetEnv(scenario=SCENARIO, max_obstacles=2, max_obstacle_vertices=6, noise=0.0)
    obs, _ = env.reset(seed=0)
    at = env.params.layout.slices
    assert list(at) == ["position", "goal", "waypoint", "actuators", "obstacles", "obstacle_mask"]
    assert at["obstacle_mask"].stop == obs.shape[0] == 6 + 2 * 3 + 2 * 2 * 6 + 2
    bounds = np.array(SCENARIO.bounds)
    np.testing.assert_allclose(obs[at["position"]], normalize(SCENARIO.start, bounds), atol=1e-7)
    np.testing.assert_allclose(obs[at["goal"]], normalize(SCENARIO.goal, bounds), atol=1e-7)
    np.testing.assert_allclose(obs[at["waypoint"]], obs[at["goal"]])  # in sight: the goal itself
    np.testing.assert_allclose(obs[at["actuators"]], ((SCENARIO.actuators - SCENARIO.start) / 100.0).ravel(), atol=1e-7)
    vertices = obs[at["obstacles"]].reshape(2, 6, 2)
    np.testing.assert_allclose(vertices[0, :5], normalize(SCENARIO.obstacles[0], bounds), atol=1e-7)
    np.testing.assert_allclose(vertices[0, 5], vertices[0, 4])  # a short polygon repeats its last vertex
    assert not vertices[1].any()  # the empty slot
    np.testing.assert_array_equal(obs[at["obstacle_mask"]], [1.0, 0.0])


def test_the_goal_env_observation_is_the_vector_without_goal_and_waypoint() -> None:
    env = gym.make("ActuatorNetGoal-v0", scenario=SCENARIO, noise=0.0)
    obs, _ = env.reset(seed=0)
    goal_env = env.unwrapped
    assert isinstance(goal_env, ActuatorNetGoalEnv)
    layout = goal_env.params.layout
    assert "goal" not in layout.slices
    assert "waypoint" not in layout.slices
    assert obs["observation"].shape == (layout.size,) == (ObservationLayout(3, 1, 5).size - 4,)
    np.testing.assert_allclose(obs["observation"][layout.slices["position"]], obs["achieved_goal"], atol=1e-7)


def test_the_blind_blocks_hold_what_they_are_declared_to_hold_and_elapsed_comes_last() -> None:
    env = ActuatorNetEnv(scenario=SCENARIO, observation="blind", noise=1.0)
    env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(np.full(3, -1.0, dtype=np.float32))  # amplitudes 0: the element drifts
    at = env.params.layout.slices
    assert list(at) == ["start", "goal", "actuators", "obstacles", "obstacle_mask", "elapsed"]
    bounds = np.array(SCENARIO.bounds)
    np.testing.assert_allclose(obs[at["start"]], normalize(SCENARIO.start, bounds), atol=1e-7)
    np.testing.assert_allclose(obs[at["actuators"]], normalize(SCENARIO.actuators, bounds).ravel(), atol=1e-7)
    np.testing.assert_allclose(obs[at["elapsed"]], [2.0 * 3 / BLIND_ELAPSED_STEPS - 1.0], atol=1e-7)
    assert env.params.layout.static_size == at["elapsed"].start  # the static block is all but the last entry


def test_the_set_kind_has_no_blocks() -> None:
    with pytest.raises(TypeError, match="SET_COLUMNS"):
        ObservationLayout(3, 0, 3, kind="set").slices  # noqa: B018


def test_every_generated_table_is_current() -> None:
    assert reference.stale_files() == [], f"run: {reference.COMMAND}"


def test_a_stale_table_is_found_and_rewritten(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name in (*reference.TARGETS, *reference.PAGES):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(reference.ROOT / name, tmp_path / name)
    card = tmp_path / "docs/environment.md"
    card.write_text(card.read_text().replace("| 9 | 0 |", "| 9 | zero |"))  # a hand edit of a generated row
    (tmp_path / "docs/envs/hold.md").unlink()  # a page not yet written
    assert reference.main(["--check", "--root", str(tmp_path)]) == 1
    assert capsys.readouterr().out.splitlines() == ["docs/environment.md: stale", "docs/envs/hold.md: stale"]
    assert reference.main(["--root", str(tmp_path)]) == 0
    assert card.read_text() == (reference.ROOT / "docs/environment.md").read_text()
    assert (tmp_path / "docs/envs/hold.md").read_text() == (reference.ROOT / "docs/envs/hold.md").read_text()
    with pytest.raises(KeyError, match="no generated table 'rewards'"):
        observation_tables.table("rewards")
