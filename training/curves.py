"""Plot the training curves of run folders: ``python -m training.curves runs/ppo_s0 runs/sac_s0 ...``.

Each run's ``evaluations.npz`` (written by ``training.train``'s periodic evaluation) gives the success
rate against training steps; runs are grouped by the algorithm in their ``args.json``. An imitation
run (``training.imitate``) gives its validation success against the environment steps it has taken
(the labelled DAgger steps, then PPO's), grouped as ``dagger (<task>)``.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.errors import ConfigError
from training.curve_plots import training_curves


def override_words(overrides: dict[str, Any]) -> list[str]:
    """A run's ``--override`` values as group-label words (``log-std -1.6``), by name: runs that
    differ by one override are told apart."""
    return [
        f"{'log-std' if name == 'log_std_init' else name.replace('_', ' ')} {value}"
        for name, value in sorted(overrides.items())
    ]


def load_curve(run: Path) -> tuple[str, tuple[Any, Any]]:
    """The algorithm of ``run`` and its ``(timesteps, success_rate)`` evaluation curve."""
    if not (run / "args.json").exists():
        raise ConfigError(f"{str(run)!r} is not a run folder (no args.json)")
    args = json.loads((run / "args.json").read_text(encoding="utf-8"))
    if "teacher" in args:
        with (run / "progress.csv").open(encoding="utf-8") as f:
            rows = [r for r in csv.DictReader(f) if r["phase"] in ("dagger", "ppo")]
        labelled = [int(r["samples"]) for r in rows if r["phase"] == "dagger"] or [0]
        steps = [int(r["samples"]) if r["phase"] == "dagger" else labelled[-1] + int(r["step"]) for r in rows]
        return f"dagger ({args['task']})", (np.array(steps), np.array([float(r["validation_success"]) for r in rows]))
    algo = str(args["algo"])
    observation = args.get("observation", "vector")
    if observation != "vector":
        algo = f"{algo} ({args.get('task', 'reach')}, {observation}, {args['scenario']})"
    if args.get("init"):  # a fine-tuning run: its start and its remedies name the group
        start = Path(args["init"]).stem.split("_")[0]
        remedies = [f"critic warm-up {args['critic_warmup']:,}"] if args.get("critic_warmup") else []
        remedies += [f"KL anchor {args['anchor_weight']:g}"] if args.get("anchor_weight") else []
        remedies += ["log amplitude"] if args.get("amplitude_mode", "repulsive") == "log" else []
        remedies += override_words(args.get("overrides", {}))
        algo = f"{algo} from {start}" + (f", {', '.join(remedies)}" if remedies else "")
    if args.get("residual_base"):  # a residual run: its base and its exploration name the group
        algo += f", residual on {args['residual_base']} (scale {args['residual_scale']:g})"
        algo += "".join(f", {word}" for word in override_words(args.get("overrides", {})))
    if not (run / "evaluations.npz").exists():
        raise ConfigError(
            f"run {str(run)!r} has no evaluation yet: evaluations.npz is written at the first one, "
            f"after --eval-freq {args.get('eval_freq')} steps"
        )
    evaluations = np.load(run / "evaluations.npz")
    return algo, (evaluations["timesteps"], np.mean(evaluations["successes"], axis=1))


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
    training_curves(curves, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    run_cli(main)
