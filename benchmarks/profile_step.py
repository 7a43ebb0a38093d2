"""Where a step's time goes: the compiled transition (noise included), the resets, and the bookkeeping.

Usage::

    python benchmarks/profile_step.py

Single env (``gymnasium.make("ActuatorNet-v1")``, paper preset, default noise): microseconds to
sample a random action, for a whole step (resets included) with pre-drawn actions, inside the
compiled transition (which draws the noise) and in starting episodes (drawing a scenario and a noise
key, preparing the layout). Vector env at N = 1024: the same split per step, with
env-steps per second and the mean field evaluations per env step. The profiler wraps the env's own
``Rows`` (a look inside, not an interface).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.cli import HelpFormatter, run_cli

STEPS = 20_000  # single-env steps timed
VECTOR_ENVS = 1024
VECTOR_STEPS = 100
WARMUP = 200


def _timed(function: Callable[..., Any], spent: list[float]) -> Callable[..., Any]:
    """``function`` with its time added to ``spent[0]``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        result = function(*args, **kwargs)
        spent[0] += time.perf_counter() - started
        return result

    return wrapper


def _instrument(rows: Any) -> tuple[list[float], list[float]]:
    kernel, resets = [0.0], [0.0]
    rows._step = _timed(rows._step, kernel)
    rows.start = _timed(rows.start, resets)
    return kernel, resets


def single() -> None:
    """Print the single-env split."""
    env = gym.make("ActuatorNet-v1")
    env.reset(seed=0)
    env.action_space.seed(0)
    started = time.perf_counter()
    actions = [env.action_space.sample() for _ in range(STEPS + WARMUP)]
    sample = (time.perf_counter() - started) / len(actions)
    kernel, noise = _instrument(env.unwrapped._rows)  # type: ignore[attr-defined]
    for k, action in enumerate(actions):
        if k == WARMUP:
            kernel[0] = noise[0] = 0.0
            started = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    total = (time.perf_counter() - started) / STEPS
    print(f"single env: sample {sample * 1e6:.1f} us, step {total * 1e6:.1f} us, of which transition "
          f"{kernel[0] / STEPS * 1e6:.1f} us and resets {noise[0] / STEPS * 1e6:.1f} us")  # fmt: skip


def vector() -> None:
    """Print the vector-env split."""
    env = gym.make_vec("ActuatorNet-v1", num_envs=VECTOR_ENVS, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(VECTOR_STEPS + 1)]
    env.step(actions[0])
    kernel, noise = _instrument(env.unwrapped._rows)  # type: ignore[attr-defined]
    evaluations = []
    started = time.perf_counter()
    for action in actions[1:]:
        evaluations.append(float(np.mean(env.step(action)[4]["field_evaluations"])))
    total = (time.perf_counter() - started) / VECTOR_STEPS
    print(f"vector env, N = {VECTOR_ENVS}: step {total * 1e3:.2f} ms ({VECTOR_ENVS / total:,.0f} env-steps/s), "
          f"transition {kernel[0] / VECTOR_STEPS / total:.0%}, resets {noise[0] / VECTOR_STEPS / total:.0%}, "
          f"field evaluations per env step {np.mean(evaluations):.2f}")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    """Print both splits."""
    argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter).parse_args(argv)
    single()
    vector()


if __name__ == "__main__":
    run_cli(main)
