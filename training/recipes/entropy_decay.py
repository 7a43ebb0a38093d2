"""Entropy decay: plain PPO with an entropy bonus that starts at ``start`` and halves every ``halflife``
environment steps (``--recipe entropy-decay --recipe-param start=0.01,halflife=100000``).

The worked example of docs/architecture.md ("Adding a recipe"): a recipe with parameters of its own
(``--recipe-param``, recorded in the manifest's ``"recipe_params"``) and a callback, in one module.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar

from actuator_env.errors import ConfigError
from training.recipes.base import Recipe, Record

if TYPE_CHECKING:
    from stable_baselines3.common.callbacks import BaseCallback

    from training.rl.config import Hyperparams
    from training.rl.train_args import Args

DEFAULTS = {"start": 0.01, "halflife": 100_000}


def decay_params(given: Record) -> dict[str, Any]:
    """``start`` (> 0) and ``halflife`` (>= 1 step), each defaulted.

    Raises:
        ConfigError: an unknown name, or a value out of range (naming it).
    """
    unknown = sorted(set(given) - set(DEFAULTS))
    if unknown:
        raise ConfigError(f"--recipe-param: recipe 'entropy-decay' takes {sorted(DEFAULTS)}, got {unknown}")
    params = {**DEFAULTS, **given}
    start, halflife = params["start"], params["halflife"]
    if isinstance(start, bool) or not isinstance(start, int | float) or not (math.isfinite(start) and start > 0):
        raise ConfigError(f"--recipe-param start must be a number > 0, got {start!r}")
    if isinstance(halflife, bool) or not isinstance(halflife, int) or halflife < 1:
        raise ConfigError(f"--recipe-param halflife must be a whole number of steps >= 1, got {halflife!r}")
    return {"start": float(start), "halflife": int(halflife)}


def entropy_coefficient(start: float, halflife: int, steps: int) -> float:
    """``start * 0.5 ** (steps / halflife)``."""
    return float(start * 0.5 ** (steps / halflife))


class EntropyDecay(Recipe):
    """PPO whose ``ent_coef`` decays between rollouts."""

    name: ClassVar[str] = "entropy-decay"
    how_to_select: ClassVar[str] = "pass --recipe entropy-decay"
    param_types: ClassVar[dict[str, tuple[type, ...]]] = {"start": (int, float), "halflife": (int,)}

    def check(self, args: Args) -> None:
        """PPO only; the parameters in range."""
        if args.algo != "ppo":
            raise ConfigError(f"recipe 'entropy-decay' sets PPO's entropy coefficient, got --algo {args.algo}")
        decay_params(args.recipe_params)

    def params(self, record: Record) -> dict[str, Any]:
        """``start`` and ``halflife``, as the run took them."""
        from training.rl.config import parse_pairs

        return decay_params(parse_pairs(str(record.get("recipe_param", "")), "--recipe-param"))

    def callbacks(self, args: Args, env: Any, hp: Hyperparams) -> list[BaseCallback]:
        """The decay (after the warm-up, if any)."""
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback

        params = decay_params(args.recipe_params)

        class Decay(BaseCallback):
            """Set ``ent_coef`` for the next update from the steps taken (PPO reads it at every update)."""

            def _on_rollout_end(self) -> None:
                assert isinstance(self.model, PPO)  # check() refuses another algorithm
                self.model.ent_coef = entropy_coefficient(params["start"], params["halflife"], self.num_timesteps)
                self.logger.record("train/ent_coef_decayed", self.model.ent_coef)

            def _on_step(self) -> bool:
                return True

        return [*super().callbacks(args, env, hp), Decay()]

    def curve_label(self, record: Record, label: str) -> str:
        """``<label>, entropy <start> halving every <halflife>``."""
        params = self.params(record)
        return f"{label}, entropy {params['start']:g} halving every {params['halflife']:,}"


RECIPE = EntropyDecay()
