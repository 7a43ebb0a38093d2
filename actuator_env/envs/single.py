"""``ActuatorNet-v0`` and ``ActuatorNetHold-v0``: one environment, a batch of one of the shared transition."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView
from actuator_env.envs.spec import PortableSpec
from actuator_env.errors import ConfigError
from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams
from actuator_env.scenarios.generators import ScenarioGenerator, resolve_scenario
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.actions import AmplitudeMode, validate_actions
from actuator_env.step.observation import ObservationKind
from actuator_env.step.params import DEFAULT_HOLD_TIME, TASK_SPECS, EnvParams, TaskKind, make_params
from actuator_env.step.rewards import RewardParams
from actuator_env.step.transition import Rows

FloatArray = NDArray[np.float64]
ObsType = Any
RESET_OPTION_KEYS = ("scenario",)
UNLISTED = ("self", "unknown")  # __init__ parameters that are not environment arguments
ROW = np.zeros(1, dtype=np.int64)  # the single environment is row 0 of a batch of one


def scenario_option(
    options: Mapping[str, Any] | None, valid: tuple[str, ...] = RESET_OPTION_KEYS, goal_rate: float = 0.0
) -> ScenarioGenerator | None:
    """The scenario source that reset ``options`` ask for, or ``None`` to keep the current one (a
    preset draws goals holdable with at least ``goal_rate``, the env's task's).

    Raises:
        ConfigError: an option key not in ``valid``.
    """
    if not options:
        return None
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise ConfigError(f"reset options: unknown key(s) {unknown}; valid keys are {list(valid)}")
    return resolve_scenario(options["scenario"], goal_rate) if "scenario" in options else None


def reject_unknown(unknown: Mapping[str, Any]) -> None:
    """Raise :class:`ConfigError` listing the valid environment arguments if ``unknown`` is not empty.

    Python's own TypeError would not be an ActuatorNetError; the message lists what is accepted.
    """
    if unknown:
        valid = [name for name in inspect.signature(ActuatorNetEnv.__init__).parameters if name not in UNLISTED]
        raise ConfigError(f"unknown environment argument(s) {sorted(unknown)}; valid arguments are {valid}")


class ActuatorNetEnv(PortableSpec, gym.Env[ObsType, NDArray[np.float32]]):
    """Guide a moving element to a goal by setting the amplitudes of fixed inverse-square actuators.

    ## Description
    A network of ``n`` fixed actuators (lights, speakers, magnets) shapes the potential
    ``U(x) = k sum_i a_i / |x - x_i|^2`` (Schiff et al., "Actuator Networks", ICRA 2008). The moving
    element follows steepest descent, ``dx/dt = -grad U(x) + noise``, and must reach the goal (task
    ``"reach"``) or be brought to rest there (task ``"hold"``, the paper's positioning task,
    ``ActuatorNetHold-v0``) without touching a polygonal obstacle or leaving the workspace. Each step
    holds the chosen amplitudes for ``dt`` time units while an embedded Runge-Kutta pair with error
    control integrates the flow (see :mod:`actuator_env.physics.dynamics`). Every rule of a step lives
    in one compiled transition (:mod:`actuator_env.step.transition`), shared with the vector envs.

    ## Action Space
    ``Box(-1, 1, (n,), float32)``. In ``amplitude_mode="repulsive"`` (the paper's model) amplitude
    ``a_i = (action_i + 1) / 2`` in [0, 1]; in ``"mixed"`` ``a_i = action_i`` in [-1, 1] (negative is
    attractive); in ``"log"`` ``a_i = (10^(3 (action_i + 1) / 2) - 1) / 999`` in [0, 1], so that
    Gaussian exploration changes an amplitude by a factor (:mod:`actuator_env.step.actions`).
    Components outside [-1, 1] are clipped and ``info["action_clipped"]`` is True; a wrongly shaped,
    non-numeric or non-finite action raises :class:`~actuator_env.errors.ActionError`.

    ## Observation Space
    ``observation="vector"`` (default): ``Box(-1, 1, (6 + 2n + M(2V + 1),), float32)`` for ``n``
    actuators and ``M`` obstacle slots of ``V`` vertices, every entry normalized, these blocks in
    order (``env.unwrapped.params.layout.slices`` gives where each sits):

    <!-- generated: vector blocks -->
    | block | size | content | normalization |
    |---|---|---|---|
    | `position` | 2 | element position x, y | bounds to [-1, 1] |
    | `goal` | 2 | goal position | bounds to [-1, 1] |
    | `waypoint` | 2 | next corner of the shortest path to the goal (the goal if in sight) | bounds to [-1, 1] |
    | `actuators` | 2 n | offsets x_i - x, y_i - y, in scenario order | / width, / height of the workspace |
    | `obstacles` | 2 M V | vertices, M slots of V (a short polygon repeats its last) | bounds to [-1, 1]; 0 if empty |
    | `obstacle_mask` | M | obstacle slot mask | 1 occupied, 0 empty |

    The goal-conditioned env passes the goal apart: its observation omits `goal`, `waypoint`.
    <!-- end generated -->

    With the obstacles in it, the observation is Markov for every scenario family.

    ``observation="set"``: ``Box(-1, 1, (n + 1, 10), float32)``, one row for the element and one
    per actuator with the same ten columns whatever ``n`` and the obstacles, so that a network that
    treats the rows as a set (:mod:`training.networks.set_policy`) runs on any number of actuators and
    obstacles. ``L`` is the larger side of the workspace, ``u_i`` the unit vector from actuator ``i``
    to the element (the direction it pushes), ``w`` the waypoint, ``s_i = 2 k dt / r_i^3`` the step
    length [units] at amplitude 1; every entry is clipped to [-1, 1]:

    <!-- generated: set columns -->
    | col | row 0: the element | rows 1..n: actuator i |
    |---|---|---|
    | 0 | position x, normalized | offset (x_i - x) / L |
    | 1 | position y, normalized | offset (y_i - y) / L |
    | 2 | goal offset (g_x - x) / L | u_i x |
    | 3 | goal offset (g_y - y) / L | u_i y |
    | 4 | waypoint offset (w_x - x) / L | log10(s_i) / 3 |
    | 5 | waypoint offset (w_y - y) / L | u_i . (unit vector toward w) |
    | 6 | log10 abs(w - x) / 2 | (x_i - g_x) / L |
    | 7 | obstacle-aware path distance / L | (y_i - g_y) / L |
    | 8 | 1 within the goal tolerance, else 0 | free run along u_i to an obstacle or the bounds / L |
    | 9 | 0 | 1 (tells actuator rows from the element's); `set-squeeze`: a_i of the goal's stiffest squeeze |
    <!-- end generated -->

    ``observation="blind"``: ``Box(-1, 1, (5 + 2n + M(2V + 1),), float32)``, the unmonitored
    element of Schiff et al. (CASE 2008), never the element's current position (the start is known:
    the element is placed there):

    <!-- generated: blind blocks -->
    | block | size | content | normalization |
    |---|---|---|---|
    | `start` | 2 | the episode's start | bounds to [-1, 1] |
    | `goal` | 2 | goal position | bounds to [-1, 1] |
    | `actuators` | 2 n | actuator positions x_i, y_i, in scenario order | bounds to [-1, 1] |
    | `obstacles` | 2 M V | vertices, M slots of V (a short polygon repeats its last) | bounds to [-1, 1]; 0 if empty |
    | `obstacle_mask` | M | obstacle slot mask | 1 occupied, 0 empty |
    | `elapsed` | 1 | steps t since the reset | 2 min(t / 1000, 1) - 1 |
    <!-- end generated -->

    Reward, success and termination are unchanged; ``env.unwrapped.position`` and
    ``info["distance"]`` still report where the element is, for evaluation, not for a blind policy.
    The goal-conditioned env refuses it (its ``achieved_goal`` is the position).

    ## Rewards
    The sum of the terms in ``info["reward_terms"]``, each a weight of :class:`RewardParams` (the
    ``rewards`` argument) times what the step did (:data:`~actuator_env.step.rewards.REWARD_TERMS`):

    <!-- generated: reward terms -->
    | term | weight `w` | default `w` | kind |
    |---|---|---|---|
    | `progress` | `progress_weight` | 0.1 | shaping |
    | `proximity` | `proximity_weight` | 0 | shaping |
    | `dwell` | `dwell_weight` | 0.25 | shaping |
    | `success` | `success_bonus` | 10 | task |
    | `collision` | `collision_penalty` | 10 | task |
    | `exit` | `exit_penalty` | 10 | task |
    | `energy` | `energy_weight` | 0.001 | task |

    What a step pays:

    - `progress`: `Phi = -w d`, `d` the obstacle-aware shortest-path distance to the goal [units] (`d'`
      after the step): `w (d - discount d')` a step, `w d` on a terminating one.
    - `proximity`: `Phi = -w log(1 + d)`: `w (log(1 + d) - discount log(1 + d'))`; it grows near the
      goal, where `progress` gives little signal for the last units.
    - `dwell`: the hold task's: `Phi = w held`, `held` the run of consecutive step ends within the
      tolerance: about `+w` a step while the element stays; leaving gives back what the run earned, and
      so does completing the hold (`-w (hold_steps - 1)`), so a completed hold's dwell sums to 0 and no
      leave-and-return schedule earns more than completing; never paid in the reach task.
    - `success`: `+w` on completing the task (reaching the goal, or completing the hold).
    - `collision`: `-w` on hitting an obstacle or entering an actuator's radius.
    - `exit`: `-w` on reaching the workspace bounds.
    - `energy`: `-w sum_i abs(a_i) dt`, the step's actuation [`w`: 1/(amplitude time)].

    The shaping terms are each exactly potential-based (Ng, Harada and Russell 1999): a step from `s` to
    `s'` pays `discount * Phi(s') - Phi(s)`, `discount` the learner's gamma (`rewards.discount`, 0.99 by
    default; `python -m training.train` sets it to the agent's), with `Phi(s') = 0` on a step that
    terminates (the episode's absorbing state) and kept at a truncation (where a learner bootstraps from
    `s'`). Over a terminated episode each sums, discounted, to `-Phi(s_0)` whatever the path, so at
    `gamma == discount` the optimal policies are those of the other terms.
    <!-- end generated -->

    ## Starting State
    The element starts at the scenario's ``start``. The scenario is drawn at every reset from the
    scenario source with the environment's ``np_random``: fixed for a ``Scenario``, a JSON file or
    ``"paper"``; a new random layout for ``"random"``.

    ## Episode End
    ``terminated`` on success (``info["is_success"]``) — reach: a step ends within ``goal_tolerance``
    of the goal; hold: ``hold_time`` consecutive time units of step ends within it (leaving resets the
    count, ``info["held_time"]`` reports it) — or when the element hits an obstacle (obstacles are
    closed: touching an edge counts), enters an actuator or reaches the bounds (unless ``terminate_on_collision`` is
    False: then walls and bounds just stop the element). ``truncated`` only at the time limit,
    which follows the task however it is chosen: ``max_steps``, by default 400 steps for the reach task
    and 500 for the hold task (a reach plus the 40-step hold), for ``ActuatorNetHold-v0`` and
    ``gymnasium.make("ActuatorNet-v0", task="hold")`` alike. The env truncates by itself, as Minigrid's
    do (the ids register no ``max_episode_steps``; ``env.unwrapped.params.max_episode_steps`` is the
    limit); ``gymnasium.make(..., max_episode_steps=N)`` adds Gymnasium's ``TimeLimit`` outside, which
    can shorten an episode but not lengthen it: pass ``max_steps=N`` for that.

    ## Info
    ``is_success``, ``distance`` (obstacle-aware shortest path to the goal [units]), ``held_time``
    [time], ``reward_terms`` (a dict), ``collision``, ``hit_actuator``, ``exited``,
    ``field_evaluations``, ``integration_truncated``, ``action_clipped``, ``amplitudes (n,)``.

    ## Arguments
    The registered ids and the arguments they pass (:mod:`actuator_env.envs.registration`); every
    argument below may be given to any of them:

    <!-- generated: registered ids -->
    | id | entry point | task | episode limit | default arguments |
    |---|---|---|---|---|
    | `ActuatorNet-v0` | actuator_env.envs.single:ActuatorNetEnv | reach | 400 | none |
    | `ActuatorNetHold-v0` | actuator_env.envs.single:ActuatorNetEnv | hold | 500 | `task='hold'` |
    | `ActuatorNetGoal-v0` | actuator_env.envs.goal:ActuatorNetGoalEnv | reach | 400 | `terminate_on_collision=False` |
    <!-- end generated -->

    - ``scenario``: a :class:`Scenario`, a preset name (the scenario families, below), preset names
      joined by ``+`` (``"random+paper-random"``: each episode from one of them, picked with the reset
      seed and named for it in ``env.unwrapped.scenario.name``, where a preset alone keeps its
      generator's name: ``paper-random``'s scenarios are ``"paper"``, the random families' ``"random"``;
      the families must have one actuator and obstacle count), a path to a scenario JSON file,
      or a generator ``rng -> Scenario``. Default ``"paper"``. With
      ``task="hold"`` a preset draws only goals where the actuators can hold a minimum with a rate
      of at least 0.02 per time unit (``TaskSpec.goal_rate``, the benchmark suite's rule; the
      ``"paper"`` preset keeps its own goal).
    - ``noise``: a level (multiple of the default ``NoiseParams()``: 0.15 rad heading noise and
      0.01 units^2/time diffusion; 0 is deterministic), ``"paper"``, a :class:`NoiseParams` or a
      mapping. Default 1. The heading noise is the paper's trajectory-error cone; the diffusion is
      this project's addition (it moves an element even at a balanced point, which makes holding
      hard); ``"paper"`` (``NoiseParams.paper()``) is the paper's model alone.
    - ``noise_range``: ``(low, high)`` to randomize the noise per episode: each reset draws a level
      uniformly from ``[low, high]`` (after the noise key) and the episode runs at ``noise`` scaled
      by it; the level is not observed. Default ``None``: every episode at ``noise``, no extra draw.
    - ``amplitude_mode``: ``"repulsive"`` (default), ``"mixed"`` or ``"log"``.
    - ``dynamics``: :class:`DynamicsParams` or a mapping of its fields (``strength``, ``dt``, ...).
    - ``rewards``: :class:`RewardParams` or a mapping of its fields.
    - ``goal_tolerance``: success radius [units], default 1.
    - ``task``: ``"reach"`` (default) or ``"hold"``; ``hold_time``: [time], default 200 (40 steps).
    - ``max_obstacles``, ``max_obstacle_vertices``: observation slots; default from a template
      scenario drawn with seed 0.
    - ``terminate_on_collision``: default True.
    - ``max_steps``: the episode limit [steps]; default ``None``, the task's (400 reach, 500 hold).
    - ``observation``: ``"vector"`` (default), ``"set"`` (per-actuator rows), ``"set-squeeze"`` (the
      same rows, each actuator's last column its amplitude in the goal's stiffest squeeze) or
      ``"blind"`` (above).
    - ``render_mode``: ``None``, ``"rgb_array"`` or ``"human"`` (needs the ``render`` extra: pygame).

    The arguments are turned into one frozen :class:`~actuator_env.step.params.EnvParams` (``env.params``),
    the configuration the vector and goal envs are built from too.

    Any other argument raises :class:`~actuator_env.errors.ConfigError` listing the valid ones. All
    arguments may also come as one mapping in the first position (``ActuatorNetEnv({"noise": 2})``,
    how RLlib passes its ``env_config``).
    Reset options: ``{"scenario": ...}`` replaces the scenario source (same forms as the argument)
    for this and later episodes.

    The presets (:data:`~actuator_env.scenarios.generators.FAMILY_SPECS`; the benchmark suite draws
    its families from them):

    <!-- generated: scenario presets -->
    | preset | actuators | obstacles | scenarios |
    |---|---|---|---|
    | `paper` | 8 | 1 | the paper's layout (Fig. 6) with its own start and goal |
    | `paper-random` | 8 | 1 | the paper's layout, a random start and goal |
    | `random` | 8 | 1 | random layouts, a rotated rectangular obstacle |
    | `large` | 20 | 3 | random layouts, smaller obstacles |
    | `random-12` | 12 | 1 | random layouts, closer actuators |
    | `hull-10` | 10 | 0 | random layouts, holdable goals (inside the hull) |
    <!-- end generated -->

    ## Vectorized use
    ``gymnasium.make_vec("ActuatorNet-v0", num_envs=N)`` gives
    :class:`~actuator_env.envs.vector.ActuatorNetVectorEnv` (all N elements in one call of the
    transition, threaded for N >= 16, each sub-environment equal to a single env seeded ``seed + i``);
    :class:`~actuator_env.envs.sb3.ActuatorNetSB3VecEnv` is the same as a Stable-Baselines3 VecEnv.

    ## Scripted policies
    ``policy_view()`` returns the :class:`~actuator_env.control.interface.EnvView` (parameters,
    scenario, shortest-path structure, element position) that scripted policies read; the same
    method of the vector env gives it for all N rows.

    ## Version History
    - v0 (1.0.0): the first public release; versioning starts here (a change that moves
      trajectories or returns under the same seed bumps the ``-vN`` suffix). Relative to the last
      development snapshot, returns change: every shaping term (``progress``, ``proximity``,
      ``dwell``) is exactly potential-based, ``discount * Phi(s') - Phi(s)`` with ``Phi = 0`` once the
      episode terminates (the success step of a hold no longer keeps the dwell potential); dynamics,
      observations and success do not change.
    - Development snapshots 0.1.0-0.6.0 (never released; their ids were ``ActuatorNet-v0`` for
      0.1-0.5 and ``ActuatorNet-v1`` for 0.6) had other rules: Euler integration (0.1), a constant
      dwell reward (0.2-0.4), blocks of ``np_random`` normals instead of the per-episode Philox
      stream (before 0.6), a 400-step limit for ``task="hold"`` made by ``ActuatorNet-v*``, returns
      whose shaping kept its potential at termination (all of them). Figures measured under them are
      not comparable with 1.0.0's; agents trained under them say so in ``agents/manifest.json``
      (``package_version``) and in the comparison's tables. ``CHANGELOG.md`` lists every change.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 8}  # noqa: RUF012
    # Whether the observation vector holds the goal and waypoint (the goal env passes them apart).
    _include_goal: ClassVar[bool] = True
    # Arguments whose default a subclass changes (the docs' table of registered ids shows them).
    ARGUMENT_DEFAULTS: ClassVar[Mapping[str, Any]] = {}

    def __init__(
        self,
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
        observation: ObservationKind = "vector",
        max_steps: int | None = None,
        noise_range: tuple[float, float] | None = None,
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        if isinstance(scenario, Mapping):
            # RLlib (and other frameworks) pass one config mapping positionally: its keys are the
            # arguments of this constructor.
            given = {name: value for name, value in locals().items() if name in DEFAULTS and name != "scenario"}
            both = sorted(unknown) + sorted(name for name, value in given.items() if value is not DEFAULTS[name])
            if both:
                raise ConfigError(f"pass the arguments either as one mapping or as keywords, not both: {both}")
            self.__init__(**dict(scenario))  # type: ignore[misc]
            return
        reject_unknown(unknown)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.params: EnvParams
        self.params, self._generator, template = make_params(
            scenario=scenario,
            noise=noise,
            amplitude_mode=amplitude_mode,
            dynamics=dynamics,
            rewards=rewards,
            goal_tolerance=goal_tolerance,
            task=task,
            hold_time=hold_time,
            max_obstacles=max_obstacles,
            max_obstacle_vertices=max_obstacle_vertices,
            terminate_on_collision=terminate_on_collision,
            include_goal=self._include_goal,
            observation=observation,
            max_steps=max_steps,
            noise_range=noise_range,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.params.num_actuators,), dtype=np.float32)
        self.observation_space = self._make_observation_space()
        self._rows = Rows(self.params, 1)
        self._rows.start(ROW, [template])  # a valid state before the first reset; not drawn twice
        self._renderer: Any = None
        self._trail: list[FloatArray] = []
        self._episode = 0

    def _make_observation_space(self) -> spaces.Space[Any]:
        return spaces.Box(-1.0, 1.0, shape=self.params.layout.shape, dtype=np.float32)

    # --- public state ---------------------------------------------------------------------------
    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario."""
        return self._rows.scenario(0)

    @property
    def position(self) -> FloatArray:
        """The element's position ``(2,)`` [units] (a copy)."""
        return np.array(self._rows.positions[0])

    @property
    def amplitudes(self) -> FloatArray:
        """The amplitudes ``(n,)`` applied during the last step (zeros after reset)."""
        return np.array(self._rows.amplitudes[0])

    @property
    def amplitude_mode(self) -> AmplitudeMode:
        """``"repulsive"``, ``"mixed"`` or ``"log"`` (see ``params``)."""
        return self.params.amplitude_mode

    @property
    def dynamics(self) -> DynamicsParams:
        """The dynamics constants (``params.dynamics``)."""
        return self.params.dynamics

    @property
    def goal_tolerance(self) -> float:
        """Success radius [units] (``params.goal_tolerance``)."""
        return self.params.goal_tolerance

    @property
    def strength(self) -> float:
        """Field constant ``k`` [units^4/time]."""
        return self.params.dynamics.strength

    @property
    def dt(self) -> float:
        """Time integrated by one step [time]."""
        return self.params.dynamics.dt

    @property
    def episode(self) -> int:
        """Number of resets so far."""
        return self._episode

    @property
    def scenario_source(self) -> ScenarioGenerator:
        """The generator ``rng -> Scenario`` that draws each episode's scenario."""
        return self._generator

    @property
    def path_distance(self) -> PathDistance:
        """Obstacle-aware shortest-path distance to the current goal."""
        return self._rows.prepare(self.scenario)

    def policy_view(self) -> EnvView:
        """What a scripted policy may read: parameters, scenario, element state (a batch of one)."""
        return EnvView.of_rows(self._rows)

    # --- Gymnasium API --------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Start an episode; ``options={"scenario": ...}`` replaces the scenario source."""
        super().reset(seed=seed)
        self._episode += 1
        source = scenario_option(options, goal_rate=TASK_SPECS[self.params.task.kind].goal_rate)
        if source is not None:
            self._generator = source
        self._rows.start(ROW, [self._generator(self.np_random)], [self.np_random])
        self._trail = [self.position] if self.render_mode is not None else []
        info = self._rows.row_info(0)
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def step(self, action: NDArray[np.float32]) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        """Hold the amplitudes given by ``action`` for ``dt`` and integrate the element's motion."""
        actions = validate_actions(action, (self.params.num_actuators,))[None]
        out = self._rows.step(actions, name="action")
        info = self._rows.row_info(0)
        if self.render_mode is not None:
            self._trail.append(self.position)
        if self.render_mode == "human":
            self.render()
        obs = self._observation()
        reward = self._reward(float(out.rewards[0]), obs, info)
        flags = out.flags[0]
        return obs, reward, bool(flags[kernel.TERMINATED]), bool(flags[kernel.TRUNCATED]), info

    def _reward(self, reward: float, obs: ObsType, info: dict[str, Any]) -> float:
        """The step's reward (the goal env replaces it with its goal-only reward)."""
        return reward

    def _observation(self) -> ObsType:
        return self._rows.observations[0].copy()

    # --- rendering ------------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame ``(H, W, 3)`` for ``"rgb_array"``; draws to a window for ``"human"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make().")
            return None
        from actuator_env.render.pygame_view import FieldRenderer  # pygame is only imported when rendering

        if self._renderer is None:
            self._renderer = FieldRenderer(self.render_mode, fps=int(self.metadata["render_fps"]))
        return self._renderer.draw(  # type: ignore[no-any-return]
            scenario=self.scenario,
            amplitudes=self.amplitudes,
            strength=self.params.dynamics.strength,
            trail=self._trail,
            goal_tolerance=self.params.goal_tolerance,
        )

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


# The constructor's defaults, to tell a positional config mapping apart from keyword arguments.
DEFAULTS = {
    name: parameter.default
    for name, parameter in inspect.signature(ActuatorNetEnv.__init__).parameters.items()
    if parameter.default is not inspect.Parameter.empty
}
