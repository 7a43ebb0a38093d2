"""The ``ActuatorNet-v0`` environment."""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from actuator_env.actions import AmplitudeMode, check_amplitude_mode, to_amplitudes, validate_actions
from actuator_env.scenarios.batch import NoiseBuffer, ScenarioBatch, env_step
from actuator_env.config import build_params, require_finite
from actuator_env.physics.dynamics import DynamicsParams, NoiseParams, StepResult
from actuator_env.errors import ConfigError, ScenarioError
from actuator_env.physics.field import nearest_distance
from actuator_env.scenarios.generators import ScenarioGenerator, resolve_scenario
from actuator_env.observation import ObservationLayout
from actuator_env.physics.path_distance import PathDistance
from actuator_env.rewards import TERM_NAMES, RewardParams
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
ObsType = Any
RESET_OPTION_KEYS = ("scenario",)
# Seed of the throwaway generator that draws a template scenario to size the spaces.
TEMPLATE_SEED = 0
UNLISTED = ("self", "unknown")  # __init__ parameters that are not environment arguments
ONE_ROW = np.ones(1, dtype=bool)  # the single environment is a batch of one active row


def resolve_noise(noise: object) -> NoiseParams:
    """Noise parameters from a level (a multiple of the default), ``NoiseParams``, a mapping or None.

    Raises:
        ConfigError: a negative or non-finite level, an unknown key, or a wrong type.
    """
    if noise is None:
        return NoiseParams()
    if isinstance(noise, NoiseParams | Mapping):
        return build_params(NoiseParams, noise, "noise")
    if isinstance(noise, bool) or not isinstance(noise, int | float):
        raise ConfigError(
            f"noise must be a level (float), a NoiseParams, a mapping or None, got {type(noise).__name__} {noise!r}"
        )
    return NoiseParams().scaled(float(noise))


def scenario_option(options: Mapping[str, Any] | None) -> ScenarioGenerator | None:
    """The scenario source that reset ``options`` ask for, or ``None`` to keep the current one.

    Raises:
        ConfigError: an unknown option key.
    """
    if not options:
        return None
    unknown = sorted(set(options) - set(RESET_OPTION_KEYS))
    if unknown:
        raise ConfigError(f"reset options: unknown key(s) {unknown}; valid keys are {list(RESET_OPTION_KEYS)}")
    return resolve_scenario(options["scenario"]) if "scenario" in options else None


class ActuatorNetEnv(gym.Env[ObsType, NDArray[np.float32]]):
    """Guide a moving element to a goal by setting the amplitudes of fixed inverse-square actuators.

    ## Description
    A network of ``n`` fixed actuators (lights, speakers, magnets) shapes the potential
    ``U(x) = k sum_i a_i / |x - x_i|^2`` (Schiff et al., "Actuator Networks", ICRA 2008). The moving
    element follows steepest descent, ``dx/dt = -grad U(x) + noise``, and must reach the goal without
    touching a polygonal obstacle or leaving the workspace. Each step holds the chosen amplitudes for
    ``dt`` time units while adaptive Euler substeps integrate the flow (see
    :mod:`actuator_env.physics.dynamics`).

    ## Action Space
    ``Box(-1, 1, (n,), float32)``. In ``amplitude_mode="repulsive"`` (the paper's model) amplitude
    ``a_i = (action_i + 1) / 2`` in [0, 1]; in ``"mixed"`` ``a_i = action_i`` in [-1, 1] (negative is
    attractive). Components outside [-1, 1] are clipped and ``info["action_clipped"]`` is True; a
    wrongly shaped, non-numeric or non-finite action raises :class:`~actuator_env.errors.ActionError`.

    ## Observation Space
    ``Box(-1, 1, (4 + 2 + 2n + M(2V + 1),), float32)``, every entry normalized:

    ===  =========================================  ============================================
    idx  observation                                normalization
    ===  =========================================  ============================================
    0-1  element position x, y                      bounds mapped to [-1, 1]
    2-3  goal position                              bounds mapped to [-1, 1]
    4-5  next waypoint of the obstacle-avoiding     bounds mapped to [-1, 1]
         shortest path (the goal when in sight)
    ...  actuator offsets ``x_i - x`` (2 per        divided by the workspace extent
         actuator, in scenario order)
    ...  obstacle vertices, M slots of V vertices   bounds mapped to [-1, 1]; 0 in empty slots
    ...  obstacle slot mask (M)                     1 occupied, 0 empty
    ===  =========================================  ============================================

    With the obstacles in it, the observation is Markov for every scenario family.

    ## Rewards
    The sum of the terms in ``info["reward_terms"]`` (weights in :class:`RewardParams`):
    ``progress`` (decrease of the obstacle-aware shortest-path distance to the goal, 0.1 per unit),
    ``proximity`` (decrease of ``log(1 + distance)``, weight 0 by default: shaping for the last units),
    ``success`` (+10 on reaching the goal), ``collision`` (-10 on hitting an obstacle or entering an
    actuator's radius), ``exit`` (-10 on reaching the workspace bounds) and ``energy``
    (-0.001 per unit of ``sum_i |a_i| dt``).

    ## Starting State
    The element starts at the scenario's ``start``. The scenario is drawn at every reset from the
    scenario source with the environment's ``np_random``: fixed for a ``Scenario``, a JSON file or
    ``"paper"``; a new random layout for ``"random"``.

    ## Episode End
    ``terminated`` when the element is within ``goal_tolerance`` of the goal (``info["is_success"]``),
    hits an obstacle, enters an actuator or reaches the bounds (unless ``terminate_on_collision`` is
    False: then walls and bounds just stop the element). ``truncated`` only at the time limit
    (``max_episode_steps=400`` when made with ``gymnasium.make``).

    ## Arguments
    - ``scenario``: a :class:`Scenario`, a preset name (``"paper"``, ``"paper-random"``, ``"random"``), a path to a
      scenario JSON file, or a generator ``rng -> Scenario``. Default ``"paper"``.
    - ``noise``: a level (multiple of the default ``NoiseParams()``: 0.15 rad heading noise and
      0.01 units^2/time diffusion; 0 is deterministic), a :class:`NoiseParams` or a mapping. Default 1.
    - ``amplitude_mode``: ``"repulsive"`` (default) or ``"mixed"``.
    - ``dynamics``: :class:`DynamicsParams` or a mapping of its fields (``strength``, ``dt``, ...).
    - ``rewards``: :class:`RewardParams` or a mapping of its fields.
    - ``goal_tolerance``: success radius [units], default 1.
    - ``max_obstacles``, ``max_obstacle_vertices``: observation slots; default from a template
      scenario drawn with seed 0.
    - ``terminate_on_collision``: default True.
    - ``render_mode``: ``None``, ``"rgb_array"`` or ``"human"``.

    Any other argument raises :class:`~actuator_env.errors.ConfigError` listing the valid ones.
    Reset options: ``{"scenario": ...}`` replaces the scenario source (same forms as the argument)
    for this and later episodes.

    ## Vectorized use
    ``gymnasium.make_vec("ActuatorNet-v0", num_envs=N)`` gives
    :class:`~actuator_env.envs.vector.ActuatorNetVectorEnv` (all N elements in one call of the step
    kernel, each sub-environment equal to a single env seeded ``seed + i``);
    :class:`~actuator_env.envs.sb3.ActuatorNetSB3VecEnv` is the same as a Stable-Baselines3 VecEnv.

    ## Version History
    - v0: initial release.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 8}  # noqa: RUF012
    # Whether the observation vector holds the goal and waypoint (the goal env passes them apart).
    _include_goal: ClassVar[bool] = True

    def __init__(
        self,
        scenario: object = "paper",
        noise: object = 1.0,
        amplitude_mode: AmplitudeMode = "repulsive",
        dynamics: DynamicsParams | Mapping[str, Any] | None = None,
        rewards: RewardParams | Mapping[str, Any] | None = None,
        goal_tolerance: float = 1.0,
        max_obstacles: int | None = None,
        max_obstacle_vertices: int | None = None,
        terminate_on_collision: bool = True,
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        if unknown:
            # Python's own TypeError would not be an ActuatorNetError; list what is accepted instead.
            valid = [name for name in inspect.signature(ActuatorNetEnv.__init__).parameters if name not in UNLISTED]
            raise ConfigError(f"unknown environment argument(s) {sorted(unknown)}; valid arguments are {valid}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        if not isinstance(terminate_on_collision, bool):
            raise ConfigError(f"terminate_on_collision must be a bool, got {terminate_on_collision!r}")
        self.render_mode = render_mode
        self.noise = resolve_noise(noise)
        self.amplitude_mode: AmplitudeMode = check_amplitude_mode(amplitude_mode)
        self.dynamics = build_params(DynamicsParams, dynamics, "dynamics")
        self.rewards = build_params(RewardParams, rewards, "rewards")
        self.goal_tolerance = require_finite("goal_tolerance", goal_tolerance, positive=True)
        self.terminate_on_collision = terminate_on_collision

        self._generator: ScenarioGenerator = resolve_scenario(scenario)
        template = self._generator(np.random.default_rng(TEMPLATE_SEED))
        self.layout = self._make_layout(template, max_obstacles, max_obstacle_vertices)
        n = template.num_actuators
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        self.observation_space = self._make_observation_space()

        self._noise_buffer = NoiseBuffer(self.noise, self.dynamics.dt, 1)
        self._prepared: tuple[Scenario, PathDistance] | None = None  # the last scenario prepared
        self._set_scenario(template)
        self._renderer: Any = None
        self._trail: list[FloatArray] = []
        self._episode = 0

    # --- construction helpers -------------------------------------------------------------------
    def _make_layout(
        self, template: Scenario, max_obstacles: int | None, max_vertices: int | None
    ) -> ObservationLayout:
        slots = len(template.obstacles) if max_obstacles is None else max_obstacles
        vertices = max((p.shape[0] for p in template.obstacles), default=4)
        return ObservationLayout(
            num_actuators=template.num_actuators,
            max_obstacles=slots,
            max_vertices=vertices if max_vertices is None else max_vertices,
            include_goal=self._include_goal,
        )

    def _make_observation_space(self) -> spaces.Space[Any]:
        return spaces.Box(-1.0, 1.0, shape=(self.layout.size,), dtype=np.float32)

    def _set_scenario(self, scenario: Scenario) -> None:
        """Install ``scenario`` and everything derived from it for the episode."""
        path = self.prepare_scenario(scenario)
        self._scenario = scenario
        self._path = path
        self._arrays = ScenarioBatch.empty(1, self.layout)
        self._arrays.set_row(0, scenario, path, self.layout)
        self._noise_buffer.discard(0)
        self._positions = scenario.start[None].copy()  # (1, 2)
        self._amplitudes = np.zeros(scenario.num_actuators)
        distance, self._waypoint = self._arrays.path_to_goal(self._positions, ONE_ROW)
        self._distance = float(distance[0])
        self._vector = self._arrays.observe(self.layout, self._positions, self._waypoint)[0]

    def prepare_scenario(self, scenario: Scenario) -> PathDistance:
        """Check that ``scenario`` fits this environment; its shortest-path structure.

        Raises:
            ScenarioError: it does not fit the observation layout, the start is inside an actuator's
                radius, or the goal cannot be reached from the start.
        """
        if self._prepared is not None and self._prepared[0] is scenario:
            return self._prepared[1]  # a fixed scenario is checked and prepared once
        self.layout.check(scenario)
        nearest = float(nearest_distance(scenario.start[None], scenario.actuators)[0])
        if nearest < self.dynamics.actuator_radius:
            raise ScenarioError(
                f"scenario {scenario.name!r}: start {scenario.start.tolist()} lies within "
                f"dynamics.actuator_radius={self.dynamics.actuator_radius} of an actuator"
            )
        path = PathDistance(scenario)
        if not math.isfinite(float(path(scenario.start)[0])):
            raise ScenarioError(f"scenario {scenario.name!r}: the goal cannot be reached from the start")
        self._prepared = (scenario, path)
        return path

    # --- public state ---------------------------------------------------------------------------
    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario."""
        return self._scenario

    @property
    def position(self) -> FloatArray:
        """The element's position ``(2,)`` [units] (a copy)."""
        return np.array(self._positions[0])

    @property
    def amplitudes(self) -> FloatArray:
        """The amplitudes ``(n,)`` applied during the last step (zeros after reset)."""
        return self._amplitudes.copy()

    @property
    def strength(self) -> float:
        """Field constant ``k`` [units^4/time]."""
        return self.dynamics.strength

    @property
    def dt(self) -> float:
        """Time integrated by one step [time]."""
        return self.dynamics.dt

    @property
    def episode(self) -> int:
        """Number of resets so far: scripted policies use it to notice a new episode."""
        return self._episode

    @property
    def scenario_source(self) -> ScenarioGenerator:
        """The generator ``rng -> Scenario`` that draws each episode's scenario."""
        return self._generator

    @property
    def path_distance(self) -> PathDistance:
        """Obstacle-aware shortest-path distance to the current goal."""
        return self._path

    # --- Gymnasium API --------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Start an episode; ``options={"scenario": ...}`` replaces the scenario source."""
        super().reset(seed=seed)
        self._episode += 1
        source = scenario_option(options)
        if source is not None:
            self._generator = source
        self._set_scenario(self._generator(self.np_random))
        self._trail = [self.position] if self.render_mode is not None else []
        info = self._info(success=self._at_goal(), result=None, clipped=False, terms=None)
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def step(self, action: NDArray[np.float32]) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        """Hold the amplitudes given by ``action`` for ``dt`` and integrate the element's motion."""
        clipped_action, clipped = validate_actions(action, (self.layout.num_actuators,))
        self._amplitudes = to_amplitudes(clipped_action, self.amplitude_mode)
        heading, drift = self._noise_buffer.take((self.np_random,), ONE_ROW)
        step = env_step(
            self._arrays, self.layout, self._positions, self._amplitudes[None], self.dynamics, heading, drift,
            ONE_ROW, self.goal_tolerance,
        )  # fmt: skip
        result = step.motion
        self._positions = result.positions
        previous = self._distance
        distance, self._waypoint, self._vector = step.distance, step.waypoints, step.observations[0]
        self._distance = float(distance[0])
        success = bool(step.success[0])
        collided = bool(result.collided[0] or result.hit_actuator[0])
        exited = bool(result.exited[0])
        terms = {
            name: float(value[0])
            for name, value in self.rewards.terms(
                previous_distance=np.array([previous]),
                distance=distance,
                success=step.success,
                collided=np.array([collided]),
                exited=np.array([exited]),
                energy=np.abs(self._amplitudes[None]).sum(axis=1) * self.dynamics.dt,
            ).items()
        }
        terminated = success or (self.terminate_on_collision and (collided or exited))
        if self.render_mode is not None:
            self._trail.append(self.position)
        if self.render_mode == "human":
            self.render()
        info = self._info(success=success, result=result, clipped=bool(clipped), terms=terms)
        return self._observation(), self._reward(terms, info), terminated, False, info

    def physics_state(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Position ``(2,)``, actuators ``(n, 2)``, bounds ``(4,)`` and obstacle edges ``(E, 2)`` x 2."""
        starts, ends = self._path.edges
        return self._positions[0], self._arrays.actuators[0], self._arrays.bounds[0], starts, ends

    def _reward(self, terms: dict[str, float], info: dict[str, Any]) -> float:
        return float(sum(terms.values()))

    def _at_goal(self) -> bool:
        gap = self._positions - self._arrays.goals
        return bool(np.hypot(gap[:, 0], gap[:, 1])[0] <= self.goal_tolerance)

    def _info(
        self,
        *,
        success: bool,
        result: StepResult | None,
        clipped: bool,
        terms: dict[str, float] | None,
    ) -> dict[str, Any]:
        zero_terms = dict.fromkeys(TERM_NAMES, 0.0)
        return {
            "is_success": success,
            "distance": self._distance,
            "reward_terms": zero_terms if terms is None else terms,
            "collision": bool(result is not None and result.collided[0]),
            "hit_actuator": bool(result is not None and result.hit_actuator[0]),
            "exited": bool(result is not None and result.exited[0]),
            "substeps": 0 if result is None else int(result.substeps[0]),
            "integration_truncated": bool(result is not None and result.truncated[0]),
            "action_clipped": clipped,
            "amplitudes": self._amplitudes.copy(),
        }

    def _observation(self) -> ObsType:
        return self._vector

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
            scenario=self._scenario,
            amplitudes=self._amplitudes,
            strength=self.dynamics.strength,
            trail=self._trail,
            goal_tolerance=self.goal_tolerance,
        )

    def close(self) -> None:
        """Close the render window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
