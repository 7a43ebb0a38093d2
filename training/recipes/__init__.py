"""The recipes of learned agents, one module each, by name (:data:`RECIPES`).

A recipe (:class:`~training.recipes.base.Recipe`) declares everything that makes its agents: see
:mod:`training.recipes.base`. Adding one is a module here, its tests, and its line in
:data:`RECIPES` (docs/architecture.md, "Adding things").
"""

from __future__ import annotations

import shlex
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from actuator_env.errors import ConfigError
from training.recipes import entropy_decay, finetune, imitation, residual, rl
from training.recipes.base import Recipe, Record, refuse_foreign_options

if TYPE_CHECKING:
    from training.rl.train_args import Args

__all__ = ["RECIPES", "Recipe", "check_run", "migrate_entry", "recipe_for", "recipe_of_entry", "recipe_of_record"]

# A run without --recipe is the first recipe here that its options select: "rl", the fallback, last.
RECIPES: dict[str, Recipe] = {
    recipe.name: recipe
    for recipe in (
        residual.RECIPE,
        finetune.RECIPE,
        imitation.RECIPE,
        entropy_decay.RECIPE,
        rl.RECIPE,
    )
}
TRAINED_RECIPES = tuple(name for name, recipe in RECIPES.items() if recipe.trained_by == "training.train")


def recipe_named(name: str, where: str = "recipe") -> Recipe:
    """The recipe ``name``.

    Raises:
        ConfigError: an unknown name (naming ``where``, the value and the known names).
    """
    if name not in RECIPES:
        raise ConfigError(f"{where} must be one of {list(RECIPES)}, got {name!r}")
    return RECIPES[name]


def recipe_for(args: Args) -> Recipe:
    """The recipe of a training run: ``--recipe``, else the first whose options the run was given."""
    if args.recipe:
        if args.recipe not in TRAINED_RECIPES:
            raise ConfigError(f"--recipe must be one of {list(TRAINED_RECIPES)}, got {args.recipe!r}")
        return RECIPES[args.recipe]
    return next(RECIPES[name] for name in TRAINED_RECIPES if RECIPES[name].selected(vars(args)))


def check_run(args: Args) -> Recipe:
    """The run's recipe, its arguments checked by it, and no option of another recipe given.

    Raises:
        ConfigError: naming the option and its value.
    """
    recipe = recipe_for(args)
    recipe.check(args)
    refuse_foreign_options(recipe, args, {name: RECIPES[name] for name in TRAINED_RECIPES})
    return recipe


def recipe_of_record(record: Record) -> Recipe:
    """The recipe of a run folder's ``args.json``: the one it names, else the first whose options it
    was given (as :func:`recipe_for` chose it for the run)."""
    if record.get("recipe"):
        return recipe_named(str(record["recipe"]), "args.json's recipe")
    return next(recipe for recipe in RECIPES.values() if recipe.selected(record))


def _flag(command: str, flag: str, default: Any) -> Any:
    """The value of ``flag`` in a shipped ``command`` (``True`` for a bare boolean flag), else ``default``."""
    words = shlex.split(command)
    if flag not in words:
        return default
    index = words.index(flag)
    following = words[index + 1] if index + 1 < len(words) else ""
    return True if isinstance(default, bool) else type(default)(following)


def migrate_entry(entry: Mapping[str, Any]) -> dict[str, Any]:
    """A manifest entry with ``"recipe"`` and ``"recipe_params"``: as it is when it has them; an entry
    written before them (its ``"residual"`` and ``"teacher"`` fields, ``--init`` in its command) in the
    new form, every other field kept."""
    out = dict(entry)
    if "recipe" in out:
        recipe_named(str(out["recipe"]), f"manifest entry {out.get('file')!r}: recipe")
        out.setdefault("recipe_params", {})
        return out
    command = str(out.get("command", ""))
    if "teacher" in out:
        params = {
            "teacher": out.pop("teacher"),
            "teacher_agent": _flag(command, "--teacher-agent", ""),
            "squeeze_gate": _flag(command, "--squeeze-gate", False),
        }
        return {**out, "recipe": "imitation", "recipe_params": params}
    if "residual" in out:
        residual_record = out.pop("residual")
        params = {"base": residual_record["base"], "scale": float(residual_record["scale"])}
        return {**out, "recipe": "residual", "recipe_params": params}
    if "--init" in shlex.split(command):
        from training.rl.config import ANCHOR_HALFLIFE  # the default a command leaves out

        params = {
            "init": _flag(command, "--init", ""),
            "anchor_weight": _flag(command, "--anchor-weight", 0.0),
            "anchor_halflife": _flag(command, "--anchor-halflife", ANCHOR_HALFLIFE),
        }
        return {**out, "recipe": "finetune", "recipe_params": params}
    return {**out, "recipe": "rl", "recipe_params": {}}


def recipe_of_entry(entry: Mapping[str, Any]) -> Recipe:
    """The recipe a manifest entry (migrated, :func:`migrate_entry`) names."""
    return recipe_named(str(entry["recipe"]), f"manifest entry {entry.get('file')!r}: recipe")
