"""Typed hyperparameters loaded from the versioned ``hyperparams.yml``."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Literal

import yaml

from actuator_env.config import build_params, require_finite
from actuator_env.errors import ConfigError
from actuator_env.step.observation import ObservationKind
from actuator_env.step.params import check_noise_range
from actuator_env.step.rewards import RewardParams

Algo = Literal["ppo", "sac", "td3"]
ALGOS: tuple[Algo, ...] = ("ppo", "sac", "td3")
HYPERPARAMS_FILE = Path(__file__).resolve().parents[1] / "hyperparams.yml"
SUPPORTED_VERSION = 1


@dataclass(frozen=True)
class Hyperparams:
    """Hyperparameters of one algorithm; ``None`` means the algorithm does not use the field.

    ``rewards`` holds :class:`~actuator_env.step.rewards.RewardParams` fields for the training
    environments (the success criterion, and so every evaluation, is unaffected by them), whose
    ``discount`` follows ``gamma`` (:func:`training_rewards`); ``log_std_init`` is the initial log
    standard deviation of PPO's Gaussian policy.
    """

    n_envs: int = 1
    learning_rate: float = 3e-4
    gamma: float = 0.99
    batch_size: int = 256
    net_arch: tuple[int, ...] = (64, 64)
    rewards: dict[str, float] | None = None
    log_std_init: float | None = None
    # the fraction of that deviation a gated set policy keeps where its squeeze gate is open
    # (SetActorCriticPolicy's open_gate_exploration)
    open_gate_exploration: float | None = None
    # on-policy (PPO)
    n_steps: int | None = None
    n_epochs: int | None = None
    gae_lambda: float | None = None
    clip_range: float | None = None
    ent_coef: float | None = None
    target_kl: float | None = None  # stop an update's epochs once the approximate KL exceeds 1.5x this
    # off-policy (SAC, TD3)
    buffer_size: int | None = None
    learning_starts: int | None = None
    tau: float | None = None
    train_freq: int | None = None
    gradient_steps: int | None = None
    action_noise_std: float | None = None

    def algorithm_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for the SB3 algorithm's constructor (without env and policy)."""
        skip = {"n_envs", "net_arch", "action_noise_std", "rewards", "log_std_init", "open_gate_exploration"}
        kwargs = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}
        kwargs = {k: v for k, v in kwargs.items() if v is not None}
        policy: dict[str, Any] = {"net_arch": list(self.net_arch)}
        if self.log_std_init is not None:
            policy["log_std_init"] = self.log_std_init
        if self.open_gate_exploration is not None:
            policy["open_gate_exploration"] = self.open_gate_exploration
        kwargs["policy_kwargs"] = policy
        return kwargs


def training_rewards(hyperparams: Hyperparams) -> dict[str, float]:
    """The training environments' :class:`~actuator_env.step.rewards.RewardParams` fields: the entry's
    ``rewards`` with ``discount`` set to the agent's ``gamma``.

    The env's shaping terms are potential-based at ``rewards.discount`` only, so it must be the
    discount the agent learns with: ``--override gamma=0.95`` trains on an env discounting at 0.95.

    Raises:
        ConfigError: the entry (or an override) sets ``rewards.discount`` to another value than ``gamma``.
    """
    rewards = dict(hyperparams.rewards or {})
    discount = rewards.get("discount", hyperparams.gamma)
    if discount != hyperparams.gamma:
        raise ConfigError(
            f"rewards.discount {discount} differs from gamma {hyperparams.gamma}: the env's shaping terms are "
            "potential-based at the agent's discount only; drop rewards.discount (it follows gamma) or make them equal"
        )
    return {**rewards, "discount": hyperparams.gamma}


# How each field of Hyperparams is checked when read from YAML (see _checked).
FIELD_KINDS = {
    f.name: "layers" if f.name == "net_arch" else "mapping" if f.name == "rewards" else str(f.type).split(" ")[0]
    for f in fields(Hyperparams)
}


def load_hyperparams(
    algo: Algo, family: str, path: Path = HYPERPARAMS_FILE, observation: ObservationKind = "vector"
) -> Hyperparams:
    """Hyperparameters for ``algo`` on scenario ``family`` with ``observation``: the first entry of
    ``<observation>/<family>``, ``<observation>`` (for an observation other than the vector; for
    ``"set-squeeze"`` then ``set/<family>`` and ``set``), then ``<family>`` and ``default``.

    Raises:
        ConfigError: the file's version is unsupported or an entry has an unknown key.
    """
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("version") != SUPPORTED_VERSION:
        raise ConfigError(f"{path}: expected 'version: {SUPPORTED_VERSION}', got {data.get('version')!r}")
    table = data.get(algo)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: no section for algorithm {algo!r}")
    # "set-squeeze" is the set observation with one column changed: the set entries are its fallback.
    kinds = {"vector": [], "set-squeeze": ["set-squeeze", "set"]}.get(observation, [observation])
    keys = [key for kind in kinds for key in (f"{kind}/{family}", kind)] + [family, "default"]
    key = next((k for k in keys if k in table), "default")
    entry = table.get(key)
    if not isinstance(entry, dict):
        raise ConfigError(f"{path}: {algo}: no entry for any of {keys}")
    names = {f.name for f in fields(Hyperparams)}
    unknown = sorted(set(entry) - names)
    if unknown:
        raise ConfigError(f"{path}: {algo}.{key}: unknown key(s) {unknown}; valid keys are {sorted(names)}")
    values = {name: _checked(f"{path}: {algo}.{key}.{name}", value, FIELD_KINDS[name]) for name, value in entry.items()}
    if "rewards" in values:
        rewards = values["rewards"]
        if not isinstance(rewards, dict):
            raise ConfigError(f"{path}: {algo}.{key}.rewards must be a mapping, got {rewards!r}")
        build_params(RewardParams, rewards, f"{path}: {algo}.{key}.rewards")  # names and values checked now
        values["rewards"] = {str(k): float(v) for k, v in rewards.items()}
    return Hyperparams(**values)


def _checked(where: str, value: Any, kind: str) -> Any:
    """``value`` as the field's type, or a :class:`ConfigError` naming ``where``, the value and the type.

    YAML reads ``3e-4`` (no dot) as a string and ``"128"`` is one: neither reaches SB3 as a number.
    """
    if value is None:
        return None
    if kind == "int" and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == "float" and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if (
        kind == "layers"
        and isinstance(value, list)
        and value
        and all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value)
    ):
        return tuple(value)
    if kind == "mapping" and isinstance(value, dict):
        return value
    expected = {
        "int": "an integer",
        "float": "a number (write 3.0e-4, not 3e-4, which YAML reads as a string)",
        "layers": "a list of positive integers",
        "mapping": "a mapping",
    }[kind]
    raise ConfigError(f"{where} must be {expected}, got {type(value).__name__} {value!r}")


def with_overrides(hyperparams: Hyperparams, overrides: Mapping[str, Any], where: str = "overrides") -> Hyperparams:
    """``hyperparams`` with some fields replaced, each checked by type as a YAML entry is.

    Raises:
        ConfigError: an unknown field, or a value of the wrong type (naming ``where``, the field and it).
    """
    names = {f.name for f in fields(Hyperparams)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ConfigError(f"{where}: unknown hyperparameter(s) {unknown}; valid ones are {sorted(names)}")
    values = {name: _checked(f"{where}.{name}", value, FIELD_KINDS[name]) for name, value in overrides.items()}
    return dataclasses.replace(hyperparams, **values)


def parse_number(text: str) -> int | float | None:
    """``text`` as an int, else as a float (as Python reads them: YAML 1.1 reads ``1e-4`` as text),
    else ``None``; for hyperparameter values given on a command line."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            continue
    return None


def parse_levels(name: str, text: str) -> list[float]:
    """Comma-separated numbers (``"1,2"``).

    Raises:
        ConfigError: naming ``name`` and the entry that is not a number.
    """
    levels = []
    for entry in text.split(","):
        value = parse_number(entry.strip())
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{name} must be comma-separated numbers, got {entry.strip()!r} in {text!r}")
        levels.append(float(value))
    return levels


def noise_range_option(text: str, name: str = "--noise-range") -> tuple[float, float] | None:
    """A ``LOW,HIGH`` command-line option as an env's ``noise_range`` (``None`` when empty).

    Raises:
        ConfigError: naming ``name``: not two numbers with ``0 <= LOW <= HIGH``.
    """
    return check_noise_range(parse_levels(name, text), name) if text else None


def validation_levels(noise: float, text: str, name: str = "--eval-noise") -> list[float]:
    """The absolute validation noise levels: ``text``'s comma-separated factors (default 1) times ``noise``.

    Raises:
        ConfigError: naming ``name``: an entry that is not a finite level >= 0.
    """
    levels = parse_levels(name, text) if text else [1.0]
    return [noise * require_finite(name, level, nonneg=True) for level in levels]


def parse_pairs(text: str, option: str) -> dict[str, Any]:
    """``NAME=VALUE,...`` as a mapping, each value a number as Python reads it
    (:func:`~training.rl.config.parse_number`: YAML 1.1 reads ``1e-4`` as text), anything else as YAML.

    Raises:
        ConfigError: a pair without ``=`` or a repeated name (naming ``option``).
    """
    pairs: dict[str, Any] = {}
    for pair in filter(None, (part.strip() for part in text.split(","))):
        name, equals, value = pair.partition("=")
        if not equals or not name.strip():
            raise ConfigError(f"{option}: {pair!r} is not NAME=VALUE")
        if name.strip() in pairs:
            raise ConfigError(f"{option}: {name.strip()!r} is given twice")
        number = parse_number(value.strip())
        pairs[name.strip()] = yaml.safe_load(value.strip()) if number is None else number
    return pairs


RESIDUAL_SCALE = 0.25  # residual RL's largest correction, in action units (log mode: a factor of 10^0.375 = 2.4)
ANCHOR_HALFLIFE = 250_000  # env steps over which the KL anchor to a fine-tuned start halves
