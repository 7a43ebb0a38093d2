"""Plot the training curves of run folders: ``python -m training.curves runs/ppo_s0 runs/sac_s0 ...``.

Each run's ``evaluations.npz`` (written by ``training.train``'s periodic evaluation) gives the success
rate against training steps; runs are grouped by the algorithm in their ``args.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.cli import HelpFormatter
from training.plots import training_curves


def load_curve(run: Path) -> tuple[str, tuple[Any, Any]]:
    """The algorithm of ``run`` and its ``(timesteps, success_rate)`` evaluation curve."""
    algo = str(json.loads((run / "args.json").read_text(encoding="utf-8"))["algo"])
    evaluations = np.load(run / "evaluations.npz")
    return algo, (evaluations["timesteps"], np.mean(evaluations["successes"], axis=1))


def main(argv: list[str] | None = None) -> None:
    """Entry point."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("figures/training_curves.png"))
    args = parser.parse_args(argv)
    curves: dict[str, list[tuple[Any, Any]]] = {}
    for run in args.runs:
        algo, curve = load_curve(run)
        curves.setdefault(algo, []).append(curve)
    training_curves(curves, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
