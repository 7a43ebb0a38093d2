"""Starting RL from an imitation policy: the critic warm-up freezes exactly the actor, the KL anchor pulls
the policy back toward its start, and the options refuse what they cannot do."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

import training.networks.set_policy  # noqa: F401  (registers "SetPolicy")
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.step.actions import LOG_DECADES
from training.networks.set_policy import ExponentialHead, GatedSqueezeHead
from training.recipes import check_run
from training.rl.config import HYPERPARAMS_FILE, load_hyperparams, with_overrides
from training.rl.finetune import (
    CriticWarmup,
    ImitationAnchor,
    actor_parameters,
    exponential_head_state,
    init_kwargs,
    init_policy,
    init_policy_kwargs,
    log_mode_kwargs,
    log_mode_state,
    recorded_amplitude_mode,
    start_from,
)
from training.train import Args, make_model, parse_overrides

N_STEPS = 16  # per env and update: 64 samples with 4 envs


def _model(learning_rate: float = 3e-4) -> PPO:
    env = ActuatorNetSB3VecEnv(4, scenario="random", observation="set")
    env.seed(0)
    return PPO("SetPolicy", env, n_steps=N_STEPS, batch_size=32, n_epochs=1, learning_rate=learning_rate, seed=0)


def _snapshot(parameters: Any) -> list[th.Tensor]:
    return [p.detach().clone() for p in parameters]


def _changed(before: list[th.Tensor], parameters: Any) -> list[bool]:
    return [not th.equal(b, p) for b, p in zip(before, parameters, strict=True)]


def test_the_actor_parameters_are_all_but_the_critics() -> None:
    policy = _model().policy
    actor = {id(p) for p in actor_parameters(policy)}
    critic = {id(p) for p in policy.mlp_extractor.critic.parameters()} | {id(p) for p in policy.value_net.parameters()}  # type: ignore[union-attr]
    assert actor
    assert critic
    assert actor.isdisjoint(critic)
    assert actor | critic == {id(p) for p in policy.parameters()}
    assert id(policy.log_std) in actor


def test_the_critic_warmup_moves_only_the_critic_then_releases_the_actor() -> None:
    model = _model()
    policy = model.policy
    actor = actor_parameters(policy)
    critic = [p for p in policy.parameters() if all(p is not a for a in actor)]
    actor_before, critic_before = _snapshot(actor), _snapshot(critic)
    warmup = CriticWarmup(steps=2 * N_STEPS * 4)  # two rollouts
    model.learn(2 * N_STEPS * 4, callback=warmup)
    assert not any(_changed(actor_before, actor))
    assert all(_changed(critic_before, critic))
    model.learn(N_STEPS * 4, callback=warmup, reset_num_timesteps=False)  # past the warm-up
    assert any(_changed(actor_before, actor))


def test_the_anchor_alone_pulls_a_perturbed_policy_back_toward_its_start() -> None:
    model = _model(learning_rate=0.0)  # PPO's own steps move nothing: only the anchor acts
    reference = PPO("SetPolicy", model.env, seed=0).policy  # type: ignore[arg-type]
    reference.load_state_dict(model.policy.state_dict())
    with th.no_grad():
        for p in model.policy.action_net.parameters():
            p.add_(0.5)
    env = ActuatorNetSB3VecEnv(4, scenario="random", observation="set")
    env.seed(1)
    states = th.as_tensor(np.concatenate([env.reset(), env.step(np.zeros((4, 8), np.float32))[0]]))

    def kl() -> float:
        with th.no_grad():
            ref, cur = (
                reference.get_distribution(states).distribution,
                model.policy.get_distribution(states).distribution,
            )
            return float(th.distributions.kl_divergence(ref, cur).sum(dim=-1).mean())  # type: ignore[arg-type]  # both Normal

    before = kl()
    anchor = ImitationAnchor(reference, weight=1.0, halflife=10**9, learning_rate=3e-4)
    model.learn(8 * N_STEPS * 4, callback=anchor)
    assert len(anchor.history) == 8
    assert before > 1.0
    assert kl() < 0.5 * before  # on states the anchor never trained on


def test_the_anchor_weight_halves_every_halflife() -> None:
    anchor = ImitationAnchor(_model().policy, weight=2.0, halflife=100, learning_rate=1e-3)
    anchor.num_timesteps = 300
    assert anchor.current_weight() == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"algo": "sac", "init": "agents/dagger_reach_s0.zip"}, "are for ppo"),
        ({"anchor_weight": 1.0}, "pass --init too"),
    ],
)
def test_fine_tuning_options_refuse_what_they_cannot_do(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        check_run(Args(**kwargs))


def test_an_override_sets_the_exploration_a_fine_tuning_starts_from(tmp_path: Path) -> None:
    overrides = parse_overrides("log_std_init=-4.6, learning_rate=1e-4, target_kl=0.01")
    assert overrides == {"log_std_init": -4.6, "learning_rate": 1e-4, "target_kl": 0.01}
    args = Args(algo="ppo", observation="set", scenario="random", init="agents/dagger_hold_s0.zip", n_envs=2)
    hp = with_overrides(load_hyperparams("ppo", "random", Path(args.hyperparams), "set"), overrides)
    env = ActuatorNetSB3VecEnv(2, scenario="random", observation="set")
    model = make_model(args, env, tmp_path, hp)
    assert th.allclose(model.policy.log_std, th.tensor(-4.6))  # type: ignore[arg-type]
    assert model.learning_rate == pytest.approx(1e-4)
    assert model.target_kl == pytest.approx(0.01)  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("text", "message"),
    [("log_std_init", "is not NAME=VALUE"), ("=3", "is not NAME=VALUE"), ("gamma=0.9,gamma=0.8", "given twice")],
)
def test_a_malformed_override_is_named(text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_overrides(text)


def test_an_override_of_an_unknown_or_mistyped_hyperparameter_is_named() -> None:
    hp = load_hyperparams("ppo", "random", HYPERPARAMS_FILE, "set")
    with pytest.raises(ConfigError, match=r"unknown hyperparameter\(s\) \['log_std'\]"):
        with_overrides(hp, parse_overrides("log_std=-2"))
    with pytest.raises(ConfigError, match="n_epochs"):
        with_overrides(hp, parse_overrides("n_epochs=many"))


def test_an_imitation_policy_in_the_log_mode_sets_the_same_amplitudes() -> None:
    file = "agents/dagger_hold_s0.zip"  # a set policy with an exponential head over 3 decades
    repulsive = ActuatorNetSB3VecEnv(4, scenario="random", observation="set", task="hold")
    log = ActuatorNetSB3VecEnv(4, scenario="random", observation="set", task="hold", amplitude_mode="log")
    repulsive.seed(3)
    observations = repulsive.reset()
    reference = init_policy(file, repulsive, None)
    model = PPO("SetPolicy", log, policy_kwargs=log_mode_kwargs(init_policy_kwargs(file, log), file), seed=0)
    start_from(model, reference, file, log_mode=True)
    action = np.clip(reference.predict(observations, deterministic=True)[0], -1.0, 1.0)
    z = np.clip(model.predict(observations, deterministic=True)[0], -1.0, 1.0)
    amplitude_log = (10.0 ** (LOG_DECADES * (z + 1.0) / 2.0) - 1.0) / (10.0**LOG_DECADES - 1.0)  # the env's map
    np.testing.assert_allclose(amplitude_log, (action + 1.0) / 2.0, atol=1e-6)
    assert np.ptp(amplitude_log) > 0.1  # not all off: a real comparison


def test_the_log_mode_refuses_a_policy_whose_head_is_not_its_map() -> None:
    with pytest.raises(ConfigError, match="exponential over 3 decades"):
        log_mode_kwargs({"hidden": 64, "amplitude_decades": None}, "agents/ppo-set_reach_s0.zip")
    with pytest.raises(ConfigError, match="--amplitude-mode must be one of"):
        Args(amplitude_mode="exp")


def test_a_log_mode_agent_sets_the_same_amplitudes_in_a_repulsive_env() -> None:
    from actuator_env.envs.vector import ActuatorNetVectorEnv
    from actuator_env.step.actions import amplitudes_of
    from training.agents.policies import ModelPolicy

    file = "agents/dagger_reach_s0.zip"
    envs = {
        mode: ActuatorNetVectorEnv(4, scenario="random", observation="set", amplitude_mode=mode)
        for mode in ("log", "repulsive")
    }
    learner = ActuatorNetSB3VecEnv(4, scenario="random", observation="set", amplitude_mode="log")
    model = PPO("SetPolicy", learner, policy_kwargs=log_mode_kwargs(init_policy_kwargs(file, learner), file))
    start_from(model, init_policy(file, envs["log"], None), file, log_mode=True)
    policy = ModelPolicy(model, amplitude_mode="log")
    applied = {}
    for mode, env in envs.items():
        observation, _ = env.reset(seed=5)
        actions = policy.act(observation, env.policy_view())
        applied[mode] = env.step(actions)[4]["amplitudes"]
        if mode == "log":
            np.testing.assert_array_equal(actions, model.predict(observation, deterministic=True)[0])  # untouched
    np.testing.assert_allclose(applied["repulsive"], applied["log"], atol=1e-6)
    assert np.ptp(applied["log"]) > 0.1
    assert np.allclose(amplitudes_of(np.array([-1.0]), "log"), 0.0)


def test_a_linear_head_continues_only_in_the_mode_its_record_names(tmp_path: Path) -> None:
    shipped = "agents/ppo-set-ft-log_hold_s0.zip"  # linear head, log mode in agents/manifest.json
    assert recorded_amplitude_mode(shipped) == "log"
    assert recorded_amplitude_mode("agents/ppo-set_hold_s0.zip") == "repulsive"
    linear: dict[str, object] = {"hidden": 64, "amplitude_decades": None}
    assert init_kwargs(linear, shipped, "log") == (linear, False)  # the weights as they are
    with pytest.raises(ConfigError, match=r"acts in amplitude mode 'log' \(its record\), this run in 'repulsive'"):
        init_kwargs(linear, shipped, "repulsive")
    exponential: dict[str, object] = {"hidden": 64, "amplitude_decades": LOG_DECADES}
    assert init_kwargs(exponential, "agents/dagger_hold_s0.zip", "log") == (
        {**exponential, "amplitude_decades": None},
        True,
    )
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "args.json").write_text('{"amplitude_mode": "mixed"}', encoding="utf-8")
    assert recorded_amplitude_mode(run / "checkpoints" / "model_100_steps.zip") == "mixed"
    assert recorded_amplitude_mode(run / "model.zip") == "mixed"
    stray = tmp_path / "stray" / "model.zip"
    assert recorded_amplitude_mode(stray) is None
    with pytest.raises(ConfigError, match=r"no manifest\.json or args\.json beside it"):
        init_kwargs(linear, stray, "log")
    assert init_kwargs(linear, stray, "repulsive") == (linear, False)


def test_a_log_mode_set_agent_starts_an_imitation_on_set_squeeze_acting_the_same() -> None:
    from training.imitate import Args as ImitateArgs
    from training.imitate import start_state

    file = "agents/ppo-set-ft-log_hold_s0.zip"  # log mode, linear head, trained on observation="set"
    env = ActuatorNetSB3VecEnv(4, scenario="random", task="hold", observation="set-squeeze")
    env.seed(1)
    observations = env.reset()
    student = PPO("SetPolicy", env, policy_kwargs={"hidden": 64, "amplitude_decades": LOG_DECADES}, device="cpu")
    fresh = student.policy.state_dict()
    student.policy.load_state_dict(start_state(ImitateArgs(task="hold", init=file, observation="set-squeeze"), fresh))
    amplitude = (np.clip(student.predict(observations, deterministic=True)[0], -1.0, 1.0) + 1.0) / 2.0
    as_trained = observations.copy()
    as_trained[:, 1:, 9] = 1.0  # what the agent read in "set": the constant column
    z = np.clip(PPO.load(file, device="cpu").predict(as_trained, deterministic=True)[0], -1.0, 1.0)
    np.testing.assert_allclose(amplitude, (10.0 ** (LOG_DECADES * (z + 1.0) / 2.0) - 1.0) / 999.0, atol=1e-6)
    assert np.ptp(observations[:, 1:, 9]) > 0.1  # the squeeze column really differs from the constant
    with pytest.raises(ConfigError, match="has a linear head: it must be a log-mode agent"):
        start_state(ImitateArgs(task="hold", init="agents/ppo-set_hold_s0.zip"), fresh)


def test_the_exponential_head_state_inverts_the_log_mode_state() -> None:
    reference = PPO.load("agents/dagger_hold_s0.zip", device="cpu").policy
    state = reference.state_dict()
    back = exponential_head_state(log_mode_state(reference))
    assert list(back) == list(state)
    assert all(th.equal(back[name], state[name]) for name in state)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"teacher": "agent+squeeze"}, "--teacher agent\\+squeeze and --teacher-agent FILE go together"),
        ({"teacher": "agent+squeeze+mpc"}, "--teacher agent\\+squeeze\\+mpc and --teacher-agent FILE go together"),
        ({"teacher_agent": "agents/dagger_hold_s0.zip"}, "go together"),
        ({"observation": "vector"}, "--observation must be one of \\['set', 'set-squeeze'\\]"),
        ({"teacher": "pcs", "teacher_settings": '{"draws": 8}'}, "--teacher-settings is for the planner teachers"),
        ({"teacher": "mpc", "teacher_settings": "draws=8"}, "--teacher-settings must be JSON, got 'draws=8'"),
        ({"teacher": "mpc", "teacher_settings": "[8]"}, "must be a JSON object of MPCSettings fields, got \\[8\\]"),
        ({"teacher": "mpc", "teacher_settings": '{"drawz": 8}'}, "--teacher-settings.*drawz"),
        (
            {"teacher": "mpc", "teacher_settings": '{"engage_radius": 0}'},
            "--teacher-settings: .*engage_radius must be > 0",
        ),
        ({"teacher": "mpc", "deviation_weight": 0.0}, "--deviation-weight must be a finite number > 0, got 0.0"),
        (
            {"teacher": "mpc", "deviation_weight": float("nan")},
            "--deviation-weight must be a finite number > 0, got nan",
        ),
        ({"teacher": "pcs", "deviation_weight": 5.0}, "--deviation-weight is for the planner teachers"),
    ],
)
def test_imitation_options_that_do_not_fit_are_refused(kwargs: dict[str, Any], message: str) -> None:
    from training.imitate import Args as ImitateArgs

    with pytest.raises(ConfigError, match=message):
        ImitateArgs(**kwargs)


def test_the_clipped_z_error_ignores_what_the_env_clips_anyway() -> None:
    from training.imitate import z_error

    z = th.tensor([-3.0, -3.0, -0.5, 1.5, 0.5, 1.2])
    target = th.tensor([-1.0, -0.2, -1.0, 1.0, 1.0, -1.0])
    np.testing.assert_allclose(z_error(z, target, clip=False).numpy(), (z - target).numpy())
    np.testing.assert_allclose(z_error(z, target, clip=True).numpy(), [0.0, -2.8, 0.5, 0.0, -0.5, 2.2])


def test_the_clipped_fit_sees_no_error_where_the_env_clips_to_the_label() -> None:
    from training.imitate import Args as ImitateArgs
    from training.imitate import fit

    env = ActuatorNetSB3VecEnv(4, scenario="random", observation="set")
    model = PPO("SetPolicy", env, policy_kwargs={"amplitude_decades": LOG_DECADES}, device="cpu")
    head = model.policy.action_net
    assert isinstance(head, ExponentialHead)
    with th.no_grad():  # z = 2 for every actuator: an action of 2 (10^4.5 - 1) / 999 - 1 = 62.3 unclipped
        head.head.linear.weight.zero_()
        head.head.linear.bias.fill_(2.0)
    observations = env.reset()
    labels = np.ones((4, 8), dtype=np.float32)  # full: where the env clips z = 2 to
    frozen = th.optim.Adam(model.policy.parameters(), lr=0.0)
    rng = np.random.default_rng(0)
    clipped = fit(model, frozen, observations, labels, ImitateArgs(epochs=1, z_clip=True), rng)
    unclipped = fit(model, frozen, observations, labels, ImitateArgs(epochs=1, z_weight=0.0), rng)
    action = 2.0 * (10.0 ** (LOG_DECADES * 1.5) - 1.0) / (10.0**LOG_DECADES - 1.0) - 1.0
    assert clipped == 0.0
    assert unclipped == pytest.approx((action - 1.0) ** 2, rel=1e-5)


def test_the_weighted_fit_is_the_weighted_mean_of_each_labels_error() -> None:
    from training.imitate import Args as ImitateArgs
    from training.imitate import fit

    env = ActuatorNetSB3VecEnv(4, scenario="random", observation="set")
    model = PPO("SetPolicy", env, policy_kwargs={"amplitude_decades": LOG_DECADES}, device="cpu")
    head = model.policy.action_net
    assert isinstance(head, ExponentialHead)
    with th.no_grad():  # z = 0 for every actuator: the action 2 (10^1.5 - 1) / 999 - 1
        head.head.linear.weight.zero_()
        head.head.linear.bias.fill_(0.0)
    observations = env.reset()
    labels = np.ones((4, 8), dtype=np.float32)
    labels[0] = -1.0
    frozen = th.optim.Adam(model.policy.parameters(), lr=0.0)
    args = ImitateArgs(epochs=1, z_weight=0.0)
    action = 2.0 * (10.0**1.5 - 1.0) / (10.0**LOG_DECADES - 1.0) - 1.0
    off, full = (action + 1.0) ** 2, (action - 1.0) ** 2
    rng = np.random.default_rng(0)
    weighted = fit(model, frozen, observations, labels, args, rng, np.array([3.0, 1.0, 1.0, 1.0], dtype=np.float32))
    assert weighted == pytest.approx((3 * off + 3 * full) / 6, rel=1e-5)
    assert fit(model, frozen, observations, labels, args, rng) == pytest.approx((off + 3 * full) / 4, rel=1e-5)
    without_first = fit(model, frozen, observations, labels, args, rng, np.array([0, 1, 1, 1], dtype=np.float32))
    assert without_first == pytest.approx(full, rel=1e-5)


def test_the_labels_a_planner_teacher_changed_get_the_deviation_weight() -> None:
    from types import SimpleNamespace

    from training.imitate import Args as ImitateArgs
    from training.imitate import label_weights

    args = ImitateArgs(teacher="mpc", num_envs=3, deviation_weight=10.0)
    planner = SimpleNamespace(deviated=np.array([False, True, False]))
    np.testing.assert_array_equal(label_weights(planner, args), [1.0, 10.0, 1.0])
    np.testing.assert_array_equal(label_weights(object(), args), [1.0, 1.0, 1.0])  # a teacher that plans nothing


def test_a_gated_imitation_policy_in_the_log_mode_sets_the_same_amplitudes(tmp_path: Path) -> None:
    repulsive = ActuatorNetSB3VecEnv(4, scenario="random", observation="set-squeeze", task="hold")
    log = ActuatorNetSB3VecEnv(4, scenario="random", observation="set-squeeze", task="hold", amplitude_mode="log")
    repulsive.seed(3)
    observations = repulsive.reset()
    kwargs = {"hidden": 64, "amplitude_decades": LOG_DECADES, "squeeze_gate": True}
    gated = PPO("SetPolicy", repulsive, policy_kwargs=kwargs, seed=0, device="cpu")
    head = gated.policy.action_net
    assert isinstance(head, GatedSqueezeHead)
    with th.no_grad():  # a gate half open and a head that is not near zero: both parts count
        head.gate_output.bias.fill_(0.0)
        head.gate_output.weight.normal_(0.0, 1.0)
        head.correction_output.weight.normal_(0.0, 0.3)
        head.head.linear.weight.normal_(0.0, 0.5)
    gated.save(tmp_path / "gated.zip")
    file = tmp_path / "gated.zip"
    reference = init_policy(file, repulsive, None)
    model = PPO("SetPolicy", log, policy_kwargs=log_mode_kwargs(init_policy_kwargs(file, log), file), seed=0)
    start_from(model, reference, file, log_mode=True)
    action = np.clip(reference.predict(observations, deterministic=True)[0], -1.0, 1.0)
    z = np.clip(model.predict(observations, deterministic=True)[0], -1.0, 1.0)
    amplitude_log = (10.0 ** (LOG_DECADES * (z + 1.0) / 2.0) - 1.0) / (10.0**LOG_DECADES - 1.0)
    np.testing.assert_allclose(amplitude_log, (action + 1.0) / 2.0, atol=1e-6)
    assert np.ptp(amplitude_log) > 0.1


def test_set_squeeze_runs_take_the_set_hyperparameters() -> None:
    assert load_hyperparams("ppo", "random", observation="set-squeeze") == load_hyperparams(
        "ppo", "random", observation="set"
    )
    assert load_hyperparams("ppo", "random", observation="set") != load_hyperparams("ppo", "random")


def test_the_set_observation_an_agent_reads_is_the_one_its_record_names(tmp_path: Path) -> None:
    from training.rl.finetune import recorded_set_observation

    assert recorded_set_observation("agents/ppo-set-ft-log_hold_s0.zip") == "set"
    assert recorded_set_observation("agents/dagger-agent-squeeze-gate-2_hold_s0.zip") == "set-squeeze"
    assert recorded_set_observation(tmp_path / "unrecorded.zip") == "set"  # no record: the set kind
    run = tmp_path / "run"
    run.mkdir()
    (run / "args.json").write_text('{"observation": "vector"}', encoding="utf-8")
    with pytest.raises(ConfigError, match="its record says observation 'vector', not one of the set kinds"):
        recorded_set_observation(run / "model.zip")
