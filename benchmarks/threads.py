"""Serial and threaded builds of the transition by batch size (``python benchmarks/threads.py``).

Steps a vector env of N rows on the paper preset with a pool of pre-drawn actions, once with each
build forced, and prints env-steps/s and their ratio; ``PARALLEL_MIN_BATCH`` in
``actuator_env/transition.py`` is set from this table.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.physics import kernel
from actuator_env.transition import _FastCall

POOL = 16
SIZES = (16, 32, 64, 128, 256, 1024, 4096)


def rate(num_envs: int, build: object, steps: int) -> float:
    """Env-steps per second of ``num_envs`` rows with the given compiled build."""
    env = ActuatorNetVectorEnv(num_envs, scenario="paper")
    env._rows._step = _FastCall(build)  # the benchmark forces one build on the env's own rows
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = [rng.uniform(-1, 1, (num_envs, 8)).astype(np.float32) for _ in range(POOL)]
    env.step(pool[0])
    started = time.perf_counter()
    for i in range(steps):
        env.step(pool[i % POOL])
    return steps * num_envs / (time.perf_counter() - started)


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter).parse_args(argv)
    rows = []
    for n in SIZES:
        steps = max(200_000 // n, 20)
        rows.append((n, rate(n, kernel.transition_serial, steps), rate(n, kernel.transition_parallel, steps)))
    print(f"numba {numba.__version__}, {numba.get_num_threads()} threads")
    print("| N | serial env-steps/s | threaded env-steps/s | threaded / serial |\n|---|---|---|---|")
    for n, serial, threaded in rows:
        print(f"| {n} | {serial:,.0f} | {threaded:,.0f} | {threaded / serial:.2f} |")


if __name__ == "__main__":
    run_cli(main)
