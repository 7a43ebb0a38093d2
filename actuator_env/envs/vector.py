"""``ActuatorNetVectorEnv``: N environments stepped by one call of each batched kernel.

The N sub-environments live in arrays (:class:`~actuator_env.scenarios.batch.ScenarioBatch`, positions,
amplitudes, distances): a step is one integration, one shortest-path query and one observation
encoding for all of them, with no Python loop over the sub-environments. Python only runs per
sub-environment at a reset (drawing its scenario) and once every
:data:`~actuator_env.scenarios.batch.NOISE_BLOCK` steps (drawing its noise block). Each sub-environment has its
own scenario and generator, so trajectories equal those of N single environments reset with seeds
``seed + i``.

Autoreset: ``NEXT_STEP`` (Gymnasium's default; the step after an episode ends resets that
sub-environment and returns its first observation, with reward 0 and no termination) or
``SAME_STEP`` (the ending step returns the new episode's first observation and puts the last one in
``info["final_obs"]``, as SB3 expects).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from actuator_env.actions import to_amplitudes, validate_actions
from actuator_env.scenarios.batch import NoiseBuffer, ScenarioBatch, env_step
from actuator_env.config import require_int
from actuator_env.envs.single import ActuatorNetEnv, scenario_option
from actuator_env.errors import ConfigError
from actuator_env.scenarios.generators import ScenarioGenerator
from actuator_env.rewards import TERM_NAMES
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


class ActuatorNetVectorEnv(VectorEnv[Any, Any, Any]):
    """``num_envs`` copies of ``ActuatorNet-v0`` stepped together.

    Args:
        num_envs: Number of sub-environments.
        max_episode_steps: Steps after which a sub-environment's episode is truncated (``None``: never).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default) or ``AutoresetMode.SAME_STEP``, or their
            names.
        **kwargs: Arguments of :class:`ActuatorNetEnv` (``scenario``, ``noise``, ...), shared by all.

    Info: arrays ``(N,)`` under the keys of :class:`ActuatorNetEnv`'s info (``reward_terms`` a dict
    of arrays), each with its Gymnasium ``_key`` mask; with ``SAME_STEP``, ``final_obs`` and
    ``final_info`` for the sub-environments whose episode ended.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        self.num_envs = require_int("num_envs", num_envs, minimum=1)
        if max_episode_steps is not None:
            require_int("max_episode_steps", max_episode_steps, minimum=1)
        if kwargs.get("render_mode") is not None:
            raise ConfigError("ActuatorNetVectorEnv does not render; make single environments to render")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in AUTORESET_MODES:
            names = [m.value for m in AUTORESET_MODES]
            raise ConfigError(f"autoreset_mode must be one of {names}, got {autoreset_mode!r}")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        # The template validates the arguments once and checks every scenario drawn later.
        self.template = ActuatorNetEnv(**kwargs)
        self.max_episode_steps = max_episode_steps
        self.single_observation_space = self.template.observation_space
        self.single_action_space = self.template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n, count = self.template.layout.num_actuators, self.num_envs
        self._sources: list[ScenarioGenerator] = [self.template.scenario_source] * count
        self._generators: list[np.random.Generator] = [seeding.np_random()[0] for _ in range(count)]
        self._scenarios: list[Scenario | None] = [None] * count
        self._arrays = ScenarioBatch.empty(count, self.template.layout)
        self._noise = NoiseBuffer(self.template.noise, self.template.dt, count)
        self._positions = np.zeros((count, 2))
        self._amplitudes = np.zeros((count, n))
        self._distances = np.zeros(count)
        self._waypoints = np.zeros((count, 2))
        self._elapsed = np.zeros(count, dtype=np.int64)
        self._needs_reset = np.zeros(count, dtype=bool)
        self._all = np.ones(count, dtype=bool)
        self._obs = np.zeros((count, self.template.layout.size), dtype=np.float32)

    @property
    def np_random_generators(self) -> list[np.random.Generator]:
        """Each sub-environment's generator (scenario draws and noise)."""
        return self._generators

    @property
    def positions(self) -> FloatArray:
        """Element positions ``(N, 2)`` [units] (a copy)."""
        return self._positions.copy()

    def scenario(self, index: int) -> Scenario:
        """The current scenario of sub-environment ``index``."""
        scenario = self._scenarios[index]
        if scenario is None:
            raise ConfigError("ActuatorNetVectorEnv: call reset() before asking for a scenario")
        return scenario

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset every sub-environment; an int seed gives sub-environment ``i`` the seed ``seed + i``."""
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"reset: seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}")
        source = scenario_option(options)
        if source is not None:
            self._sources = [source] * self.num_envs
        for i, s in enumerate(seeds):
            if s is not None:
                self._generators[i] = seeding.np_random(s)[0]
        self._reset_rows(np.arange(self.num_envs))
        self._needs_reset[:] = False
        return self._observations(), self._infos(self._all, None, None, np.zeros(self.num_envs, dtype=bool), None)

    def _reset_rows(self, rows: NDArray[np.int64]) -> None:
        """Start a new episode in each sub-environment of ``rows``, drawing from its own generator."""
        for i in rows:
            scenario = self._sources[i](self._generators[i])
            if scenario is not self._scenarios[i]:
                path = self.template.prepare_scenario(scenario)  # cached for a fixed scenario
                self._arrays.set_row(i, scenario, path, self.template.layout)
                self._scenarios[i] = scenario
            self._noise.discard(i)
            self._positions[i] = scenario.start
        self._amplitudes[rows] = 0.0
        self._elapsed[rows] = 0
        fresh = np.zeros(self.num_envs, dtype=bool)
        fresh[rows] = True
        distance, waypoint = self._arrays.path_to_goal(self._positions, fresh)
        self._distances[rows], self._waypoints[rows] = distance[rows], waypoint[rows]
        self._arrays.observe_rows(self.template.layout, self._positions, self._waypoints, rows, self._obs)

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], FloatArray, BoolArray, BoolArray, dict[str, Any]]:
        """Step all sub-environments: one batched integration for those not being reset."""
        clipped_actions, clipped = validate_actions(actions, self.action_space.shape or (), "actions")
        template = self.template
        moving = ~self._needs_reset
        resetting = np.flatnonzero(self._needs_reset)
        self._amplitudes = np.where(
            moving[:, None], to_amplitudes(clipped_actions, template.amplitude_mode), self._amplitudes
        )
        heading, drift = self._noise.take(self._generators, moving)
        step = env_step(
            self._arrays, template.layout, self._positions, self._amplitudes, template.dynamics, heading, drift,
            moving, template.goal_tolerance,
        )  # fmt: skip
        result = step.motion
        self._positions = result.positions
        previous = self._distances.copy()
        self._distances = np.where(moving, step.distance, self._distances)
        self._waypoints = np.where(moving[:, None], step.waypoints, self._waypoints)
        self._obs[moving] = step.observations[moving]

        success = step.success
        hit = result.collided | result.hit_actuator
        terms = template.rewards.terms(
            previous_distance=previous,
            distance=self._distances,
            success=success,
            collided=hit,
            exited=result.exited,
            energy=np.abs(self._amplitudes).sum(axis=1) * template.dt,
        )
        rewards = np.where(moving, sum(terms.values()), 0.0)
        terminated = moving & (success | (template.terminate_on_collision & (hit | result.exited)))
        self._elapsed += moving
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = moving & (self._elapsed >= self.max_episode_steps)  # as TimeLimit: even if terminated
        infos = self._infos(moving, result, terms, clipped & moving, success)

        self._reset_rows(resetting)  # NEXT_STEP: these rows ignore the action and start a new episode
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            infos["final_obs"] = np.array([None] * self.num_envs, dtype=object)
            final = self._observations()
            for i in np.flatnonzero(done):
                infos["final_obs"][i] = final[i]
            self._reset_rows(np.flatnonzero(done))
            infos["_final_obs"] = done.copy()
            infos["final_info"] = {key: value for key, value in infos.items() if key not in ("final_obs", "_final_obs")}
            infos["_final_info"] = done.copy()
            done = np.zeros(self.num_envs, dtype=bool)
        self._needs_reset = done
        if resetting.size and self.autoreset_mode == AutoresetMode.NEXT_STEP:
            infos = self._merge_reset_infos(infos, resetting)
        return self._observations(), rewards, terminated, truncated, infos

    def _at_goal(self) -> BoolArray:
        gap = self._positions - self._arrays.goals
        return np.asarray(np.hypot(gap[:, 0], gap[:, 1]) <= self.template.goal_tolerance)

    def _observations(self) -> NDArray[np.float32]:
        return self._obs.copy()

    def _infos(
        self,
        moving: BoolArray,
        result: Any,
        terms: dict[str, FloatArray] | None,
        clipped: BoolArray,
        success: BoolArray | None,
    ) -> dict[str, Any]:
        """The step's info arrays; rows that did not move report a fresh episode's values."""
        count = self.num_envs
        zeros = np.zeros(count)
        false = np.zeros(count, dtype=bool)

        def moved(values: NDArray[Any] | None, empty: NDArray[Any]) -> NDArray[Any]:
            return empty.copy() if values is None else np.where(moving, values, empty)

        reward_terms = {name: moved(None if terms is None else terms[name], zeros) for name in TERM_NAMES}
        info: dict[str, Any] = {
            "is_success": self._at_goal() if success is None else success.copy(),
            "distance": self._distances.copy(),
            "reward_terms": {**reward_terms, **{f"_{name}": self._all.copy() for name in TERM_NAMES}},
            "collision": moved(None if result is None else result.collided, false),
            "hit_actuator": moved(None if result is None else result.hit_actuator, false),
            "exited": moved(None if result is None else result.exited, false),
            "substeps": moved(None if result is None else result.substeps, np.zeros(count, dtype=np.int64)),
            "integration_truncated": moved(None if result is None else result.truncated, false),
            "action_clipped": clipped.copy(),
            "amplitudes": self._amplitudes.copy(),
        }
        for key in list(info):
            info[f"_{key}"] = self._all.copy()
        return info

    def _merge_reset_infos(self, infos: dict[str, Any], rows: NDArray[np.int64]) -> dict[str, Any]:
        """Overwrite ``rows``' success and distance with their new episode's values (NEXT_STEP)."""
        infos["is_success"][rows] = self._at_goal()[rows]
        infos["distance"][rows] = self._distances[rows]
        infos["amplitudes"][rows] = 0.0
        return infos
