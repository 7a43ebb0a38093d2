"""Tuning runs of ``mpc`` settings against PCS on the development split (never the test split).

Usage::

    python -m training.comparison.variants --task hold --noise 2 --cases 6 \\
        --variant shield '{"shield_draws": 8}' --variant none '{"shield_draws": 0}'

Each ``--variant NAME JSON`` is an :class:`~baselines.mpc.MPCSettings` (the JSON's keys are its
fields); every variant and PCS run on the same ``--cases`` dev cases per family, one family per
batch on ``--jobs`` processes. Prints, per variant, the success over all cases, the difference to
PCS with the cases it does better and worse on, and the success per family. The dev split's cases
are the suite's (:func:`~training.comparison.suite.build_suite`); the test split is not offered.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.config import build_params
from actuator_env.errors import ConfigError
from actuator_env.step.params import TASKS
from baselines.mpc import MPCPolicy, MPCSettings
from baselines.pcs import PCSPolicy
from training.comparison.evaluation import run_cases
from training.comparison.suite import FAMILIES, build_suite


def _run(job: tuple[str, dict[str, Any], str, float, int, str]) -> tuple[str, str, list[bool]]:
    """One variant on one family's dev cases: ``(variant, family, successes)``."""
    name, settings, task, noise, cases, family = job
    suite = build_suite(cases, tasks=[task], families=[family], split="dev")  # type: ignore[list-item]
    chosen = build_params(MPCSettings, settings, f"--variant {name}")
    factory = (lambda env: PCSPolicy()) if name == "pcs" else (lambda env: MPCPolicy(settings=chosen))
    return name, family, [episode.success for episode in run_cases(name, factory, suite, noise)]


def variants(task: str, noise: float, cases: int, chosen: dict[str, dict[str, Any]], jobs: int) -> list[str]:
    """The report's lines: PCS, then each variant of ``chosen`` (name -> MPCSettings fields)."""
    for name, settings in chosen.items():
        build_params(MPCSettings, settings, f"--variant {name}")  # every variant checked before any episode
        if name == "pcs":
            raise ConfigError("--variant: 'pcs' is the reference's name; choose another")
    work = [(name, settings, task, noise, cases, family) for name, settings in {"pcs": {}, **chosen}.items()
            for family in FAMILIES]  # fmt: skip
    results: dict[str, dict[str, list[bool]]] = {}
    with ProcessPoolExecutor(jobs) as pool:
        for name, family, successes in pool.map(_run, work):
            results.setdefault(name, {})[family] = successes
    reference = np.concatenate([np.array(results["pcs"][f], dtype=float) for f in FAMILIES])
    lines = []
    for name, by_family in results.items():
        mine = np.concatenate([np.array(by_family[f], dtype=float) for f in FAMILIES])
        families = " ".join(f"{f} {np.mean(by_family[f]):.0%}" for f in FAMILIES)
        lines.append(
            f"{name}: {mine.mean():.1%} over {mine.size} cases, {100 * np.mean(mine - reference):+.1f} points "
            f"(better on {int(np.sum(mine > reference))}, worse on {int(np.sum(mine < reference))}); {families}"
        )
    return lines


def _variant(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise argparse.ArgumentTypeError(f"not JSON: {text!r} ({error.msg})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"a JSON object of MPCSettings fields, got {text!r}")
    return value


def main(argv: list[str] | None = None) -> list[str]:
    """Run the variants and print their lines."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--task", choices=TASKS, default="hold", help="task")
    parser.add_argument("--noise", type=float, default=2.0, help="noise level (>= 0)")
    parser.add_argument("--cases", type=positive_int, default=6, help="dev cases per family")
    parser.add_argument("--variant", nargs=2, action="append", default=[], metavar=("NAME", "JSON"),
                        help="a named MPCSettings variant (repeatable)")  # fmt: skip
    parser.add_argument("--jobs", type=positive_int, default=2, help="processes")
    args = parser.parse_args(argv)
    if not args.noise >= 0.0:
        parser.error(f"--noise must be >= 0, got {args.noise}")
    if not args.variant:
        parser.error("--variant NAME JSON: at least one")
    try:
        chosen = {name: _variant(text) for name, text in args.variant}
    except argparse.ArgumentTypeError as error:
        parser.error(f"--variant: {error}")
    lines = variants(args.task, args.noise, args.cases, chosen, args.jobs)
    print("\n".join(lines))
    return lines


if __name__ == "__main__":
    run_cli(main)
