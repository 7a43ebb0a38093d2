"""The Gymnasium environments: API checks, determinism, rewards, episode end, bad input, rendering."""

from __future__ import annotations

import inspect
import itertools
import textwrap
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import actuator_env
from actuator_env import ActionError, ActuatorNetEnv, ConfigError, Scenario, ScenarioError
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv

ENV_IDS = ["ActuatorNet-v0", "ActuatorNetGoal-v0"]
LINE = Scenario(
    name="line",
    actuators=np.array([[10.0, 50.0], [90.0, 10.0], [90.0, 90.0]]),
    obstacles=(np.array([[60.0, 40.0], [62.0, 40.0], [62.0, 60.0], [60.0, 60.0]]),),
    start=np.array([15.0, 50.0]),
    goal=np.array([30.0, 50.0]),
)


def amplitude_action(amplitudes: list[float]) -> np.ndarray:
    return np.asarray(2.0 * np.asarray(amplitudes) - 1.0, dtype=np.float32)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("render_mode", [None, "rgb_array", "human"])
def test_gymnasium_check_env_passes_without_warnings(env_id: str, render_mode: str | None) -> None:
    env = gym.make(env_id, render_mode=render_mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("scenario", ["paper", "random"])
def test_sb3_check_env_passes_without_warnings(env_id: str, scenario: str) -> None:
    env = gym.make(env_id, scenario=scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env.unwrapped, warn=True)


def rollout(env: gym.Env, seed: int, steps: int, action_seed: int = 0) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    observations = [obs]
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        observations.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            observations.append(obs)
    return np.array(observations)


def test_same_seed_gives_bit_identical_rollouts() -> None:
    first = rollout(gym.make("ActuatorNet-v0", scenario="random", noise=1.0), seed=3, steps=500)
    second = rollout(gym.make("ActuatorNet-v0", scenario="random", noise=1.0), seed=3, steps=500)
    np.testing.assert_array_equal(first, second)


def test_different_seeds_differ_under_noise_but_not_without() -> None:
    noisy = [rollout(gym.make("ActuatorNet-v0", noise=1.0), seed=s, steps=30) for s in (1, 2)]
    assert noisy[0].shape != noisy[1].shape or not np.array_equal(noisy[0], noisy[1])
    clean = [rollout(gym.make("ActuatorNet-v0", noise=0.0), seed=s, steps=30) for s in (1, 2)]
    np.testing.assert_array_equal(clean[0], clean[1])


def test_observation_layout_and_normalization() -> None:
    env = ActuatorNetEnv(scenario=LINE)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2 + 4 + 2 * 3 + 1 * (2 * 4 + 1),)
    np.testing.assert_allclose(obs[0:2], [15 / 50 - 1, 0.0], atol=1e-7)  # position
    np.testing.assert_allclose(obs[2:4], [30 / 50 - 1, 0.0], atol=1e-7)  # goal
    np.testing.assert_allclose(obs[4:6], obs[2:4])  # the goal is in sight: waypoint = goal
    np.testing.assert_allclose(obs[6:8], [(10 - 15) / 100, 0.0], atol=1e-7)  # offset to actuator 0
    np.testing.assert_allclose(obs[12:14], [60 / 50 - 1, 40 / 50 - 1], atol=1e-7)  # obstacle vertex 0
    assert obs[-1] == 1.0  # obstacle slot occupied


def test_step_observation_equals_the_layout_encoding_of_the_new_state() -> None:
    env = ActuatorNetEnv(scenario="paper-random")
    env.reset(seed=4)
    for _ in range(5):
        obs, _, _, _, _ = env.step(env.action_space.sample())
        position = env.position[None]
        scenario = env.scenario
        _, waypoint = env.path_distance.distance_and_waypoint(position)
        expected = env.params.layout.encode(
            position, scenario.actuators[None], np.asarray(scenario.bounds)[None],
            env.params.layout.static_block(scenario)[None], goals=scenario.goal[None], waypoints=waypoint,
        )[0]  # fmt: skip
        np.testing.assert_array_equal(obs, expected)


def test_analytic_push_reaches_the_goal_and_terminates_with_success() -> None:
    # One actuator pushes radially: r(t)^4 = r0^4 + 8 k a t. Choose a so that r(dt) = 20 exactly.
    env = ActuatorNetEnv(scenario=LINE, noise=0.0)
    env.reset(seed=0)
    a = (20.0**4 - 5.0**4) / (8 * env.strength * env.dt)
    _, reward, terminated, truncated, info = env.step(amplitude_action([a, 0.0, 0.0]))
    np.testing.assert_allclose(env.position, np.array([30.0, 50.0]), atol=0.15)  # Euler error < 1%
    assert terminated
    assert not truncated
    assert info["is_success"]
    terms = info["reward_terms"]
    assert terms["success"] == 10.0
    # Potential-based with Phi(s') = 0 on termination: the terminating step pays w * d, d = 15 before it.
    assert terms["progress"] == pytest.approx(0.1 * 15.0, rel=1e-12)
    np.testing.assert_allclose(terms["energy"], -1e-3 * a * env.dt)
    assert terms["proximity"] == 0.0  # off by default
    assert reward == pytest.approx(sum(terms.values()))


def test_proximity_term_is_the_discounted_decrease_of_log_one_plus_distance() -> None:
    """Potential-based, Phi = -w log(1 + d): a step that does not terminate pays
    w (log(1 + d) - discount * log(1 + d'))."""
    env = ActuatorNetEnv(scenario=LINE, noise=0.0, rewards={"proximity_weight": 2.0})
    env.reset(seed=0)
    before = env.path_distance(env.position)[0]
    _, _, terminated, _, info = env.step(amplitude_action([0.01, 0.0, 0.0]))
    after = info["distance"]
    assert after < before
    assert not terminated
    discount = env.params.rewards.discount
    np.testing.assert_allclose(
        info["reward_terms"]["proximity"], 2.0 * (np.log1p(before) - discount * np.log1p(after)), rtol=1e-12
    )


def step_until_done(env: ActuatorNetEnv, action: np.ndarray, limit: int = 50) -> tuple[bool, dict[str, Any]]:
    for _ in range(limit):
        _, _, terminated, _, info = env.step(action)
        if terminated:
            return terminated, info
    return False, info


def test_collision_terminates_with_penalty() -> None:
    env = ActuatorNetEnv(scenario=LINE, noise=0.0)
    env.reset(seed=0)
    terminated, info = step_until_done(env, amplitude_action([1.0, 0.0, 0.0]))
    assert info["collision"]
    assert terminated
    assert not info["is_success"]
    assert info["reward_terms"]["collision"] == -10.0
    assert env.position[0] < 60.0  # stopped in front of the wall


def test_without_termination_walls_stop_the_element() -> None:
    env = ActuatorNetEnv(scenario=LINE, noise=0.0, terminate_on_collision=False)
    env.reset(seed=0)
    collisions = 0
    for _ in range(30):
        _, _, terminated, _, info = env.step(amplitude_action([1.0, 0.0, 0.0]))
        assert not terminated
        collisions += bool(info["collision"])
        assert env.position[0] < 60.0
    assert collisions > 10  # it keeps pressing against the wall


def test_exit_terminates_with_penalty() -> None:
    scenario = LINE.replace(obstacles=())
    env = ActuatorNetEnv(scenario=scenario, noise=0.0)
    env.reset(seed=0)
    terminated, info = step_until_done(env, amplitude_action([1.0, 0.0, 0.0]), limit=400)
    assert info["exited"]
    assert terminated
    assert info["reward_terms"]["exit"] == -10.0
    np.testing.assert_allclose(env.position[0], 100.0)


def test_zero_action_does_not_move_at_noise_zero() -> None:
    env = ActuatorNetEnv(noise=0.0)
    env.reset(seed=0)
    start = env.position
    env.step(-np.ones(8, dtype=np.float32))
    np.testing.assert_array_equal(env.position, start)


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.array([0.0, np.nan, 0.0]), r"action\[1\] must be finite, got nan"),
        (np.array([np.inf, 0.0, 0.0]), r"action\[0\] must be finite, got inf"),
        (np.zeros(4), r"action must have shape \(3,\), got shape \(4,\)"),
        (np.zeros((1, 3)), r"action must have shape \(3,\), got shape \(1, 3\)"),
        (np.array(["a", "b", "c"]), "action must hold real numbers, got dtype <U1"),
        (np.array([True, False, True]), "action must hold real numbers, got dtype bool"),
    ],
)
def test_bad_actions_raise_clear_errors(action: np.ndarray, message: str) -> None:
    env = ActuatorNetEnv(scenario=LINE)
    env.reset(seed=0)
    with pytest.raises(ActionError, match=message):
        env.step(action)


def test_out_of_range_actions_are_clipped_and_reported() -> None:
    results = []
    for action in ([1.0, -1.0, -1.0], [5.0, -3.0, -1.0]):
        env = ActuatorNetEnv(scenario=LINE, noise=0.0)
        env.reset(seed=0)
        obs, _, _, _, info = env.step(np.array(action, dtype=np.float32))
        results.append((obs, info["action_clipped"], info["amplitudes"]))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1] is False
    assert results[1][1] is True
    np.testing.assert_array_equal(results[1][2], [1.0, 0.0, 0.0])


def test_mixed_mode_maps_actions_to_signed_amplitudes() -> None:
    env = ActuatorNetEnv(scenario=LINE, noise=0.0, amplitude_mode="mixed")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-0.5, 0.25, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(info["amplitudes"], [-0.5, 0.25, 0.0])


def test_reset_option_swaps_the_scenario(tmp_path: Path) -> None:
    path = tmp_path / "mine.json"
    LINE.to_json(path)
    env = gym.make("ActuatorNet-v0", scenario=LINE)
    env.reset(seed=0, options={"scenario": str(path)})
    assert env.unwrapped.scenario == LINE  # type: ignore[attr-defined]
    moved = LINE.replace(start=np.array([20.0, 45.0]))
    env.reset(options={"scenario": moved})
    np.testing.assert_array_equal(env.unwrapped.position, [20.0, 45.0])  # type: ignore[attr-defined]
    env.reset()  # the swap persists
    np.testing.assert_array_equal(env.unwrapped.position, [20.0, 45.0])  # type: ignore[attr-defined]


def test_make_accepts_a_scenario_file(tmp_path: Path) -> None:
    path = tmp_path / "mine.json"
    LINE.to_json(path)
    env = gym.make("ActuatorNet-v0", scenario=str(path))
    assert env.action_space.shape == (3,)
    assert env.unwrapped.scenario == LINE  # type: ignore[attr-defined]


def test_wrong_scenarios_at_reset_are_named() -> None:
    env = ActuatorNetEnv(scenario=LINE)
    with pytest.raises(ScenarioError, match="has 8 actuators but this environment was built for 3"):
        env.reset(options={"scenario": "paper"})
    with pytest.raises(ConfigError, match=r"reset options: unknown key\(s\) \['goal'\]"):
        env.reset(options={"goal": [1, 2]})
    near = LINE.replace(start=np.array([10.5, 50.0]))
    with pytest.raises(ScenarioError, match=r"start \[10.5, 50.0\] lies within dynamics.actuator_radius=1.0"):
        ActuatorNetEnv(scenario=near)


@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dynamics": {"dtt": 1.0}}, r"dynamics: unknown key\(s\) \['dtt'\]"),
        ({"rewards": {"success_bonus": -1.0}}, r"rewards.success_bonus must be >= 0, got -1.0"),
        ({"noise": "loud"}, "noise must be a level .* got str 'loud'"),
        ({"noise": -1.0}, "noise level must be >= 0, got -1.0"),
        ({"noise": {"heading": 0.1}}, r"noise: unknown key\(s\) \['heading'\]"),
        (
            {"amplitude_mode": "attractive"},
            r"amplitude_mode must be one of \['repulsive', 'mixed', 'log'\], got 'attractive'",
        ),
        ({"render_mode": "ansi"}, r"render_mode must be None or one of \['human', 'rgb_array'\], got 'ansi'"),
        ({"goal_tolerance": 0}, "goal_tolerance must be > 0, got 0"),
        ({"scenario": 42}, "scenario must be a Scenario, a preset name"),
        ({"scenario": "nope"}, r"scenario 'nope' is neither a preset \['hull-10', 'large', 'paper', 'paper-random'"),
        ({"dynamics": "fast"}, "dynamics: expected a DynamicsParams, a mapping or None, got str 'fast'"),
        ({"dynamics": {"dt": "5"}}, "dynamics.dt must be a real number, got str '5'"),
        ({"dynamics": {"max_substeps": 0}}, "dynamics.max_substeps must be >= 1, got 0"),
        ({"rewards": 3}, "rewards: expected a RewardParams, a mapping or None, got int 3"),
        ({"goal_tolerance": "1"}, "goal_tolerance must be a real number, got str '1'"),
        ({"noise": True}, "noise must be a level .* got bool True"),
        ({"noise": float("inf")}, "noise level must be finite, got inf"),
        ({"amplitude_mode": None}, r"amplitude_mode must be one of \['repulsive', 'mixed', 'log'\], got None"),
        ({"max_obstacles": -1}, "max_obstacles must be >= 0, got -1"),
        ({"max_obstacles": 1.5}, "max_obstacles must be an integer, got float 1.5"),
        ({"max_obstacles": 0}, "has 1 obstacles but the observation has max_obstacles=0 slots"),
        ({"max_obstacle_vertices": 2}, "max_obstacle_vertices must be >= 3, got 2"),
        ({"terminate_on_collision": "yes"}, "terminate_on_collision must be a bool, got 'yes'"),
        ({"render_mode": 3}, r"render_mode must be None or one of \['human', 'rgb_array'\], got 3"),
        ({"colour": "red"}, r"unknown environment argument\(s\) \['colour'\]; valid arguments are \['scenario', "),
    ],
)
def test_bad_environment_arguments_are_named(kwargs: dict[str, Any], message: str) -> None:
    expected = ScenarioError if "scenario" in kwargs or kwargs.get("max_obstacles") == 0 else ConfigError
    with pytest.raises(expected, match=message):
        ActuatorNetEnv(**kwargs)  # directly: gym.make checks render_mode itself before the env sees it
    if "render_mode" not in kwargs:
        with pytest.raises(expected, match=message):
            gym.make("ActuatorNet-v0", **kwargs)
    if "colour" in kwargs:
        with pytest.raises(expected, match=message):
            gym.make_vec("ActuatorNet-v0", num_envs=2, **kwargs)


def test_info_reports_success_and_reward_terms_on_reset_and_step() -> None:
    env = gym.make("ActuatorNet-v0")
    _, info = env.reset(seed=0)
    assert info["is_success"] is False
    assert set(info["reward_terms"]) == {"progress", "proximity", "dwell", "success", "collision", "exit", "energy"}
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert reward == pytest.approx(sum(info["reward_terms"].values()))


def _steps_until_truncated(env: Any) -> int:
    """Steps of an all-off episode at noise 0 (the element never moves) until ``truncated``."""
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(-np.ones(env.action_space.shape, dtype=np.float32))
        assert not terminated
        steps += 1
    return steps


@pytest.mark.parametrize(
    ("make", "limit"),
    [
        (lambda: gym.make("ActuatorNet-v0", noise=0.0), actuator_env.MAX_EPISODE_STEPS),
        (lambda: gym.make("ActuatorNet-v0", noise=0.0, task="hold"), actuator_env.HOLD_MAX_EPISODE_STEPS),
        (lambda: gym.make("ActuatorNetHold-v0", noise=0.0), actuator_env.HOLD_MAX_EPISODE_STEPS),
        (lambda: gym.make("ActuatorNetGoal-v0", noise=0.0, task="hold"), actuator_env.HOLD_MAX_EPISODE_STEPS),
        (lambda: ActuatorNetEnv(noise=0.0, task="hold"), actuator_env.HOLD_MAX_EPISODE_STEPS),
        (lambda: gym.make("ActuatorNet-v0", noise=0.0, max_steps=450), 450),  # longer than the task's
        (lambda: gym.make("ActuatorNet-v0", noise=0.0, max_episode_steps=30), 30),  # Gymnasium's TimeLimit
    ],
    ids=["reach", "hold-by-argument", "hold-id", "goal-hold", "direct-hold", "max-steps", "time-limit"],
)
def test_the_time_limit_follows_the_task_however_it_is_chosen(make: Any, limit: int) -> None:
    assert _steps_until_truncated(make()) == limit


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_vector_envs_truncate_at_the_tasks_limit(task: str) -> None:
    expected = actuator_env.MAX_EPISODE_STEPS if task == "reach" else actuator_env.HOLD_MAX_EPISODE_STEPS
    vec = gym.make_vec("ActuatorNet-v0", num_envs=2, noise=0.0, task=task)
    adapter = ActuatorNetSB3VecEnv(2, noise=0.0, task=task)
    vec.reset(seed=0)
    adapter.reset()
    off = -np.ones((2, 8), dtype=np.float32)  # every amplitude 0 (repulsive mode)
    for step in range(1, expected + 1):
        _, _, terminated, truncated, _ = vec.step(off)
        _, _, dones, infos = adapter.step(off)
        assert not terminated.any()
        assert truncated.all() == (step == expected)
        assert dones.all() == (step == expected)
    assert infos[0]["TimeLimit.truncated"]


def test_goal_env_reward_is_batched_and_depends_only_on_goals() -> None:
    env = gym.make("ActuatorNetGoal-v0", scenario=LINE, noise=0.0)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    unwrapped = env.unwrapped
    achieved = np.array([[-0.4, 0.0], [-0.7, 0.0], [0.0, 0.0]])
    desired = np.array([[-0.4, 0.01], [-0.4, 0.0], [0.0, 0.03]])  # 0.5, 15 and 1.5 units apart
    rewards = unwrapped.compute_reward(achieved, desired, [{}, {}, {}])  # type: ignore[attr-defined]
    np.testing.assert_array_equal(rewards, [0.0, -1.0, -1.0])
    a = (20.0**4 - 5.0**4) / (8 * unwrapped.strength * unwrapped.dt)  # type: ignore[attr-defined]
    obs, reward, terminated, _, info = env.step(amplitude_action([a, 0.0, 0.0]))
    assert reward == 0.0
    assert terminated
    assert info["is_success"]


def test_rgb_frame_shows_the_field() -> None:
    env = ActuatorNetEnv(scenario=LINE, render_mode="rgb_array", noise=0.0)
    env.reset(seed=0)
    env.step(amplitude_action([1.0, 0.0, 0.0]))
    frame = env.render()
    assert frame is not None
    assert frame.shape == (480, 480, 3)
    assert frame.dtype == np.uint8
    # The heat map is brighter next to the switched-on actuator (10, 50) than in the far corner.
    near = frame[240 - 20 : 240 + 20, 48 + 10 : 48 + 30].astype(float).mean()
    far = frame[400:470, 400:470].astype(float).mean()
    assert near > far + 30


def test_record_video_writes_a_file(tmp_path: Path) -> None:
    pytest.importorskip("moviepy", reason="video recording needs the 'video' extra")
    env = gym.wrappers.RecordVideo(
        gym.make("ActuatorNet-v0", render_mode="rgb_array"), str(tmp_path / "videos"), episode_trigger=lambda _: True
    )
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    env.close()  # type: ignore[no-untyped-call]
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1
    assert videos[0].stat().st_size > 1000


def test_the_arguments_may_come_as_one_positional_mapping_as_rllib_passes_them() -> None:
    env = ActuatorNetEnv({"scenario": "paper-random", "noise": 2.0, "task": "hold"})
    assert env.params.task.kind == "hold"
    assert env.params.noise.heading_std == pytest.approx(0.3)
    with pytest.raises(ConfigError, match=r"unknown environment argument\(s\) \['colour'\]"):
        ActuatorNetEnv({"colour": "red"})
    with pytest.raises(ConfigError, match="either as one mapping or as keywords"):
        ActuatorNetEnv({"noise": 1.0}, task="hold")


def test_human_rendering_starts_only_the_display_and_prints_nothing(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    script = (
        "import gymnasium as gym, actuator_env\n"
        "env = gym.make('ActuatorNet-v0', render_mode='human')\n"
        "env.reset(seed=0)\n"
        "env.step(env.action_space.sample())\n"
        "env.close()\n"
    )
    environment = {k: v for k, v in os.environ.items() if k not in ("SDL_AUDIODRIVER", "PYGAME_HIDE_SUPPORT_PROMPT")}
    environment["SDL_VIDEODRIVER"] = "dummy"  # a display without a screen; audio left to its defaults
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=environment, capture_output=True,
                          text=True, timeout=120, check=False)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert "ALSA" not in done.stderr  # pygame.init() would have opened the audio device
    assert done.stdout == ""  # not even pygame's greeting


def test_the_papers_noise_model_is_the_heading_cone_alone() -> None:
    """Under the paper's model an element in a field-free spot stays put (a rotated zero velocity is
    zero); this project's diffusion moves it."""
    from actuator_env.physics.dynamics import NoiseParams

    assert NoiseParams.paper() == NoiseParams(heading_std=0.15, diffusion=0.0)
    assert NoiseParams.paper(2.0) == NoiseParams(heading_std=0.3, diffusion=0.0)
    moved = {}
    for noise in ("paper", 1.0):
        env = gym.make("ActuatorNet-v0", noise=noise)
        env.reset(seed=3)
        start = env.unwrapped.position.copy()  # type: ignore[attr-defined]
        off = -np.ones(env.unwrapped.scenario.num_actuators, dtype=np.float32)  # type: ignore[attr-defined]
        for _ in range(5):
            env.step(off)  # all off: no field at all
        moved[noise] = float(np.linalg.norm(env.unwrapped.position - start))  # type: ignore[attr-defined]
    assert moved["paper"] == 0.0
    assert moved[1.0] > 0.1  # 5 steps of per-axis variance 0.05: ~0.5 units
    with pytest.raises(ConfigError, match="noise must be a level"):
        gym.make("ActuatorNet-v0", noise="cone")


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_the_blind_observation_never_shows_where_the_element_is(task: str) -> None:
    """Same scenario, different noise: the positions part ways, the observations stay identical; they
    hold the start, the goal, the layout and the elapsed steps only."""
    from actuator_env.step.observation import BLIND_ELAPSED_STEPS, normalize

    runs = []
    for seed in (1, 2):
        env = gym.make("ActuatorNet-v0", scenario="paper", task=task, observation="blind", noise=2.0)
        obs, _ = env.reset(seed=seed)
        trace, positions = [obs], []
        action = np.full(8, -0.2, dtype=np.float32)
        for _ in range(6):
            obs, *_ = env.step(action)
            trace.append(obs)
            positions.append(env.unwrapped.position.copy())  # type: ignore[attr-defined]
        runs.append((np.array(trace), np.array(positions)))
    (obs_a, pos_a), (obs_b, pos_b) = runs
    np.testing.assert_array_equal(obs_a, obs_b)
    assert np.linalg.norm(pos_a[-1] - pos_b[-1]) > 0.1
    scenario = actuator_env.paper_scenario()
    bounds = np.asarray(scenario.bounds)
    known = normalize(np.concatenate([scenario.start[None], scenario.goal[None], scenario.actuators]), bounds)
    np.testing.assert_allclose(obs_a[:, : known.size], np.repeat(known.ravel()[None], 7, axis=0), atol=1e-6)
    clock = obs_a[:, -1]
    np.testing.assert_allclose(clock, 2.0 * np.arange(7) / BLIND_ELAPSED_STEPS - 1.0, atol=1e-6)


def test_the_blind_vector_env_equals_single_envs_and_the_goal_env_refuses_blind() -> None:
    vec = gym.make_vec("ActuatorNetHold-v0", num_envs=2, scenario="random", observation="blind")
    obs, _ = vec.reset(seed=4)
    for i in range(2):
        single = gym.make("ActuatorNetHold-v0", scenario="random", observation="blind")
        np.testing.assert_array_equal(obs[i], single.reset(seed=4 + i)[0])
    assert vec.single_observation_space.shape == (4 + 1 + 16 + 9,)  # 8 actuators, one 4-gon slot
    with pytest.raises(ConfigError, match="achieved_goal is the element's position"):
        gym.make("ActuatorNetGoal-v0", observation="blind")


def test_a_spec_with_scenario_and_parameter_objects_round_trips_through_json() -> None:
    from gymnasium.envs.registration import EnvSpec

    from actuator_env import NoiseParams, RewardParams

    scenario = gym.make("ActuatorNet-v0", scenario="random").unwrapped.scenario  # type: ignore[attr-defined]
    env = gym.make("ActuatorNet-v0", scenario=scenario, rewards=RewardParams(progress_weight=1.0), noise=NoiseParams())
    again = gym.make(EnvSpec.from_json(env.spec.to_json()))  # type: ignore[union-attr]
    assert again.unwrapped.scenario == scenario  # type: ignore[attr-defined]
    assert again.unwrapped.params == env.unwrapped.params  # type: ignore[attr-defined]
    vec = gym.make_vec("ActuatorNet-v0", num_envs=2, scenario=scenario)
    assert gym.make_vec(EnvSpec.from_json(vec.spec.to_json())).unwrapped.params == vec.unwrapped.params  # type: ignore[union-attr,attr-defined]


def test_json_text_is_a_scenario_argument() -> None:
    scenario = gym.make("ActuatorNet-v0").unwrapped.scenario  # type: ignore[attr-defined]
    assert gym.make("ActuatorNet-v0", scenario=scenario.to_json()).unwrapped.scenario == scenario  # type: ignore[attr-defined]
    with pytest.raises(ScenarioError, match="scenario JSON text is not valid JSON"):
        gym.make("ActuatorNet-v0", scenario="{not json")


def test_the_env_arguments_are_make_params_arguments_with_the_same_defaults() -> None:
    import inspect

    from actuator_env.envs.vector import ENV_ARGUMENTS
    from actuator_env.step.params import make_params

    env = inspect.signature(ActuatorNetEnv.__init__).parameters
    params = inspect.signature(make_params).parameters
    own = {"self", "render_mode", "unknown"}
    assert [name for name in env if name not in own] == list(ENV_ARGUMENTS)
    assert all(env[name].default == params[name].default for name in ENV_ARGUMENTS)
    card = ActuatorNetEnv.__doc__ or ""
    assert all(f"``{name}``" in card for name in ENV_ARGUMENTS)  # each documented on the card


def test_the_log_amplitude_mode_maps_actions_exponentially_and_inverts() -> None:
    from actuator_env.step.actions import LOG_DECADES, to_actions

    env = ActuatorNetEnv(scenario=LINE, amplitude_mode="log", noise=0.0)
    env.reset(seed=0)
    actions = np.array([-1.0, 0.0, 1.0], dtype=np.float32)
    _, _, _, _, info = env.step(actions)
    expected = [0.0, (10 ** (LOG_DECADES / 2) - 1) / (10**LOG_DECADES - 1), 1.0]  # off exactly, ~3%, full
    np.testing.assert_allclose(info["amplitudes"], expected, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(to_actions(np.asarray(expected), "log"), actions, atol=1e-6)
    amplitudes = np.array([0.0, 1e-3, 0.02, 0.5, 1.0])
    back = ActuatorNetEnv(scenario=LINE, amplitude_mode="log", noise=0.0)
    back.reset(seed=0)
    for a in amplitudes:  # a scripted policy's amplitude comes back through the log map
        _, _, _, _, info = back.step(np.full(3, to_actions(np.array([a]), "log")[0]))
        assert info["amplitudes"][0] == pytest.approx(a, rel=1e-6, abs=1e-9)
        back.reset(seed=0)


def test_the_goal_env_cards_sb3_check_runs_as_written_and_says_why(capsys: pytest.CaptureFixture[str]) -> None:
    """The card's ``check_env(... .unwrapped)`` passes; the made env itself fails as the card says."""
    from actuator_env.envs.goal import ActuatorNetGoalEnv

    card = inspect.getdoc(ActuatorNetGoalEnv)
    assert card is not None
    block = card.split("## Checking with SB3")[1].split("::\n", 1)[1].splitlines()
    indented = itertools.takewhile(lambda line: not line.strip() or line.startswith("    "), block)
    code = textwrap.dedent("\n".join(indented))  # the literal block after "::"
    assert 'check_env(gymnasium.make("ActuatorNetGoal-v0").unwrapped)' in code
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exec(compile(code, "ActuatorNetGoalEnv's card", "exec"), {})  # the project's own example
    assert "We detected your env to be a GoalEnv" in capsys.readouterr().out  # SB3 checked it as a goal env
    with pytest.raises(AttributeError, match="'OrderEnforcing' object has no attribute 'compute_reward'"):
        sb3_check_env(gym.make("ActuatorNetGoal-v0"))
