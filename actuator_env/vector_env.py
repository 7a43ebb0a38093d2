"""``ActuatorNetVectorEnv``: N environments whose elements move in one call of the physics kernel.

Each sub-environment keeps its own scenario, noise stream (``np_random``) and episode bookkeeping
(an :class:`ActuatorNetEnv` holds them); the integration of all N elements is one batched
:func:`actuator_env.dynamics.integrate` call, with the obstacle edges padded to a common length and
masked. Trajectories equal those of N single environments reset with seeds ``seed + i``.

Autoreset mode ``NEXT_STEP`` (Gymnasium's default): the step after an episode ends resets that
sub-environment and returns its first observation, with reward 0 and no termination.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from actuator_env.config import require_int
from actuator_env.dynamics import integrate
from actuator_env.env import ActuatorNetEnv
from actuator_env.errors import ActionError, ConfigError


class ActuatorNetVectorEnv(VectorEnv[Any, Any, Any]):
    """``num_envs`` copies of ``ActuatorNet-v0`` stepped together.

    Args:
        num_envs: Number of sub-environments.
        max_episode_steps: Steps after which a sub-environment's episode is truncated (``None``: never).
        **kwargs: Arguments of :class:`ActuatorNetEnv` (``scenario``, ``noise``, ...), shared by all.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(self, num_envs: int, max_episode_steps: int | None = None, **kwargs: Any) -> None:
        self.num_envs = require_int("num_envs", num_envs, minimum=1)
        if kwargs.get("render_mode") is not None:
            raise ConfigError("ActuatorNetVectorEnv does not render; make single environments to render")
        self.envs = [ActuatorNetEnv(**kwargs) for _ in range(self.num_envs)]
        self.max_episode_steps = max_episode_steps
        first = self.envs[0]
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, self.num_envs)
        self.action_space = batch_space(first.action_space, self.num_envs)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)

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
        infos: dict[str, Any] = {}
        observations = []
        for i, (env, s) in enumerate(zip(self.envs, seeds, strict=True)):
            obs, info = env.reset(seed=s, options=options)
            observations.append(obs)
            infos = self._add_info(infos, info, i)
        self._elapsed[:] = 0
        self._needs_reset[:] = False
        return np.stack(observations), infos

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        """Step all sub-environments: one batched integration for those not being reset."""
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ActionError(f"actions must have shape {self.action_space.shape}, got shape {actions.shape}")
        moving = np.flatnonzero(~self._needs_reset)
        noise = {int(i): self.envs[i].prepare_step(actions[i]) for i in moving}
        results = self._integrate(moving, noise)
        observations: list[Any] = [None] * self.num_envs
        rewards = np.zeros(self.num_envs)
        terminations = np.zeros(self.num_envs, dtype=bool)
        truncations = np.zeros(self.num_envs, dtype=bool)
        infos: dict[str, Any] = {}
        for i, env in enumerate(self.envs):
            if self._needs_reset[i]:
                observations[i], info = env.reset()
                self._elapsed[i] = 0
                self._needs_reset[i] = False
            else:
                obs, reward, terminated, _, info = env.finish_step(results[i], noise[i][2])
                self._elapsed[i] += 1
                truncated = self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps
                observations[i], rewards[i] = obs, reward
                terminations[i], truncations[i] = terminated, truncated and not terminated
                self._needs_reset[i] = terminated or truncated
            infos = self._add_info(infos, info, i)
        return np.stack(observations), rewards, terminations, truncations, infos

    def _integrate(self, moving: NDArray[np.int64], noise: dict[int, tuple[Any, Any, bool]]) -> dict[int, Any]:
        """One :func:`integrate` call for the sub-environments ``moving``; results by index."""
        if moving.size == 0:
            return {}
        states = [self.envs[i].physics_state() for i in moving]
        edges = max(state[3].shape[0] for state in states)
        starts = np.zeros((moving.size, edges, 2))
        ends = np.zeros((moving.size, edges, 2))
        mask = np.zeros((moving.size, edges), dtype=bool)
        for row, state in enumerate(states):
            count = state[3].shape[0]
            starts[row, :count], ends[row, :count], mask[row, :count] = state[3], state[4], True
        result = integrate(
            np.stack([state[0] for state in states]),
            np.stack([state[1] for state in states]),
            np.stack([self.envs[i].amplitudes for i in moving]),
            self.envs[0].dynamics,
            np.stack([state[2] for state in states]),
            starts,
            ends,
            edge_mask=mask,
            heading=np.concatenate([noise[int(i)][0] for i in moving]),
            drift=np.concatenate([noise[int(i)][1] for i in moving]),
        )
        return {int(i): result.row(row) for row, i in enumerate(moving)}
