"""What a recipe is: one way of making a learned agent, declared in one module.

A recipe says, in one place, everything that makes its agents what they are: its name, which
options it takes and how they are checked, how it wraps the training env, what it adds to the
policy's network, how it prepares a fresh model (weights from a teacher, a zeroed head), its
callbacks, what it writes into the manifest (``"recipe"`` and ``"recipe_params"``), the name its
agents ship under unless ``--name`` gives one, how its training curves are labelled, and how a
shipped entry is loaded back onto the policy boundary. :mod:`training.train`, :mod:`training.ship`,
:func:`training.agents.policies.make_policy` and :mod:`training.diagnostics.curves` ask the recipe; none of them
branches on a recipe's options.

The methods of :class:`Recipe` are the hooks, each with the default a plain run takes; a recipe
overrides the ones it changes. Heavy imports (SB3, torch) stay inside the hooks, so reading the
registry (the manifest, ``--help``) costs nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from actuator_env.errors import ConfigError

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv

    from training.agents.entries import AgentEntry
    from training.rl.config import Hyperparams
    from training.rl.train_args import Args

Record = Mapping[str, Any]  # a run's args.json, or a manifest entry


class Recipe:
    """A recipe of learned agents; subclass it, override the hooks that differ, register an instance.

    Attributes:
        name: The recipe's name (``--recipe``, the manifest's ``"recipe"``).
        trained_by: The module whose command trains it (``python -m <trained_by>``).
        options: The :class:`~training.rl.train_args.Args` fields this recipe owns: set in a run of
            another recipe, they are refused by name.
    """

    name: ClassVar[str] = ""
    trained_by: ClassVar[str] = "training.train"
    options: ClassVar[tuple[str, ...]] = ()
    how_to_select: ClassVar[str] = ""
    """what a run passes to be this recipe's (said when one of its options is given alone)"""

    # --- which runs it is, and their arguments ---------------------------------------------------
    def selected(self, record: Record) -> bool:
        """Whether a run that names no recipe is this recipe's, by the options it was given (its
        arguments, ``vars(args)``, or its args.json)."""
        return False

    def check(self, args: Args) -> None:
        """Refuse arguments this recipe cannot train with (:class:`ConfigError` naming the option and value)."""

    def params(self, record: Record) -> dict[str, Any]:
        """The manifest's ``"recipe_params"``: what makes a run of this recipe, read from its args.json."""
        return {}

    param_types: ClassVar[Mapping[str, tuple[type, ...]]] = {}
    """the types of its manifest ``"recipe_params"``, by name"""
    required_params: ClassVar[tuple[str, ...]] = ()
    """the ``"recipe_params"`` its agents cannot be loaded without"""

    def check_params(self, params: Mapping[str, Any], where: str) -> None:
        """Refuse a manifest entry's ``"recipe_params"`` that this recipe does not take, lacks or mistypes.

        Raises:
            ConfigError: naming ``where`` (the entry), the parameter and its value.
        """
        unknown = sorted(set(params) - set(self.param_types))
        missing = [name for name in self.required_params if name not in params]
        if unknown or missing:
            raise ConfigError(
                f"{where}: recipe {self.name!r} takes recipe_params {sorted(self.param_types)} "
                f"(needs {list(self.required_params)}), got unknown {unknown}, missing {missing}"
            )
        for name, value in params.items():
            kinds = self.param_types[name]
            if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
                expected = " or ".join(kind.__name__ for kind in kinds)
                raise ConfigError(f"{where}: recipe_params {name} must be {expected}, got {value!r}")

    # --- training ----------------------------------------------------------------------------------
    def wrap_env(self, env: VecEnv, args: Args) -> VecEnv:
        """The training env this recipe learns in (the batched env as built, by default)."""
        return env

    def policy_kwargs(self, args: Args, env: Any, run_kwargs: dict[str, Any]) -> dict[str, Any]:
        """The policy's ``policy_kwargs``, given those of the run's hyperparameters."""
        return run_kwargs

    def prepare_model(self, model: BaseAlgorithm, args: Args, env: Any, hp: Hyperparams) -> None:
        """Set a fresh model up before training (its weights as built, by default)."""

    def callbacks(self, args: Args, env: Any, hp: Hyperparams) -> list[BaseCallback]:
        """Callbacks beyond the evaluation and the checkpoints: the critic warm-up, where asked.

        ``--critic-warmup`` is a PPO option of every recipe (a fine-tuning and a residual agent use it
        alike), so it lives here; a recipe adding callbacks extends this list.
        """
        if not args.critic_warmup:
            return []
        from training.rl.finetune import CriticWarmup

        return [CriticWarmup(args.critic_warmup)]

    def starts_trained(self, args: Args) -> bool:
        """Whether the model acts well before training (validated at step 0 too)."""
        return False

    def validation_policy(self, args: Args) -> Callable[[Any], Any] | None:
        """``model -> policy`` that the validation runs (``None``: the model itself, as shipped)."""
        return None

    # --- shipping, curves, loading -------------------------------------------------------------------
    default_names: ClassVar[Mapping[tuple[Any, ...], str]] = {}
    """the names chosen for this recipe's agents, by :meth:`name_key` (others ship with ``--name``)"""

    def name_key(self, entry: Record) -> tuple[Any, ...]:
        """What the default name depends on: the algorithm, the observation and the amplitude mode."""
        return (entry["algo"], entry.get("observation", "vector"), entry.get("amplitude_mode", "repulsive"))

    def default_name(self, entry: Record) -> str:
        """The name a manifest ``entry`` of this recipe ships under without ``--name``.

        Raises:
            ConfigError: no name was chosen for this kind of agent (naming the recipe and what it is).
        """
        key = self.name_key(entry)
        if key not in self.default_names:
            raise ConfigError(
                f"recipe {self.name!r} has no name chosen for {key} (chosen: {dict(self.default_names)}): "
                "pass --name to ship it under a name of your own"
            )
        return self.default_names[key]

    def curve_label(self, record: Record, label: str) -> str:
        """The training-curve group of a run, given the plain label (algorithm, task, observation)."""
        return label

    def curve(self, run: Path, record: Record) -> tuple[str, tuple[Any, Any]]:
        """A run's group and its ``(timesteps, success_rate)`` curve, from its ``evaluations.npz``.

        Raises:
            ConfigError: the run has not been evaluated yet.
        """
        import numpy as np

        label = str(record["algo"])
        observation = record.get("observation", "vector")
        if observation != "vector":
            label = f"{label} ({record.get('task', 'reach')}, {observation}, {record['scenario']})"
        label = self.curve_label(record, label)
        if not (run / "evaluations.npz").exists():
            raise ConfigError(
                f"run {str(run)!r} has no evaluation yet: evaluations.npz is written at the first one, "
                f"after --eval-freq {record.get('eval_freq')} steps"
            )
        evaluations = np.load(run / "evaluations.npz")
        return label, (evaluations["timesteps"], np.mean(evaluations["successes"], axis=1))

    def load(self, agent: AgentEntry, env: Any) -> Any:
        """A shipped agent on the policy boundary (``act(observation, view)``) for ``env``."""
        from training.agents.entries import ModelPolicy
        from training.agents.model_files import load_agent

        return ModelPolicy(load_agent(agent.algo, agent.file, env), agent.amplitude_mode)


def override_words(overrides: Mapping[str, Any]) -> list[str]:
    """A run's ``--override`` values as group-label words (``log-std -1.6``), by name: runs that
    differ by one override are told apart."""
    return [
        f"{'log-std' if name == 'log_std_init' else name.replace('_', ' ')} {value}"
        for name, value in sorted(overrides.items())
    ]


def refuse_foreign_options(recipe: Recipe, args: Args, recipes: Mapping[str, Recipe]) -> None:
    """Refuse an option another recipe owns, set in a run of ``recipe`` (naming the option and its value).

    Raises:
        ConfigError: e.g. ``--residual-scale 0.5`` without ``--residual-base``.
    """
    defaults = type(args).__dataclass_fields__  # the run's Args: its options' defaults
    for other in recipes.values():
        if other is recipe:
            continue
        for option in other.options:
            if option in recipe.options:
                continue
            value = getattr(args, option)
            if value != defaults[option].default:
                raise ConfigError(
                    f"--{option.replace('_', '-')} {value!r} is an option of recipe {other.name!r}, "
                    f"not of this run's recipe {recipe.name!r}: {other.how_to_select}"
                )
