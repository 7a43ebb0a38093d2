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
:mod:`training.rl.validation`) and the final ``model.zip``. For a family name, training draws the
family's layouts with the task's goal rate (hold: holdable goals only, as in the benchmark suite).
SIGINT (Ctrl-C) or SIGTERM saves ``checkpoints/interrupted.zip``
(whatever signal disposition the process inherited) and exits non-zero.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

import actuator_env  # registers the environments; its version goes into args.json
import training.networks.set_policy  # noqa: F401  (registers the "SetPolicy" name)
from actuator_env.cli import Stopped, run_cli, stop_signals
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.scenarios.generators import resolve_scenario
from actuator_env.step.observation import SET_KINDS, ObservationKind
from actuator_env.step.params import TASK_SPECS, TaskKind
from training.agents.model_files import ALGORITHMS, load_agent
from training.atomic import atomic_write, atomic_write_text
from training.recipes import check_run, recipe_for
from training.rl.checkpoints import AtomicCheckpoints, replay_buffer_path, save_checkpoint
from training.rl.config import Hyperparams, load_hyperparams, training_rewards, with_overrides
from training.rl.run_tools import ProgressBar, final_validation, set_threads, validation_line
from training.rl.train_args import ENV_IDS, Args, parse_overrides
from training.rl.train_args import parse_args as _parse_args
from training.rl.validation import ValidationCallback, validation_scenarios

__all__ = [  # the arguments are training.rl.train_args', re-exported: callers build runs through this module
    "ENV_IDS", "Args", "check_discount", "make_model", "make_train_env", "parse_args", "parse_overrides", "train",
]  # fmt: skip
EVAL_SEED_OFFSET = 10_000  # evaluation episodes draw from seeds apart from the training ones


def parse_args(argv: list[str] | None = None) -> Args:
    """The command line's :class:`Args` (the parser built from its fields and their docstrings), its
    recipe's checks passed (:func:`~training.recipes.check_run`)."""
    args = _parse_args(argv, __doc__)
    check_run(args)
    return args


def make_train_env(args: Args, n_envs: int, env_kwargs: dict[str, Any], seed: int) -> VecEnv:
    """The training environments: the batched ``ActuatorNetSB3VecEnv`` (one transition per step for
    all of them), for ``ActuatorNet-v0`` and for the goal-conditioned env that HER needs, as the
    run's recipe wraps it."""
    batched: VecEnv = ActuatorNetSB3VecEnv(n_envs, env_id=args.env_id, **env_kwargs)
    env = VecMonitor(recipe_for(args).wrap_env(batched, args))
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
    (:class:`~training.rl.validation.ValidationCallback`); the goal env's dictionary observations go
    through SB3's ``EvalCallback`` on as many episodes of a separate env."""
    task: TaskKind = args.task  # type: ignore[assignment]
    if not args.her:
        scenarios = validation_scenarios(args.scenario, task, args.eval_episodes)
        recipe = recipe_for(args)
        return ValidationCallback(
            args.eval_freq, run_dir, scenarios, task, args.validation_noise, args.observation,  # type: ignore[arg-type]
            at_start=recipe.starts_trained(args), env_kwargs={"amplitude_mode": args.amplitude_mode},
            policy=recipe.validation_policy(args),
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


def make_model(args: Args, env: Any, run_dir: Path, hp: Hyperparams) -> BaseAlgorithm:
    """The SB3 algorithm with the project's hyperparameters, its policy and start as the run's recipe
    makes them (or loaded from ``args.resume``)."""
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
    recipe = recipe_for(args)
    kwargs["policy_kwargs"] = recipe.policy_kwargs(args, env, kwargs.get("policy_kwargs", {}))
    policy = "MultiInputPolicy" if args.her else ("SetPolicy" if args.observation in SET_KINDS else "MlpPolicy")
    model = algo_cls(
        policy, env, seed=args.seed, device=args.device, tensorboard_log=str(run_dir / "tb"), verbose=0, **kwargs
    )
    recipe.prepare_model(model, args, env, hp)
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

    Raises:
        ConfigError: ``args`` its recipe refuses (:func:`~training.recipes.check_run`), before anything is written.
        ScenarioError: a ``--scenario`` that names no preset, mixture or file, before anything is written.
    """
    check_run(args)
    resolve_scenario(args.scenario)  # a bad --scenario refused before the run folder exists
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

    set_threads(args.threads)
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
            *recipe_for(args).callbacks(args, env, hp),
            *([ProgressBar()] if args.progress else []),
        ]
    )
    started = time.perf_counter()
    try:
        with stop_signals():
            model.learn(
                total_timesteps=args.timesteps,
                callback=callbacks,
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
    validation = final_validation(run_dir)
    summary = {
        "timesteps": model.num_timesteps,
        "wall_time_s": round(time.perf_counter() - started, 1),
        **validation,
    }
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    print(f"saved {run_dir / 'model.zip'} after {model.num_timesteps} steps in {summary['wall_time_s']} s")
    print(validation_line(run_dir, validation), flush=True)
    return run_dir


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``python -m training.train``."""
    args = parse_args(argv)
    train(args, parse_overrides(args.override))


if __name__ == "__main__":
    run_cli(main)
