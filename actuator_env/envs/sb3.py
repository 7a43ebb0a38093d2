"""An SB3 ``VecEnv`` over :class:`~actuator_env.envs.vector.ActuatorNetVectorEnv` (needs stable-baselines3).

Stable-Baselines3 cannot consume a Gymnasium ``VectorEnv``; :class:`ActuatorNetSB3VecEnv` gives it
the batched environment directly, so PPO can collect from 64 or more sub-environments in one process
with one kernel call per step instead of a Python loop over ``DummyVecEnv``'s environments::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from actuator_env.envs.sb3 import ActuatorNetSB3VecEnv

    env = VecMonitor(ActuatorNetSB3VecEnv(num_envs=64, scenario="paper-random"))
    PPO("MlpPolicy", env).learn(100_000)

It follows SB3's conventions: an episode that ends resets at once, its last observation is in
``info["terminal_observation"]`` with ``info["TimeLimit.truncated"]`` and ``info["is_success"]``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.envs.vector import ActuatorNetGoalVectorEnv, ActuatorNetVectorEnv
from actuator_env.errors import ConfigError

RENDER_FPS = int(ActuatorNetEnv.metadata["render_fps"])


class ActuatorNetSB3VecEnv(VecEnv):
    """``num_envs`` ActuatorNet-v0 sub-environments as one SB3 ``VecEnv``.

    Args:
        num_envs: Number of sub-environments.
        env_id: ``"ActuatorNet-v0"``, ``"ActuatorNetHold-v0"`` or ``"ActuatorNetGoal-v0"`` (its registered
            arguments are the defaults).
        **kwargs: Arguments of :class:`~actuator_env.envs.single.ActuatorNetEnv`, shared by all.

    ``get_attr`` reads the shared parameters (``"params"`` and its fields, e.g. ``"dynamics"``), and
    ``"scenario"``, each sub-environment's current scenario.
    """

    def __init__(
        self,
        num_envs: int,
        env_id: str = "ActuatorNet-v0",
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"ActuatorNetSB3VecEnv: render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._render_mode = render_mode
        self._renderer: Any = None
        spec = gym.spec(env_id)
        vector_class = ActuatorNetGoalVectorEnv if env_id == "ActuatorNetGoal-v0" else ActuatorNetVectorEnv
        self.vector = vector_class(
            num_envs,
            autoreset_mode=AutoresetMode.SAME_STEP,
            **{**spec.kwargs, **kwargs},
        )
        self._actions: NDArray[np.float32] | None = None
        self._trails: list[list[NDArray[np.float64]]] = [[] for _ in range(num_envs)]
        super().__init__(num_envs, self.vector.single_observation_space, self.vector.single_action_space)

    def reset(self) -> NDArray[np.float32]:
        """Reset every sub-environment with the seeds given to :meth:`seed` (then forgotten)."""
        seeds = list(self._seeds)
        obs, _ = self.vector.reset(seed=None if all(s is None for s in seeds) else seeds)
        self._reset_seeds()
        self._reset_options()
        if self._render_mode is not None:
            self._trails = [[p] for p in self.vector.positions]
        return obs  # type: ignore[no-any-return]  # (N, D) float32, or a dict of them for the goal env

    def step_async(self, actions: NDArray[np.float32]) -> None:
        """Store the actions ``(num_envs, n)`` for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step all sub-environments in one batched call; returns obs, rewards, dones, infos."""
        if self._actions is None:
            raise ConfigError("ActuatorNetSB3VecEnv: step_wait() called without step_async()")
        obs, rewards, terminated, truncated, info = self.vector.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        if self._render_mode is not None:
            for row, position in enumerate(self.vector.positions):
                self._trails[row] = [position] if dones[row] else [*self._trails[row], position]
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i] = {
                "terminal_observation": info["final_obs"][i],
                "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                "is_success": bool(info["final_info"]["is_success"][i]),
            }
        return obs, rewards.astype(np.float32), dones, infos

    def get_images(self) -> Sequence[NDArray[np.uint8] | None]:
        """One RGB frame ``(H, W, 3)`` per sub-environment (``render_mode="rgb_array"``; for
        ``VecVideoRecorder``): the field heat map, obstacles, actuators and the episode's trail."""
        if self._render_mode is None:
            raise ConfigError("ActuatorNetSB3VecEnv: make it with render_mode='rgb_array' to render")
        from actuator_env.render.pygame_view import FieldRenderer  # pygame is only imported when rendering

        if self._renderer is None:
            self._renderer = FieldRenderer("rgb_array", fps=RENDER_FPS)
        params = self.vector.params
        return [
            self._renderer.draw(
                scenario=self.vector.scenario(i),
                amplitudes=self.vector.amplitudes[i],
                strength=params.dynamics.strength,
                trail=self._trails[i],
                goal_tolerance=params.goal_tolerance,
            )
            for i in range(self.num_envs)
        ]

    def close(self) -> None:
        """Release the renderer, if any (the sub-environments are arrays in this process)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _indices(self, indices: VecEnvIndices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices) if isinstance(indices, Iterable) else [int(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """A shared parameter (``"params"``, ``"dynamics"``, ...) or each row's ``"scenario"``."""
        rows = self._indices(indices)
        if attr_name == "scenario":
            return [self.vector.scenario(i) for i in rows]
        if attr_name == "render_mode":
            return [getattr(self, "_render_mode", None) for _ in rows]
        params = self.vector.params
        if attr_name == "params":
            return [params for _ in rows]
        if not hasattr(params, attr_name):
            raise AttributeError(
                f"ActuatorNetSB3VecEnv: no attribute {attr_name!r} (ask for 'params' or one of its fields)"
            )
        value = getattr(params, attr_name)
        return [value for _ in rows]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Not supported: the sub-environments share one configuration, fixed at construction."""
        raise ConfigError(f"ActuatorNetSB3VecEnv: cannot set {attr_name!r}; make a new vector env instead")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kw: Any) -> list[Any]:
        """Call a method of the vector env once per index (``compute_reward`` for HER, for example)."""
        method = getattr(self.vector, method_name)
        return [method(*method_args, **kw) for _ in self._indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]], indices: VecEnvIndices = None
    ) -> list[bool]:
        """No sub-environment is wrapped (wrap the VecEnv itself, e.g. in ``VecMonitor``)."""
        return [False for _ in self._indices(indices)]
