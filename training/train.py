"""Train a Stable-Baselines3 agent on ActuatorNet, top to bottom (CleanRL style).

Usage::

    python -m training.train --algo ppo --timesteps 200000 --seed 0
    python -m training.train --algo sac --her        # SAC + HER on ActuatorNetGoal-v0
    tensorboard --logdir runs                         # watch it
    python -m training.train --algo ppo --resume runs/<run>/checkpoints/<file>.zip
    python -m training.train --task hold --observation set --residual-base pcs --amplitude-mode log  # corrects PCS

A run folder ``runs/<task>-<observation>-<scenario>__<algo>__s<seed>__<time>`` holds ``args.json``,
TensorBoard logs, periodic checkpoints (with the replay buffer for off-policy algorithms),
``evaluations.npz`` (the periodic evaluation's success on validation layouts the run never trains on,
:mod:`training.validation`) and the final ``model.zip``. For a family name, training draws the
family's layouts with the task's goal rate (hold: holdable goals only, as in the benchmark suite).
SIGINT (Ctrl-C) or SIGTERM saves ``checkpoints/interrupted.zip``
(whatever signal disposition the process inherited) and exits non-zero.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args

import numpy as np
import torch
import yaml
from stable_baselines3 import PPO, HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

import actuator_env  # registers the environments; its version goes into args.json
import training.set_policy  # noqa: F401  (registers the "SetPolicy" name)
from actuator_env.cli import Stopped, dataclass_parser, run_cli, stop_signals
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.step.actions import AMPLITUDE_MODES
from actuator_env.step.observation import OBSERVATION_KINDS, SET_KINDS, ObservationKind
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind
from training.atomic import atomic_write, atomic_write_text
from training.config import (
    ALGOS,
    HYPERPARAMS_FILE,
    Algo,
    Hyperparams,
    load_hyperparams,
    noise_range_option,
    parse_number,
    training_rewards,
    validation_levels,
    with_overrides,
)
from training.finetune import (
    CriticWarmup,
    ImitationAnchor,
    init_kwargs,
    init_policy,
    init_policy_kwargs,
    start_from,
)
from training.model_files import ALGORITHMS, load_agent
from training.residual import (
    BASE_COLUMNS,
    DEFAULT_SCALE,
    ResidualVecEnv,
    check_base,
    check_scale,
    residual_policy_maker,
    zero_correction,
)
from training.validation import ValidationCallback, validation_scenarios

ENV_IDS = {task: spec.env_id for task, spec in TASK_SPECS.items()}
EVAL_SEED_OFFSET = 10_000  # evaluation episodes draw from seeds apart from the training ones


@dataclass
class Args:
    """Command-line arguments of a training run."""

    algo: Algo = "ppo"
    """algorithm: ppo, sac or td3"""
    scenario: str = "paper-random"
    """scenario family: a preset name or a scenario JSON file"""
    noise: float = 1.0
    """noise level (1 = the environment's default)"""
    noise_range: str = ""
    """LOW,HIGH: each training episode at --noise times a level drawn from [LOW, HIGH] (empty: all at --noise)"""
    eval_noise: str = ""
    """validation noise levels, comma-separated factors on --noise like the range's (empty: 1)"""
    task: str = "reach"
    """task: reach (touch the goal) or hold (stay within the tolerance for the hold time)"""
    timesteps: int = 200_000
    """environment steps to train for"""
    seed: int = 0
    """seed of the run"""
    n_envs: int = 0
    """parallel environments (0 = from the hyperparameters file)"""
    hyperparams: str = str(HYPERPARAMS_FILE)
    """hyperparameters YAML file"""
    override: str = ""
    """hyperparameters replacing the file's: NAME=VALUE,... each value read as YAML (log_std_init=-4.6)"""
    her: bool = False
    """use HER replay on ActuatorNetGoal-v0 (sac and td3)"""
    observation: str = "vector"
    """observation kind: vector (MlpPolicy) or set (per-actuator rows, training.set_policy's SetPolicy)"""
    out: str = "runs"
    """folder holding run folders"""
    run_name: str = ""
    """run folder name (default: <env>__<algo>__s<seed>__<time>)"""
    eval_freq: int = 10_000
    """environment steps between evaluations"""
    eval_episodes: int = 64
    """validation layouts per evaluation (one episode each, in one vector env; --her runs them one by one)"""
    checkpoint_freq: int = 50_000
    """environment steps between checkpoints"""
    resume: str = ""
    """checkpoint .zip to resume from (its step counter continues)"""
    init: str = ""
    """PPO model file whose policy this run starts from (e.g. agents/dagger_reach_s0.zip; its network's shape)"""
    amplitude_mode: str = "repulsive"
    """how actions become amplitudes: repulsive (linear), mixed or log (exploration changes an amplitude by a factor)"""
    critic_warmup: int = 0
    """environment steps at the start during which only the critic learns (the actor is frozen)"""
    anchor_weight: float = 0.0
    """weight of KL(start policy || policy), pulled down after every rollout (needs --init; 0 = off)"""
    anchor_halflife: int = 250_000
    """environment steps over which the anchor's weight halves"""
    residual_base: str = ""
    """scripted policy whose actions the agent corrects (pcs, greedy-squeeze, ...; empty: none; training.residual)"""
    residual_scale: float = DEFAULT_SCALE
    """largest correction of a residual agent, in action units"""
    progress: bool = True
    """show a progress bar"""
    device: str = "cpu"
    """torch device"""
    threads: int = 0
    """torch CPU threads (0 = torch's default; 1 when running several trainings side by side)"""
    force: bool = False
    """replace a finished run of the same --run-name (without it, such a run is an error)"""
    env_id: str = field(init=False, default="ActuatorNet-v0")

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ConfigError(f"--algo must be one of {list(ALGOS)}, got {self.algo!r}")
        if self.her and self.algo == "ppo":
            raise ConfigError("--her needs an off-policy algorithm (sac or td3), got ppo")
        if self.task not in TASKS:
            raise ConfigError(f"--task must be one of {list(TASKS)}, got {self.task!r}")
        if self.amplitude_mode not in AMPLITUDE_MODES:
            raise ConfigError(f"--amplitude-mode must be one of {list(AMPLITUDE_MODES)}, got {self.amplitude_mode!r}")
        if self.observation not in OBSERVATION_KINDS:
            raise ConfigError(f"--observation must be one of {list(OBSERVATION_KINDS)}, got {self.observation!r}")
        if self.observation in SET_KINDS and self.her:
            raise ConfigError("--her needs the goal env, whose observation is the vector: drop --observation set")
        if (self.init or self.critic_warmup or self.anchor_weight) and self.algo != "ppo":
            raise ConfigError(f"--init, --critic-warmup and --anchor-weight are for ppo, got --algo {self.algo}")
        if self.residual_base:
            check_base(self.residual_base)
            check_scale(self.residual_scale)
            if self.algo != "ppo" or self.observation not in SET_KINDS or self.init:
                raise ConfigError(
                    "--residual-base trains a fresh PPO set policy: it needs --algo ppo and --observation set "
                    f"or set-squeeze, without --init (got --algo {self.algo}, --observation {self.observation}, "
                    f"--init {self.init!r})"
                )
        if self.anchor_weight and not self.init:
            raise ConfigError("--anchor-weight pulls toward the --init policy: pass --init too")
        self.env_id = "ActuatorNetGoal-v0" if self.her else ENV_IDS[self.task]
        if self.eval_noise and self.her:
            raise ConfigError("--eval-noise is for the batched validation, not --her's EvalCallback")
        noise_range_option(self.noise_range)  # both options checked here, their errors naming them
        validation_levels(self.noise, self.eval_noise)

    @property
    def noise_levels(self) -> tuple[float, float] | None:
        """``--noise-range`` as ``(low, high)``, or ``None``."""
        return noise_range_option(self.noise_range)

    @property
    def validation_noise(self) -> list[float]:
        """The validation's noise levels (absolute: ``--eval-noise`` times ``--noise``)."""
        return validation_levels(self.noise, self.eval_noise)


def parse_args(argv: list[str] | None = None) -> Args:
    """Build the parser from :class:`Args`' fields, their types and docstrings."""
    parser = dataclass_parser(Args, __doc__, {"algo": get_args(Algo), "task": TASKS, "amplitude_mode": AMPLITUDE_MODES})
    return Args(**vars(parser.parse_args(argv)))


def replay_buffer_path(checkpoint: Path) -> Path:
    """Where the replay buffer of ``checkpoint`` is kept (``CheckpointCallback``'s naming)."""
    stem = checkpoint.stem
    name = stem.replace("model", "replay_buffer") if "model" in stem else f"{stem}_replay_buffer"
    return checkpoint.with_name(name + ".pkl")


def save_checkpoint(model: BaseAlgorithm, path: Path) -> Path:
    """Save ``model`` to ``path.zip`` atomically (and its replay buffer, for off-policy algorithms)."""
    target = path.with_suffix(".zip")
    if isinstance(model, OffPolicyAlgorithm):
        buffer = replay_buffer_path(target)
        atomic_write(buffer, lambda tmp: model.save_replay_buffer(tmp), suffix=".partial.pkl")
    atomic_write(target, lambda tmp: model.save(tmp), suffix=".partial.zip")
    return target


class AtomicCheckpoints(BaseCallback):
    """Save a checkpoint every ``every`` environment steps, atomically (SB3's own writes in place).

    Files: ``model_<steps>_steps.zip`` (and ``replay_buffer_<steps>_steps.pkl`` for off-policy
    algorithms) in ``folder``.
    """

    def __init__(self, every: int, folder: Path) -> None:
        super().__init__()
        self.every = every
        self.folder = folder
        self._next = every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.every + 1) * self.every
            save_checkpoint(self.model, self.folder / f"model_{self.num_timesteps}_steps")
        return True


def make_train_env(args: Args, n_envs: int, env_kwargs: dict[str, Any], seed: int) -> VecEnv:
    """The training environments: the batched ``ActuatorNetSB3VecEnv`` (one transition per step for
    all of them), for ``ActuatorNet-v0`` and for the goal-conditioned env that HER needs."""
    batched: VecEnv = ActuatorNetSB3VecEnv(n_envs, env_id=args.env_id, **env_kwargs)
    if args.residual_base:
        batched = ResidualVecEnv(batched, args.residual_base, args.residual_scale)
    env = VecMonitor(batched)
    env.seed(seed)
    return env


def her_learning_starts(learning_starts: int, n_envs: int, limit: int) -> int:
    """``learning_starts`` raised, if needed, to one complete episode per environment.

    HER samples goals from finished episodes; SB3 counts ``learning_starts`` over all environments,
    so 5,000 steps over 16 environments are 312 per environment, less than one 400-step episode, and
    sampling fails. The raise is printed, never silent.
    """
    needed = n_envs * limit
    if learning_starts < needed:
        print(
            f"HER: learning_starts raised from {learning_starts} to {needed} "
            f"(one {limit}-step episode in each of the {n_envs} environments before the first update)",
            flush=True,
        )
        return needed
    return learning_starts


def run_label(args: Args) -> str:
    """``<task>-<observation>-<scenario>`` (``-her`` for the goal env): what a run folder is named by."""
    scenario = Path(args.scenario).stem if args.scenario.endswith(".json") else args.scenario
    return f"{args.task}-{'her' if args.her else args.observation}-{scenario}"


def make_evaluation(args: Args, env_kwargs: dict[str, Any], run_dir: Path, n_envs: int) -> BaseCallback:
    """The periodic evaluation: on ``args.eval_episodes`` validation layouts, batched
    (:class:`~training.validation.ValidationCallback`); the goal env's dictionary observations go
    through SB3's ``EvalCallback`` on as many episodes of a separate env."""
    task: TaskKind = args.task  # type: ignore[assignment]
    if not args.her:
        scenarios = validation_scenarios(args.scenario, task, args.eval_episodes)
        return ValidationCallback(
            args.eval_freq, run_dir, scenarios, task, args.validation_noise, args.observation,  # type: ignore[arg-type]
            at_start=bool(args.init or args.residual_base), env_kwargs={"amplitude_mode": args.amplitude_mode},
            policy=residual_policy_maker(args.residual_base, args.residual_scale) if args.residual_base else None,
        )  # fmt: skip
    eval_env = make_train_env(args, 1, env_kwargs, args.seed + EVAL_SEED_OFFSET)
    return EvalCallback(
        eval_env,
        n_eval_episodes=args.eval_episodes,
        eval_freq=max(args.eval_freq // n_envs, 1),  # counted in calls of the n_envs training envs
        log_path=str(run_dir),
        best_model_save_path=None,
        deterministic=True,
        verbose=0,
    )


def finetune_callbacks(args: Args, env: Any, hp: Hyperparams) -> list[BaseCallback]:
    """The critic warm-up and the KL anchor to the ``--init`` policy, as asked (:mod:`training.finetune`)."""
    callbacks: list[BaseCallback] = []
    if args.critic_warmup:
        callbacks.append(CriticWarmup(args.critic_warmup))
    if args.anchor_weight:
        reference = init_policy(args.init, env, hp.log_std_init)
        callbacks.append(ImitationAnchor(reference, args.anchor_weight, args.anchor_halflife, hp.learning_rate))
    return callbacks


# policy_kwargs a run's hyperparameters set even when --init gives the network: how it explores.
RUN_POLICY_KWARGS = ("open_gate_exploration",)


def make_model(args: Args, env: Any, run_dir: Path, hp: Hyperparams) -> BaseAlgorithm:
    """The SB3 algorithm with the project's hyperparameters (or loaded from ``args.resume``)."""
    algo_cls = ALGORITHMS[args.algo]
    if args.resume:
        load_agent(args.algo, args.resume, env)  # a clear error for a missing, bad or foreign file
        model = algo_cls.load(args.resume, env=env, device=args.device, tensorboard_log=str(run_dir / "tb"))
        if isinstance(model, OffPolicyAlgorithm):
            buffer = replay_buffer_path(Path(args.resume))
            if buffer.exists():
                model.load_replay_buffer(buffer)
        return model
    kwargs = hp.algorithm_kwargs()
    n_actions = env.action_space.shape[0]
    if args.algo == "td3" and hp.action_noise_std:
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n_actions), hp.action_noise_std * np.ones(n_actions))
    if args.her:
        kwargs["learning_starts"] = her_learning_starts(
            kwargs.get("learning_starts") or 0,
            env.num_envs,
            TASK_SPECS[args.task].max_episode_steps,  # type: ignore[index]
        )
        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    convert = False
    if args.init:  # the network the file holds (its width and head), whatever the file of hyperparameters says
        from_file, convert = init_kwargs(init_policy_kwargs(args.init, env), args.init, args.amplitude_mode)
        # The file's network, with this run's exploration (which a policy's shape does not fix).
        run_policy = kwargs.get("policy_kwargs", {})
        exploration = {k: run_policy[k] for k in RUN_POLICY_KWARGS if k in run_policy}
        kwargs["policy_kwargs"] = {**run_policy, **from_file, **exploration}
    if args.residual_base:  # the base's action as each row's extra column
        kwargs["policy_kwargs"] = {**kwargs.get("policy_kwargs", {}), "extra_columns": BASE_COLUMNS}
    policy = "MultiInputPolicy" if args.her else ("SetPolicy" if args.observation in SET_KINDS else "MlpPolicy")
    model = algo_cls(
        policy, env, seed=args.seed, device=args.device, tensorboard_log=str(run_dir / "tb"), verbose=0, **kwargs
    )
    if args.residual_base:  # the run starts as its base, exactly
        assert isinstance(model, PPO)  # checked in Args.__post_init__
        zero_correction(model.policy)
    if args.init:
        assert isinstance(model, PPO)
        start_from(model, init_policy(args.init, env, hp.log_std_init), args.init, convert)
    return model


def check_discount(model: BaseAlgorithm, discount: float, resume: str = "") -> None:
    """Refuse a model that learns with another discount than the environments' shaping is set for.

    A fresh model takes the hyperparameters' ``gamma``, as the environments do; a resumed one keeps its
    checkpoint's.

    Raises:
        ConfigError: ``model.gamma`` differs from ``discount`` (one line naming both).
    """
    assert isinstance(model, OnPolicyAlgorithm | OffPolicyAlgorithm)  # PPO, SAC and TD3: each has a gamma
    gamma = float(model.gamma)
    if gamma != discount:
        source = f"the checkpoint {resume}" if resume else "the model"
        raise ConfigError(
            f"{source} learns with gamma {gamma} but the environments' rewards.discount is {discount}: "
            f"pass --override gamma={gamma}"
        )


def train(args: Args, overrides: Mapping[str, Any] | None = None) -> Path:
    """Run one training; returns the run folder.

    ``overrides`` replaces hyperparameters of the file's entry (checked by type; a sweep's search
    space goes through here, with no YAML file per trial).
    """
    stamp = time.strftime("%Y%m%d-%H%M%S")
    run_dir = Path(args.out) / (args.run_name or f"{run_label(args)}__{args.algo}__s{args.seed}__{stamp}")
    if (run_dir / "model.zip").exists() and not (args.force or args.resume):
        raise ConfigError(f"{run_dir} holds a finished run; pass --force to replace it or another --run-name")
    (run_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
    # The package version is recorded so a shipped agent says which env rules it learned under.
    record = {
        **dataclasses.asdict(args),
        "overrides": dict(overrides or {}),
        "package_version": actuator_env.__version__,
    }
    atomic_write_text(run_dir / "args.json", json.dumps(record, indent=2) + "\n")

    if args.threads:
        torch.set_num_threads(args.threads)
    observation: ObservationKind = args.observation  # type: ignore[assignment]  # checked in Args.__post_init__
    hp = with_overrides(
        load_hyperparams(args.algo, args.scenario, Path(args.hyperparams), observation), overrides or {}
    )
    n_envs = args.n_envs or hp.n_envs
    task: TaskKind = args.task  # type: ignore[assignment]  # checked in Args.__post_init__
    env_kwargs: dict[str, Any] = {
        "scenario": args.scenario,  # a family name draws the task's goals (hold: holdable), as the suite does
        "noise": args.noise,
        "task": task,
    }
    if args.noise_levels is not None:
        env_kwargs["noise_range"] = args.noise_levels
    if args.observation != "vector":
        env_kwargs["observation"] = args.observation
    if args.amplitude_mode != "repulsive":
        env_kwargs["amplitude_mode"] = args.amplitude_mode
    env_kwargs["rewards"] = training_rewards(hp)  # the shaping's discount is the agent's gamma
    env = make_train_env(args, n_envs, env_kwargs, args.seed)
    model = make_model(args, env, run_dir, hp)
    check_discount(model, env_kwargs["rewards"]["discount"], args.resume)
    callbacks = CallbackList(
        [
            make_evaluation(args, env_kwargs, run_dir, n_envs),
            AtomicCheckpoints(args.checkpoint_freq, run_dir / "checkpoints"),
            *finetune_callbacks(args, env, hp),
        ]
    )
    started = time.perf_counter()
    try:
        with stop_signals():
            model.learn(
                total_timesteps=args.timesteps,
                callback=callbacks,
                progress_bar=args.progress,
                reset_num_timesteps=not args.resume,
                tb_log_name=args.algo,
            )
    except KeyboardInterrupt as stop:
        saved = save_checkpoint(model, run_dir / "checkpoints" / "interrupted")
        why = f" by {stop}" if isinstance(stop, Stopped) else ""
        print(
            f"interrupted{why} at step {model.num_timesteps}: saved {saved}; resume with --resume {saved}", flush=True
        )
        raise
    except Exception:
        # A crash (in the env, a callback or an evaluation episode) is re-raised with its traceback;
        # the progress so far is kept.
        saved = save_checkpoint(model, run_dir / "checkpoints" / "crashed")
        print(f"training crashed at step {model.num_timesteps}: saved {saved}")
        raise
    atomic_write(run_dir / "model.zip", lambda tmp: model.save(tmp), suffix=".partial.zip")
    summary = {"timesteps": model.num_timesteps, "wall_time_s": round(time.perf_counter() - started, 1)}
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    print(f"saved {run_dir / 'model.zip'} after {model.num_timesteps} steps in {summary['wall_time_s']} s")
    return run_dir


def parse_overrides(text: str) -> dict[str, Any]:
    """``--override``'s ``NAME=VALUE,...`` as a mapping, each value a number or YAML (checked by
    :func:`~training.config.with_overrides` against the hyperparameters' types).

    Raises:
        ConfigError: a pair without ``=`` or a repeated name.
    """
    overrides: dict[str, Any] = {}
    for pair in filter(None, (part.strip() for part in text.split(","))):
        name, equals, value = pair.partition("=")
        if not equals or not name.strip():
            raise ConfigError(f"--override: {pair!r} is not NAME=VALUE")
        if name.strip() in overrides:
            raise ConfigError(f"--override: {name.strip()!r} is given twice")
        overrides[name.strip()] = _override_value(value.strip())
    return overrides


def _override_value(text: str) -> Any:
    """A number as Python reads it (:func:`~training.config.parse_number`), anything else as YAML."""
    number = parse_number(text)
    return yaml.safe_load(text) if number is None else number


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``python -m training.train``."""
    args = parse_args(argv)
    train(args, parse_overrides(args.override))


if __name__ == "__main__":
    run_cli(main)
