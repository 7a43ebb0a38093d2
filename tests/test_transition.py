"""The one batched transition: golden trajectories, vector = single, threads, tasks, goal vector env."""

from __future__ import annotations

import importlib.util
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import actuator_env
from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.control.rollout import rollout, rollout_batch
from actuator_env.envs.vector import ActuatorNetGoalVectorEnv, ActuatorNetVectorEnv
from actuator_env.physics import kernel
from actuator_env.step.rewards import TERM_NAMES
from actuator_env.step.transition import Rows, empty_state, transition
from baselines.heuristics import AllOffPolicy, GreedyPusher

GOLDEN = Path(__file__).parent / "data" / "golden.npz"
_spec = importlib.util.spec_from_file_location("make_golden", GOLDEN.with_name("make_golden.py"))
assert _spec is not None
assert _spec.loader is not None
make_golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_golden)


@pytest.mark.parametrize("case", [f"{s}/{n}/{t}" for s, n, t in make_golden.CASES])
def test_trajectories_equal_the_recorded_ones(case: str) -> None:
    """Exact trajectories under a seed: the recorded actions replayed give the recorded positions,
    rewards and flags (to round-off; re-record with tests/data/make_golden.py and say why)."""
    data = np.load(GOLDEN)
    assert str(data["version"]) == actuator_env.__version__
    scenario, noise, task = case.split("/")
    replay = make_golden.record(scenario, float(noise), task)
    np.testing.assert_array_equal(replay["action"], data[f"{case}/action"])
    np.testing.assert_allclose(replay["position"], data[f"{case}/position"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(replay["reward"], data[f"{case}/reward"], rtol=1e-12, atol=1e-12)
    for flag in ("terminated", "truncated", "success"):
        np.testing.assert_array_equal(replay[flag], data[f"{case}/{flag}"])


def _uniform_actions(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rng.uniform(-0.2, 1.0, size=shape).astype(np.float32)


@pytest.mark.parametrize("task", ["reach", "hold"])
def test_vector_env_equals_single_envs_across_resets_with_infos(task: str) -> None:
    n_envs, steps, limit = 3, 150, 90  # time limits end episodes inside the run
    vec = ActuatorNetVectorEnv(n_envs, max_steps=limit, autoreset_mode="SameStep", scenario="paper", task=task)
    singles = [gym.make("ActuatorNet-v0", scenario="paper", task=task, max_steps=limit) for _ in range(n_envs)]
    obs, _ = vec.reset(seed=3)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(obs[i], env.reset(seed=3 + i)[0])
    rng = np.random.default_rng(1)
    endings = 0
    for _ in range(steps):
        actions = _uniform_actions(rng, (n_envs, 8))
        obs, rewards, terminated, truncated, info = vec.step(actions)
        for i, env in enumerate(singles):
            single_obs, reward, term, trunc, single_info = env.step(actions[i])
            assert rewards[i] == reward
            assert (terminated[i], truncated[i]) == (term, trunc)
            source = info["final_info"] if term or trunc else info
            for key in ("is_success", "distance", "held_time", "collision", "exited", "field_evaluations"):
                assert source[key][i] == single_info[key], key
            for name, value in single_info["reward_terms"].items():
                assert source["reward_terms"][name][i] == value
            if term or trunc:
                np.testing.assert_array_equal(info["final_obs"][i], single_obs)
                single_obs, _ = env.reset()
                endings += 1
            np.testing.assert_array_equal(obs[i], single_obs)
    assert endings >= n_envs


def test_vector_reset_options_replace_the_scenario_of_every_row() -> None:
    vec = ActuatorNetVectorEnv(2, scenario="paper")
    other = actuator_env.RandomScenarioGenerator()(np.random.default_rng(5))
    vec.reset(seed=0, options={"scenario": other})
    assert vec.scenario(0) is other
    assert vec.scenario(1) is other
    with pytest.raises(actuator_env.ConfigError, match=r"unknown key\(s\) \['colour'\]"):
        vec.reset(options={"colour": 1})


def test_threaded_transition_is_bit_identical_to_the_serial_one() -> None:
    batch = 300  # well above PARALLEL_MIN_BATCH rows
    vec = ActuatorNetVectorEnv(batch, scenario="random", noise=1.0)
    vec.reset(seed=0)
    rows: Rows = vec._rows  # the test compares the two builds on the env's own arrays
    rng = np.random.default_rng(0)
    n, size = vec.params.num_actuators, vec.params.layout.size
    state = rows.state
    for _ in range(5):
        actions = rng.uniform(-1.2, 1.2, size=(batch, n))
        active = rng.uniform(size=batch) < 0.9
        key = rng.integers(0, 2**32, size=(batch, 2), dtype=np.uint64)
        counter = rng.integers(0, 400, batch)
        outs = []
        for build in (kernel.transition_serial, kernel.transition_parallel):
            out = empty_state(batch, n, size)
            noise = kernel.NoiseStream(key, counter.copy(), rows.noise.stream.scale)
            build(rows.dynamics, rows.rules, rows.arrays.layouts(), state, actions, noise, active, out)
            outs.append((out, noise.counter))
        (serial, serial_counter), (parallel, parallel_counter) = outs
        for a, b in zip(serial, parallel, strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(serial_counter, parallel_counter)
        np.testing.assert_array_equal(serial_counter, counter + active)
        state = serial


def test_transition_function_steps_like_the_environment() -> None:
    env = gym.make("ActuatorNet-v0", scenario="paper", noise=0.0)
    env.reset(seed=0)
    rows: Rows = env.unwrapped._rows  # type: ignore[attr-defined]
    before = rows.state
    actions = np.full((1, 8), 0.25)  # exact in float32 too
    out = transition(
        rows.rules, rows.dynamics, rows.arrays, before, actions, rows.noise.stream, np.ones(1, dtype=bool),
        empty_state(1, 8, rows.params.layout.size),
    )  # fmt: skip
    obs, reward, *_ = env.step(actions[0].astype(np.float32))
    np.testing.assert_array_equal(out.observations[0], obs)
    assert out.rewards[0] == reward
    # And what both computed is the physics, checked independently: the noise-free step against
    # solve_ivp of dx/dt = -grad U (amplitude (0.25 + 1) / 2 each), the energy term by hand.
    from scipy.integrate import solve_ivp

    from actuator_env.physics.field import gradient

    params = rows.params
    amplitudes = np.full(8, 0.625)
    actuators = env.unwrapped.scenario.actuators  # type: ignore[attr-defined]
    exact = solve_ivp(
        lambda _t, x: -gradient(x[None], actuators, amplitudes, params.dynamics.strength)[0],
        (0.0, params.dynamics.dt), before.positions[0].copy(), method="DOP853", rtol=1e-11, atol=1e-11,
    ).y[:, -1]  # fmt: skip
    travel = float(np.linalg.norm(exact - before.positions[0]))
    assert travel > 0.5
    assert np.linalg.norm(out.positions[0] - exact) < 0.01 * travel
    energy = out.terms[0, list(TERM_NAMES).index("energy")]
    assert energy == pytest.approx(-1e-3 * 8 * 0.625 * params.dynamics.dt, rel=1e-12)
    assert out.rewards[0] == pytest.approx(out.terms[0].sum(), rel=1e-12)


def test_a_push_through_the_goal_reaches_but_does_not_hold() -> None:
    # One actuator pushes the element radially: r^4 = r0^4 + 8 k a t. From r0 = 8 with a = 0.03 the
    # step ends lie at r = 11.9, 13.8, 15.2, ...: the second is within 1 unit of a goal at r = 14,
    # and the element flies on.
    base = actuator_env.paper_scenario()
    pusher = base.actuators[3]
    direction = np.array([11.0, 13.0]) / np.hypot(11.0, 13.0)
    scenario = base.replace(start=pusher + 8.0 * direction, goal=pusher + 14.0 * direction)

    class Push(ScriptedPolicy):
        def amplitudes(self, view: EnvView, row: int) -> np.ndarray:
            a = np.zeros(8)
            a[3] = 0.03
            return a

    reach = rollout(gym.make("ActuatorNet-v0", scenario=scenario, noise=0.0), Push(), seed=0)
    hold = rollout(gym.make("ActuatorNetHold-v0", scenario=scenario, noise=0.0), Push(), seed=0)
    assert reach.success
    assert reach.steps == 2
    assert not hold.success
    assert max(info["held_time"] for info in hold.infos) == 5.0  # one step end within the tolerance


def _at_goal_scenario(offset: float) -> actuator_env.Scenario:
    """The paper layout with the start ``offset`` units from the goal (50, 70)."""
    base = actuator_env.paper_scenario()
    goal = np.array([50.0, 70.0])
    return base.replace(start=goal + np.array([offset, 0.0]), goal=goal)


def test_switching_off_next_to_the_goal_does_not_hold_at_the_default_noise_a_cage_does() -> None:
    """Paired on 200 episodes (the same seeds, so the same noise draws): all off, the diffusion
    carries the element out of the 1-unit tolerance long before 40 steps in almost every episode (6%
    hold anywhere in 500 steps, docs/design.md); the stiffest squeeze at the goal brings it back."""
    from baselines.amplitudes import general_squeeze

    scenario = _at_goal_scenario(0.3)
    squeeze = general_squeeze(scenario.actuators, scenario.goal, actuator_env.DynamicsParams().strength)
    assert squeeze is not None
    held = squeeze.amplitudes

    class Squeeze(ScriptedPolicy):
        def amplitudes(self, view: EnvView, row: int) -> np.ndarray:
            return np.asarray(held)

    rates = {}
    for name, policy in (("off", AllOffPolicy()), ("squeeze", Squeeze())):
        env = ActuatorNetVectorEnv(200, max_steps=500, scenario=scenario, task="hold")
        records = rollout_batch(env, policy, seed=0)
        rates[name] = float(np.mean([r.success for r in records]))
    assert rates["off"] < 0.15
    assert rates["squeeze"] > rates["off"] + 0.5


def test_a_cage_at_the_goal_holds_and_held_time_counts_up_and_resets() -> None:
    from baselines.amplitudes import cage_amplitudes
    from baselines.triangulation import Triangulation

    scenario = actuator_env.paper_scenario()
    tri = Triangulation.of(scenario)
    t = next(i for i in range(tri.num_triangles) if not tri.blocked[i])
    goal = tri.incenters[t]
    amplitudes = np.zeros(8)
    amplitudes[tri.simplices[t]] = cage_amplitudes(tri.corners[t], goal)
    caged = scenario.replace(start=goal + np.array([0.4, 0.0]), goal=goal)

    class Cage(ScriptedPolicy):
        def amplitudes(self, view: EnvView, row: int) -> np.ndarray:
            return amplitudes

    env = gym.make("ActuatorNetHold-v0", scenario=caged)
    record = rollout(env, Cage(), seed=0)
    assert record.success
    assert record.steps == 40
    assert [info["held_time"] for info in record.infos[:3]] == [5.0, 10.0, 15.0]
    assert record.infos[-1]["reward_terms"]["success"] == 10.0
    # Potential-based dwell: the first step end inside raises the potential from 0 to 0.25.
    assert record.infos[0]["reward_terms"]["dwell"] == pytest.approx(0.99 * 0.25, rel=1e-12)
    reach = rollout(gym.make("ActuatorNet-v0", scenario=caged), Cage(), seed=0)
    assert reach.success
    assert reach.steps == 1


def test_goal_vector_env_equals_goal_envs_and_its_reward_is_compute_reward() -> None:
    vec = gym.make_vec("ActuatorNetGoal-v0", num_envs=2, scenario="paper-random")
    assert isinstance(vec.unwrapped, ActuatorNetGoalVectorEnv)
    singles = [gym.make("ActuatorNetGoal-v0", scenario="paper-random") for _ in range(2)]
    obs, _ = vec.reset(seed=11)
    rng = np.random.default_rng(2)
    for i, env in enumerate(singles):
        single, _ = env.reset(seed=11 + i)
        for key in single:
            np.testing.assert_array_equal(obs[key][i], single[key])
    for _ in range(30):
        actions = _uniform_actions(rng, (2, 8))
        obs, rewards, _, _, info = vec.step(actions)
        np.testing.assert_array_equal(
            rewards,
            vec.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info),
        )
        for i, env in enumerate(singles):
            single, reward, *_ = env.step(actions[i])
            assert rewards[i] == reward
            np.testing.assert_array_equal(obs["observation"][i], single["observation"])


def test_scripted_policies_run_on_the_vector_env_as_on_single_envs() -> None:
    vec = ActuatorNetVectorEnv(2, scenario="random", noise=0.0)
    obs, _ = vec.reset(seed=4)
    policy = GreedyPusher()
    singles = [gym.make("ActuatorNet-v0", scenario="random", noise=0.0) for _ in range(2)]
    single_obs = [env.reset(seed=4 + i)[0] for i, env in enumerate(singles)]
    for _ in range(5):
        actions = policy.act(obs, vec.policy_view())
        obs, *_ = vec.step(actions)
        for i, env in enumerate(singles):
            expected = policy.act(single_obs[i][None], env.unwrapped.policy_view())[0]  # type: ignore[attr-defined]
            np.testing.assert_array_equal(actions[i], expected)
            single_obs[i] = env.step(expected)[0]


@pytest.mark.parametrize("env_id", ["ActuatorNet-v0", "ActuatorNetHold-v0", "ActuatorNetGoal-v0"])
@pytest.mark.parametrize("scenario", ["paper", "paper-random", "random"])
def test_every_preset_pickles_and_steps_alike_after_unpickling(env_id: str, scenario: str) -> None:
    env = gym.make(env_id, scenario=scenario)
    env.reset(seed=0)
    copy: Any = pickle.loads(pickle.dumps(env))
    action = np.full(8, 0.1, dtype=np.float32)
    first, second = env.step(action)[0], copy.step(action)[0]
    if isinstance(first, dict):
        first, second = first["observation"], second["observation"]
    np.testing.assert_array_equal(first, second)


def test_a_non_finite_action_raises_and_leaves_the_episode_untouched() -> None:
    env = gym.make("ActuatorNet-v0", scenario="paper")
    twin = gym.make("ActuatorNet-v0", scenario="paper")
    env.reset(seed=2)
    twin.reset(seed=2)
    bad = np.full(8, 0.5, dtype=np.float32)
    bad[5] = np.nan
    with pytest.raises(actuator_env.ActionError, match=r"action\[5\] must be finite, got nan"):
        env.step(bad)
    good = np.full(8, 0.25, dtype=np.float32)
    for _ in range(3):  # same positions and noise as an env that never saw the bad action
        first, second = env.step(good), twin.step(good)
        np.testing.assert_array_equal(first[0], second[0])
        assert first[1] == second[1]
    info_keys = set(env.reset(seed=0)[1])
    assert info_keys == set(env.step(good)[4])  # reset and step report the same keys


def test_rollout_batch_gives_each_row_the_single_env_episode() -> None:
    layouts = [actuator_env.RandomScenarioGenerator()(np.random.default_rng(k)) for k in range(3)]
    vec = ActuatorNetVectorEnv(3, max_steps=60, scenario=layouts[0])
    records = rollout_batch(vec, GreedyPusher(), seed=20, options={"scenarios": layouts})
    for row, record in enumerate(records):
        env = gym.make("ActuatorNet-v0", scenario=layouts[row], max_steps=60)
        single = rollout(env, GreedyPusher(), seed=20 + row)
        np.testing.assert_array_equal(record.positions, single.positions)
        np.testing.assert_array_equal(record.rewards, single.rewards)
        assert (record.success, record.ending) == (single.success, single.ending)
        assert record.infos[-1]["distance"] == single.infos[-1]["distance"]


def test_read_only_and_float32_actions_step_like_writable_float64_ones() -> None:
    first, second = (gym.make("ActuatorNet-v0", scenario="paper", noise=0.0) for _ in range(2))
    first.reset(seed=0)
    second.reset(seed=0)
    frozen = np.full(8, 0.5)
    frozen.setflags(write=False)
    for action in (frozen, np.full(8, 0.5, dtype=np.float32)):
        np.testing.assert_array_equal(first.step(action)[0], second.step(np.full(8, 0.5))[0])


def test_the_adaptive_build_runs_whichever_build_is_faster_now() -> None:
    from actuator_env.step.builds import PROBE_EVERY, AdaptiveBuild

    now = [0.0]
    cost = {"serial": 1.0, "threaded": 0.25}  # [s] per call, changed below as a busy core would
    ran: list[str] = []

    def build(name: str) -> Callable[..., None]:
        def call(*args: object) -> None:
            ran.append(name)
            now[0] += cost[name]

        return call

    adaptive = AdaptiveBuild(build("serial"), build("threaded"), clock=lambda: now[0])
    for _ in range(3 * PROBE_EVERY):
        adaptive()
    assert adaptive.current == 1  # idle cores: threaded stays, the serial build only runs as a probe
    assert ran.count("serial") == 3
    cost["threaded"] = 20.0  # another process takes a core: the threads' barrier waits
    ran.clear()
    for _ in range(3 * PROBE_EVERY):
        adaptive()
    assert adaptive.current == 0
    assert ran.count("threaded") <= 4  # a few calls until the mean turns, then probes only
    cost["threaded"] = 0.25  # the core is free again: the probes bring the threads back
    for _ in range(16 * PROBE_EVERY):  # the running mean of the probes falls below serial's in ~11
        adaptive()
    assert adaptive.current == 1


def test_one_numba_thread_runs_the_serial_build_alone() -> None:
    """With numba at one thread (the comparison's workers) a batch of any size steps the serial
    build only: the threaded build is never called, so never compiled there."""
    import numba

    from actuator_env.step.builds import PARALLEL_MIN_BATCH, AdaptiveBuild, threaded_pays
    from actuator_env.step.transition import Rows

    params = ActuatorNetVectorEnv(1, scenario="random").params
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert not threaded_pays(10 * PARALLEL_MIN_BATCH)
        assert not isinstance(Rows(params, 4 * PARALLEL_MIN_BATCH)._step, AdaptiveBuild)
        if numba.config.NUMBA_NUM_THREADS > 1:  # type: ignore[attr-defined]  # a machine with more than one core: the choice comes back
            numba.set_num_threads(2)
            assert threaded_pays(PARALLEL_MIN_BATCH)
            assert not threaded_pays(PARALLEL_MIN_BATCH - 1)
            assert isinstance(Rows(params, 4 * PARALLEL_MIN_BATCH)._step, AdaptiveBuild)
    finally:
        numba.set_num_threads(before)


def _primes(count: int) -> list[int]:
    """The first ``count`` primes."""
    found: list[int] = []
    candidate = 2
    while len(found) < count:
        if all(candidate % p for p in found):
            found.append(candidate)
        candidate += 1
    return found


def test_primes_are_the_first_primes() -> None:
    assert _primes(7) == [2, 3, 5, 7, 11, 13, 17]


def test_each_reward_weight_scales_the_term_of_its_name() -> None:
    from actuator_env import ActuatorNetEnv
    from actuator_env.step.rewards import TERM_WEIGHTS

    ones = dict.fromkeys(TERM_WEIGHTS.values(), 1.0)
    # A distinct prime per declared term: no product of one term's weight is another's.
    primes = dict(zip(TERM_WEIGHTS.values(), map(float, _primes(len(TERM_WEIGHTS))), strict=True))
    terms = []
    for weights in (ones, primes):
        env = ActuatorNetEnv(scenario="paper", noise=0.0, rewards=weights)
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.full(8, 0.5, dtype=np.float32))
        terms.append(info["reward_terms"])
    moved = 0
    for name, field in TERM_WEIGHTS.items():
        assert terms[1][name] == pytest.approx(primes[field] * terms[0][name], rel=1e-12), name
        moved += terms[0][name] != 0.0
    assert moved >= 3  # progress, proximity and energy are paid on this step: their columns are checked


def test_info_masks_are_all_true_and_survive_gymnasiums_add_info_and_the_next_step() -> None:
    """Every ``_key`` mask of a step is all True (one array per step, shared by the keys); Gymnasium's
    ``_add_info`` writes True into it, which leaves every mask all True; the next steps leave
    this step's arrays as they were (they are copies, the state buffers are reused)."""
    env = gym.make_vec("ActuatorNet-v0", num_envs=4, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    actions = np.zeros(env.action_space.shape or (), dtype=np.float32)
    info = env.step(actions)[4]
    masks = [value for key, value in info.items() if key.startswith("_")]
    masks += [value for key, value in info["reward_terms"].items() if key.startswith("_")]
    assert len(masks) == len([k for k in info if not k.startswith("_")]) + len(info["reward_terms"]) // 2
    env.unwrapped._add_info(info, {"distance": 1.0}, 2)
    assert all(mask.dtype == np.bool_ and mask.all() for mask in masks)
    kept = {key: np.array(value) for key, value in info.items() if not key.startswith("_") and key != "reward_terms"}
    kept.update({f"reward_terms/{key}": np.array(value) for key, value in info["reward_terms"].items()})
    for _ in range(2):  # both state buffers rewritten
        env.step(np.ones_like(actions))
    for key, value in kept.items():
        group, _, name = key.rpartition("/")
        np.testing.assert_array_equal((info[group] if group else info)[name], value)
    env.close()
