"""Copy trained runs into ``agents/`` and write ``agents/manifest.json`` for ``python -m training.comparison``.

Usage::

    python -m training.ship runs/ppo_s0 runs/ppo_s1 runs/sac_s0 ...   # added to the manifest
    python -m training.ship --force runs/ppo_s0                         # replace a shipped ppo_s0
    python -m training.ship --name dagger-agent-squeeze-gate-2 runs/imitate/...  # a name of your own

For each run folder: ``model.zip`` becomes ``agents/<name>_s<seed>.zip`` for an agent that runs
on every task (the vector observation), else ``agents/<name>_<task>_s<seed>.zip``; ``<name>`` is
``--name``, or the name the run's recipe chose for its kind of agent (:mod:`training.recipes`: ``ppo``,
``ppo-set``, ``ppo-set-residual-pcs-log``, ``dagger``, ...; a kind it chose none for needs ``--name``).
The manifest records the recipe and its parameters (``"recipe"``, ``"recipe_params"``), the command
that trained it, seed, timesteps, wall time and the last periodic evaluation (success rate and mean
return over its episodes). The manifest's other entries are kept; a file that is already shipped is replaced only
with ``--force``, and ``--only`` writes a manifest of the given runs alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import shlex
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env import __version__
from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.errors import ConfigError
from actuator_env.scenarios.generators import resolve_scenario
from actuator_env.step.params import TASK_SPECS
from training.agents.manifest import manifest_entries
from training.agents.policies import AGENTS_DIR, OPTIONAL, SCRIPTED
from training.atomic import atomic_write_text
from training.recipes import migrate_entry, recipe_of_record
from training.rl.train_args import Args

REPRODUCED = ("algo", "scenario", "noise", "timesteps", "seed")  # always in a shipped command
NOT_REPRODUCED = ("out", "run_name", "resume", "progress", "device", "hyperparams", "force")  # where, not what


def option_words(option: str, value: Any) -> list[str]:
    """``option`` set to ``value`` on a command line of ``actuator_env.cli.dataclass_parser``: a
    boolean as ``--flag`` / ``--no-flag``, anything else as ``--flag value``."""
    flag = "--" + option.replace("_", "-")
    if isinstance(value, bool):
        return [flag if value else "--no-" + flag[2:]]
    return [flag, shlex.quote(str(value))]  # a value a shell would split (JSON) is quoted


def trained_under(args: dict[str, Any]) -> dict[str, str]:
    """The package version a run was trained under (its ``args.json``'s ``package_version``; runs
    written before that field existed: this version's), for the manifest's ``package_version``."""
    return {"package_version": str(args.get("package_version", __version__))}


def trained_actuators(scenario: str, num_actuators: int) -> int:
    """The actuator count of an imitation run's layouts: ``--num-actuators`` in the random family,
    else the count of ``scenario``'s own layouts (a mixture's families share it)."""
    if scenario == "random":
        return num_actuators
    return resolve_scenario(scenario)(np.random.default_rng(0)).num_actuators


def imitation_entry(run: Path, args: dict[str, Any], summary: dict[str, Any], name: str = "") -> dict[str, Any]:
    """Describe one :mod:`training.imitate` run's model (it runs on its own task only), shipped as
    ``name`` (default: its recipe's choice)."""
    from training.imitation.args import Args

    recipe = recipe_of_record(args)
    observation = args.get("observation", "set")
    scenario = str(args.get("scenario", "random"))  # runs before --scenario drew the random family
    defaults = Args().__dict__
    unshown = ("out", "force", "package_version", "recipe")  # where and under what, not what
    shown = {key: value for key, value in args.items() if key not in unshown and value != defaults.get(key)}
    flags = [word for key, value in shown.items() for word in option_words(key, value)]
    item = {
        "algo": "ppo",
        "recipe": recipe.name,
        "recipe_params": recipe.params(args),
        "seed": args["seed"],
        "command": " ".join(["python -m training.imitate", *flags]),
        "env_id": TASK_SPECS[args["task"]].env_id,
        **trained_under(args),
        "task": args["task"],
        "tasks": [args["task"]],
        "observation": observation,
        "scenario": scenario,
        "num_actuators": trained_actuators(scenario, args["num_actuators"]),
        "noise": args["noise"],
        "wall_time_s": summary["wall_time_s"],
        "result": {
            "kept": summary["best_phase"],
            "validation_success": summary["validation_success"],
            "validation_cases": args["validation_cases"],
        },
    }
    return renamed(item, name) if name else named(item, recipe.default_name(item))


def entry(run: Path, name: str = "") -> dict[str, Any]:
    """Describe one run's model as a manifest entry, shipped as ``name`` (default: its recipe's choice;
    its ``file`` the name it is shipped under).

    Raises:
        ConfigError: ``run`` is not a finished run folder, or its recipe chose no name for it and
            ``name`` is empty.
    """
    missing = [name for name in ("args.json", "summary.json", "model.zip") if not (run / name).exists()]
    if missing:
        raise ConfigError(f"run {str(run)!r} is not a finished run folder: no {', '.join(missing)}")
    args = json.loads((run / "args.json").read_text(encoding="utf-8"))
    summary = json.loads((run / "summary.json").read_text(encoding="utf-8"))
    recipe = recipe_of_record(args)
    if recipe.trained_by == "training.imitate":
        return imitation_entry(run, args, summary, name)
    observation = args.get("observation", "vector")
    mode = args.get("amplitude_mode", "repulsive")
    task = args.get("task", "reach")
    evaluations = np.load(run / "evaluations.npz")
    flags = ["--algo", args["algo"], "--scenario", shlex.quote(args["scenario"]), "--noise", str(args["noise"]),
             "--timesteps", str(args["timesteps"]), "--seed", str(args["seed"])]  # fmt: skip
    # Every other argument that differs from its default, so the command reproduces the run.
    defaults = {f.name: getattr(Args(), f.name) for f in dataclasses.fields(Args) if f.init}  # options only
    for option, default in defaults.items():
        if option in REPRODUCED or option in NOT_REPRODUCED or option not in args or args[option] == default:
            continue
        flags += option_words(option, args[option])
    # Set agents run on their own task (the comparison reads "tasks"); vector ones on every task.
    runs_on = {} if observation == "vector" else {"tasks": [task], "observation": observation}
    if mode != "repulsive":
        runs_on["amplitude_mode"] = mode  # the comparison converts its actions to its envs' mode
    item = {
        "algo": args["algo"],
        "recipe": recipe.name,
        "recipe_params": recipe.params(args),
        **runs_on,
        "seed": args["seed"],
        "command": "python -m training.train " + " ".join(flags),
        "env_id": args["env_id"],
        **trained_under(args),
        "task": task,
        "overrides": args.get("overrides", {}),  # hyperparameters a sweep set beyond the YAML file
        "scenario": args["scenario"],
        "noise": args["noise"],
        "timesteps": summary["timesteps"],
        "wall_time_s": summary["wall_time_s"],
        "result": {
            "last_eval_timestep": int(evaluations["timesteps"][-1]),
            "last_eval_success_rate": float(np.mean(evaluations["successes"][-1])),
            "last_eval_mean_return": float(np.mean(evaluations["results"][-1])),
            "eval_episodes": int(evaluations["results"].shape[1]),
        },
    }
    return renamed(item, name) if name else named(item, recipe.default_name(item))


def named(item: dict[str, Any], name: str) -> dict[str, Any]:
    """``item`` under its recipe's chosen ``name``: file ``<name>_s<seed>.zip`` for an agent of every
    task (no ``"tasks"``), ``<name>_<task>_s<seed>.zip`` otherwise."""
    task = f"_{item['task']}" if "tasks" in item else ""
    return {"algo": item["algo"], "name": name, **item, "file": f"{name}{task}_s{item['seed']}.zip"}


def renamed(item: dict[str, Any], name: str) -> dict[str, Any]:
    """``item`` shipped as policy ``name``: file ``<name>_<task>_s<seed>.zip``.

    Raises:
        ConfigError: ``name`` is not a plain name (letters, digits, ``-``; it becomes a file name).
    """
    if not name or not all(c.isalnum() or c == "-" for c in name):
        raise ConfigError(f"--name must be letters, digits and '-', got {name!r}")
    return {"algo": item["algo"], "name": name, **item, "file": f"{name}_{item['task']}_s{item['seed']}.zip"}


def _recipe(item: dict[str, Any]) -> str:
    """An entry's training command without its seed: entries of one policy differ by the seed only."""
    return re.sub(r" --seed \d+", "", str(item.get("command", "")))


def mixed_recipes(shipped: list[dict[str, Any]], existing: list[dict[str, Any]]) -> list[str]:
    """Where a run would join a policy (name and task) trained by another command: the comparison
    averages a policy's seeds, so a different run among them silently changes its published row."""
    problems = []
    for item in shipped:
        others = [e for e in existing if e.get("name", e["algo"]) == item["name"] and e.get("task") == item.get("task")]
        differing = [e for e in others if _recipe(e) != _recipe(item)]
        if differing:
            problems.append(
                f"{item['file']} would join policy {item['name']!r} ({item.get('task')}), whose seeds were trained by "
                f"{_recipe(differing[0])!r}, not {_recipe(item)!r}"
            )
    return problems


def name_clashes(shipped: list[dict[str, Any]], folder: Path) -> tuple[list[str], list[str]]:
    """``(scripted, repository)``: the names among ``shipped`` that a scripted policy has (the
    comparison could never tell them apart), and, shipping into a folder of one's own, those of the
    policies shipped in the repository's ``agents/``, which the comparison runs beside that folder's
    and so refuses the folder for (``training.comparison.arguments.user_agents``)."""
    names = {item["name"] for item in shipped}
    scripted = sorted(names & (set(SCRIPTED) | set(OPTIONAL)))
    ours = set()
    if folder.resolve() != AGENTS_DIR.resolve():
        ours = {e.get("name", e["algo"]) for e in manifest_entries(AGENTS_DIR)}
    return scripted, sorted(names & ours)


def main(argv: list[str] | None = None) -> None:
    """Ship the given runs."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="finished run folders (training.train, training.imitate)")
    parser.add_argument("--agents", type=Path, default=AGENTS_DIR, help="folder of the shipped models and manifest")
    parser.add_argument("--force", action="store_true", help="replace models that are already shipped")
    parser.add_argument("--only", action="store_true", help="write a manifest of these runs alone (needs --force)")
    parser.add_argument(
        "--name", default="", help="the comparison's name for these runs (default: the one their recipe chose)"
    )
    args = parser.parse_args(argv)
    shipped = [entry(run, args.name) for run in args.runs]
    scripted, repository = name_clashes(shipped, args.agents)
    if scripted:
        raise ConfigError(f"{scripted} also name scripted policies; pass --name with another name")
    if repository:  # a folder of one's own may serve elsewhere, but not beside the shipped agents
        print(
            f"note: {repository} also name agents shipped in {AGENTS_DIR}; training.comparison --agents "
            f"{args.agents} will refuse the folder until they are shipped under another --name",
            file=sys.stderr,
        )
    path = args.agents / "manifest.json"
    # Entries written before recipes were recorded are kept in the new form.
    existing = [migrate_entry(e) for e in manifest_entries(args.agents)]
    files = {e["file"] for e in shipped}
    replaced = sorted(files & {e["file"] for e in existing} | {f for f in files if (args.agents / f).exists()})
    if replaced and not args.force:
        raise ConfigError(f"already shipped in {args.agents}: {replaced}; pass --force to replace them")
    mixed = [m for m in mixed_recipes(shipped, [e for e in existing if e["file"] not in files]) if not args.force]
    if mixed:
        raise ConfigError(
            f"{mixed[0]}: pass --name to ship the run as a policy of its own (or --force to add it anyway)"
        )
    if args.only and existing and not args.force:
        raise ConfigError(f"--only drops the {len(existing)} other entries of {path}; pass --force as well")
    args.agents.mkdir(parents=True, exist_ok=True)
    for run, item in zip(args.runs, shipped, strict=True):
        shutil.copyfile(run / "model.zip", args.agents / item["file"])
    kept = [] if args.only else [e for e in existing if e["file"] not in files]
    manifest = {"agents": kept + shipped}
    atomic_write_text(path, json.dumps(manifest, indent=2) + "\n")
    count = len(manifest["agents"])
    noun = "agent" if count == 1 else "agents"
    print(f"wrote {path} with {count} {noun} ({len(shipped)} shipped, {len(replaced)} replaced)")


if __name__ == "__main__":
    run_cli(main)
