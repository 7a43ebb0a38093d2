"""Serial, threaded and adaptive builds of the transition by batch size, on idle cores and with one
core kept busy by another process (``python benchmarks/threads.py``).

Steps a vector env of N rows on the paper preset with a pool of pre-drawn actions, once with each
build forced and once with the env's own choice (:class:`actuator_env.step.builds.AdaptiveBuild`),
after a warm-up; each figure is the median of three repeats. ``PARALLEL_MIN_BATCH`` in
``actuator_env/step/builds.py`` is set from the idle columns; the busy columns run the same with a
busy-looping Python process beside them (what a second training, or a learner beside the env, does).
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator

import numba
import numpy as np

from actuator_env.cli import HelpFormatter, run_cli
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.physics import kernel
from actuator_env.step.builds import _FastCall

POOL = 16
SIZES = (16, 32, 64, 128, 256, 1024, 4096)


REPEATS = 3
STEPS = 40_000  # env-steps per timed run (divided among the N rows)
WARMUP = 50  # steps before timing: compiled code loaded, the adaptive build's first probes done


def rate(num_envs: int, build: object | None, steps: int) -> float:
    """Env-steps per second of ``num_envs`` rows with the given compiled build (``None``: the env's
    own adaptive choice), the median of :data:`REPEATS` timed runs."""
    env = ActuatorNetVectorEnv(num_envs, scenario="paper")
    if build is not None:
        env._rows._step = _FastCall(build)  # the benchmark forces one build on the env's own rows
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = [rng.uniform(-1, 1, (num_envs, 8)).astype(np.float32) for _ in range(POOL)]
    for i in range(WARMUP):
        env.step(pool[i % POOL])
    rates = []
    for _ in range(REPEATS):
        started = time.perf_counter()
        for i in range(steps):
            env.step(pool[i % POOL])
        rates.append(steps * num_envs / (time.perf_counter() - started))
    return statistics.median(rates)


@contextlib.contextmanager
def busy_core() -> Iterator[None]:
    """Another process busy-looping on one core while the block runs."""
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)  # let it take its core
        yield
    finally:
        spinner.kill()
        spinner.wait()


def table_row(n: int, steps: int) -> list[float]:
    """Serial, threaded and adaptive env-steps/s of ``n`` rows."""
    return [rate(n, kernel.transition_serial, steps), rate(n, kernel.transition_parallel, steps), rate(n, None, steps)]


def main(argv: list[str] | None = None) -> None:
    """Print the table, a row per batch size as it is measured."""
    argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter).parse_args(argv)
    print(f"numba {numba.__version__}, {numba.get_num_threads()} threads; env-steps/s, medians of {REPEATS}")
    print("| N | serial | threaded | adaptive | one core busy: serial | threaded | adaptive | busy / idle, adaptive |")
    print("|---|---|---|---|---|---|---|---|", flush=True)
    for n in SIZES:
        steps = max(STEPS // n, 20)
        idle = table_row(n, steps)
        with busy_core():
            busy = table_row(n, steps)
        cells = " | ".join(f"{v:,.0f}" for v in idle + busy)
        print(f"| {n} | {cells} | {busy[2] / idle[2]:.2f} |", flush=True)
    print(f"threading layer: {numba.threading_layer()}")


if __name__ == "__main__":
    run_cli(main)
