"""Where a step's time goes: the compiled transition (noise included), the resets, and the bookkeeping.

Usage::

    python benchmarks/profile_step.py
    python benchmarks/profile_step.py --quick   # a smoke run: tiny loops (the row parts still compile: a few seconds)

Single env (``gymnasium.make("ActuatorNet-v0")``, paper preset, default noise): microseconds to
sample a random action, for a whole step (resets included) with pre-drawn actions, inside the
compiled transition (which draws the noise) and in starting episodes (drawing a scenario and a noise
key, preparing the layout). Vector env at N = 1024: the same split per step, with
env-steps per second and the mean field evaluations per env step. Then the compiled row itself, one
thread: nanoseconds per row of the whole transition and of its parts run alone over the same rows
(the integrator with the step's own amplitudes and noise draw, the shortest-path query, the
observation, and the noise draw alone; the rest is the action map, the rules and the reward terms),
medians of ``--repeats``. The profiler wraps the env's own
``Rows`` (a look inside, not an interface).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from smoke import parse_args  # the sibling module's (benchmarks/ is the script's own sys.path entry)

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.physics import kernel

STEPS = 20_000  # single-env steps timed
VECTOR_ENVS = 1024
VECTOR_STEPS = 100
WARMUP = 200
REPEATS = 7  # timed passes over the rows per part
PASSES = 20  # transitions of all rows per timed pass
QUICK = {"steps": 300, "vector_steps": 3, "repeats": 3, "passes": 1}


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


def single(steps: int) -> None:
    """Print the single-env split over ``steps`` timed steps."""
    env = gym.make("ActuatorNet-v0")
    env.reset(seed=0)
    env.action_space.seed(0)
    started = time.perf_counter()
    actions = [env.action_space.sample() for _ in range(steps + WARMUP)]
    sample = (time.perf_counter() - started) / len(actions)
    kernel, noise = _instrument(env.unwrapped._rows)  # type: ignore[attr-defined]
    for k, action in enumerate(actions):
        if k == WARMUP:
            kernel[0] = noise[0] = 0.0
            started = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    total = (time.perf_counter() - started) / steps
    print(f"single env: sample {sample * 1e6:.1f} us, step {total * 1e6:.1f} us, of which transition "
          f"{kernel[0] / steps * 1e6:.1f} us and resets {noise[0] / steps * 1e6:.1f} us")  # fmt: skip


def vector(steps: int) -> None:
    """Print the vector-env split over ``steps`` timed calls."""
    env = gym.make_vec("ActuatorNet-v0", num_envs=VECTOR_ENVS, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps + 1)]
    env.step(actions[0])
    kernel, noise = _instrument(env.unwrapped._rows)  # type: ignore[attr-defined]
    evaluations = []
    started = time.perf_counter()
    for action in actions[1:]:
        evaluations.append(float(np.mean(env.step(action)[4]["field_evaluations"])))
    total = (time.perf_counter() - started) / steps
    print(f"vector env, N = {VECTOR_ENVS}: step {total * 1e3:.2f} ms ({VECTOR_ENVS / total:,.0f} env-steps/s), "
          f"transition {kernel[0] / steps / total:.0%}, resets {noise[0] / steps / total:.0%}, "
          f"field evaluations per env step {np.mean(evaluations):.2f}")  # fmt: skip


@numba.njit(cache=False)
def _noise_only(noise: Any, passes: int) -> float:
    total = 0.0
    for _ in range(passes):
        for b in range(noise.key.shape[0]):
            z0, z1, z2 = kernel.standard_normals(noise.key[b, 0], noise.key[b, 1], noise.counter[b])
            total += z0 + z1 + z2
    return total


@numba.njit(cache=False)
def _integrate_only(dyn: Any, layouts: Any, state: Any, amplitudes: Any, noise: Any, passes: int) -> float:
    total = 0.0
    for _ in range(passes):
        for b in range(state.positions.shape[0]):
            z0, z1, z2 = kernel.standard_normals(noise.key[b, 0], noise.key[b, 1], noise.counter[b])
            x, y, _, _, _, _, _ = kernel.integrate_row(
                state.positions[b, 0], state.positions[b, 1], layouts.actuators[b], amplitudes[b],
                layouts.bounds[b], layouts.edge_start[b], layouts.edge_end[b], layouts.edge_mask[b],
                noise.scale[b, 0] * z0, noise.scale[b, 1] * z1, noise.scale[b, 1] * z2, dyn,
            )  # fmt: skip
            total += x + y
    return total


@numba.njit(cache=False)
def _path_only(layouts: Any, state: Any, out: Any, passes: int) -> float:
    total = 0.0
    for _ in range(passes):
        for b in range(state.positions.shape[0]):
            total += kernel.locate_row(b, state.positions[b, 0], state.positions[b, 1], layouts, out)
    return total


@numba.njit(cache=False)
def _observe_only(dyn: Any, rules: Any, layouts: Any, out: Any, passes: int) -> None:
    for _ in range(passes):
        for b in range(out.positions.shape[0]):
            kernel.observe_row(
                b, dyn, rules, layouts, out.positions, out.distance, out.waypoints, out.elapsed, out.observations
            )


@numba.njit(cache=False)
def _transition(
    dyn: Any, rules: Any, layouts: Any, state: Any, actions: Any, noise: Any, out: Any, passes: int
) -> None:
    for _ in range(passes):
        for b in range(state.positions.shape[0]):
            kernel.transition_row(b, dyn, rules, layouts, state, actions, noise, out)


def row_parts(repeats: int, passes: int) -> None:
    """Print the compiled row's split (one thread, the vector env's rows after some random steps): the
    median of ``repeats`` timed runs of ``passes`` transitions of all rows per part."""
    env = gym.make_vec("ActuatorNet-v0", num_envs=VECTOR_ENVS, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(10):
        env.step(env.action_space.sample())
    rows = env.unwrapped._rows  # type: ignore[attr-defined]
    dyn, rules, layouts, state, stream = rows.dynamics, rows.rules, rows.arrays.layouts(), rows.state, rows.noise.stream
    out = rows._spare
    actions = np.ascontiguousarray(env.action_space.sample(), dtype=np.float64)
    counter = stream.counter.copy()
    parts: dict[str, Callable[[], Any]] = {
        "transition": lambda: _transition(dyn, rules, layouts, state, actions, stream, out, passes),
        "integrator": lambda: _integrate_only(dyn, layouts, state, out.amplitudes, stream, passes),
        "path query": lambda: _path_only(layouts, out, rows._spare, passes),
        "observation": lambda: _observe_only(dyn, rules, layouts, out, passes),
        "noise draw": lambda: _noise_only(stream, passes),  # a part of the integrator's figure
    }
    nanoseconds = {}
    for name, part in parts.items():
        part()  # compile
        times = []
        for _ in range(repeats):
            stream.counter[:] = counter
            started = time.perf_counter()
            part()
            times.append((time.perf_counter() - started) / (passes * VECTOR_ENVS) * 1e9)
        nanoseconds[name] = (float(np.median(times)), min(times), max(times))
    whole = nanoseconds["transition"][0]
    rest = whole - sum(nanoseconds[name][0] for name in ("integrator", "path query", "observation"))
    print(f"compiled row, one thread, N = {VECTOR_ENVS}: ns per row, median of {repeats} (min-max), share")
    for name, (median, low, high) in nanoseconds.items():
        print(f"  {name:12s} {median:7.0f} ({low:.0f}-{high:.0f})  {median / whole:4.0%}")
    print(f"  {'the rest':12s} {rest:7.0f}  {rest / whole:4.0%}  (action map, rules, reward terms)")
    print("  (the integrator's figure includes the noise draw)")


def main(argv: list[str] | None = None) -> None:
    """Print the splits."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--steps", type=positive_int, default=STEPS, help="single-env steps timed")
    parser.add_argument("--vector-steps", type=positive_int, default=VECTOR_STEPS, help="vector-env calls timed")
    parser.add_argument("--repeats", type=positive_int, default=REPEATS, help="timed passes per row part (median)")
    parser.add_argument("--passes", type=positive_int, default=PASSES, help="transitions of all rows per timed pass")
    args = parse_args(parser, argv, **QUICK)
    single(args.steps)
    vector(args.vector_steps)
    row_parts(args.repeats, args.passes)


if __name__ == "__main__":
    run_cli(main)
