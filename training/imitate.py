"""Imitation for the set policy: DAgger from a scripted teacher on random layouts (or another family's:
``--scenario``), then (optionally)
PPO fine-tuning. One file, top to bottom, in the spirit of CleanRL.

Usage::

    python -m training.imitate --task reach --teacher greedy --seed 0
    python -m training.imitate --task hold --teacher pcs+greedy --seed 0 --finetune-timesteps 200000

Round 0 lets the teacher drive; in round ``r`` each row follows the teacher with probability
``beta ** r`` and the learner otherwise, and every visited observation is labelled with the teacher's
action (DAgger: the learner is taught in the states it reaches itself). After each round the policy
(:class:`training.networks.set_policy.SetActorCriticPolicy`) is fitted to all labels gathered so far (squared
error of its deterministic actions, :func:`fit`), and scored on held-out validation layouts
(deterministic actions; seeds apart from training and from the benchmark suite). The best round's
model is kept. PPO fine-tuning then continues from it with the environment's reward, validated the same way.

The run folder holds ``args.json``, ``progress.csv`` (one row per round and fine-tuning check) and
``model.zip`` (a PPO model file: ``PPO.load`` it, or ship it with :mod:`training.ship`).
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from numpy.typing import NDArray
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecMonitor

import actuator_env
import training.networks.set_policy  # noqa: F401  (registers "SetPolicy")
from actuator_env.cli import dataclass_parser, run_cli
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.step.observation import SET_KINDS, ObservationKind
from actuator_env.step.params import TASKS, TaskKind
from training.agents.entries import ModelPolicy
from training.atomic import atomic_write, atomic_write_text
from training.imitation.args import Args
from training.imitation.fit import dataset_labels, fit, head_outputs, parameter_groups, start_state, z_error
from training.imitation.layouts import generator
from training.imitation.teachers import TEACHERS, PlanOrGreedy, SetAgent, make_teacher
from training.rl.config import noise_range_option, validation_levels
from training.rl.validation import validation_scenarios, validation_successes

__all__ = [  # the teachers and the fit, re-exported: imitation is run and tested through this module
    "TEACHERS", "Args", "PlanOrGreedy", "SetAgent", "dataset_labels", "fit", "head_outputs", "main", "make_teacher",
    "parameter_groups", "start_state", "validate", "z_error",
]  # fmt: skip
FINETUNE_LOG_STD = -1.0
FINETUNE_N_STEPS = 128  # per env and PPO update: 4,096 steps with 32 envs
FINETUNE_BATCH = 1024  # exploration restored before PPO (maximum likelihood shrinks the std)


def validate(model: PPO | None, args: Args, policy: Any = None) -> float:
    """Success rate on the validation layouts (:func:`~training.rl.validation.validation_scenarios` of
    :func:`generator`) of ``model`` (deterministic) or of a scripted ``policy``, all rows in one
    vector env; with several ``--eval-noise`` levels, the mean of their rates."""
    task: TaskKind = args.task  # type: ignore[assignment]
    scenarios = validation_scenarios(generator(task, args.num_actuators, args.scenario), task, args.validation_cases)
    chosen = policy or ModelPolicy(model)
    levels = validation_levels(args.noise, args.eval_noise)
    observation: ObservationKind = args.observation  # type: ignore[assignment]  # checked in Args
    return float(
        np.mean([validation_successes(chosen, scenarios, task, level, observation).mean() for level in levels])
    )


class Validation(BaseCallback):
    """Validate every ``every`` fine-tuning steps; keep the best model's parameters."""

    def __init__(self, args: Args, log: list[dict[str, Any]], best: dict[str, Any], started: float) -> None:
        super().__init__()
        self.args, self.log, self.best, self.started = args, log, best, started
        self.next_check = args.finetune_check

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_check:
            self.next_check += self.args.finetune_check
            rate = validate(self.model, self.args)  # type: ignore[arg-type]
            self.log.append({"phase": "ppo", "step": self.num_timesteps, "validation_success": rate,
                             "wall_s": round(time.perf_counter() - self.started, 1)})  # fmt: skip
            print(f"ppo {self.num_timesteps}: validation success {rate:.3f}")
            if rate > self.best["rate"]:
                self.best.update(rate=rate, state=_copy_state(self.model), phase=f"ppo {self.num_timesteps}")
        return True


def _copy_state(model: Any) -> dict[str, th.Tensor]:
    return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}


def parse_args(argv: list[str] | None = None) -> Args:
    """The command line's :class:`Args` (the parser built from its fields and their docstrings)."""
    parser = dataclass_parser(Args, __doc__, {"task": TASKS, "teacher": TEACHERS, "observation": SET_KINDS})
    return Args(**vars(parser.parse_args(argv)))


@dataclass
class Progress:
    """Where a run stands: its folder, its start, one log row per phase and check, and its best phase
    so far (``rate``, the policy's ``state`` and the ``phase``'s name)."""

    run: Path
    started: float
    log: list[dict[str, Any]] = field(default_factory=list)
    best: dict[str, Any] = field(default_factory=lambda: {"rate": -1.0, "state": None, "phase": ""})

    def wall(self) -> float:
        """Seconds since the run started, rounded as the log keeps them."""
        return round(time.perf_counter() - self.started, 1)


def main(argv: Sequence[str] | None = None) -> Path:
    """Run imitation (and fine-tuning); returns the run folder."""
    args = parse_args(None if argv is None else list(argv))
    th.set_num_threads(args.threads)
    th.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    progress = Progress(start_run(args), time.perf_counter())
    env, model = make_learner(args)
    settings = args.planner_settings()
    teacher = make_teacher(args.teacher, args.teacher_agent, settings)
    teacher_rate = validate(None, args, make_teacher(args.teacher, args.teacher_agent, settings))
    progress.log.append({"phase": "teacher", "validation_success": teacher_rate})
    print(f"teacher {args.teacher}: validation success {teacher_rate:.3f}", flush=True)
    if args.init:
        start_from_init(args, model, progress)
    dagger(args, env, model, teacher, rng, progress)
    if args.finetune_timesteps > 0:
        finetune(args, model, progress)
    model.policy.load_state_dict(progress.best["state"])
    write_run(progress.run, model, progress.best, progress.log, progress.started)
    best = progress.best
    print(f"kept {best['phase']} (validation success {best['rate']:.3f}); wrote {progress.run}/model.zip")
    return progress.run


def run_name(args: Args) -> str:
    """The run folder's name: ``<task>_<teacher>_s<seed>``, with ``_<scenario>`` before the seed when
    the layouts are not the random family's (so runs on other families do not overwrite it)."""
    where = "" if args.scenario == "random" else f"_{args.scenario}"
    return f"{args.task}_{args.teacher}{where}_s{args.seed}"


def start_run(args: Args) -> Path:
    """The run folder, checked before anything is written, with its ``args.json``."""
    run = Path(args.out) / run_name(args)
    if args.init and Path(args.init).resolve().parent == run.resolve():
        raise ConfigError(
            f"--init {args.init} lies in this run's own folder {run}, which the run writes: copy it or pass --out"
        )
    if (run / "model.zip").exists() and not args.force:
        raise ConfigError(f"{run} already holds a finished run; pass --force to replace it or --out for another folder")
    run.mkdir(parents=True, exist_ok=True)
    # The package version is recorded so a shipped agent says which env rules it learned under.
    record = {**asdict(args), "recipe": "imitation", "package_version": actuator_env.__version__}
    atomic_write_text(run / "args.json", json.dumps(record, indent=2) + "\n")
    return run


def make_learner(args: Args) -> tuple[ActuatorNetSB3VecEnv, PPO]:
    """The training env (``--num-envs`` rows of ``--scenario``'s layouts) and the learner: a PPO model of the set
    policy, set up for the fine-tuning that may follow the fit."""
    env = ActuatorNetSB3VecEnv(
        num_envs=args.num_envs, scenario=generator(args.task, args.num_actuators, args.scenario), noise=args.noise,
        task=args.task, observation=args.observation, noise_range=noise_range_option(args.noise_range),
    )  # fmt: skip
    env.seed(args.seed)
    model = PPO(
        "SetPolicy", VecMonitor(env), seed=args.seed, verbose=0, device="cpu", n_steps=FINETUNE_N_STEPS,
        batch_size=min(FINETUNE_BATCH, FINETUNE_N_STEPS * args.num_envs), learning_rate=args.finetune_learning_rate,
        ent_coef=0.0,
        policy_kwargs={"hidden": args.hidden, "amplitude_decades": args.amplitude_decades,
                       "squeeze_gate": args.squeeze_gate},
    )  # fmt: skip
    return env, model


def start_from_init(args: Args, model: PPO, progress: Progress) -> None:
    """Continue from ``--init``'s model file (a finished DAgger run, say, to fine-tune it only): its
    weights, validated, are the first best phase."""
    model.policy.load_state_dict(start_state(args, model.policy.state_dict()))
    rate = validate(model, args)
    progress.log.append({"phase": "init", "step": 0, "validation_success": rate})
    progress.best.update(rate=rate, state=_copy_state(model), phase="init")
    print(f"init {args.init}: validation success {rate:.3f}", flush=True)


def dagger(
    args: Args, env: ActuatorNetSB3VecEnv, model: PPO, teacher: Any, rng: np.random.Generator, progress: Progress
) -> None:
    """Behaviour cloning from ``--dataset`` first (if given), then ``--rounds`` DAgger rounds; the run
    folder is written after every round."""
    observations: list[NDArray[np.float32]] = []
    labels: list[NDArray[np.float32]] = []
    weights: list[NDArray[np.float32]] = []
    optimizer = th.optim.Adam(parameter_groups(model, args))
    if args.dataset:  # behaviour cloning from recorded teacher episodes first
        observations, labels = dataset_labels(args.dataset, env.observation_space.shape)
        weights = [np.ones(len(o), dtype=np.float32) for o in observations]
        loss = fit(model, optimizer, np.concatenate(observations), np.concatenate(labels), args, rng)
        rate = validate(model, args)
        samples = sum(len(o) for o in observations)
        progress.log.append({"phase": "dataset", "step": 0, "samples": samples, "loss": round(loss, 4),
                             "validation_success": rate, "wall_s": progress.wall()})  # fmt: skip
        print(f"dataset {args.dataset}: {samples} labels, validation success {rate:.3f}", flush=True)
        # The cloned start replaces --init's as the phase to beat, whichever validated higher.
        progress.best.update(rate=rate, state=_copy_state(model), phase="dataset")
    obs: Any = env.reset()
    for round_ in range(args.rounds):
        follow_teacher = args.beta**round_
        for _ in range(args.steps_per_round):
            label = teacher.act(obs, env.vector.policy_view())
            learner, _ = model.predict(obs, deterministic=False)
            use_teacher = rng.random(args.num_envs) < follow_teacher
            observations.append(obs.copy())
            labels.append(label)
            weights.append(label_weights(teacher, args))
            obs, _, _, _ = env.step(np.where(use_teacher[:, None], label, learner))
        loss = fit(model, optimizer, np.concatenate(observations), np.concatenate(labels), args, rng,
                   np.concatenate(weights))  # fmt: skip
        rate = validate(model, args)
        samples = sum(len(o) for o in observations)
        progress.log.append({"phase": "dagger", "step": round_, "samples": samples, "loss": round(loss, 4),
                             "validation_success": rate, "wall_s": progress.wall()})  # fmt: skip
        print(f"round {round_}: {samples} labels, loss {loss:.4f}, validation success {rate:.3f}", flush=True)
        if rate > progress.best["rate"]:
            progress.best.update(rate=rate, state=_copy_state(model), phase=f"dagger {round_}")
        write_run(progress.run, model, progress.best, progress.log, progress.started)


def label_weights(teacher: Any, args: Args) -> NDArray[np.float32]:
    """``(num_envs,)`` weights of the step's labels: ``--deviation-weight`` where a planner teacher's
    look-ahead replaced its base's field (``MPCPolicy.deviated``), 1 elsewhere."""
    deviated = getattr(teacher, "deviated", None)
    if deviated is None or args.deviation_weight == 1.0:
        return np.ones(args.num_envs, dtype=np.float32)
    return np.where(deviated, args.deviation_weight, 1.0).astype(np.float32)


def finetune(args: Args, model: PPO, progress: Progress) -> None:
    """PPO from the best phase so far, with the environment's reward and its exploration restored,
    validated every ``--finetune-check`` steps."""
    model.policy.load_state_dict(progress.best["state"])
    with th.no_grad():
        model.policy.log_std.fill_(FINETUNE_LOG_STD)
    model.learn(args.finetune_timesteps, callback=Validation(args, progress.log, progress.best, progress.started))


def write_run(run: Path, model: PPO, best: dict[str, Any], log: list[dict[str, Any]], started: float) -> None:
    """The run folder as it stands: the best phase's model (``model``'s weights are left as they
    are), ``progress.csv`` and ``summary.json``, each written atomically. Called after every DAgger
    round too, so a run stopped between rounds is a finished run of the rounds it did."""
    current = _copy_state(model)
    model.policy.load_state_dict(best["state"])
    atomic_write(run / "model.zip", lambda tmp: model.save(tmp), suffix=".partial.zip")
    model.policy.load_state_dict(current)
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=sorted({k for row in log for k in row}), lineterminator="\n")
    writer.writeheader()
    writer.writerows(log)
    atomic_write_text(run / "progress.csv", table.getvalue())
    summary = {
        "best_phase": best["phase"],
        "validation_success": best["rate"],
        "wall_time_s": round(time.perf_counter() - started, 1),
    }
    atomic_write_text(run / "summary.json", json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    run_cli(main)
