"""``EnvParams``: everything that configures an ActuatorNet environment, frozen and validated.

The single, vector and goal environments are all built from an :class:`EnvParams` (and a scenario
source); none of them serves as another's configuration. :func:`make_params` turns the keyword
arguments that ``gymnasium.make`` passes into one, with errors that name the argument and the value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np

from actuator_env.config import build_params, require_finite, require_int
from actuator_env.errors import ConfigError
from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams
from actuator_env.scenarios.generators import ScenarioGenerator, resolve_scenario
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.actions import AMPLITUDE_MODES, LOG_DECADES, AmplitudeMode, check_amplitude_mode
from actuator_env.step.observation import BLIND_ELAPSED_STEPS, ObservationKind, ObservationLayout
from actuator_env.step.rewards import RewardParams

TaskKind = Literal["reach", "hold"]
TASKS: tuple[TaskKind, ...] = ("reach", "hold")


@dataclass(frozen=True)
class TaskSpec:
    """A task's registration.

    Attributes:
        env_id: The Gymnasium id registered for the task.
        max_episode_steps: Episode limit [steps].
        goal_rate: Minimum holding rate [1/time] of the goals that the benchmark suite and the
            training scripts draw for the task (0: any goal). A hold goal where no non-negative
            amplitudes make a stable minimum cannot be held, so episodes there teach nothing.
    """

    env_id: str
    max_episode_steps: int
    goal_rate: float = 0.0


# The one table of tasks: actuator_env registers these ids, and training, the comparison and the
# PCS evaluation read their ids and limits from here. Hold: a reach's 400 steps plus the 40-step hold
# and slack; its goals are minima with a rate of at least 0.02 [1/time]: at the default diffusion
# (0.01 units^2/time) the noise-free restoring flow then keeps the element's stationary spread
# sqrt(D / (2 rate)) at 0.5 units, within the 1-unit tolerance.
TASK_SPECS: dict[TaskKind, TaskSpec] = {
    "reach": TaskSpec("ActuatorNet-v0", 400),
    "hold": TaskSpec("ActuatorNetHold-v0", 500, goal_rate=0.02),
}
# Time [time units] the element must stay within the goal tolerance in the hold task: 40 steps of
# dt = 5. Left alone at a goal at the default noise, the element stays within 1 unit for 10 steps in
# about half of the episodes but for 40 steps in under 2% (docs/design.md, "The task").
DEFAULT_HOLD_TIME = 200.0
# Seed of the throwaway generator that draws a template scenario to size the spaces.
TEMPLATE_SEED = 0
# Slack when converting a hold time to whole steps, so 200 / 5 is 40 steps despite rounding.
STEP_ROUNDING = 1e-9


@dataclass(frozen=True)
class TaskParams:
    """What counts as success.

    Attributes:
        kind: ``"reach"``: a step ends within the goal tolerance (touching the goal once, the default).
            ``"hold"``: the element has stayed within the tolerance for ``hold_time`` consecutive time
            units, measured at step ends (the paper's positioning task: bring it to rest at the goal).
        hold_time: Time [time] to stay within the tolerance in the hold task.
    """

    kind: TaskKind = "reach"
    hold_time: float = DEFAULT_HOLD_TIME

    def __post_init__(self) -> None:
        if self.kind not in TASKS:
            raise ConfigError(f"task must be one of {list(TASKS)}, got {self.kind!r}")
        object.__setattr__(self, "hold_time", require_finite("hold_time", self.hold_time, positive=True))

    def hold_steps(self, dt: float) -> int:
        """Consecutive step ends within the tolerance that make a success (1 for the reach task)."""
        if self.kind == "reach":
            return 1
        return max(1, math.ceil(self.hold_time / dt - STEP_ROUNDING))


@dataclass(frozen=True)
class EnvParams:
    """The complete configuration of an environment, shared by its single, vector and goal forms.

    Attributes:
        layout: Observation layout: actuator count, obstacle slots, whether the goal is in the vector.
        dynamics: Field constant, step length and integrator settings.
        noise: Heading noise and diffusion (at level 1 when ``noise_range`` is given).
        rewards: Weights of the reward terms.
        task: Reach or hold, and the hold time.
        goal_tolerance: Success radius [units].
        amplitude_mode: ``"repulsive"`` (amplitudes in [0, 1], linear, the paper's), ``"mixed"``
            ([-1, 1]) or ``"log"`` ([0, 1], exponential in the action: :mod:`actuator_env.step.actions`).
        terminate_on_collision: End the episode on a collision, an actuator hit or an exit (else walls
            and bounds only stop the element).
        max_steps: Episode limit [steps] (``None``: the task's, :data:`TASK_SPECS`: 400 reach, 500
            hold); the transition truncates there.
        noise_range: ``(low, high)``: each episode's noise is ``noise`` scaled by a level drawn
            uniformly from ``[low, high]`` at its reset (domain randomization; the level is not
            observed). ``None`` (default): every episode at ``noise``.
    """

    layout: ObservationLayout
    dynamics: DynamicsParams = field(default_factory=DynamicsParams)
    noise: NoiseParams = field(default_factory=NoiseParams)
    rewards: RewardParams = field(default_factory=RewardParams)
    task: TaskParams = field(default_factory=TaskParams)
    goal_tolerance: float = 1.0
    amplitude_mode: AmplitudeMode = "repulsive"
    terminate_on_collision: bool = True
    max_steps: int | None = None
    noise_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name, cls in (
            ("layout", ObservationLayout),
            ("dynamics", DynamicsParams),
            ("noise", NoiseParams),
            ("rewards", RewardParams),
            ("task", TaskParams),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"{name} must be a {cls.__name__}, got {getattr(self, name)!r}")
        object.__setattr__(self, "goal_tolerance", require_finite("goal_tolerance", self.goal_tolerance, positive=True))
        check_amplitude_mode(self.amplitude_mode)
        if not isinstance(self.terminate_on_collision, bool):
            raise ConfigError(f"terminate_on_collision must be a bool, got {self.terminate_on_collision!r}")
        if self.max_steps is not None:
            require_int("max_steps", self.max_steps, minimum=1)
        if self.noise_range is not None:
            object.__setattr__(self, "noise_range", check_noise_range(self.noise_range))

    @property
    def num_actuators(self) -> int:
        """``n``, the size of the action space."""
        return self.layout.num_actuators

    @property
    def hold_steps(self) -> int:
        """Consecutive step ends within the tolerance that make a success."""
        return self.task.hold_steps(self.dynamics.dt)

    @property
    def max_episode_steps(self) -> int:
        """The episode limit [steps]: ``max_steps``, else the task's (400 reach, 500 hold)."""
        return TASK_SPECS[self.task.kind].max_episode_steps if self.max_steps is None else self.max_steps

    def rules(self) -> kernel.Rules:
        """The step rules for the compiled transition."""
        return kernel.Rules(
            goal_tolerance=self.goal_tolerance,
            hold_steps=self.hold_steps,
            terminate_on_collision=self.terminate_on_collision,
            max_episode_steps=self.max_episode_steps,
            observe_goal=self.layout.include_goal,
            observe_set=self.layout.is_set,
            observe_squeeze=self.layout.kind == "set-squeeze",
            observe_blind=self.layout.kind == "blind",
            blind_elapsed_steps=float(BLIND_ELAPSED_STEPS),
            amplitude_map=AMPLITUDE_MODES.index(self.amplitude_mode),
            log_decades=LOG_DECADES,
            dt=self.dynamics.dt,
            weights=self.rewards.weights,
            discount=self.rewards.discount,
        )


def resolve_noise(noise: object) -> NoiseParams:
    """Noise parameters from a level (a multiple of the default), ``"paper"`` (the paper's heading cone
    alone, :meth:`NoiseParams.paper`), ``NoiseParams``, a mapping or None.

    Raises:
        ConfigError: a negative or non-finite level, an unknown key, or a wrong type.
    """
    if noise is None:
        return NoiseParams()
    if noise == "paper":
        return NoiseParams.paper()
    if isinstance(noise, NoiseParams | Mapping):
        return build_params(NoiseParams, noise, "noise")
    if isinstance(noise, bool) or not isinstance(noise, int | float):
        raise ConfigError(
            f"noise must be a level (float), 'paper', a NoiseParams, a mapping or None, "
            f"got {type(noise).__name__} {noise!r}"
        )
    return NoiseParams().scaled(float(noise))


def check_noise_range(noise_range: object, name: str = "noise_range") -> tuple[float, float]:
    """``noise_range`` as ``(low, high)`` floats (``name``: what errors call it).

    Raises:
        ConfigError: not a pair of finite levels with ``0 <= low <= high``.
    """
    if isinstance(noise_range, str | bytes) or not isinstance(noise_range, Sequence) or len(noise_range) != 2:
        raise ConfigError(f"{name} must be a pair (low, high) of noise levels, got {noise_range!r}")
    low = require_finite(f"{name}[0]", noise_range[0], nonneg=True)
    high = require_finite(f"{name}[1]", noise_range[1], nonneg=True)
    if low > high:
        raise ConfigError(f"{name} must have low <= high, got {tuple(noise_range)!r}")
    return low, high


def _layout(
    template: Scenario,
    max_obstacles: int | None,
    max_vertices: int | None,
    include_goal: bool,
    kind: ObservationKind,
) -> ObservationLayout:
    slots = len(template.obstacles) if max_obstacles is None else max_obstacles
    vertices = max((p.shape[0] for p in template.obstacles), default=4)
    return ObservationLayout(
        num_actuators=template.num_actuators,
        max_obstacles=slots,
        max_vertices=vertices if max_vertices is None else max_vertices,
        include_goal=include_goal,
        kind=kind,
    )


class EnvSetup(NamedTuple):
    """What :func:`make_params` builds: the parameters, the scenario source, and the template scenario
    (drawn with :data:`TEMPLATE_SEED`) they were sized from."""

    params: EnvParams
    source: ScenarioGenerator
    template: Scenario


def make_params(
    scenario: object = "paper",
    noise: object = 1.0,
    amplitude_mode: AmplitudeMode = "repulsive",
    dynamics: DynamicsParams | Mapping[str, Any] | None = None,
    rewards: RewardParams | Mapping[str, Any] | None = None,
    goal_tolerance: float = 1.0,
    task: TaskKind = "reach",
    hold_time: float = DEFAULT_HOLD_TIME,
    max_obstacles: int | None = None,
    max_obstacle_vertices: int | None = None,
    terminate_on_collision: bool = True,
    include_goal: bool = True,
    observation: ObservationKind = "vector",
    max_steps: int | None = None,
    noise_range: tuple[float, float] | None = None,
) -> EnvSetup:
    """Parameters and scenario source from the environments' keyword arguments (see the env card).

    The observation layout is sized from a template scenario drawn with seed :data:`TEMPLATE_SEED`
    unless ``max_obstacles`` / ``max_obstacle_vertices`` are given.

    Raises:
        ConfigError: an invalid value, naming the argument.
        ScenarioError: an invalid scenario source.
    """
    source = resolve_scenario(scenario, TASK_SPECS[task].goal_rate)  # hold: holdable goals
    template = source(np.random.default_rng(TEMPLATE_SEED))
    params = EnvParams(
        layout=_layout(template, max_obstacles, max_obstacle_vertices, include_goal, observation),
        dynamics=build_params(DynamicsParams, dynamics, "dynamics"),
        noise=resolve_noise(noise),
        rewards=build_params(RewardParams, rewards, "rewards"),
        task=TaskParams(kind=task, hold_time=hold_time),
        goal_tolerance=require_finite("goal_tolerance", goal_tolerance, positive=True),
        amplitude_mode=check_amplitude_mode(amplitude_mode),
        terminate_on_collision=terminate_on_collision,
        max_steps=max_steps,
        noise_range=noise_range,
    )
    return EnvSetup(params, source, template)
