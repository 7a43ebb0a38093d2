"""Loading SB3 model files, checked against the environment they are meant for (imports SB3)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

from actuator_env.errors import ModelFileError

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}


@cache
def _load_model(algo: str, file: str) -> Any:
    path = Path(file)
    if algo not in ALGORITHMS:
        raise ModelFileError(f"model {file}: algo must be one of {sorted(ALGORITHMS)}, got {algo!r}")
    if not path.is_file():
        raise ModelFileError(f"model file {file} does not exist")
    try:
        return ALGORITHMS[algo].load(path, device="cpu")
    except Exception as error:  # SB3 raises whatever zipfile, pickle or torch raise on a bad file
        raise ModelFileError(
            f"model file {file} is not a readable {algo.upper()} model ({type(error).__name__}: {error})"
        ) from error


def load_agent(algo: str, file: str | Path, env: Any) -> Any:
    """Load an SB3 model for ``env`` (a single or a vector env), checking that it was trained for the
    same spaces.

    Model files are pickles: load only files from trusted sources.

    Raises:
        ModelFileError: the file is missing or unreadable, or its observation or action space differs
            from ``env``'s (a model for another environment, scenario family or layout size).
    """
    model = _load_model(algo, str(file))
    for name in ("observation_space", "action_space"):
        # A vector env is checked by its sub-environments' spaces.
        expected = getattr(env, f"single_{name}", None) or getattr(env, name)
        found = getattr(model, name)
        if expected != found:
            raise ModelFileError(
                f"model file {file} was trained with {name} {found}, but the environment has {expected}"
            )
    return model
