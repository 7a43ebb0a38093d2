"""Serial, threaded and adaptive builds of the transition by batch size, on idle cores and with one
core kept busy by another process (``python benchmarks/threads.py``).

Steps a vector env of N rows on the paper preset with a pool of pre-drawn actions, once with each
build forced and once with the env's own choice (:class:`actuator_env.step.builds.AdaptiveBuild`),
after a warm-up; each figure is the median of three repeats (``--repeats``). ``PARALLEL_MIN_BATCH``
in ``actuator_env/step/builds.py`` is set from the idle columns; the busy columns run the same with a
busy-looping Python process beside them (what a second training, or a learner beside the env, does).
``--quick``: a smoke run of two sizes, one short repeat each (the busy process is still started).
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
from smoke import parse_args  # the sibling module's (benchmarks/ is the script's own sys.path entry)

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.physics import kernel
from actuator_env.step.builds import _FastCall

POOL = 16
SIZES = (16, 32, 64, 128, 256, 1024, 4096)


REPEATS = 3
STEPS = 40_000  # env-steps per timed run (divided among the N rows)
WARMUP = 50  # steps before timing: compiled code loaded, the adaptive build's first probes done
QUICK = {"sizes": [16, 256], "steps": 1_000, "repeats": 1}


def rate(num_envs: int, build: object | None, steps: int, repeats: int = REPEATS) -> float:
    """Env-steps per second of ``num_envs`` rows with the given compiled build (``None``: the env's
    own adaptive choice), the median of ``repeats`` timed runs of ``steps`` calls."""
    env = ActuatorNetVectorEnv(num_envs, scenario="paper")
    if build is not None:
        env._rows._step = _FastCall(build)  # the benchmark forces one build on the env's own rows
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = [rng.uniform(-1, 1, (num_envs, 8)).astype(np.float32) for _ in range(POOL)]
    for i in range(WARMUP):
        env.step(pool[i % POOL])
    rates = []
    for _ in range(repeats):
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


def table_row(n: int, steps: int, repeats: int = REPEATS) -> list[float]:
    """Serial, threaded and adaptive env-steps/s of ``n`` rows."""
    return [rate(n, build, steps, repeats) for build in (kernel.transition_serial, kernel.transition_parallel, None)]


def main(argv: list[str] | None = None) -> None:
    """Print the table, a row per batch size as it is measured."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--sizes", type=positive_int, nargs="+", default=list(SIZES), help="batch sizes N")
    parser.add_argument("--steps", type=positive_int, default=STEPS, help="env-steps per timed run (over the N rows)")
    parser.add_argument("--repeats", type=positive_int, default=REPEATS, help="timed runs per figure (median)")
    args = parse_args(parser, argv, **QUICK)
    print(f"numba {numba.__version__}, {numba.get_num_threads()} threads; env-steps/s, medians of {args.repeats}")
    print("| N | serial | threaded | adaptive | one core busy: serial | threaded | adaptive | busy / idle, adaptive |")
    print("|---|---|---|---|---|---|---|---|", flush=True)
    for n in args.sizes:
        steps = max(args.steps // n, 20)
        idle = table_row(n, steps, args.repeats)
        with busy_core():
            busy = table_row(n, steps, args.repeats)
        cells = " | ".join(f"{v:,.0f}" for v in idle + busy)
        print(f"| {n} | {cells} | {busy[2] / idle[2]:.2f} |", flush=True)
    print(f"threading layer: {numba.threading_layer()}")


if __name__ == "__main__":
    run_cli(main)
