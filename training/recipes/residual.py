"""Residual RL: a bounded, learned correction on a scripted base's actions (:mod:`training.rl.residual`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar

from actuator_env.errors import ConfigError
from actuator_env.step.observation import SET_KINDS
from training.recipes.base import Recipe, Record, override_words

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

    from training.agents.entries import AgentEntry
    from training.rl.config import Hyperparams
    from training.rl.train_args import Args


class Residual(Recipe):
    """A fresh PPO set policy whose rows carry the base's action and whose head starts at zero."""

    name: ClassVar[str] = "residual"
    options: ClassVar[tuple[str, ...]] = ("residual_base", "residual_scale")
    how_to_select: ClassVar[str] = "pass --residual-base too"
    default_names: ClassVar[dict[tuple[Any, ...], str]] = {
        ("ppo", "set", "log", "pcs", 0.25): "ppo-set-residual-pcs-log",
    }

    def selected(self, record: Record) -> bool:
        """A run given ``--residual-base``."""
        return bool(record.get("residual_base"))

    def check(self, args: Args) -> None:
        """A known base, a usable scale, and a fresh PPO set policy."""
        from training.rl.residual import check_base, check_scale

        check_base(args.residual_base)
        check_scale(args.residual_scale)
        if args.algo != "ppo" or args.observation not in SET_KINDS or args.init:
            raise ConfigError(
                "--residual-base trains a fresh PPO set policy: it needs --algo ppo and --observation set "
                f"or set-squeeze, without --init (got --algo {args.algo}, --observation {args.observation}, "
                f"--init {args.init!r})"
            )

    def params(self, record: Record) -> dict[str, Any]:
        """The base and the correction's bound."""
        return {"base": record["residual_base"], "scale": record["residual_scale"]}

    param_types: ClassVar[dict[str, tuple[type, ...]]] = {"base": (str,), "scale": (int, float)}
    required_params: ClassVar[tuple[str, ...]] = ("base", "scale")

    def check_params(self, params: Mapping[str, Any], where: str) -> None:
        """Typed, a known base and a usable bound (:func:`training.rl.residual.check_base`'s rules)."""
        super().check_params(params, where)
        from training.agents.scripted import SCRIPTED_POLICIES  # the bases

        base, scale = params["base"], params["scale"]
        if base not in SCRIPTED_POLICIES:
            raise ConfigError(f"{where}: recipe_params base must be one of {sorted(SCRIPTED_POLICIES)}, got {base!r}")
        if not 0.0 < float(scale) <= 2.0:
            raise ConfigError(f"{where}: recipe_params scale must be in (0, 2] (action units), got {scale!r}")

    def wrap_env(self, env: VecEnv, args: Args) -> VecEnv:
        """The base runs on every row; the agent's action is added to its."""
        from training.rl.residual import ResidualVecEnv

        return ResidualVecEnv(env, args.residual_base, args.residual_scale)

    def policy_kwargs(self, args: Args, env: Any, run_kwargs: dict[str, Any]) -> dict[str, Any]:
        """The base's action as each row's extra column."""
        from training.rl.residual import BASE_COLUMNS

        return {**run_kwargs, "extra_columns": BASE_COLUMNS}

    def prepare_model(self, model: BaseAlgorithm, args: Args, env: Any, hp: Hyperparams) -> None:
        """The head zeroed: the run starts as its base, exactly."""
        from stable_baselines3 import PPO

        from training.rl.residual import zero_correction

        assert isinstance(model, PPO)  # check() refuses another algorithm
        zero_correction(model.policy)

    def starts_trained(self, args: Args) -> bool:
        """It starts as its base: validated at step 0."""
        return True

    def validation_policy(self, args: Args) -> Any:
        """The model around a fresh base, as the comparison runs it."""
        from training.rl.residual import residual_policy_maker

        return residual_policy_maker(args.residual_base, args.residual_scale)

    def name_key(self, entry: Record) -> tuple[Any, ...]:
        """The plain key, the base and the bound."""
        params = entry.get("recipe_params", {})
        return (*super().name_key(entry), params.get("base"), params.get("scale"))

    def curve_label(self, record: Record, label: str) -> str:
        """``<label>, residual on <base> (scale <s>)`` and the overrides."""
        label += f", residual on {record['residual_base']} (scale {record['residual_scale']:g})"
        return label + "".join(f", {word}" for word in override_words(record.get("overrides", {})))

    def load(self, agent: AgentEntry, env: Any) -> Any:
        """The model around a fresh base (:func:`training.rl.residual.load_residual`)."""
        from training.rl.residual import load_residual

        params = agent.recipe_params
        return load_residual(agent.algo, agent.file, env, params["base"], float(params["scale"]), agent.amplitude_mode)


RECIPE = Residual()
