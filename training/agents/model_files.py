"""Loading SB3 model files, checked against the environment they are meant for (imports SB3)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy

from actuator_env.errors import ModelFileError

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}


@cache
def _load_model(algo: str, file: str, set_size: int | None = None, extra_columns: int = 0) -> Any:
    """The model in ``file``; ``set_size``: a set policy rebuilt for that many actuators (its rows
    ``extra_columns`` wider than the set observation's)."""
    path = Path(file)
    if algo not in ALGORITHMS:
        raise ModelFileError(f"model {file}: algo must be one of {sorted(ALGORITHMS)}, got {algo!r}")
    if not path.is_file():
        raise ModelFileError(f"model file {file} does not exist")
    try:
        custom = None if set_size is None else _set_spaces(set_size, extra_columns)
        return ALGORITHMS[algo].load(path, device="cpu", custom_objects=custom)
    except Exception as error:  # SB3 raises whatever zipfile, pickle or torch raise on a bad file
        raise ModelFileError(
            f"model file {file} is not a readable {algo.upper()} model ({type(error).__name__}: {error})"
        ) from error


def load_agent(algo: str, file: str | Path, env: Any) -> Any:
    """Load an SB3 model for ``env`` (a single or a vector env), checking that it was trained for the
    same spaces.

    A set policy (:mod:`training.networks.set_policy`, trained with ``observation="set"``) has no weight that
    depends on the actuator count: it is loaded for any ``env`` with the set observation, with that
    env's spaces (an 8-actuator model runs 12 actuators). A residual agent's
    rows carry its base's action (:mod:`training.rl.residual`): pass an ``env`` with the residual spaces
    (:func:`training.rl.residual.residual_space`).

    Model files are pickles: load only files from trusted sources.

    Raises:
        ModelFileError: the file is missing or unreadable, or its observation or action space differs
            from ``env``'s (a model for another environment, scenario family or layout size).
    """
    model = _load_model(algo, str(file))
    observation_space = getattr(env, "single_observation_space", None) or env.observation_space
    action_space = getattr(env, "single_action_space", None) or env.action_space
    extra = int(getattr(model.policy, "extra_columns", 0))
    if (
        _is_set_policy(model)
        and _is_set_space(observation_space, extra)
        and (observation_space != model.observation_space or action_space != model.action_space)
    ):
        model = _load_model(algo, str(file), int(action_space.shape[0]), extra)
    for name in ("observation_space", "action_space"):
        # A vector env is checked by its sub-environments' spaces.
        expected = getattr(env, f"single_{name}", None) or getattr(env, name)
        found = getattr(model, name)
        if expected != found:
            raise ModelFileError(space_mismatch(file, name, found, expected))
    return model


def space_mismatch(file: str | Path, name: str, found: Any, expected: Any) -> str:
    """The one message of a model that does not fit an env: both spaces, and what to pass instead.

    SB3 says ``Observation spaces do not match: (9, 11) != (9, 10)`` for ``PPO.load(file, env=env)``
    into such an env; this says which of the env's arguments differ from the model's training.
    """
    found_shape, expected_shape = tuple(getattr(found, "shape", ()) or ()), tuple(getattr(expected, "shape", ()) or ())
    if name == "action_space":
        hint = "it drives another actuator count: build the env on the layout size it was trained on"
    elif len(found_shape) == 2 and len(expected_shape) != 2:
        hint = "it reads a set observation: build the env with observation='set' (or 'set-squeeze', as it was trained)"
    elif len(found_shape) != 2 and len(expected_shape) == 2:
        hint = "it reads the vector observation: build the env with observation='vector'"
    elif len(found_shape) == 2 and found_shape[1] > expected_shape[1]:
        hint = (
            f"its rows carry {found_shape[1] - expected_shape[1]} more column(s) than the env's: a residual agent, "
            "whose rows hold its scripted base's action; load it with its base (make_policy, or load_agent by name)"
        )
    else:
        hint = "it was trained for another actuator count or obstacle slots (max_obstacles), or another observation"
    return (
        f"model file {file} was trained with {name} {found}, but the environment has {expected}: {hint}; "
        "training.agents.load_agent(name or path) builds the env an agent's record describes"
    )


def _is_set_policy(model: Any) -> bool:
    from training.networks.set_policy import SetActorCriticPolicy, SetSACPolicy

    return isinstance(model.policy, SetActorCriticPolicy | SetSACPolicy)


def _is_set_space(space: Any, extra_columns: int = 0) -> bool:
    from training.networks.set_policy import check_set_space

    try:
        check_set_space(space, extra_columns)
    except ValueError:
        return False
    return True


def _set_spaces(num_actuators: int, extra_columns: int = 0) -> dict[str, Any]:
    import numpy as np
    from gymnasium import spaces

    from actuator_env.step.observation import SET_FEATURES

    return {
        "observation_space": spaces.Box(
            -1.0, 1.0, shape=(num_actuators + 1, SET_FEATURES + extra_columns), dtype=np.float32
        ),
        "action_space": spaces.Box(-1.0, 1.0, shape=(num_actuators,), dtype=np.float32),
    }


def deterministic_actions(model: Any, observation: Any) -> NDArray[Any]:
    """``model.predict(observation, deterministic=True)[0]`` for a batch ``(B, *obs_shape)``: the same
    numbers, without what ``predict`` does on every call besides (switching every module to
    evaluation mode, checking the observation), which costs about as much as the network itself
    on this project's small set networks and is paid at every step of every comparison episode.

    For an actor-critic policy with a Box action space and no squashing (every PPO and A2C agent
    here): its distribution's mode, clipped to the action space as ``predict`` clips it. Any other
    model, or an observation of another shape (``predict`` raises SB3's own error on it), goes
    through ``predict``.
    """
    policy = model.policy
    observation = np.asarray(observation)
    fast = (
        isinstance(policy, ActorCriticPolicy)
        and isinstance(policy.action_space, spaces.Box)
        and not policy.squash_output
        and observation.shape[1:] == policy.observation_space.shape
    )
    if not fast:
        return np.asarray(model.predict(observation, deterministic=True)[0])
    if policy.training:  # training flips it back each update; predict sets it on every call
        policy.set_training_mode(False)
    with th.inference_mode():
        tensor = th.as_tensor(observation, device=policy.device)
        actions = policy.get_distribution(tensor).get_actions(deterministic=True)
    low, high = policy.action_space.low, policy.action_space.high
    clipped: NDArray[Any] = np.clip(actions.cpu().numpy().reshape((-1, *policy.action_space.shape)), low, high)
    return clipped
