"""Typed hyperparameters loaded from the versioned ``hyperparams.yml``."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Literal

import yaml

from actuator_env.errors import ConfigError

Algo = Literal["ppo", "sac", "td3"]
ALGOS: tuple[Algo, ...] = ("ppo", "sac", "td3")
HYPERPARAMS_FILE = Path(__file__).with_name("hyperparams.yml")
SUPPORTED_VERSION = 1


@dataclass(frozen=True)
class Hyperparams:
    """Hyperparameters of one algorithm; ``None`` means the algorithm does not use the field."""

    n_envs: int = 1
    learning_rate: float = 3e-4
    gamma: float = 0.99
    batch_size: int = 256
    net_arch: tuple[int, ...] = (64, 64)
    # on-policy (PPO)
    n_steps: int | None = None
    n_epochs: int | None = None
    gae_lambda: float | None = None
    clip_range: float | None = None
    ent_coef: float | None = None
    # off-policy (SAC, TD3)
    buffer_size: int | None = None
    learning_starts: int | None = None
    tau: float | None = None
    train_freq: int | None = None
    gradient_steps: int | None = None
    action_noise_std: float | None = None

    def algorithm_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for the SB3 algorithm's constructor (without env and policy)."""
        skip = {"n_envs", "net_arch", "action_noise_std"}
        kwargs = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}
        kwargs = {k: v for k, v in kwargs.items() if v is not None}
        kwargs["policy_kwargs"] = {"net_arch": list(self.net_arch)}
        return kwargs


def load_hyperparams(algo: Algo, family: str, path: Path = HYPERPARAMS_FILE) -> Hyperparams:
    """Hyperparameters for ``algo`` on scenario ``family`` (falling back to ``default``).

    Raises:
        ConfigError: the file's version is unsupported or an entry has an unknown key.
    """
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("version") != SUPPORTED_VERSION:
        raise ConfigError(f"{path}: expected 'version: {SUPPORTED_VERSION}', got {data.get('version')!r}")
    table = data.get(algo)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: no section for algorithm {algo!r}")
    entry = table.get(family, table.get("default"))
    if not isinstance(entry, dict):
        raise ConfigError(f"{path}: {algo}: no entry for family {family!r} and no 'default'")
    names = {f.name for f in fields(Hyperparams)}
    unknown = sorted(set(entry) - names)
    if unknown:
        raise ConfigError(f"{path}: {algo}.{family}: unknown key(s) {unknown}; valid keys are {sorted(names)}")
    values = dict(entry)
    if "net_arch" in values:
        values["net_arch"] = tuple(int(v) for v in values["net_arch"])
    return Hyperparams(**values)
