"""Residual agents (:mod:`training.rl.residual`): the rows carry the base's action, the correction is
bounded, a fresh agent acts exactly as its base (in training, in validation and once shipped), and
bad configurations are refused naming the value."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO

import training.networks.set_policy  # noqa: F401  (registers "SetPolicy")
from actuator_env.control.interface import ScriptedPolicy
from actuator_env.control.rollout import rollout_batch
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.errors import ConfigError
from actuator_env.step.observation import SET_FEATURES
from baselines.heuristics import GreedySqueeze
from baselines.pcs import PCSPolicy
from training import ship
from training.agents.policies import AgentEntry, load_manifest, make_policy
from training.networks.set_policy import PerActuatorHead, SetActorCriticPolicy
from training.recipes import check_run
from training.rl.residual import (
    BASE_COLUMNS,
    ResidualPolicy,
    ResidualVecEnv,
    check_base,
    check_scale,
    residual_actions,
    residual_observation,
    residual_space,
    zero_correction,
)
from training.rl.validation import validation_scenarios, validation_successes
from training.train import Args, train

SCALE = 0.25
ACTIONS = spaces.Box(-1.0, 1.0, (8,), np.float32)
ENV_KWARGS = {"scenario": "random", "task": "hold", "observation": "set", "amplitude_mode": "log"}


def residual_model(env: ResidualVecEnv, zero: bool = True) -> PPO:
    model = PPO("SetPolicy", env, policy_kwargs={"extra_columns": BASE_COLUMNS}, seed=0, device="cpu")
    if zero:
        zero_correction(model.policy)
    return model


def test_the_rows_carry_the_base_actions_in_a_last_column() -> None:
    rng = np.random.default_rng(0)
    rows = rng.uniform(-1, 1, (3, 9, SET_FEATURES)).astype(np.float32)
    base = rng.uniform(-1, 1, (3, 8)).astype(np.float32)
    out = residual_observation(rows, base)
    assert out.shape == (3, 9, SET_FEATURES + 1)
    assert out.dtype == np.float32
    np.testing.assert_array_equal(out[..., :SET_FEATURES], rows)
    np.testing.assert_array_equal(out[:, 0, SET_FEATURES], 0.0)  # the element's row
    np.testing.assert_array_equal(out[:, 1:, SET_FEATURES], base)


def test_a_correction_is_bounded_by_the_scale() -> None:
    base = np.array([[-1.0, 0.2, 0.9]], dtype=np.float32)
    out = residual_actions(base, np.array([[3.0, -2.0, 0.5]]), SCALE)
    np.testing.assert_allclose(out, [[-1.0 + SCALE, 0.2 - SCALE, 0.9 + 0.5 * SCALE]], rtol=0, atol=1e-7)
    np.testing.assert_array_equal(residual_actions(base, np.zeros((1, 3)), SCALE), base)  # exactly the base


def test_the_training_env_steps_the_base_plus_the_correction() -> None:
    kwargs = {**ENV_KWARGS, "task": "reach"}  # episodes that end within the loop
    plain = ActuatorNetSB3VecEnv(3, **kwargs)
    wrapped = ResidualVecEnv(ActuatorNetSB3VecEnv(3, **kwargs), "greedy-squeeze", SCALE)
    plain.seed(5)
    wrapped.seed(5)
    base = GreedySqueeze()
    obs_plain, obs = np.asarray(plain.reset()), np.asarray(wrapped.reset())
    assert wrapped.observation_space.shape == (9, SET_FEATURES + 1)
    correction = np.tile(np.linspace(-1.0, 1.0, 8, dtype=np.float32), (3, 1))
    ended = 0
    for _ in range(300):
        base_actions = base.act(obs_plain, plain.vector.policy_view())
        np.testing.assert_array_equal(obs[..., :SET_FEATURES], obs_plain)
        np.testing.assert_array_equal(obs[:, 1:, SET_FEATURES], base_actions)  # what the agent corrects
        stepped_plain, rewards_plain, dones_plain, infos_plain = plain.step(base_actions + SCALE * correction)
        stepped, rewards, dones, infos = wrapped.step(correction)
        np.testing.assert_array_equal(rewards, rewards_plain)
        np.testing.assert_array_equal(dones, dones_plain)
        for i in np.flatnonzero(dones):  # a finished episode's last rows, with the base's last action
            terminal = infos[i]["terminal_observation"]
            np.testing.assert_array_equal(terminal[:, :SET_FEATURES], infos_plain[i]["terminal_observation"])
            np.testing.assert_array_equal(terminal[1:, SET_FEATURES], base_actions[i])
            ended += 1
        obs_plain, obs = np.asarray(stepped_plain), np.asarray(stepped)
    assert ended >= 3


BASES = [
    pytest.param("greedy-squeeze", GreedySqueeze, "reach", id="greedy-squeeze"),
    pytest.param("pcs", PCSPolicy, "reach", id="pcs", marks=pytest.mark.integration),  # ~15 s: a controller per row
]


@pytest.mark.parametrize(("name", "base", "task"), BASES)
def test_a_fresh_residual_agent_acts_exactly_as_its_base(name: str, base: type[ScriptedPolicy], task: str) -> None:
    kwargs = {**ENV_KWARGS, "task": task}
    env = ActuatorNetVectorEnv(3, **kwargs)
    model = residual_model(ResidualVecEnv(ActuatorNetSB3VecEnv(3, **kwargs), name, SCALE))
    seeds = [11, 12, 13]
    agent = rollout_batch(env, ResidualPolicy(model, base(), SCALE), seed=seeds)
    alone = rollout_batch(env, base(), seed=seeds)
    assert [(r.steps, r.total_reward, r.success) for r in agent] == [
        (r.steps, r.total_reward, r.success) for r in alone
    ]


def test_the_head_is_what_moves_it_off_its_base() -> None:
    env = ResidualVecEnv(ActuatorNetSB3VecEnv(2, **ENV_KWARGS), "greedy-squeeze", SCALE)
    model = residual_model(env)
    head = model.policy.action_net
    assert isinstance(head, PerActuatorHead)
    with th.no_grad():
        head.linear.bias.fill_(10.0)
    view_env = ActuatorNetVectorEnv(2, **ENV_KWARGS)
    obs, _ = view_env.reset(seed=[1, 2])
    actions = ResidualPolicy(model, GreedySqueeze(), SCALE).act(obs, view_env.policy_view())
    base = GreedySqueeze().act(obs, view_env.policy_view())
    np.testing.assert_allclose(actions, base + SCALE, atol=1e-6)  # the mean saturates at the bound


def test_a_run_starts_at_its_bases_validation_and_ships_with_its_base(tmp_path: Path) -> None:
    args = Args(
        algo="ppo", scenario="random", task="hold", observation="set", amplitude_mode="log",
        residual_base="greedy-squeeze", timesteps=128, n_envs=2, eval_freq=10_000, eval_episodes=6,
        out=str(tmp_path), run_name="r", progress=False, threads=1,
    )  # fmt: skip
    run = train(args, {"n_steps": 64, "batch_size": 64, "n_epochs": 1})
    with np.load(run / "evaluations.npz") as data:
        first = data["successes"][0]
    scenarios = validation_scenarios("random", "hold", 6)
    expected = validation_successes(GreedySqueeze(), scenarios, "hold", 1.0, "set")
    np.testing.assert_array_equal(first, expected)  # the log mode's base is the repulsive base here
    with pytest.raises(ConfigError, match=r"recipe 'residual' has no name chosen for .*'greedy-squeeze'.*--name"):
        ship.main([str(run), "--agents", str(tmp_path / "agents")])  # names are chosen, not built from options
    ship.main([str(run), "--agents", str(tmp_path / "agents"), "--name", "ppo-set-residual-greedy-squeeze-log"])
    (agent,) = load_manifest(tmp_path / "agents")
    assert agent.name == "ppo-set-residual-greedy-squeeze-log"
    assert (agent.recipe, agent.recipe_params) == ("residual", {"base": "greedy-squeeze", "scale": SCALE})
    assert (agent.base, agent.residual_scale) == ("greedy-squeeze", SCALE)
    assert "--residual-base greedy-squeeze" in agent.record["command"]
    assert isinstance(make_policy(agent.name, ActuatorNetVectorEnv(1, observation="set"), agent), ResidualPolicy)


def shipped_residual(folder: Path) -> AgentEntry:
    """A fresh greedy-squeeze residual agent written to ``folder`` with its manifest, as loaded."""
    train_env = ResidualVecEnv(ActuatorNetSB3VecEnv(2, **ENV_KWARGS), "greedy-squeeze", SCALE)
    residual_model(train_env).save(folder / "r.zip")
    entry = {
        "algo": "ppo", "name": "ppo-residual", "seed": 0, "file": "r.zip", "tasks": ["hold"], "observation": "set",
        "amplitude_mode": "log", "residual": {"base": "greedy-squeeze", "scale": SCALE},
    }  # fmt: skip
    (folder / "manifest.json").write_text(json.dumps({"agents": [entry]}))
    (agent,) = load_manifest(folder)
    return agent


def test_a_shipped_residual_agent_loads_from_the_manifest_for_twelve_actuators(tmp_path: Path) -> None:
    agent = shipped_residual(tmp_path)
    assert (agent.base, agent.residual_scale) == ("greedy-squeeze", SCALE)
    env = ActuatorNetVectorEnv(3, scenario="random-12", task="hold", observation="set")  # repulsive, 12 actuators
    policy = make_policy(agent.name, env, agent)
    assert isinstance(policy, ResidualPolicy)
    obs, _ = env.reset(seed=[4, 5, 6])
    actions = policy.act(obs, env.policy_view())
    base = GreedySqueeze().act(obs, env.policy_view())
    assert actions.shape == (3, 12)
    np.testing.assert_allclose(actions, base, atol=1e-5)  # through the log mode and back


def test_the_comparison_runs_a_shipped_residual_agent(tmp_path: Path) -> None:
    from training.comparison.batches import _fits
    from training.comparison.suite import build_suite

    agent = shipped_residual(tmp_path)
    cases = tuple(build_suite(1, ["hold"], ["random-12"]))
    assert _fits(agent, cases)  # checked against its residual spaces, not refused as "other spaces"


@pytest.mark.parametrize("value", ["nope", "PCS", ""])
def test_an_unknown_base_is_refused_by_name(value: str) -> None:
    with pytest.raises(ConfigError, match=repr(value)):
        check_base(value)


@pytest.mark.parametrize("value", [0.0, -0.1, 2.5, float("nan")])
def test_a_scale_outside_its_range_is_refused(value: float) -> None:
    with pytest.raises(ConfigError, match="residual scale"):
        check_scale(value)


def test_residual_configurations_that_do_not_fit_are_refused() -> None:
    with pytest.raises(ConfigError, match="--observation vector"):
        check_run(Args(residual_base="pcs", observation="vector"))
    with pytest.raises(ConfigError, match="--algo sac"):
        check_run(Args(residual_base="pcs", observation="set", algo="sac"))
    with pytest.raises(ConfigError, match="'nope'"):
        check_run(Args(residual_base="nope", observation="set"))
    with pytest.raises(ConfigError, match="set observation"):
        residual_space(ActuatorNetSB3VecEnv(1).observation_space)
    space = ActuatorNetSB3VecEnv(1, observation="set-squeeze").observation_space
    with pytest.raises(ValueError, match="extra_columns=1"):
        SetActorCriticPolicy(space, ACTIONS, lambda _: 1e-3, squeeze_gate=True, extra_columns=1)
