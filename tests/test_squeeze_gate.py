"""The squeeze gate (:class:`training.networks.set_policy.GatedSqueezeHead`): open it sets the squeeze column's
amplitudes, shut the head's; it follows a permutation of the actuators; an imitation started from an
agent without it acts as that agent; its fit can leave everything but the gate where it is."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import DiagGaussianDistribution

import training.networks.set_policy  # noqa: F401  (registers "SetPolicy")
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.step.actions import LOG_DECADES
from actuator_env.step.observation import SQUEEZE_COLUMN
from training.agents.model_files import load_agent
from training.networks.set_policy import GATE_INIT_BIAS, SQUEEZE_HEAD_PREFIXES, GatedSqueezeHead

PERMUTATION = np.array([3, 7, 0, 5, 1, 6, 2, 4])
AGENT = "agents/ppo-set-ft-log_hold_s0.zip"  # log mode, linear head, trained on observation="set"


def log_amplitude(z: np.ndarray) -> np.ndarray:
    """The log mode's amplitude of action ``z`` (its documented map, clipped as the env clips)."""
    z = np.clip(z, -1.0, 1.0)
    return np.asarray((10.0 ** (LOG_DECADES * (z + 1.0) / 2.0) - 1.0) / (10.0**LOG_DECADES - 1.0))


def head(model: PPO) -> GatedSqueezeHead:
    """The model's gated head (typed)."""
    action_net = model.policy.action_net
    assert isinstance(action_net, GatedSqueezeHead)
    return action_net


@pytest.fixture(scope="module")
def env() -> ActuatorNetSB3VecEnv:
    env = ActuatorNetSB3VecEnv(4, scenario="random", task="hold", observation="set-squeeze")
    env.seed(1)
    return env


def gated(env: ActuatorNetSB3VecEnv, decades: float | None = LOG_DECADES) -> PPO:
    kwargs = {"hidden": 64, "amplitude_decades": decades, "squeeze_gate": True}
    model = PPO("SetPolicy", env, policy_kwargs=kwargs, seed=0, device="cpu")
    with th.no_grad():  # a head that is not near zero, so "shut" and "open" differ
        for p in head(model).head.parameters():
            p.normal_(0.0, 0.5)
    return model


def set_gate(model: PPO, bias: float) -> None:
    with th.no_grad():
        head(model).gate_output.bias.fill_(bias)


def test_an_open_gate_sets_the_squeeze_and_a_shut_one_the_head(env: ActuatorNetSB3VecEnv) -> None:
    observations = env.reset()
    squeeze = observations[:, 1:, SQUEEZE_COLUMN]
    assert np.ptp(squeeze) > 0.1  # a real squeeze column, not a constant
    model = gated(env)
    set_gate(model, 40.0)
    actions = model.predict(observations, deterministic=True)[0]
    np.testing.assert_allclose((actions + 1.0) / 2.0, squeeze, atol=1e-5)  # repulsive: a = (x + 1) / 2
    # Shut, it is the exponential head over the same network.
    set_gate(model, -40.0)
    plain = PPO("SetPolicy", env, policy_kwargs={"hidden": 64, "amplitude_decades": LOG_DECADES}, device="cpu")
    plain.policy.load_state_dict(
        {k: v for k, v in model.policy.state_dict().items() if not k.startswith(SQUEEZE_HEAD_PREFIXES)}
    )
    shut = plain.predict(observations, deterministic=True)[0]
    np.testing.assert_allclose(model.predict(observations, deterministic=True)[0], shut, atol=1e-6)
    assert np.abs(actions - shut).max() > 0.1


def test_an_open_gate_adds_its_correction_to_the_squeeze(env: ActuatorNetSB3VecEnv) -> None:
    observations = env.reset()
    model = gated(env, decades=None)  # z itself: the correction is a shift in z
    set_gate(model, 40.0)
    with th.no_grad():
        head(model).correction_output.bias.fill_(0.25)
    z = model.predict(observations, deterministic=True)[0]
    squeeze = observations[:, 1:, SQUEEZE_COLUMN]
    z_squeeze = 2.0 * np.log10(1.0 + squeeze * (10.0**LOG_DECADES - 1.0)) / LOG_DECADES - 1.0
    np.testing.assert_allclose(z, np.clip(z_squeeze + 0.25, -1.0, 1.0), atol=1e-5)


def test_without_decades_the_gate_outputs_the_log_modes_action(env: ActuatorNetSB3VecEnv) -> None:
    observations = env.reset()
    model = gated(env, decades=None)
    set_gate(model, 40.0)
    z = model.predict(observations, deterministic=True)[0]
    np.testing.assert_allclose(log_amplitude(z), observations[:, 1:, SQUEEZE_COLUMN], atol=1e-5)
    assert z.min() >= -1.0 - 1e-6  # an actuator off in the squeeze is exactly off: z = -1


def test_the_gate_follows_a_permutation_of_the_actuators(env: ActuatorNetSB3VecEnv) -> None:
    observations = env.reset()
    model = gated(env)
    with th.no_grad():
        head(model).gate_output.weight.normal_(0.0, 1.0)
        head(model).gate_output.bias.fill_(0.0)
        head(model).correction_output.weight.normal_(0.0, 0.3)
    opening = head(model).opening
    latent = model.policy.mlp_extractor.forward_actor(th.as_tensor(observations).flatten(1))
    assert float(opening(latent).detach().std()) > 0.05  # the gate differs from actuator to actuator
    moved = observations.copy()
    moved[:, 1:] = observations[:, 1:][:, PERMUTATION]
    actions = model.predict(observations, deterministic=True)[0]
    np.testing.assert_allclose(model.predict(moved, deterministic=True)[0], actions[:, PERMUTATION], atol=1e-5)


def test_a_gated_model_saves_and_loads_with_its_gate(env: ActuatorNetSB3VecEnv, tmp_path: Path) -> None:
    observations = env.reset()
    model = gated(env)
    set_gate(model, 0.3)
    model.save(tmp_path / "gated.zip")
    loaded = load_agent("ppo", tmp_path / "gated.zip", env)
    head(loaded)
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )


def _imitation_args(**kwargs: Any) -> Any:
    from training.imitate import Args

    return Args(task="hold", init=AGENT, observation="set-squeeze", squeeze_gate=True, **kwargs)


def test_an_imitation_with_the_gate_starts_as_the_agent_it_starts_from(env: ActuatorNetSB3VecEnv) -> None:
    from training.imitate import start_state

    observations = env.reset()
    student = gated(env)
    fresh = student.policy.state_dict()
    student.policy.load_state_dict(start_state(_imitation_args(), fresh))
    assert float(head(student).gate_output.bias.detach()[0]) == GATE_INIT_BIAS
    amplitude = (np.clip(student.predict(observations, deterministic=True)[0], -1.0, 1.0) + 1.0) / 2.0
    as_trained = observations.copy()
    as_trained[:, 1:, SQUEEZE_COLUMN] = 1.0  # what the agent read in "set": the constant column
    with th.no_grad():  # the agent's z before predict clips it to the action space
        agent = PPO.load(AGENT, device="cpu").policy
        z = agent.get_distribution(th.as_tensor(as_trained)).get_actions(deterministic=True).numpy()
    # Shut, the gate mixes in sigmoid(GATE_INIT_BIAS) of the squeeze's z: exactly that, and no more.
    off = 1.0 / (1.0 + np.exp(-GATE_INIT_BIAS))
    squeeze = observations[:, 1:, SQUEEZE_COLUMN]
    z_squeeze = 2.0 * np.log10(1.0 + squeeze * (10.0**LOG_DECADES - 1.0)) / LOG_DECADES - 1.0
    np.testing.assert_allclose(amplitude, log_amplitude(z + off * (z_squeeze - z)), atol=1e-5)
    assert np.abs(amplitude - log_amplitude(z)).max() < 0.05  # close to the agent it starts from


def test_a_gated_start_without_the_gate_is_refused(env: ActuatorNetSB3VecEnv, tmp_path: Path) -> None:
    from training.imitate import Args, start_state

    model = gated(env)
    model.save(tmp_path / "gated.zip")
    args = Args(task="hold", init=str(tmp_path / "gated.zip"), observation="set-squeeze")
    with pytest.raises(ConfigError, match="has a squeeze gate: pass --squeeze-gate"):
        start_state(args, model.policy.state_dict())


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"squeeze_gate": True}, "--squeeze-gate reads the squeeze column: it needs --observation set-squeeze"),
        ({"trunk_learning_rate": 0.0}, "--trunk-learning-rate 0 needs --squeeze-gate"),
    ],
)
def test_gate_options_that_do_not_fit_are_refused(kwargs: dict[str, Any], message: str) -> None:
    from training.imitate import Args

    with pytest.raises(ConfigError, match=message):
        Args(**kwargs)


def test_a_frozen_trunk_fits_the_gate_alone(env: ActuatorNetSB3VecEnv) -> None:
    from training.imitate import fit, parameter_groups
    from training.networks.set_policy import GATE_PREFIX

    observations = np.concatenate([env.reset(), env.step(np.zeros((4, 8), np.float32))[0]])
    labels = 2.0 * observations[:, 1:, SQUEEZE_COLUMN] - 1.0  # the squeeze: the gate should open
    model = gated(env)
    args = _imitation_args(trunk_learning_rate=0.0, epochs=20, batch_size=8)
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    optimizer = th.optim.Adam(parameter_groups(model, args))
    targets = labels.astype(np.float32)
    first = fit(model, optimizer, observations, targets, _imitation_args(epochs=1), np.random.default_rng(0))
    last = fit(model, optimizer, observations, targets, args, np.random.default_rng(0))
    after = model.policy.state_dict()
    moved = sorted(k for k in after if not th.equal(after[k], before[k]))
    assert moved == sorted(f"{GATE_PREFIX}{k}" for k in ("0.bias", "0.weight", "2.bias", "2.weight"))
    assert last < first


def test_a_gated_student_ships_under_a_name_of_its_own_and_a_command_that_runs(tmp_path: Path) -> None:
    import shlex
    from dataclasses import asdict

    from actuator_env.cli import dataclass_parser
    from training.imitate import Args
    from training.ship import imitation_entry

    summary = {"wall_time_s": 1.0, "best_phase": "dagger 3", "validation_success": 0.5}
    for gate, name in ((False, "dagger-agent-squeeze"), (True, "dagger-agent-squeeze-gate")):
        args = Args(task="hold", teacher="agent+squeeze", teacher_agent=AGENT, observation="set-squeeze",
                    squeeze_gate=gate, z_clip=True, trunk_learning_rate=1e-4 if gate else -1.0)  # fmt: skip
        shipped = imitation_entry(tmp_path, asdict(args), summary)
        assert (shipped["name"], shipped["file"]) == (name, f"{name}_hold_s0.zip")
        words = shlex.split(shipped["command"])
        assert words[:3] == ["python", "-m", "training.imitate"]
        parsed = dataclass_parser(Args, None).parse_args(words[3:])
        assert Args(**vars(parsed)) == args  # the shipped command reproduces the run's arguments


def gaussian(model: PPO, observations: th.Tensor) -> DiagGaussianDistribution:
    """The policy's action distribution at ``observations``."""
    with th.no_grad():
        distribution = model.policy.get_distribution(observations)
    assert isinstance(distribution, DiagGaussianDistribution)
    return distribution


def exploring(env: ActuatorNetSB3VecEnv, fraction: float) -> PPO:
    """A gated log-mode policy at log-std -2 whose gate keeps ``fraction`` of it where it is open."""
    kwargs = {"hidden": 64, "amplitude_decades": None, "squeeze_gate": True, "open_gate_exploration": fraction}
    return PPO("SetPolicy", env, policy_kwargs={**kwargs, "log_std_init": -2.0}, seed=0, device="cpu")


def test_exploration_shrinks_where_the_gate_is_open(env: ActuatorNetSB3VecEnv) -> None:
    observations = th.as_tensor(env.reset())
    model = exploring(env, 0.1)
    sigma = float(np.exp(-2.0))
    for bias, expected in ((40.0, 0.1 * sigma), (-40.0, sigma)):
        set_gate(model, bias)
        np.testing.assert_allclose(gaussian(model, observations).distribution.stddev.numpy(), expected, rtol=1e-5)
    # Half open: sigma (1 - 0.9 / 2); the log-probability is the Gaussian's with that deviation.
    set_gate(model, 0.0)
    distribution = gaussian(model, observations)
    actions = distribution.distribution.mean + 0.01
    with th.no_grad():
        log_prob = distribution.log_prob(actions).numpy()
    std = sigma * (1.0 - 0.9 * 0.5)
    np.testing.assert_allclose(distribution.distribution.stddev.numpy(), std, rtol=1e-5)
    n = actions.shape[1]
    expected = -n * (0.5 * (0.01 / std) ** 2 + np.log(std) + 0.5 * np.log(2.0 * np.pi))
    np.testing.assert_allclose(log_prob, expected, rtol=1e-5)


def test_exploration_at_one_is_the_shared_deviation_and_the_mean_is_unchanged(env: ActuatorNetSB3VecEnv) -> None:
    observations = env.reset()
    spared, plain = exploring(env, 0.1), exploring(env, 1.0)
    plain.policy.load_state_dict(spared.policy.state_dict())
    set_gate(spared, 40.0)
    set_gate(plain, 40.0)
    np.testing.assert_array_equal(
        spared.predict(observations, deterministic=True)[0], plain.predict(observations, deterministic=True)[0]
    )
    std = gaussian(plain, th.as_tensor(observations)).distribution.stddev.numpy()
    np.testing.assert_allclose(std, np.exp(-2.0), rtol=1e-6)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"squeeze_gate": True, "open_gate_exploration": 0.0}, "open_gate_exploration must be in"),
    ({"squeeze_gate": True, "open_gate_exploration": 1.5}, "open_gate_exploration must be in"),
    ({"open_gate_exploration": 0.5}, "needs squeeze_gate=True"),
])  # fmt: skip
def test_bad_exploration_fractions_are_refused(env: ActuatorNetSB3VecEnv, kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PPO("SetPolicy", env, policy_kwargs={"hidden": 16, **kwargs}, device="cpu")


def test_a_run_from_a_file_takes_the_runs_exploration(tmp_path: Path, env: ActuatorNetSB3VecEnv) -> None:
    """The file's network, the run's exploration: a file saved with one fraction, a run with another."""
    from training.train import parse_args, train

    kwargs = {"hidden": 64, "amplitude_decades": LOG_DECADES, "squeeze_gate": True, "open_gate_exploration": 0.5}
    PPO("SetPolicy", env, policy_kwargs=kwargs, seed=0, device="cpu").save(tmp_path / "gated.zip")
    args = parse_args([
        "--algo", "ppo", "--observation", "set-squeeze", "--scenario", "random", "--task", "hold",
        "--timesteps", "64", "--init", str(tmp_path / "gated.zip"), "--amplitude-mode", "log",
        "--eval-freq", "100000", "--threads", "1", "--out", str(tmp_path),
    ])  # fmt: skip
    run = train(args, {"open_gate_exploration": 0.25, "n_steps": 16, "batch_size": 16})
    model = PPO.load(run / "model.zip", device="cpu")
    assert model.policy.open_gate_exploration == 0.25
    assert model.policy.squeeze_gate  # the file's network
