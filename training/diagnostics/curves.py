"""Plot the training curves of run folders: ``python -m training.diagnostics.curves runs/ppo_s0 runs/sac_s0 ...``.

Each run's ``evaluations.npz`` (written by ``training.train``'s periodic evaluation) gives the success
rate against training steps; runs are grouped by the algorithm in their ``args.json``. An imitation
run (``training.imitate``) gives its validation success against the environment steps it has taken
(the labelled DAgger steps, then PPO's), grouped as ``dagger (<task>)``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.errors import ConfigError
from training.diagnostics.curve_plots import training_curves
from training.recipes import recipe_of_record
from training.recipes.base import override_words

__all__ = ["load_curve", "load_curves", "main", "override_words"]


def load_curve(run: Path) -> tuple[str, tuple[Any, Any]]:
    """The group of ``run`` and its ``(timesteps, success_rate)`` evaluation curve, as its recipe
    reads and labels them (:meth:`training.recipes.base.Recipe.curve`)."""
    if not (run / "args.json").exists():
        raise ConfigError(f"{str(run)!r} is not a run folder (no args.json)")
    args = json.loads((run / "args.json").read_text(encoding="utf-8"))
    return recipe_of_record(args).curve(run, args)


def load_curves(run: Path) -> list[tuple[str, tuple[Any, Any]]]:
    """:func:`load_curve`, split by validation noise level where a run was validated at several
    (``--eval-noise``): one ``(group at noise L, curve)`` per level, so levels are not averaged."""
    algo, curve = load_curve(run)
    path = run / "evaluations.npz"
    if not path.exists():
        return [(algo, curve)]
    with np.load(path) as evaluations:
        if "noise_levels" not in evaluations or len(np.unique(evaluations["noise_levels"])) < 2:
            return [(algo, curve)]
        levels, successes, steps = evaluations["noise_levels"], evaluations["successes"], evaluations["timesteps"]
        return [
            (f"{algo} at noise {level:g}", (steps, successes[:, levels == level].mean(axis=1)))
            for level in np.unique(levels)
        ]


def main(argv: list[str] | None = None) -> None:
    """Entry point."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of training.train or training.imitate")
    parser.add_argument("--out", type=Path, default=Path("figures/training_curves.png"), help="the PNG to write")
    args = parser.parse_args(argv)
    curves: dict[str, list[tuple[Any, Any]]] = {}
    for run in args.runs:
        for algo, curve in load_curves(run):
            curves.setdefault(algo, []).append(curve)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    training_curves(curves, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    run_cli(main)
