"""The environments' own rates, for comparing two builds on a host whose speed wanders.

Usage::

    python benchmarks/env_rates.py
    python benchmarks/env_rates.py --quick   # a smoke run (a few calls each: the figures mean nothing)
    # two checkouts, alternately, the medians compared (the script's own actuator_env comes first):
    for i in $(seq 8); do
        PYTHONPATH=old python benchmarks/env_rates.py; PYTHONPATH=. python benchmarks/env_rates.py
    done

Prints, on one line, env-steps/s of ``gymnasium.make_vec("ActuatorNet-v0", num_envs=N)`` at N = 1,
64 and 1024 and steps/s of the single env (``gymnasium.make``), each with pre-drawn random actions
after a warm-up (:func:`run.vector_steps_per_second`, :func:`run.steps_per_second`). No reference
is timed: a ratio between builds is only as good as the alternation, so run both many times.
"""

from __future__ import annotations

import argparse

from run import steps_per_second, vector_steps_per_second  # the sibling scripts'
from smoke import parse_args

from actuator_env.cli import HelpFormatter, run_cli

VECTOR_CALLS = {1: 3000, 64: 300, 1024: 40}  # about a second each on the 2 cores
SINGLE_STEPS = 10_000
QUICK_VECTOR_CALLS = {1: 30, 64: 3, 1024: 1}  # --quick: after the same warm-up calls
QUICK_SINGLE_STEPS = 200


def main(argv: list[str] | None = None) -> None:
    """Print the rates."""
    args = parse_args(argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter), argv)
    vector_calls, single_steps = (
        (QUICK_VECTOR_CALLS, QUICK_SINGLE_STEPS) if args.quick else (VECTOR_CALLS, SINGLE_STEPS)
    )
    rates = [f"N={n}: {vector_steps_per_second('ActuatorNet-v0', n, calls):,.0f}" for n, calls in vector_calls.items()]
    rates.append(f"single: {steps_per_second('ActuatorNet-v0', single_steps, pool=True):,.0f}")
    print(" | ".join(rates))


if __name__ == "__main__":
    run_cli(main)
