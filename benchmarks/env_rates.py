"""The environments' own rates, for comparing two builds on a host whose speed wanders.

Usage::

    python benchmarks/env_rates.py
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

from run import steps_per_second, vector_steps_per_second  # the sibling script's

from actuator_env.cli import HelpFormatter, run_cli

VECTOR_CALLS = {1: 3000, 64: 300, 1024: 40}  # about a second each on the 2 cores
SINGLE_STEPS = 10_000


def main(argv: list[str] | None = None) -> None:
    """Print the rates."""
    argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter).parse_args(argv)
    rates = [f"N={n}: {vector_steps_per_second('ActuatorNet-v0', n, calls):,.0f}" for n, calls in VECTOR_CALLS.items()]
    rates.append(f"single: {steps_per_second('ActuatorNet-v0', SINGLE_STEPS, pool=True):,.0f}")
    print(" | ".join(rates))


if __name__ == "__main__":
    run_cli(main)
