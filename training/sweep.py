"""Sweeps with Ray Tune: seeds x hyperparameters x scenario families x tasks, one table of results.

Usage::

    python -m training.sweep --algo ppo --seeds 0 1 2 --scenarios paper-random random --tasks reach hold \\
        --timesteps 200000 --set learning_rate=1e-4,3e-4 --set n_steps=128,256
    python -m training.sweep ... --address auto        # on a running Ray cluster (ray start --head ...)

Every combination is a Tune trial that calls the project's own :func:`training.train.train` with
its seed, family, task and hyperparameter overrides (checked by type as a YAML entry is; no YAML
file per trial), one CPU each. Each trial reports the success rate of its last periodic evaluation;
the gathered table is printed and written to ``<out>/sweep.csv`` and ``<out>/sweep.md``. Needs the
``ray`` extra (``pip install -e ".[train,ray]"``).
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.errors import ConfigError
from actuator_env.step.params import TASKS
from training.atomic import atomic_write_text
from training.rl.config import ALGOS, parse_number

TRIAL_CPUS = 1


def parse_value(text: str) -> Any:
    """A search-space value from the command line: an int, a float, else the string."""
    number = parse_number(text)
    return text if number is None else number


def search_space(assignments: Sequence[str]) -> dict[str, list[Any]]:
    """``["lr=1e-4,3e-4", "n_steps=128"]`` -> ``{"lr": [1e-4, 3e-4], "n_steps": [128]}``.

    Raises:
        SystemExit: an entry without ``=`` or without values.
    """
    space: dict[str, list[Any]] = {}
    for item in assignments:
        name, sep, values = item.partition("=")
        if not sep or not name or not values:
            raise ConfigError(f"--set expects name=value[,value...], got {item!r}")
        space[name] = [parse_value(v) for v in values.split(",")]
    return space


def trial_grid(
    seeds: Sequence[int], scenarios: Sequence[str], tasks: Sequence[str], space: dict[str, list[Any]]
) -> list[dict[str, Any]]:
    """Every combination of seed, scenario family, task and hyperparameter values."""
    names = sorted(space)
    grid = []
    for seed, scenario, task, *values in itertools.product(seeds, scenarios, tasks, *(space[n] for n in names)):
        grid.append(
            {"seed": seed, "scenario": scenario, "task": task, "overrides": dict(zip(names, values, strict=True))}
        )
    return grid


def run_trial(config: dict[str, Any]) -> dict[str, Any]:
    """One trial: train with the trial's settings; the last periodic evaluation's success rate."""
    from training.train import Args, train

    args = Args(
        algo=config["algo"],
        scenario=config["scenario"],
        task=config["task"],
        seed=config["seed"],
        timesteps=config["timesteps"],
        n_envs=config["n_envs"],
        eval_freq=config["eval_freq"],
        eval_episodes=config["eval_episodes"],
        out=config["out"],
        run_name=config["run_name"],
        progress=False,
        threads=TRIAL_CPUS,
    )
    run = train(args, config["overrides"])
    evaluations = np.load(run / "evaluations.npz")
    summary = json.loads((run / "summary.json").read_text(encoding="utf-8"))
    return {
        "success_rate": float(np.mean(evaluations["successes"][-1])),
        "eval_timestep": int(evaluations["timesteps"][-1]),
        "timesteps": int(summary["timesteps"]),
        "wall_time_s": float(summary["wall_time_s"]),
        "run": str(run),
    }


def _tune_trial(config: dict[str, Any]) -> None:
    from ray import tune

    tune.report(run_trial(config["cell"]))


def table(rows: Sequence[dict[str, Any]]) -> str:
    """The gathered results as markdown, one row per trial."""
    lines = ["| seed | scenario | task | overrides | success | eval step | wall s |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        overrides = ", ".join(f"{k}={v}" for k, v in r["overrides"].items()) or "-"
        lines.append(
            f"| {r['seed']} | {r['scenario']} | {r['task']} | {overrides} | {r['success_rate']:.0%} | "
            f"{r['eval_timestep']} | {r['wall_time_s']:.0f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the sweep; returns one row per trial."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--algo", choices=ALGOS, default="ppo", help="algorithm")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds")
    parser.add_argument("--scenarios", nargs="+", default=["paper-random"], help="scenario families")
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=["reach"], help="tasks")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=V1,V2",
                        help="a hyperparameter and the values to sweep (repeatable)")  # fmt: skip
    parser.add_argument("--timesteps", type=int, default=200_000, help="environment steps per trial")
    parser.add_argument("--n-envs", type=int, default=0, help="environments per trial (0: the hyperparameters file)")
    parser.add_argument("--eval-freq", type=int, default=50_000, help="environment steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=10, help="episodes per evaluation")
    parser.add_argument("--address", default=None, help="Ray cluster address (none: a local Ray on this machine)")
    parser.add_argument("--out", type=Path, default=Path("runs/sweep"), help="output folder")
    args = parser.parse_args(argv)

    try:
        import ray
        from ray import tune
    except ModuleNotFoundError as missing:
        raise ConfigError(
            f"the sweep needs Ray Tune ({missing.name} is not installed): pip install -e '.[ray]' "
            "(or make test-ray, which sets up .venv-ray)"
        ) from None

    grid = trial_grid(args.seeds, args.scenarios, args.tasks, search_space(args.set))
    out = args.out.resolve()
    shared = {
        "algo": args.algo, "timesteps": args.timesteps, "n_envs": args.n_envs, "eval_freq": args.eval_freq,
        "eval_episodes": args.eval_episodes, "out": str(out),
    }  # fmt: skip
    configs = [{**shared, **cell, "run_name": f"trial_{k:03d}"} for k, cell in enumerate(grid)]
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    try:
        tuner = tune.Tuner(
            tune.with_resources(_tune_trial, {"cpu": TRIAL_CPUS}),
            param_space={"cell": tune.grid_search(configs)},
            run_config=tune.RunConfig(storage_path=str(out / "tune"), name="sweep", verbose=0),
        )
        results = tuner.fit()
    finally:
        ray.shutdown()
    rows = []
    for index in range(len(results)):
        result = results[index]
        if result.error is not None:
            raise SystemExit(f"a trial failed: {result.error}")
        cell = result.config["cell"]
        rows.append({key: cell[key] for key in ("seed", "scenario", "task", "overrides")} | result.metrics)
    rows.sort(key=lambda r: (r["scenario"], r["task"], json.dumps(r["overrides"], sort_keys=True), r["seed"]))
    keys = ["seed", "scenario", "task", "overrides", "success_rate", "eval_timestep", "timesteps", "wall_time_s", "run"]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=keys, extrasaction="ignore")
    writer.writeheader()
    writer.writerows({**r, "overrides": json.dumps(r["overrides"], sort_keys=True)} for r in rows)
    atomic_write_text(out / "sweep.csv", text.getvalue())
    atomic_write_text(out / "sweep.md", table(rows) + "\n")
    print(table(rows))
    print(f"\nwrote {out / 'sweep.csv'} and {out / 'sweep.md'}")
    return rows


if __name__ == "__main__":
    run_cli(main)
