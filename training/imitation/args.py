"""The arguments of ``python -m training.imitate``: :class:`Args`, checked on construction."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from actuator_env.config import build_params
from actuator_env.errors import ConfigError, ScenarioError
from actuator_env.scenarios.generators import FAMILY_SPECS, resolve_scenario
from actuator_env.step.observation import SET_KINDS
from training.rl.config import noise_range_option, validation_levels

RANDOM_ACTUATORS = FAMILY_SPECS["random"].actuators  # the random family's own count, --num-actuators' default


def is_planner_teacher(name: str) -> bool:
    """Whether the teacher ``name`` is the model-predictive planner (``mpc``) or the planner around an
    agent (``agent+mpc``, ``agent+squeeze+mpc``): the teachers ``--teacher-settings`` and
    ``--deviation-weight`` apply to."""
    return name.endswith("mpc")


@dataclass(frozen=True)
class Args:
    """Command-line arguments (``--help`` lists them with their defaults)."""

    task: str = "reach"
    """task: reach or hold"""
    teacher: str = "greedy-levels"
    """policy whose actions label the visited states (agent+squeeze: --teacher-agent, squeezed near the goal;
    agent+mpc, agent+squeeze+mpc: the model-predictive planner around the agent, or around it squeezed)"""
    teacher_agent: str = ""
    """for --teacher agent+...: a set-policy model file (its actions, the squeeze near a holdable goal)"""
    teacher_settings: str = ""
    """for the planner teachers (mpc, agent+mpc, agent+squeeze+mpc): a JSON object of MPCSettings fields
    replacing the teacher's ('{"engage_radius": 0.001}': no goal phase, so with agent+mpc the shield alone)"""
    observation: str = "set"
    """the set observation: set, or set-squeeze (each actuator row's last column its goal-squeeze amplitude)"""
    seed: int = 0
    """seed of the run (layouts, DAgger's coin flips, the network's initial weights)"""
    scenario: str = "random"
    """the training and validation layouts: a scenario family, or families of one shape joined by +
    (random+paper-random), as the environments take them (hold: holdable goals only)"""
    num_actuators: int = RANDOM_ACTUATORS
    """actuators of the random family's training and validation layouts (one obstacle each; other families
    have their own count)"""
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
    deviation_weight: float = 1.0
    """with a planner teacher: the fit's weight (> 0) on the labels where its look-ahead replaced its base's
    field (the rest weigh 1), so the few steps where the planner differs are not lost among the many
    where it acts as the student's start"""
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
    """validation layouts (seeds 3,000,000 + i), one episode each at every --eval-noise level"""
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
        if self.teacher.startswith("agent+") != bool(self.teacher_agent):
            raise ConfigError(f"--teacher {self.teacher} and --teacher-agent FILE go together (agent+ teachers)")
        self.planner_settings()  # errors name the option
        if self.scenario != "random" and self.num_actuators != RANDOM_ACTUATORS:
            raise ConfigError(
                f"--num-actuators {self.num_actuators} is the random family's; --scenario {self.scenario} has its own"
            )
        try:
            resolve_scenario(self.scenario)
        except ScenarioError as error:
            raise ConfigError(f"--scenario: {error}") from None
        if not (math.isfinite(self.deviation_weight) and self.deviation_weight > 0.0):
            raise ConfigError(f"--deviation-weight must be a finite number > 0, got {self.deviation_weight!r}")
        if self.deviation_weight != 1.0 and not is_planner_teacher(self.teacher):
            raise ConfigError(f"--deviation-weight is for the planner teachers (…mpc), got --teacher {self.teacher}")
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

    def planner_settings(self) -> dict[str, Any]:
        """``--teacher-settings`` as MPCSettings fields (``{}`` when empty), checked against them.

        Raises:
            ConfigError: not a JSON object, an unknown or invalid field, or a teacher without the planner.
        """
        if not self.teacher_settings:
            return {}
        if not is_planner_teacher(self.teacher):
            raise ConfigError(f"--teacher-settings is for the planner teachers (…mpc), got --teacher {self.teacher}")
        try:
            value = json.loads(self.teacher_settings)
        except json.JSONDecodeError as error:
            raise ConfigError(f"--teacher-settings must be JSON, got {self.teacher_settings!r} ({error.msg})") from None
        if not isinstance(value, dict):
            raise ConfigError(f"--teacher-settings must be a JSON object of MPCSettings fields, got {value!r}")
        from baselines.mpc import MPCSettings  # the planner imports much; only these teachers need it

        try:
            build_params(MPCSettings, value, "--teacher-settings")
        except ConfigError as error:
            text = str(error)
            raise ConfigError(
                text if text.startswith("--teacher-settings") else f"--teacher-settings: {text}"
            ) from None
        return value
