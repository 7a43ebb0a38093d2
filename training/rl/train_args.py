"""The arguments of ``python -m training.train``: :class:`Args`, checked on construction, and the parsers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, get_args

from actuator_env.cli import dataclass_parser
from actuator_env.errors import ConfigError
from actuator_env.step.actions import AMPLITUDE_MODES
from actuator_env.step.observation import OBSERVATION_KINDS, SET_KINDS
from actuator_env.step.params import TASK_SPECS, TASKS
from training.rl.config import (
    ALGOS,
    ANCHOR_HALFLIFE,
    HYPERPARAMS_FILE,
    RESIDUAL_SCALE,
    Algo,
    noise_range_option,
    parse_pairs,
    validation_levels,
)

ENV_IDS = {task: spec.env_id for task, spec in TASK_SPECS.items()}


@dataclass
class Args:
    """Command-line arguments of a training run, each checked on construction.

    The checks of the run's recipe (its options together, no option of another recipe) are the
    recipes' own: :func:`training.recipes.check_run`, which :func:`training.train.parse_args` and
    :func:`training.train.train` call (the recipes read these arguments; this module does not import them).
    """

    algo: Algo = "ppo"
    """algorithm: ppo, sac or td3"""
    scenario: str = "paper-random"
    """scenario family: a preset, presets joined by + (random+paper-random: each episode one of them), or a JSON file"""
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
    """observation kind: vector (MlpPolicy) or set (per-actuator rows, training.networks.set_policy's SetPolicy)"""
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
    anchor_halflife: int = ANCHOR_HALFLIFE
    """environment steps over which the anchor's weight halves"""
    residual_base: str = ""
    """scripted policy whose actions the agent corrects (pcs, greedy-squeeze, ...; empty: none; training.rl.residual)"""
    residual_scale: float = RESIDUAL_SCALE
    """largest correction of a residual agent, in action units"""
    recipe: str = ""
    """recipe of the agent (training/recipes/; empty: the one its options select: residual, finetune or rl)"""
    recipe_param: str = ""
    """parameters of a recipe that has no options of its own: NAME=VALUE,... each value read as YAML"""
    progress: bool = True
    """show a progress bar"""
    device: str = "cpu"
    """torch device"""
    threads: int = 0
    """torch and numba CPU threads (0 = their defaults; 1 when running several trainings side by side)"""
    force: bool = False
    """replace a finished run of the same --run-name (without it, such a run is an error)"""
    env_id: str = field(init=False, default="ActuatorNet-v0")

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ConfigError(f"--algo must be one of {list(ALGOS)}, got {self.algo!r}")
        if self.timesteps <= 0:
            raise ConfigError(f"--timesteps must be a positive number of environment steps, got {self.timesteps}")
        if self.threads < 0:
            raise ConfigError(f"--threads must be 0 (the defaults) or a positive count, got {self.threads}")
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
        if self.critic_warmup and self.algo != "ppo":  # PPO's actor and critic: every PPO recipe's option
            raise ConfigError(f"--init, --critic-warmup and --anchor-weight are for ppo, got --algo {self.algo}")
        parse_pairs(self.recipe_param, "--recipe-param")  # its errors name it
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

    @property
    def recipe_params(self) -> dict[str, Any]:
        """``--recipe-param`` as a mapping."""
        return parse_pairs(self.recipe_param, "--recipe-param")


def parse_args(argv: list[str] | None = None, description: str | None = None) -> Args:
    """Build the parser from :class:`Args`' fields, their types and docstrings (``description``: its help's)."""
    choices = {"algo": get_args(Algo), "task": TASKS, "amplitude_mode": AMPLITUDE_MODES}
    parser = dataclass_parser(Args, description, choices)
    return Args(**vars(parser.parse_args(argv)))


def parse_overrides(text: str) -> dict[str, Any]:
    """``--override``'s ``NAME=VALUE,...`` as a mapping (checked by
    :func:`~training.rl.config.with_overrides` against the hyperparameters' types).

    Raises:
        ConfigError: a pair without ``=`` or a repeated name.
    """
    return parse_pairs(text, "--override")
