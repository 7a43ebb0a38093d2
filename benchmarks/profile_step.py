"""Where a step's time goes: the compiled step kernel against the bookkeeping around it.

Usage::

    python benchmarks/profile_step.py

Single env (``gymnasium.make("ActuatorNet-v0")``, paper preset, default noise): microseconds to
sample a random action, for a whole step (resets included) with pre-drawn actions, and inside
:func:`actuator_env.scenarios.batch.env_step`. Vector env at N = 1024: milliseconds per step with pre-drawn
actions, the share spent in the step kernel, env-steps per second and the mean substep count.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import actuator_env.envs.single
import actuator_env.envs.vector

STEPS = 20_000  # single-env steps timed
VECTOR_ENVS = 1024
VECTOR_STEPS = 100
WARMUP = 200


def timed(module: Any, spent: list[float]) -> Callable[..., Any]:
    """Replace ``module.env_step`` with a wrapper adding its time to ``spent[0]``; returns the original."""
    original = module.env_step

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        result = original(*args, **kwargs)
        spent[0] += time.perf_counter() - started
        return result

    module.env_step = wrapper
    return original  # type: ignore[no-any-return]


def single() -> None:
    """Print the single-env split."""
    env = gym.make("ActuatorNet-v0")
    env.reset(seed=0)
    env.action_space.seed(0)
    started = time.perf_counter()
    actions = [env.action_space.sample() for _ in range(STEPS + WARMUP)]
    sample = (time.perf_counter() - started) / len(actions)
    spent = [0.0]
    original = timed(actuator_env.envs.single, spent)
    for k, action in enumerate(actions):
        if k == WARMUP:
            spent[0], started = 0.0, time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    total = (time.perf_counter() - started) / STEPS
    setattr(actuator_env.envs.single, "env_step", original)  # noqa: B010
    print(f"single env: sample {sample * 1e6:.1f} us, step {total * 1e6:.1f} us, "
          f"of which step kernel {spent[0] / STEPS * 1e6:.1f} us")  # fmt: skip


def vector() -> None:
    """Print the vector-env split."""
    env = gym.make_vec("ActuatorNet-v0", num_envs=VECTOR_ENVS, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(VECTOR_STEPS + 1)]
    env.step(actions[0])
    spent = [0.0]
    original = timed(actuator_env.envs.vector, spent)
    substeps = []
    started = time.perf_counter()
    for action in actions[1:]:
        substeps.append(float(np.mean(env.step(action)[4]["substeps"])))
    total = (time.perf_counter() - started) / VECTOR_STEPS
    setattr(actuator_env.envs.vector, "env_step", original)  # noqa: B010
    print(f"vector env, N = {VECTOR_ENVS}: step {total * 1e3:.2f} ms ({VECTOR_ENVS / total:,.0f} env-steps/s), "
          f"step kernel {spent[0] / VECTOR_STEPS / total:.0%}, mean substeps {np.mean(substeps):.1f}")  # fmt: skip


if __name__ == "__main__":
    single()
    vector()
