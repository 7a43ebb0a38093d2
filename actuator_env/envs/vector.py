"""Native vector envs: N rows of one transition, for ``ActuatorNet-v0``, ``ActuatorNetHold-v0`` and the goal env.

The N sub-environments live in arrays (:class:`~actuator_env.step.transition.Rows`): a step is one call of
the compiled transition for all of them (threaded for large N), with no Python loop over the
sub-environments. Python only runs per sub-environment at a reset (drawing its scenario and its
noise stream's key); every step's noise is drawn inside the transition from the row's counter-based
stream. Each
sub-environment has its own scenario and generator, so trajectories equal those of N single
environments reset with seeds ``seed + i``.

Autoreset: ``NEXT_STEP`` (Gymnasium's default; the step after an episode ends resets that
sub-environment and returns its first observation, with reward 0 and no termination) or
``SAME_STEP`` (the ending step returns the new episode's first observation and puts the last one in
``info["final_obs"]``, as SB3 expects).
"""

from __future__ import annotations

import inspect
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from actuator_env.config import require_int
from actuator_env.control.interface import EnvView
from actuator_env.envs.goal import goal_observations, goal_space, sparse_goal_reward
from actuator_env.envs.single import reject_unknown, scenario_option
from actuator_env.envs.spec import PortableSpec
from actuator_env.errors import ConfigError
from actuator_env.physics import kernel
from actuator_env.scenarios.generators import ScenarioGenerator, resolve_scenario
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.actions import validate_actions
from actuator_env.step.params import TASK_SPECS, EnvParams, make_params
from actuator_env.step.transition import Rows

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
VECTOR_RESET_OPTIONS = ("scenario", "scenarios")
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
# The environment arguments a vector env accepts: make_params' (the one list; render_mode is refused:
# render single envs; include_goal is the env class's, not the user's).
ENV_ARGUMENTS = tuple(name for name in inspect.signature(make_params).parameters if name != "include_goal")


def _autoreset_mode(value: AutoresetMode | str) -> AutoresetMode:
    try:
        mode = AutoresetMode(value)
    except ValueError:
        mode = None
    if mode not in AUTORESET_MODES:
        raise ConfigError(f"autoreset_mode must be one of {[m.value for m in AUTORESET_MODES]}, got {value!r}")
    return mode


class ActuatorNetVectorEnv(PortableSpec, VectorEnv[Any, Any, Any]):
    """``num_envs`` copies of ``ActuatorNet-v0`` stepped together by one call of the transition.

    Args:
        num_envs: Number of sub-environments.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default) or ``AutoresetMode.SAME_STEP``, or their
            names.
        **kwargs: Arguments of :class:`~actuator_env.envs.single.ActuatorNetEnv` (``scenario``,
            ``noise``, ``task``, ...), shared by all.

    Info: arrays ``(N,)`` under the keys of :class:`ActuatorNetEnv`'s info (``reward_terms`` a dict
    of arrays), each with its Gymnasium ``_key`` mask; with ``SAME_STEP``, ``final_obs`` and
    ``final_info`` for the sub-environments whose episode ended.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012
    _include_goal: ClassVar[bool] = True

    def __init__(
        self,
        num_envs: int,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        self.num_envs = require_int("num_envs", num_envs, minimum=1)
        if kwargs.pop("render_mode", None) is not None:
            raise ConfigError(f"{type(self).__name__} does not render; make single environments to render")
        reject_unknown({key: value for key, value in kwargs.items() if key not in ENV_ARGUMENTS})
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self._set_defaults(kwargs)
        self.params: EnvParams
        self.params, source, _ = make_params(**kwargs, include_goal=self._include_goal)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self.params.num_actuators,), dtype=np.float32)
        self.single_observation_space = self._single_observation_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        count = self.num_envs
        self._sources: list[ScenarioGenerator] = [source] * count
        self._generators: list[np.random.Generator] = [seeding.np_random()[0] for _ in range(count)]
        self._rows = Rows(self.params, count)
        self._needs_reset = np.zeros(count, dtype=bool)
        self._started = False

    def _set_defaults(self, kwargs: dict[str, Any]) -> None:
        """Fill in defaults that differ by env family (the goal env's ``terminate_on_collision``)."""

    def _single_observation_space(self) -> spaces.Space[Any]:
        return spaces.Box(-1.0, 1.0, shape=self.params.layout.shape, dtype=np.float32)

    @property
    def np_random_generators(self) -> list[np.random.Generator]:
        """Each sub-environment's generator (scenario draws and noise)."""
        return self._generators

    @property
    def positions(self) -> FloatArray:
        """Element positions ``(N, 2)`` [units] (a copy)."""
        return self._rows.positions.copy()

    @property
    def amplitudes(self) -> FloatArray:
        """Amplitudes ``(N, n)`` of the last step (a copy)."""
        return self._rows.amplitudes.copy()

    def scenario(self, index: int) -> Scenario:
        """The current scenario of sub-environment ``index``."""
        if not self._started:
            raise ConfigError(f"{type(self).__name__}: call reset() before asking for a scenario")
        return self._rows.scenario(index)

    def policy_view(self) -> EnvView:
        """What a scripted policy may read of all N rows (see :mod:`actuator_env.control.interface`)."""
        return EnvView.of_rows(self._rows)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every sub-environment; an int seed gives sub-environment ``i`` the seed ``seed + i``.

        ``options={"scenario": ...}`` replaces every sub-environment's scenario source;
        ``options={"scenarios": [...]}`` gives each its own (one per row, same forms).
        """
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"reset: seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}")
        goal_rate = TASK_SPECS[self.params.task.kind].goal_rate
        source = scenario_option(options, VECTOR_RESET_OPTIONS, goal_rate)
        per_row = (options or {}).get("scenarios")
        if source is not None:
            self._sources = [source] * self.num_envs
        if per_row is not None:
            if isinstance(per_row, str | bytes) or len(per_row) != self.num_envs:
                raise ConfigError(
                    f"reset: options['scenarios'] must hold one scenario source per row ({self.num_envs})"
                )
            self._sources = [resolve_scenario(item, goal_rate) for item in per_row]
        for i, s in enumerate(seeds):
            if s is not None:
                self._generators[i] = seeding.np_random(s)[0]
        self._start(np.arange(self.num_envs))
        self._started = True
        self._needs_reset[:] = False
        return self._observations(), self._masked(self._rows.info())

    def _start(self, rows: NDArray[np.int64]) -> None:
        self._rows.start(
            rows, [self._sources[i](self._generators[i]) for i in rows], [self._generators[i] for i in rows]
        )

    def step(self, actions: NDArray[np.float32]) -> tuple[Any, FloatArray, BoolArray, BoolArray, dict[str, Any]]:
        """Step all sub-environments: one transition for those not being reset."""
        checked = validate_actions(actions, self.action_space.shape or (), "actions")
        resetting = np.flatnonzero(self._needs_reset)
        if resetting.size:
            self._start(resetting)  # NEXT_STEP: these rows ignore the action and start a new episode
        moving = ~self._needs_reset
        out = self._rows.step(checked, moving if resetting.size else None)
        info = self._masked(self._rows.info())
        observations = self._observations()
        rewards = np.where(moving, self._rewards(out, observations, info), 0.0)
        terminated = out.flags[:, kernel.TERMINATED].copy()
        truncated = out.flags[:, kernel.TRUNCATED].copy()
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            ended = np.flatnonzero(done)
            info["final_obs"] = np.array([None] * self.num_envs, dtype=object)
            for i in ended:
                info["final_obs"][i] = self._row_observation(observations, int(i))
            info["_final_obs"] = done.copy()
            info["final_info"] = {key: value for key, value in info.items() if key not in ("final_obs", "_final_obs")}
            info["_final_info"] = done.copy()
            self._start(ended)
            observations = self._observations()
            done = np.zeros(self.num_envs, dtype=bool)
        self._needs_reset = done
        return observations, rewards, terminated, truncated, info

    def _rewards(self, out: kernel.State, observations: Any, info: dict[str, Any]) -> FloatArray:
        return np.array(out.rewards)

    def _observations(self) -> Any:
        return self._rows.observations.copy()

    def _row_observation(self, observations: Any, row: int) -> Any:
        return observations[row]

    def _masked(self, info: dict[str, Any]) -> dict[str, Any]:
        """``info`` with Gymnasium's ``_key`` masks (every key is set for every row).

        The masks of one step are one all-True array (writing True into it, as Gymnasium's
        ``_add_info`` does, changes nothing); each step has its own.
        """
        mask = np.ones(self.num_envs, dtype=bool)
        terms = info["reward_terms"]
        info["reward_terms"] = {**terms, **dict.fromkeys([f"_{name}" for name in terms], mask)}
        info.update(dict.fromkeys([f"_{key}" for key in info], mask))
        return info


class ActuatorNetGoalVectorEnv(ActuatorNetVectorEnv):
    """``num_envs`` copies of ``ActuatorNetGoal-v0``: Dict observations ``(N, ...)``, sparse goal reward.

    The same transition as :class:`ActuatorNetVectorEnv`; observations, reward and the default
    ``terminate_on_collision=False`` are those of :class:`~actuator_env.envs.goal.ActuatorNetGoalEnv`.
    """

    _include_goal: ClassVar[bool] = False

    def _set_defaults(self, kwargs: dict[str, Any]) -> None:
        kwargs.setdefault("terminate_on_collision", False)

    def _single_observation_space(self) -> spaces.Space[Any]:
        return goal_space(self.params)

    def _observations(self) -> dict[str, NDArray[np.float32]]:
        return goal_observations(self._rows)

    def _row_observation(self, observations: Any, row: int) -> Any:
        return {key: value[row] for key, value in observations.items()}

    def _rewards(self, out: kernel.State, observations: Any, info: dict[str, Any]) -> FloatArray:
        return self.compute_reward(observations["achieved_goal"], observations["desired_goal"], info)

    def compute_reward(self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any) -> FloatArray:
        """Sparse reward ``(...)``: 0 within ``goal_tolerance`` of the desired goal, else -1.

        Every row shares the workspace bounds of the first row's scenario (the generators keep the
        bounds fixed).
        """
        return sparse_goal_reward(achieved_goal, desired_goal, self._rows.arrays.bounds[0], self.params.goal_tolerance)
