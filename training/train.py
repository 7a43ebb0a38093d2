"""Train a Stable-Baselines3 agent on ActuatorNet, top to bottom (CleanRL style).

Usage::

    python -m training.train --algo ppo --timesteps 200000 --seed 0
    python -m training.train --algo sac --her        # SAC + HER on ActuatorNetGoal-v0
    tensorboard --logdir runs                         # watch it
    python -m training.train --algo ppo --resume runs/<run>/checkpoints/<file>.zip

A run folder ``runs/<env>__<algo>__s<seed>__<time>`` holds ``args.json``, TensorBoard logs, periodic
checkpoints (with the replay buffer for off-policy algorithms), ``evaluations.npz`` (success rate of
the periodic evaluation) and the final ``model.zip``. Ctrl-C saves ``checkpoints/interrupted.zip``.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args

import numpy as np
import torch
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from training.config import ALGOS, HYPERPARAMS_FILE, Algo, load_hyperparams
from training.model_files import ALGORITHMS, load_agent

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
    timesteps: int = 200_000
    """environment steps to train for"""
    seed: int = 0
    """seed of the run"""
    n_envs: int = 0
    """parallel environments (0 = from the hyperparameters file)"""
    hyperparams: str = str(HYPERPARAMS_FILE)
    """hyperparameters YAML file (default: the project's training/hyperparams.yml)"""
    her: bool = False
    """use HER replay on ActuatorNetGoal-v0 (sac and td3)"""
    out: str = "runs"
    """folder holding run folders"""
    run_name: str = ""
    """run folder name (default: <env>__<algo>__s<seed>__<time>)"""
    eval_freq: int = 10_000
    """environment steps between evaluations"""
    eval_episodes: int = 10
    """episodes per evaluation"""
    checkpoint_freq: int = 50_000
    """environment steps between checkpoints"""
    resume: str = ""
    """checkpoint .zip to resume from (its step counter continues)"""
    progress: bool = True
    """show a progress bar"""
    device: str = "cpu"
    """torch device"""
    threads: int = 0
    """torch CPU threads (0 = torch's default; 1 when running several trainings side by side)"""
    env_id: str = field(init=False, default="ActuatorNet-v0")

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise SystemExit(f"--algo must be one of {list(ALGOS)}, got {self.algo!r}")
        if self.her and self.algo == "ppo":
            raise SystemExit("--her needs an off-policy algorithm (sac or td3), got ppo")
        self.env_id = "ActuatorNetGoal-v0" if self.her else "ActuatorNet-v0"


def parse_args(argv: list[str] | None = None) -> Args:
    """Build the parser from :class:`Args`' fields, their types and docstrings."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    docs = _field_docs()
    for f in dataclasses.fields(Args):
        if not f.init:
            continue
        flag = "--" + f.name.replace("_", "-")
        if f.type in ("bool", bool):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=f.default, help=docs.get(f.name))
        elif f.name == "algo":
            parser.add_argument(flag, choices=list(get_args(Algo)), default=f.default, help=docs.get(f.name))
        else:
            kind = {"int": int, "float": float}.get(str(f.type), str)
            parser.add_argument(flag, type=kind, default=f.default, help=docs.get(f.name))
    return Args(**vars(parser.parse_args(argv)))


def _field_docs() -> dict[str, str]:
    """The string literal under each field of :class:`Args` (CleanRL's convention)."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(Args))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, nxt in itertools.pairwise(body):
        if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant):
            docs[node.target.id] = str(nxt.value.value)  # type: ignore[union-attr]
    return docs


def replay_buffer_path(checkpoint: Path) -> Path:
    """Where the replay buffer of ``checkpoint`` is kept (``CheckpointCallback``'s naming)."""
    stem = checkpoint.stem
    name = stem.replace("model", "replay_buffer") if "model" in stem else f"{stem}_replay_buffer"
    return checkpoint.with_name(name + ".pkl")


def save_checkpoint(model: BaseAlgorithm, path: Path) -> Path:
    """Save ``model`` to ``path.zip`` (and its replay buffer, for off-policy algorithms)."""
    model.save(path)
    if isinstance(model, OffPolicyAlgorithm):
        model.save_replay_buffer(replay_buffer_path(path.with_suffix(".zip")))
    return path.with_suffix(".zip")


def make_train_env(args: Args, n_envs: int, env_kwargs: dict[str, Any], seed: int) -> VecEnv:
    """The training environments: the batched ``ActuatorNetSB3VecEnv`` (one kernel call per step for
    all of them), or SB3's ``DummyVecEnv`` for the goal-conditioned env that HER needs."""
    if args.env_id == "ActuatorNet-v0":
        env = VecMonitor(ActuatorNetSB3VecEnv(n_envs, **env_kwargs))
        env.seed(seed)
        return env
    return make_vec_env(args.env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)


def make_model(args: Args, env: Any, run_dir: Path) -> BaseAlgorithm:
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
    hp = load_hyperparams(args.algo, args.scenario, Path(args.hyperparams))
    kwargs = hp.algorithm_kwargs()
    n_actions = env.action_space.shape[0]
    if args.algo == "td3" and hp.action_noise_std:
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n_actions), hp.action_noise_std * np.ones(n_actions))
    if args.her:
        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    policy = "MultiInputPolicy" if args.her else "MlpPolicy"
    return algo_cls(
        policy, env, seed=args.seed, device=args.device, tensorboard_log=str(run_dir / "tb"), verbose=0, **kwargs
    )


def train(args: Args) -> Path:
    """Run one training; returns the run folder."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    run_dir = Path(args.out) / (args.run_name or f"{args.env_id}__{args.algo}__s{args.seed}__{stamp}")
    (run_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
    (run_dir / "args.json").write_text(json.dumps(dataclasses.asdict(args), indent=2) + "\n", encoding="utf-8")

    if args.threads:
        torch.set_num_threads(args.threads)
    hp = load_hyperparams(args.algo, args.scenario, Path(args.hyperparams))
    n_envs = args.n_envs or hp.n_envs
    env_kwargs: dict[str, Any] = {"scenario": args.scenario, "noise": args.noise}
    if hp.rewards:
        env_kwargs["rewards"] = hp.rewards
    env = make_train_env(args, n_envs, env_kwargs, args.seed)
    eval_env = make_train_env(args, 1, env_kwargs, args.seed + EVAL_SEED_OFFSET)
    model = make_model(args, env, run_dir)

    callbacks = CallbackList(
        [
            EvalCallback(
                eval_env,
                n_eval_episodes=args.eval_episodes,
                eval_freq=max(args.eval_freq // n_envs, 1),
                log_path=str(run_dir),
                best_model_save_path=None,
                deterministic=True,
                verbose=0,
            ),
            CheckpointCallback(
                save_freq=max(args.checkpoint_freq // n_envs, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="model",
                save_replay_buffer=True,
            ),
        ]
    )
    started = time.perf_counter()
    try:
        model.learn(
            total_timesteps=args.timesteps,
            callback=callbacks,
            progress_bar=args.progress,
            reset_num_timesteps=not args.resume,
            tb_log_name=args.algo,
        )
    except KeyboardInterrupt:
        saved = save_checkpoint(model, run_dir / "checkpoints" / "interrupted")
        print(f"interrupted at step {model.num_timesteps}: saved {saved}; resume with --resume {saved}")
        raise
    except Exception:
        # A crash (in the env, a callback or an evaluation episode) is re-raised with its traceback;
        # the progress so far is kept.
        saved = save_checkpoint(model, run_dir / "checkpoints" / "crashed")
        print(f"training crashed at step {model.num_timesteps}: saved {saved}")
        raise
    model.save(run_dir / "model")
    summary = {"timesteps": model.num_timesteps, "wall_time_s": round(time.perf_counter() - started, 1)}
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    print(f"saved {run_dir / 'model.zip'} after {model.num_timesteps} steps in {summary['wall_time_s']} s")
    return run_dir


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``python -m training.train``."""
    train(parse_args(argv))


if __name__ == "__main__":
    main()
