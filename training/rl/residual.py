"""Residual RL: a learned, bounded correction on a scripted base policy's actions.

A residual agent is a set policy (:class:`~training.networks.set_policy.SetActorCriticPolicy` with one extra
column) whose output ``c`` in [-1, 1]^n corrects the action of a scripted base (``pcs``,
``greedy-squeeze``, ... of :data:`training.agents.scripted.SCRIPTED_POLICIES`), actuator by actuator::

    action = base_action + scale * c        (then clipped to [-1, 1] by the transition, as always)

in the agent's amplitude mode; under ``amplitude_mode="log"`` (the mode residual agents train in) a
correction multiplies an amplitude by at most ``10^(LOG_DECADES scale / 2)`` and an actuator the base
keeps off stays nearly off. The agent sees what it corrects: each actuator's row carries the base's
action in an extra last column (0 in the element's row), so a stateful base such as PCS, whose
action depends on its phase, is visible to the network.

Its action head starts at zero (:func:`zero_correction`), so before any training the residual
agent acts exactly as its base: RL starts from the base's success, and whatever it adds is measured
against it on the same layouts.

- :class:`ResidualPolicy`: the agent on the policy boundary (``act(observation, view)``), the base
  running inside it; what the validation and the comparison run.
- :class:`ResidualVecEnv`: the training side, an SB3 ``VecEnvWrapper`` over
  :class:`~actuator_env.envs.sb3.ActuatorNetSB3VecEnv` that runs the base on every row after every
  step and adds the correction PPO samples.

Both go through :func:`residual_observation` and :func:`residual_actions`, so what the agent sees and
does in training is what it sees and does when evaluated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn
from torch import nn

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.errors import ConfigError
from actuator_env.step.actions import AmplitudeMode, in_mode
from actuator_env.step.observation import SET_FEATURES
from training.agents.model_files import deterministic_actions, load_agent
from training.agents.scripted import SCRIPTED_POLICIES, scripted_policy
from training.networks.set_policy import PerActuatorHead
from training.rl.config import RESIDUAL_SCALE as DEFAULT_SCALE

FloatArray = NDArray[np.float32]
BASE_COLUMNS = 1  # the columns a residual agent's rows add to the set observation: the base's action


def check_base(name: str) -> str:
    """``name`` if it is a scripted policy that can serve as a base.

    Raises:
        ConfigError: naming the value and the known bases.
    """
    if name not in SCRIPTED_POLICIES:
        raise ConfigError(f"residual base must be one of {sorted(SCRIPTED_POLICIES)}, got {name!r}")
    return name


def check_scale(scale: float) -> float:
    """``scale`` if it is a usable correction bound: in (0, 2] action units.

    Raises:
        ConfigError: naming the value.
    """
    if not (np.isfinite(scale) and 0.0 < scale <= 2.0):
        raise ConfigError(f"residual scale must be in (0, 2] (action units), got {scale!r}")
    return float(scale)


def residual_space(space: spaces.Space[Any]) -> spaces.Box:
    """The observation space of a residual agent over an env with the set observation ``space``.

    Raises:
        ConfigError: ``space`` is not the set observation's.
    """
    if not isinstance(space, spaces.Box) or len(space.shape) != 2 or space.shape[1] != SET_FEATURES:
        raise ConfigError(f"a residual agent needs the set observation (n + 1, {SET_FEATURES}) rows, got {space}")
    return spaces.Box(-1.0, 1.0, shape=(space.shape[0], SET_FEATURES + BASE_COLUMNS), dtype=np.float32)


def residual_observation(observation: NDArray[np.floating], base_actions: NDArray[np.floating]) -> FloatArray:
    """Set rows ``(B, n + 1, F)`` with the base's actions ``(B, n)`` as a last column (0 in row 0):
    ``(B, n + 1, F + 1)``."""
    rows = np.asarray(observation, dtype=np.float32)
    column = np.zeros((*rows.shape[:2], BASE_COLUMNS), dtype=np.float32)
    column[:, 1:, 0] = np.clip(base_actions, -1.0, 1.0)
    return np.concatenate([rows, column], axis=-1)


def residual_actions(base_actions: NDArray[np.floating], corrections: NDArray[np.floating], scale: float) -> FloatArray:
    """``base + scale * clip(c, -1, 1)`` ``(B, n)``: the correction bounded by ``scale``."""
    bounded = np.clip(np.asarray(corrections, dtype=np.float32), -1.0, 1.0)
    return np.asarray(base_actions, dtype=np.float32) + np.float32(scale) * bounded


def zero_correction(policy: ActorCriticPolicy) -> None:
    """Zero the policy's action head, so its mean correction is exactly 0 (the agent acts as its base)."""
    head = policy.action_net
    if not isinstance(head, PerActuatorHead):
        raise ConfigError(f"a residual agent's head is a linear PerActuatorHead, got {type(head).__name__}")
    nn.init.zeros_(head.linear.weight)
    nn.init.zeros_(head.linear.bias)


class ResidualPolicy:
    """A residual agent on the policy boundary: the base's actions, corrected by the model.

    Args:
        model: The SB3 model (a set policy with :data:`BASE_COLUMNS` extra columns).
        base: The scripted base (a fresh one per evaluation: PCS keeps a controller per row).
        scale: The correction bound it was trained with.
        amplitude_mode: The mode it was trained in (``None``: the env's); in an env of another mode the
            base's actions are converted into it and the corrected actions back (same amplitudes).
        deterministic: The model's mean correction (evaluation) or a sample.
    """

    def __init__(
        self,
        model: Any,
        base: ScriptedPolicy,
        scale: float = DEFAULT_SCALE,
        amplitude_mode: AmplitudeMode | None = None,
        deterministic: bool = True,
    ) -> None:
        self.model = model
        self.base = base
        self.scale = check_scale(scale)
        self.amplitude_mode = amplitude_mode
        self.deterministic = deterministic

    def act(self, observation: Any, view: EnvView) -> FloatArray:
        """Actions ``(B, n)`` in the env's amplitude mode."""
        target = view.params.amplitude_mode
        mode = self.amplitude_mode or target
        base = in_mode(self.base.act(observation, view), target, mode)
        rows = residual_observation(np.asarray(observation).reshape(view.batch, -1, SET_FEATURES), base)
        if self.deterministic:
            correction = deterministic_actions(self.model, rows)
        else:
            correction, _ = self.model.predict(rows, deterministic=False)
        actions = residual_actions(base, np.asarray(correction).reshape(view.batch, -1), self.scale)
        return in_mode(actions, mode, target)


@dataclass(frozen=True)
class ResidualSpaces:
    """The spaces a residual agent's model has over an env's (what :func:`load_agent` checks)."""

    observation_space: spaces.Box
    action_space: spaces.Space[Any]

    @classmethod
    def of(cls, env: Any) -> ResidualSpaces:
        """The residual spaces over a single or vector env with the set observation."""
        observation = getattr(env, "single_observation_space", None) or env.observation_space
        action = getattr(env, "single_action_space", None) or env.action_space
        return cls(residual_space(observation), action)


def load_residual(
    algo: str, file: str, env: Any, base: str, scale: float, amplitude_mode: AmplitudeMode | None = None
) -> ResidualPolicy:
    """A shipped residual agent for ``env`` (any actuator count): its model, checked by
    :func:`~training.agents.model_files.load_agent` against the residual spaces, around a fresh ``base``."""
    model = load_agent(algo, file, ResidualSpaces.of(env))
    return ResidualPolicy(model, scripted_policy(check_base(base)), scale, amplitude_mode)


def residual_policy_maker(base: str, scale: float) -> Callable[[Any], ResidualPolicy]:
    """``model -> ResidualPolicy`` with a fresh ``base`` each call (what a validation evaluates)."""
    check_base(base)
    return lambda model: ResidualPolicy(model, scripted_policy(base), scale)


class ResidualVecEnv(VecEnvWrapper):
    """The training side of a residual agent: ``venv``'s rows with the base's action as an extra
    column, and the agent's correction added to the base's action at every step.

    Args:
        venv: An :class:`~actuator_env.envs.sb3.ActuatorNetSB3VecEnv` with a set observation (or a
            wrapper of one, e.g. ``VecMonitor``).
        base: Name of the scripted base (:func:`check_base`).
        scale: The correction bound (:func:`check_scale`).

    The base acts on every row after every step (and after the reset), so the observation a row
    returns already holds the base's action for its next step; a finished episode's
    ``terminal_observation`` carries the action the base took last (its controller is gone then).
    """

    def __init__(self, venv: VecEnv, base: str, scale: float = DEFAULT_SCALE) -> None:
        super().__init__(venv, observation_space=residual_space(venv.observation_space))
        self.base_name = check_base(base)
        self.base = scripted_policy(base)
        self.scale = check_scale(scale)
        n = int(np.prod(venv.action_space.shape or (0,)))
        self._base_actions = np.zeros((self.num_envs, n), dtype=np.float32)

    def _view(self) -> EnvView:
        view: EnvView = self.venv.unwrapped.vector.policy_view()  # type: ignore[attr-defined]
        return view

    def _observe(self, observation: NDArray[np.float32]) -> FloatArray:
        self._base_actions = self.base.act(observation, self._view())
        return residual_observation(observation, self._base_actions)

    def reset(self) -> FloatArray:
        """Reset every row; the observation holds the base's first actions."""
        return self._observe(self.venv.reset())  # type: ignore[arg-type]

    def step_async(self, actions: NDArray[np.float32]) -> None:
        """Step with the base's actions plus the bounded corrections ``actions (num_envs, n)``."""
        self.venv.step_async(residual_actions(self._base_actions, actions, self.scale))

    def step_wait(self) -> VecEnvStepReturn:
        """The wrapped step, every observation with its row's next base action."""
        observation, rewards, dones, infos = self.venv.step_wait()
        last = self._base_actions
        for i in np.flatnonzero(dones):
            terminal = infos[i].get("terminal_observation")
            if terminal is not None:
                infos[i]["terminal_observation"] = residual_observation(terminal[None], last[i][None])[0]
        return self._observe(observation), rewards, dones, infos  # type: ignore[arg-type]
