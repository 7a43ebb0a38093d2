"""Fine-tuning: PPO that starts from a model file's policy (a DAgger student, say), with the remedies
of :mod:`training.rl.finetune` (a critic warm-up, a KL anchor to the start)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from actuator_env.errors import ConfigError
from training.recipes.base import Recipe, Record, override_words

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback

    from training.rl.config import Hyperparams
    from training.rl.train_args import Args

# policy_kwargs a run's hyperparameters set even when --init gives the network: how it explores.
RUN_POLICY_KWARGS = ("open_gate_exploration",)


class FineTune(Recipe):
    """PPO from ``--init``'s weights (its network's shape, whatever the hyperparameters say)."""

    name: ClassVar[str] = "finetune"
    options: ClassVar[tuple[str, ...]] = ("init", "anchor_weight", "anchor_halflife")
    how_to_select: ClassVar[str] = "pass --init too"
    default_names: ClassVar[dict[tuple[Any, ...], str]] = {
        ("ppo", "set", "repulsive"): "ppo-set-ft",
        ("ppo", "set", "log"): "ppo-set-ft-log",
    }

    def selected(self, record: Record) -> bool:
        """A run given ``--init``."""
        return bool(record.get("init"))

    def check(self, args: Args) -> None:
        """PPO only, from a model file."""
        if args.algo != "ppo":
            raise ConfigError(f"--init, --critic-warmup and --anchor-weight are for ppo, got --algo {args.algo}")
        if not args.init:
            raise ConfigError("recipe 'finetune' starts from a model file: pass --init")

    param_types: ClassVar[dict[str, tuple[type, ...]]] = {
        "init": (str,), "anchor_weight": (int, float), "anchor_halflife": (int,),
    }  # fmt: skip

    def params(self, record: Record) -> dict[str, Any]:
        """The start and the anchor (the warm-up is an option of every PPO recipe)."""
        return {key: record[key] for key in ("init", "anchor_weight", "anchor_halflife") if key in record}

    def policy_kwargs(self, args: Args, env: Any, run_kwargs: dict[str, Any]) -> dict[str, Any]:
        """The file's network, with this run's exploration (which a policy's shape does not fix)."""
        from training.rl.finetune import init_kwargs, init_policy_kwargs

        from_file, _ = init_kwargs(init_policy_kwargs(args.init, env), args.init, args.amplitude_mode)
        exploration = {k: run_kwargs[k] for k in RUN_POLICY_KWARGS if k in run_kwargs}
        return {**run_kwargs, **from_file, **exploration}

    def prepare_model(self, model: BaseAlgorithm, args: Args, env: Any, hp: Hyperparams) -> None:
        """The file's weights (an exponential head rebuilt as the log mode's linear one where asked)."""
        from stable_baselines3 import PPO

        from training.rl.finetune import init_kwargs, init_policy, init_policy_kwargs, start_from

        assert isinstance(model, PPO)  # check() refuses another algorithm
        _, convert = init_kwargs(init_policy_kwargs(args.init, env), args.init, args.amplitude_mode)
        start_from(model, init_policy(args.init, env, hp.log_std_init), args.init, convert)

    def callbacks(self, args: Args, env: Any, hp: Hyperparams) -> list[BaseCallback]:
        """The warm-up, and the KL anchor to the ``--init`` policy where ``--anchor-weight`` asks."""
        callbacks = super().callbacks(args, env, hp)
        if args.anchor_weight:
            from training.rl.finetune import ImitationAnchor, init_policy

            reference = init_policy(args.init, env, hp.log_std_init)
            callbacks.append(ImitationAnchor(reference, args.anchor_weight, args.anchor_halflife, hp.learning_rate))
        return callbacks

    def starts_trained(self, args: Args) -> bool:
        """It starts as its teacher: validated at step 0, the curve's first point."""
        return True

    def curve_label(self, record: Record, label: str) -> str:
        """``<label> from <start>, <remedies>``: the start and the remedies name the group."""
        start = Path(record["init"]).stem.split("_")[0]
        remedies = [f"critic warm-up {record['critic_warmup']:,}"] if record.get("critic_warmup") else []
        remedies += [f"KL anchor {record['anchor_weight']:g}"] if record.get("anchor_weight") else []
        remedies += ["log amplitude"] if record.get("amplitude_mode", "repulsive") == "log" else []
        remedies += override_words(record.get("overrides", {}))
        return f"{label} from {start}" + (f", {', '.join(remedies)}" if remedies else "")


RECIPE = FineTune()
