"""Scenario validation, JSON files and the generators."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from actuator_env import RandomScenarioGenerator, Scenario, ScenarioError, paper_scenario
from actuator_env.errors import ConfigError
from actuator_env.physics.geometry import points_in_any_polygon, points_in_polygon
from actuator_env.physics.kernel import first_hits_batch
from actuator_env.scenarios.generators import PRESETS, resolve_scenario
from actuator_env.scenarios.path_distance import PathDistance

VALID: dict[str, Any] = {
    "actuators": [[10.0, 10.0], [90.0, 10.0], [50.0, 90.0]],
    "obstacles": [[[40.0, 30.0], [60.0, 30.0], [60.0, 40.0], [40.0, 40.0]]],
    "start": [20.0, 15.0],
    "goal": [50.0, 70.0],
}


def with_(**changes: Any) -> dict[str, Any]:
    data = dict(VALID)
    data.update(changes)
    return data


def test_valid_scenario_is_frozen_and_read_only() -> None:
    scenario = Scenario.from_dict(VALID)
    assert scenario.bounds == (0.0, 0.0, 100.0, 100.0)
    assert scenario.num_actuators == 3
    with pytest.raises(AttributeError):
        scenario.start = np.zeros(2)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        scenario.actuators[0, 0] = 5.0


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (with_(actuators=[[10, 10], [90, 10]]), "actuators must hold at least 3 positions, got 2"),
        (
            with_(actuators=[[10, 10], [90, 10], [10, 10]]),
            r"actuators\[0\] and actuators\[2\] coincide at \[10.0, 10.0\]",
        ),
        (with_(actuators=[[10, 10], [20, 20], [30, 30]]), "actuators are all collinear"),
        (with_(actuators=[[10, 10], [90, 10], [50, float("nan")]]), r"actuators\[2, 1\] must be finite, got nan"),
        (with_(actuators=[[10, 10], [90, 10], [50, float("inf")]]), r"actuators\[2, 1\] must be finite, got inf"),
        (with_(actuators=[[10, 10], [90, 10], [50, 190]]), r"actuators\[2\] \[50.0, 190.0\] lies outside bounds"),
        (
            with_(actuators=[[10, 10, 3], [90, 10, 3], [50, 90, 3]]),
            r"actuators must have shape \(m, 2\), got shape \(3, 3\)",
        ),
        (with_(actuators=[["a", 10], [90, 10], [50, 90]]), "actuators must be numbers of shape"),
        (with_(start=[20.0]), r"start must have shape \(2\), got shape \(1,\)"),
        (with_(start=[50.0, 35.0]), r"start \[50.0, 35.0\] lies inside obstacles\[0\]"),
        (with_(goal=[50.0, 35.0]), r"goal \[50.0, 35.0\] lies inside obstacles\[0\]"),
        (with_(goal=[150.0, 35.0]), r"goal \[150.0, 35.0\] lies outside bounds"),
        (with_(obstacles=[[[40, 30], [60, 30]]]), r"obstacles\[0\] must have at least 3 vertices, got 2"),
        (with_(obstacles=[[[40, 30], [60, 30], [80, 30]]]), r"obstacles\[0\] is degenerate \(zero area\)"),
        (
            with_(obstacles=[[[40, 30], [60, 40], [60, 30], [40, 40]]]),
            r"obstacles\[0\] is not a simple polygon: edge 0 crosses edge 2",
        ),
        (
            with_(obstacles=[[[40, 30], [60, 30], [60, 140]]]),
            r"obstacles\[0\]\[2\] \[60.0, 140.0\] lies outside bounds",
        ),
        (with_(obstacles="square"), "obstacles must be a list of polygons, got str"),
        (with_(bounds=[0, 0, -1, 100]), "bounds must satisfy xmin < xmax and ymin < ymax"),
        (with_(name=5), "name must be a string, got 5"),
        (with_(colour="red"), r"unknown key\(s\) \['colour'\]"),
        ({"actuators": VALID["actuators"], "start": [1, 1]}, r"missing required key\(s\) \['goal'\]"),
    ],
)
def test_each_invalid_field_is_named(data: dict[str, Any], message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        Scenario.from_dict(data)


def test_absurd_sizes_are_refused() -> None:
    too_many = np.random.default_rng(0).uniform(0, 100, size=(100_001, 2)).tolist()
    with pytest.raises(ScenarioError, match="actuators holds 100001 positions, more than the limit 100000"):
        Scenario.from_dict(with_(actuators=too_many))


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_json_round_trip_of_every_preset(preset: str, tmp_path: Path) -> None:
    scenario = resolve_scenario(preset)(np.random.default_rng(7))
    path = tmp_path / f"{preset}.json"
    scenario.to_json(path)
    loaded = Scenario.from_json(path)
    assert loaded == scenario
    np.testing.assert_array_equal(loaded.actuators, scenario.actuators)
    for a, b in zip(loaded.obstacles, scenario.obstacles, strict=True):
        np.testing.assert_array_equal(a, b)


def test_malformed_json_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{"actuators": [[1, 2], ', encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"scenario file '.*broken\.json' is not valid JSON: .* line 1"):
        Scenario.from_json(path)


def test_invalid_scenario_file_names_the_file_and_field(tmp_path: Path) -> None:
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(with_(start=[1.0, "x"])), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"scenario file '.*nan\.json': start must be numbers"):
        Scenario.from_json(path)
    path.write_text("[1, 2, 3]", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"nan\.json': expected a JSON object, got list"):
        Scenario.from_json(path)


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"scenario file '.*nowhere\.json' cannot be read"):
        Scenario.from_json(tmp_path / "nowhere.json")


def test_unknown_preset_is_named() -> None:
    with pytest.raises(
        ScenarioError,
        match=r"scenario 'papr' is neither a preset \['hull-10', 'large', 'paper', 'paper-random', 'random', "
        r"'random-12'\] nor a JSON file",
    ):
        resolve_scenario("papr")


def test_paper_preset_matches_its_description() -> None:
    scenario = paper_scenario()
    assert scenario.num_actuators == 8
    assert len(scenario.obstacles) == 1
    assert scenario.start[0] < 50 < scenario.start[1]  # top left
    assert scenario.goal[1] < 50 < scenario.goal[0]  # bottom right
    # The obstacle sits on the straight line from start to goal, so the path must go around it.
    straight = np.linalg.norm(scenario.goal - scenario.start)
    assert PathDistance(scenario)(scenario.start[None])[0] > straight + 1.0


def test_random_generator_is_reproducible_and_valid() -> None:
    generator = RandomScenarioGenerator(num_actuators=8, num_obstacles=2)
    first = [generator(np.random.default_rng(s)) for s in range(20)]
    again = [generator(np.random.default_rng(s)) for s in range(20)]
    assert first == again
    assert len({hash(s) for s in first}) == 20
    for scenario in first:
        assert scenario.num_actuators == 8
        assert len(scenario.obstacles) == 2
        gaps = np.linalg.norm(scenario.actuators[:, None] - scenario.actuators[None], axis=2)
        assert gaps[~np.eye(8, dtype=bool)].min() >= generator.min_spacing
        ends = np.stack([scenario.start, scenario.goal])
        assert not points_in_any_polygon(ends, scenario.obstacles).any()
        assert np.isfinite(PathDistance(scenario)(scenario.start[None])[0])


def test_impossible_generator_configuration_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"100 actuators with min_spacing 30\.0 do not fit"):
        RandomScenarioGenerator(num_actuators=100, min_spacing=30.0)


@pytest.mark.parametrize("point", [(30.0, 44.0), (62.0, 44.0), (40.0, 38.0), (40.0, 50.0), (30.0, 38.0)],
                         ids=["left", "right", "bottom", "top", "corner"])  # fmt: skip
def test_obstacles_are_closed_every_edge_counts_as_inside(point: tuple[float, float]) -> None:
    obstacle = paper_scenario().obstacles[0]  # the rectangle [30, 62] x [38, 50]
    assert points_in_polygon(np.array([point]), obstacle)[0]
    assert not points_in_polygon(np.array([[point[0] - 1e-6 if point[0] == 30.0 else point[0], 37.9]]), obstacle)[0]
    with pytest.raises(ScenarioError, match=r"inside obstacles\[0\] \(or on its boundary\)"):
        paper_scenario().replace(start=np.array(point))


def test_every_suite_family_is_an_environment_preset() -> None:
    """One table of families: the suite's generators are the env presets (for the reach task, any
    goal), so `gymnasium.make(..., scenario="large")` trains where the comparison evaluates."""
    import gymnasium as gym

    from actuator_env.scenarios.generators import PRESETS, family
    from training.comparison.suite import FAMILIES, family_generator

    assert set(FAMILIES) - {"paper-cone"} == set(PRESETS)  # paper-cone is the paper preset, another noise
    for name in PRESETS:
        suite = family_generator(name, "reach")(np.random.default_rng(3))
        preset = PRESETS[name]()(np.random.default_rng(3))
        np.testing.assert_array_equal(suite.actuators, preset.actuators)
        np.testing.assert_array_equal(suite.goal, family(name)(np.random.default_rng(3)).goal)
    env = gym.make("ActuatorNet-v0", scenario="large")
    env.reset(seed=0)
    assert env.unwrapped.scenario.num_actuators == 20  # type: ignore[attr-defined]
    with pytest.raises(ScenarioError, match="unknown scenario family 'huge'"):
        family("huge")


def test_an_actuator_inside_an_obstacle_is_refused() -> None:
    square = np.array([[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]])
    start, goal = np.array([20.0, 80.0]), np.array([80.0, 80.0])
    with pytest.raises(ScenarioError, match=r"actuators\[2\] \[50.0, 50.0\] lies inside obstacles\[0\]"):
        Scenario(actuators=np.array([[10.0, 10], [90, 10], [50, 50]]), obstacles=(square,), start=start, goal=goal)
    with pytest.raises(ScenarioError, match=r"actuators\[2\] \[40.0, 50.0\] lies inside obstacles\[0\]"):  # its edge
        Scenario(actuators=np.array([[10.0, 10], [90, 10], [40, 50]]), obstacles=(square,), start=start, goal=goal)


@pytest.mark.parametrize("name", ["start", "goal"])
def test_a_start_or_goal_on_an_actuator_rim_is_refused(name: str) -> None:
    import gymnasium as gym

    scenario = paper_scenario()
    rim = scenario.actuators[0] + np.array([1.0, 0.0])  # exactly the default actuator_radius away
    with pytest.raises(ScenarioError, match=rf"{name} \[.*\] lies within dynamics.actuator_radius=1.0"):
        gym.make("ActuatorNet-v0", scenario=scenario.replace(**{name: rim}), noise=0.0)
    outside = scenario.actuators[0] + np.array([1.0 + 1e-6, 0.0])
    env = gym.make("ActuatorNet-v0", scenario=scenario.replace(**{name: outside}), noise=0.0)
    env.reset(seed=0)
    if name == "start":  # the closed disk is the kernel's too: all off, the element stays outside it
        _, _, terminated, _, info = env.step(np.full(8, -1.0, dtype=np.float32))
        assert not info["hit_actuator"]
        assert not terminated


def test_json_round_trips_from_the_text_and_from_a_file(tmp_path: Path) -> None:
    scenario = paper_scenario()
    assert Scenario.from_json(scenario.to_json()) == scenario
    path = tmp_path / "paper.json"
    scenario.to_json(path)
    assert Scenario.from_json(path) == scenario
    assert Scenario.from_json(str(path)) == scenario
    with pytest.raises(ScenarioError, match=r"^scenario JSON text is not valid JSON"):
        Scenario.from_json('{"actuators": ')


def test_the_path_query_answers_as_the_nodes_visited_in_index_order() -> None:
    """The compiled query against the plain loop: over the nodes in index order, the first with the
    least total (straight length plus the node's graph distance) whose segment meets no obstacle edge."""
    generator = RandomScenarioGenerator(num_actuators=8, num_obstacles=3)
    rng = np.random.default_rng(7)
    hidden = 0
    for seed in range(6):
        scenario = generator(np.random.default_rng(seed))
        paths = PathDistance(scenario)
        points = rng.uniform(0.0, 100.0, size=(400, 2))
        distances, waypoints = paths.distance_and_waypoint(points)
        starts, ends = paths.edges
        for point, distance, waypoint in zip(points, distances, waypoints, strict=True):
            expected, node = np.inf, -1
            for v, (corner, rest) in enumerate(zip(paths.nodes, paths.node_to_goal, strict=True)):
                total = float(np.sqrt((corner[0] - point[0]) ** 2 + (corner[1] - point[1]) ** 2)) + rest
                if not rest < np.inf or total >= expected:
                    continue
                if np.isfinite(first_hits_batch(point[None], corner[None], starts[None], ends[None],
                                                np.ones((1, starts.shape[0]), dtype=bool))[0]):  # fmt: skip
                    continue
                expected, node = total, v
            assert distance == expected
            np.testing.assert_array_equal(waypoint, paths.nodes[node] if node >= 0 else scenario.goal)
            hidden += node != paths.nodes.shape[0] - 1
    assert hidden > 100  # not vacuous: many points see a corner first, not the goal


def test_the_hull_of_a_sampled_layout_is_searched_with_one_blas_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    """scipy's first find_simplex factorizes per triangle; OpenBLAS threads waiting on each other made
    that 20-600x slower on busy cores, so sampling holds BLAS to one thread there, and only there."""
    from scipy.spatial import Delaunay
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads() -> set[int]:
        return {int(lib["num_threads"]) for lib in threadpool_info() if lib["user_api"] == "blas"}

    seen: list[set[int]] = []
    find = Delaunay.find_simplex

    def recording(self: Any, *args: Any, **kwargs: Any) -> Any:
        seen.append(blas_threads())
        return find(self, *args, **kwargs)

    monkeypatch.setattr(Delaunay, "find_simplex", recording)
    with threadpool_limits(2, user_api="blas"):  # two outside, whatever the machine's default
        RandomScenarioGenerator(num_actuators=8, num_obstacles=1, min_goal_rate=0.02)(np.random.default_rng(0))
        assert blas_threads() == {2}  # restored after the block
    assert seen
    assert all(threads == {1} for threads in seen)


def test_a_family_mixture_draws_each_episode_from_one_of_its_families() -> None:
    """ "random+paper-random": every episode a random layout or the paper's layout with random
    endpoints, both families among 40 reset seeds, each scenario named for its family, the same
    scenario again from the same seed; the environments take the mixture by name and step it."""
    import gymnasium as gym

    import actuator_env  # noqa: F401  (registers the ids)
    from actuator_env.step.observation import SET_FEATURES

    mixture = resolve_scenario("random+paper-random", 0.0)
    paper = paper_scenario().actuators
    drawn = [mixture(np.random.default_rng(seed)) for seed in range(40)]
    on_paper = [bool(np.array_equal(s.actuators, paper)) for s in drawn]
    assert 5 < sum(on_paper) < 35  # both families, about half each
    assert [s.name for s in drawn] == ["paper-random" if paper_layout else "random" for paper_layout in on_paper]
    again = mixture(np.random.default_rng(3))
    np.testing.assert_array_equal(again.actuators, drawn[3].actuators)
    np.testing.assert_array_equal(again.goal, drawn[3].goal)
    env = gym.make("ActuatorNet-v0", scenario="random+paper-random", observation="set")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (9, SET_FEATURES)  # the element's row and 8 actuators' in both families
    assert env.observation_space.shape == (9, SET_FEATURES)
    assert env.unwrapped.scenario.name in {"random", "paper-random"}  # type: ignore[attr-defined]
    env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("random+large", r"one shape \(random: 8 actuators, 1 obstacle, large: 20 actuators"),
        ("random+mars", r"unknown family 'mars'"),
        ("random+random", r"'random' is named twice"),
        ("random+", r"an empty family name"),
    ],
)
def test_a_mixture_of_unknown_repeated_or_differently_shaped_families_is_refused(spec: str, message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        resolve_scenario(spec, 0.0)


def test_a_json_file_with_a_plus_in_its_name_is_a_file(tmp_path: Path) -> None:
    path = tmp_path / "paper+goal.json"
    with pytest.raises(ScenarioError, match=r"scenario file .*paper\+goal\.json' cannot be read"):  # not a family
        resolve_scenario(str(path), 0.0)
    path.write_text(paper_scenario().to_json(), encoding="utf-8")
    np.testing.assert_array_equal(
        resolve_scenario(str(path), 0.0)(np.random.default_rng(0)).goal, paper_scenario().goal
    )
