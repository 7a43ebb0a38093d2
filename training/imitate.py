"""Imitation for the set policy: DAgger from a scripted teacher on random layouts, then (optionally)
PPO fine-tuning. One file, top to bottom, in the spirit of CleanRL.

Usage::

    python -m training.imitate --task reach --teacher greedy --seed 0
    python -m training.imitate --task hold --teacher pcs+greedy --seed 0 --finetune-timesteps 200000

Round 0 lets the teacher drive; in round ``r`` each row follows the teacher with probability
``beta ** r`` and the learner otherwise, and every visited observation is labelled with the teacher's
action (DAgger: the learner is taught in the states it reaches itself). After each round the policy
(:class:`training.set_policy.SetActorCriticPolicy`) is fitted to all labels gathered so far (squared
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
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from numpy.typing import NDArray
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecMonitor

import actuator_env
import training.set_policy  # noqa: F401  (registers "SetPolicy")
from actuator_env.cli import dataclass_parser, run_cli
from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv
from actuator_env.errors import ConfigError
from actuator_env.scenarios.generators import RandomScenarioGenerator
from actuator_env.step.actions import LOG_DECADES
from actuator_env.step.observation import SET_KINDS, SQUEEZE_COLUMN, ObservationKind
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind
from baselines.heuristics import GreedyPusher, SqueezeEndgame
from baselines.pcs import PCSPolicy
from training.atomic import atomic_write, atomic_write_text
from training.config import noise_range_option, validation_levels
from training.finetune import (
    exponential_head_state,
    recorded_amplitude_mode,
    recorded_set_observation,
    squeeze_column_state,
)
from training.model_files import load_agent
from training.policies import ModelPolicy, scripted_policy
from training.set_policy import GATE_PREFIX, SQUEEZE_HEAD_PREFIXES, GatedSqueezeHead
from training.validation import VALIDATION_SEED, validation_successes

TEACHERS = ("greedy-levels", "greedy", "pcs", "pcs+greedy", "greedy-squeeze", "agent+squeeze")
FINETUNE_LOG_STD = -1.0
FINETUNE_N_STEPS = 128  # per env and PPO update: 4,096 steps with 32 envs
FINETUNE_BATCH = 1024  # exploration restored before PPO (maximum likelihood shrinks the std)


@dataclass(frozen=True)
class Args:
    """Command-line arguments (``--help`` lists them with their defaults)."""

    task: str = "reach"
    """task: reach or hold"""
    teacher: str = "greedy-levels"
    """policy whose actions label the visited states (agent+squeeze: --teacher-agent, squeezed near the goal)"""
    teacher_agent: str = ""
    """for --teacher agent+squeeze: a set-policy model file (its actions, the squeeze near a holdable goal)"""
    observation: str = "set"
    """the set observation: set, or set-squeeze (each actuator row's last column its goal-squeeze amplitude)"""
    seed: int = 0
    """seed of the run (layouts, DAgger's coin flips, the network's initial weights)"""
    num_actuators: int = 8
    """actuators of the random training and validation layouts (one obstacle each)"""
    noise: float = 1.0
    """noise level of the training and validation episodes"""
    noise_range: str = ""
    """LOW,HIGH: each training episode at --noise times a level drawn from [LOW, HIGH] (empty: all at --noise)"""
    eval_noise: str = ""
    """validation noise levels, comma-separated factors on --noise (empty: 1); a round scores their mean"""
    num_envs: int = 32
    """episodes collected side by side (rows of one vector env)"""
    rounds: int = 10
    """DAgger rounds (round 0: the teacher drives)"""
    steps_per_round: int = 200
    """steps of every row per round (labelled states per round: this times --num-envs)"""
    beta: float = 0.5
    """in round r a row follows the teacher with probability beta ** r, else the learner"""
    epochs: int = 8
    """passes over all labels gathered so far after each round"""
    batch_size: int = 1024
    """labels per gradient step of the fit"""
    learning_rate: float = 1e-3
    """Adam's step size for the fit"""
    hidden: int = 64
    """width of every layer of the set network"""
    amplitude_decades: float = 3.0
    """range of the exponential amplitude head, in decades below the full amplitude"""
    z_weight: float = 0.1
    """weight of the squared error in the head's latent z beside the error in action space"""
    squeeze_gate: bool = False
    """mix each actuator's output with its squeeze amplitude through a learned gate (--observation set-squeeze)"""
    gate_learning_rate: float = 3e-2
    """with --squeeze-gate: the fit's step size for the gate (it starts shut and must open within a round)"""
    trunk_learning_rate: float = -1.0
    """with --squeeze-gate: the fit's step size for everything but the gate (negative: --learning-rate; 0 freezes)"""
    z_clip: bool = False
    """no z error beyond +-1 on a label's side at that bound (the env clips there): for a start from an RL agent"""
    validation_cases: int = 64
    """validation layouts (seeds 3,000,000 + i), one episode each"""
    init: str = ""
    """model file to start from (e.g. a finished DAgger run, to fine-tune it only)"""
    dataset: str = ""
    """Minari dataset id (python -m training.datasets, set observation) whose actions are labels before round 0"""
    finetune_timesteps: int = 0
    """PPO steps after DAgger, with the environment's reward (0: none)"""
    finetune_learning_rate: float = 1e-4
    """PPO's learning rate while fine-tuning"""
    finetune_check: int = 50_000
    """PPO steps between validations while fine-tuning"""
    threads: int = 1
    """torch CPU threads"""
    out: str = "runs/imitate"
    """folder of run folders (each <task>_<teacher>_s<seed>)"""
    force: bool = False
    """replace a finished run of the same task, teacher and seed"""

    def __post_init__(self) -> None:
        noise_range_option(self.noise_range)  # errors name the option
        validation_levels(self.noise, self.eval_noise)
        if (self.teacher == "agent+squeeze") != bool(self.teacher_agent):
            raise ConfigError("--teacher agent+squeeze and --teacher-agent FILE go together")
        if self.observation not in SET_KINDS:
            raise ConfigError(f"--observation must be one of {list(SET_KINDS)}, got {self.observation!r}")
        if self.squeeze_gate and self.observation != "set-squeeze":
            raise ConfigError(
                f"--squeeze-gate reads the squeeze column: it needs --observation set-squeeze, got {self.observation!r}"
            )
        if self.trunk_learning_rate >= 0.0 and not self.squeeze_gate:
            raise ConfigError(
                f"--trunk-learning-rate {self.trunk_learning_rate:g} needs --squeeze-gate (the rest beside the gate)"
            )


class PlanOrGreedy(ScriptedPolicy):
    """PCS where it has a plan for the row's episode, the greedy pusher where it has none."""

    def __init__(self) -> None:
        super().__init__()
        self.pcs = PCSPolicy()
        self.greedy = GreedyPusher()

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """PCS's actions, with the greedy pusher's in the rows PCS has no plan for."""
        actions = self.pcs.act(observation, view)
        reasons = [c.reason if c is not None else "" for c in self.pcs.controllers]
        unplanned = view.active & np.array([bool(reasons[r]) if r < len(reasons) else False for r in range(view.batch)])
        if unplanned.any():
            fallback = self.greedy.act(observation, replace(view, active=unplanned))
            actions[unplanned] = fallback[unplanned]
        return actions


class SetAgent:
    """A set-policy model file on the policy boundary, in the amplitude mode and set observation its
    record names; a ``"set"`` agent in a ``"set-squeeze"`` env reads the constant column it was trained
    with."""

    def __init__(self, file: str) -> None:
        probe = ActuatorNetSB3VecEnv(num_envs=1, scenario="random", observation="set")
        self.policy = ModelPolicy(load_agent("ppo", file, probe), recorded_amplitude_mode(file) or "repulsive")
        probe.close()
        self.observation = recorded_set_observation(file)

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """The agent's actions ``(B, n)``."""
        if self.observation == "set" and view.params.layout.kind == "set-squeeze":
            observation = observation.copy()
            observation[:, 1:, SQUEEZE_COLUMN] = 1.0
        return self.policy.act(observation, view)


def make_teacher(name: str, agent: str = "") -> Any:
    """The teacher ``name`` (one of :data:`TEACHERS`; ``agent``: the model file of ``"agent+squeeze"``)."""
    if name not in TEACHERS:
        raise ConfigError(f"teacher must be one of {list(TEACHERS)}, got {name!r}")
    if name == "agent+squeeze":
        return SqueezeEndgame(SetAgent(agent))
    return PlanOrGreedy() if name == "pcs+greedy" else scripted_policy(name)


def start_state(args: Args, fresh: dict[str, th.Tensor]) -> dict[str, th.Tensor]:
    """The weights of ``--init`` for this run's network (an exponential head, ``--observation``): a
    log-mode agent's linear head becomes the exponential head (the same amplitudes), a ``"set"``
    agent's constant column is folded away for ``"set-squeeze"`` (the same actions), and an agent
    without a squeeze gate gets ``fresh``'s gate and correction (this run's new network's), which
    start shut and at 0.

    Raises:
        ConfigError: a linear head not recorded as log mode, or over other decades than the run's.
    """
    reference = PPO.load(args.init, device="cpu")
    state = reference.policy.state_dict()
    if reference.policy_kwargs.get("amplitude_decades") is None:
        mode = recorded_amplitude_mode(args.init)
        if mode != "log" or args.amplitude_decades != LOG_DECADES:
            raise ConfigError(
                f"--init {args.init} has a linear head: it must be a log-mode agent (its record says {mode!r}) "
                f"and --amplitude-decades {LOG_DECADES:g} (got {args.amplitude_decades:g})"
            )
        state = exponential_head_state(state)
    if args.observation == "set-squeeze" and recorded_set_observation(args.init) == "set":
        state = squeeze_column_state(state)
    gated = any(name.startswith(GATE_PREFIX) for name in state)
    if args.squeeze_gate and not gated:
        state = {**state, **{name: value for name, value in fresh.items() if name.startswith(SQUEEZE_HEAD_PREFIXES)}}
    elif gated and not args.squeeze_gate:
        raise ConfigError(f"--init {args.init} has a squeeze gate: pass --squeeze-gate (and --observation set-squeeze)")
    return state


def generator(task: str, num_actuators: int) -> RandomScenarioGenerator:
    """Random layouts with one obstacle (the suite's ``random`` family; hold: holdable goals only)."""
    rate = TASK_SPECS[task].goal_rate  # type: ignore[index]
    return RandomScenarioGenerator(num_actuators=num_actuators, num_obstacles=1, min_goal_rate=rate)


def validate(model: PPO | None, args: Args, policy: Any = None) -> float:
    """Success rate on the validation layouts (:data:`~training.validation.VALIDATION_SEED` + i) of
    ``model`` (deterministic) or of a scripted ``policy``, all rows in one vector env; with several
    ``--eval-noise`` levels, the mean of their rates."""
    source = generator(args.task, args.num_actuators)
    scenarios = [source(np.random.default_rng(VALIDATION_SEED + i)) for i in range(args.validation_cases)]
    task: TaskKind = args.task  # type: ignore[assignment]
    chosen = policy or ModelPolicy(model)
    levels = validation_levels(args.noise, args.eval_noise)
    observation: ObservationKind = args.observation  # type: ignore[assignment]  # checked in Args
    return float(
        np.mean([validation_successes(chosen, scenarios, task, level, observation).mean() for level in levels])
    )


def parameter_groups(model: PPO, args: Args) -> list[dict[str, Any]]:
    """The fit's Adam groups: everything at ``--learning-rate``; with ``--squeeze-gate`` the gate at
    ``--gate-learning-rate`` and the rest at ``--trunk-learning-rate`` (``--learning-rate`` when
    negative; left out when 0: frozen).

    The gate starts shut (its logit at ``GATE_INIT_BIAS``) and Adam moves a parameter by about its
    step size per step: with everything at 1e-3, one round's fit (28 steps) left the gate at a mean
    opening of 0.008 near the goal while the rest of the network, fitting the squeeze labels
    instead, forgot the approach (docs/training.md, "A gate for the squeeze").
    """
    parameters = list(model.policy.parameters())
    if not args.squeeze_gate:
        return [{"params": parameters, "lr": args.learning_rate}]
    head = model.policy.action_net
    assert isinstance(head, GatedSqueezeHead)  # squeeze_gate builds one
    gate = list(head.gate.parameters())
    trunk = args.learning_rate if args.trunk_learning_rate < 0.0 else args.trunk_learning_rate
    groups = [{"params": gate, "lr": args.gate_learning_rate}]
    if trunk > 0.0:
        rest = [p for p in parameters if all(p is not q for q in gate)]
        groups.append({"params": rest, "lr": trunk})
    return groups


def head_outputs(model: PPO, observations: th.Tensor) -> th.Tensor:
    """The action head's ``z (B, n)`` (:class:`training.set_policy.ExponentialHead`), differentiable."""
    policy: Any = model.policy
    latent = policy.mlp_extractor.forward_actor(policy.extract_features(observations, policy.pi_features_extractor))
    z: th.Tensor = policy.action_net.latent(latent)
    return z


def fit(
    model: PPO,
    optimizer: th.optim.Optimizer,
    observations: NDArray[np.float32],
    labels: NDArray[np.float32],
    args: Args,
    rng: np.random.Generator,
) -> float:
    """Epochs of squared error between the policy's deterministic actions and the labels, in action
    space plus ``z_weight`` times in the exponential head's ``z``; the last epoch's mean loss.

    Action space: where the teacher's choice between two actuators is a toss-up the fit averages
    them (both half on), which still pushes. ``z``: an amplitude of 0.01 is as far from 0.03 as 0.1
    from 0.3, so the small corrections that hold the element are learnt too (in action space alone
    they vanish next to the pushes, and the fit learns "all off" near the goal). The mean, not the
    likelihood: the deterministic action is what is evaluated. ``--z-clip``: :func:`z_error`, and
    the action error of the action as the env clips it (an RL agent's ``z`` can lie well above 1,
    where the head's action is tens and the unclipped error would swamp every other label).
    """
    head: Any = model.policy.action_net
    obs_t = th.as_tensor(observations)
    target = th.as_tensor(labels).clamp(-1.0, 1.0)
    target_z = head.to_latent(target)
    loss_sum = 0.0
    for _ in range(args.epochs):
        order = rng.permutation(len(obs_t))
        loss_sum, batches = 0.0, 0
        for start in range(0, len(order), args.batch_size):
            index = th.as_tensor(order[start : start + args.batch_size])
            z = head_outputs(model, obs_t[index])
            action = head.to_action(z)
            if args.z_clip:  # the env clips the action to [-1, 1], so beyond it nothing is wrong
                action = action.clamp(-1.0, 1.0)
            loss = th.nn.functional.mse_loss(action, target[index])
            loss = loss + args.z_weight * th.mean(z_error(z, target_z[index], args.z_clip) ** 2)
            optimizer.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            optimizer.step()
            loss_sum, batches = loss_sum + float(loss.detach()), batches + 1
        loss_sum /= max(batches, 1)
    return loss_sum


def z_error(z: th.Tensor, target: th.Tensor, clip: bool) -> th.Tensor:
    """``z - target``; with ``clip``, 0 where both lie at or beyond the same bound of [-1, 1]: the env
    clips the action there, so a policy whose off actuators sit at z = -3 (PPO leaves them wherever
    they are off) already acts as its label -1 says."""
    error = z - target
    if not clip:
        return error
    same_side = ((target <= -1.0) & (z <= -1.0)) | ((target >= 1.0) & (z >= 1.0))
    return th.where(same_side, th.zeros_like(error), error)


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


def dataset_labels(
    dataset_id: str, shape: tuple[int, ...] | None
) -> tuple[list[NDArray[np.float32]], list[NDArray[np.float32]]]:
    """The (observation, action) pairs of a Minari dataset's episodes, one array pair per episode.

    Raises:
        ConfigError: Minari is missing, the dataset is unknown, or its observations are not the set
            observation of this run's layouts (``shape``).
    """
    try:
        import minari
    except ModuleNotFoundError:
        raise ConfigError("--dataset needs Minari: pip install -e '.[datasets]'") from None
    if dataset_id not in minari.list_local_datasets():
        raise ConfigError(f"--dataset {dataset_id!r} is not a local Minari dataset (python -m training.datasets)")
    dataset = minari.load_dataset(dataset_id)
    if dataset.observation_space.shape != shape:
        raise ConfigError(
            f"--dataset {dataset_id!r} has observations of shape {dataset.observation_space.shape}, "
            f"this run's set observation is {shape} (record it with --observations set)"
        )
    observations, labels = [], []
    for episode in dataset.iterate_episodes():
        observations.append(np.asarray(episode.observations[:-1], dtype=np.float32))
        labels.append(np.asarray(episode.actions, dtype=np.float32))
    return observations, labels


def _copy_state(model: Any) -> dict[str, th.Tensor]:
    return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}


def parse_args(argv: list[str] | None = None) -> Args:
    """The command line's :class:`Args` (the parser built from its fields and their docstrings)."""
    parser = dataclass_parser(Args, __doc__, {"task": TASKS, "teacher": TEACHERS, "observation": SET_KINDS})
    return Args(**vars(parser.parse_args(argv)))


def main(argv: Sequence[str] | None = None) -> Path:
    """Run imitation (and fine-tuning); returns the run folder."""
    args = parse_args(None if argv is None else list(argv))
    th.set_num_threads(args.threads)
    th.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    run = Path(args.out) / f"{args.task}_{args.teacher}_s{args.seed}"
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
    started = time.perf_counter()

    # --- environment, learner, teacher -------------------------------------------------------------
    env = ActuatorNetSB3VecEnv(
        num_envs=args.num_envs, scenario=generator(args.task, args.num_actuators), noise=args.noise,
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
    teacher = make_teacher(args.teacher, args.teacher_agent)
    teacher_rate = validate(None, args, make_teacher(args.teacher, args.teacher_agent))
    log: list[dict[str, Any]] = [{"phase": "teacher", "validation_success": teacher_rate}]
    print(f"teacher {args.teacher}: validation success {teacher_rate:.3f}", flush=True)
    best: dict[str, Any] = {"rate": -1.0, "state": None, "phase": ""}

    if args.init:  # continue from a model file (e.g. a finished DAgger run, for fine-tuning only)
        model.policy.load_state_dict(start_state(args, model.policy.state_dict()))
        rate = validate(model, args)
        log.append({"phase": "init", "step": 0, "validation_success": rate})
        best.update(rate=rate, state=_copy_state(model), phase="init")
        print(f"init {args.init}: validation success {rate:.3f}", flush=True)

    # --- DAgger ----------------------------------------------------------------------------------
    observations: list[NDArray[np.float32]] = []
    labels: list[NDArray[np.float32]] = []
    optimizer = th.optim.Adam(parameter_groups(model, args))
    if args.dataset:  # behaviour cloning from recorded teacher episodes first
        observations, labels = dataset_labels(args.dataset, env.observation_space.shape)
        loss = fit(model, optimizer, np.concatenate(observations), np.concatenate(labels), args, rng)
        rate = validate(model, args)
        samples = sum(len(o) for o in observations)
        log.append({"phase": "dataset", "step": 0, "samples": samples, "loss": round(loss, 4),
                    "validation_success": rate, "wall_s": round(time.perf_counter() - started, 1)})  # fmt: skip
        print(f"dataset {args.dataset}: {samples} labels, validation success {rate:.3f}", flush=True)
        best.update(rate=rate, state=_copy_state(model), phase="dataset")
    obs: Any = env.reset()
    for round_ in range(args.rounds):
        follow_teacher = args.beta**round_
        for _ in range(args.steps_per_round):
            label = teacher.act(obs, env.vector.policy_view())
            learner, _ = model.predict(obs, deterministic=False)
            use_teacher = rng.random(args.num_envs) < follow_teacher
            observations.append(obs.copy())
            labels.append(label)
            obs, _, _, _ = env.step(np.where(use_teacher[:, None], label, learner))
        loss = fit(model, optimizer, np.concatenate(observations), np.concatenate(labels), args, rng)
        rate = validate(model, args)
        samples = sum(len(o) for o in observations)
        wall = round(time.perf_counter() - started, 1)
        log.append({"phase": "dagger", "step": round_, "samples": samples, "loss": round(loss, 4),
                    "validation_success": rate, "wall_s": wall})  # fmt: skip
        print(f"round {round_}: {samples} labels, loss {loss:.4f}, validation success {rate:.3f}", flush=True)
        if rate > best["rate"]:
            best.update(rate=rate, state=_copy_state(model), phase=f"dagger {round_}")
        write_run(run, model, best, log, started)

    # --- PPO fine-tuning ---------------------------------------------------------------------------
    if args.finetune_timesteps > 0:
        model.policy.load_state_dict(best["state"])
        with th.no_grad():
            model.policy.log_std.fill_(FINETUNE_LOG_STD)
        model.learn(args.finetune_timesteps, callback=Validation(args, log, best, started))

    model.policy.load_state_dict(best["state"])
    write_run(run, model, best, log, started)
    print(f"kept {best['phase']} (validation success {best['rate']:.3f}); wrote {run}/model.zip")
    return run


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
