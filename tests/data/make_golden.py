"""Record reference trajectories of ``ActuatorNet-v0`` (``python tests/data/make_golden.py``).

The file ``golden_v0.npz`` was written by this script with the explicit-Euler integrator of
version 0.1.0, before the core was redesigned; ``tests/test_golden.py`` compares today's
trajectories with it (see that module for the tolerance and why).
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import actuator_env  # noqa: F401

CASES = (("paper", 1.0), ("paper", 0.0), ("paper-random", 1.0), ("random", 1.0), ("random", 0.0))
STEPS = 150
SEED = 7
OUT = Path(__file__).with_name("golden_v0.npz")


def record(scenario: str, noise: float) -> dict[str, np.ndarray]:
    """Positions, rewards and flags of ``STEPS`` steps with seeded uniform actions (resets included)."""
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=noise)
    rng = np.random.default_rng(SEED)
    env.reset(seed=SEED)
    n = env.action_space.shape[0]  # type: ignore[index]
    rows: dict[str, list[object]] = {
        k: [] for k in ("action", "position", "reward", "terminated", "truncated", "success")
    }
    for _ in range(STEPS):
        action = rng.uniform(-1, 1, size=n).astype(np.float32)
        _, reward, terminated, truncated, info = env.step(action)
        rows["action"].append(action)
        rows["position"].append(env.unwrapped.position)  # type: ignore[attr-defined]
        rows["reward"].append(reward)
        rows["terminated"].append(terminated)
        rows["truncated"].append(truncated)
        rows["success"].append(info["is_success"])
        if terminated or truncated:
            env.reset()
    return {key: np.asarray(value) for key, value in rows.items()}


def main() -> None:
    """Write ``golden_v0.npz``."""
    arrays = {}
    for scenario, noise in CASES:
        for key, value in record(scenario, noise).items():
            arrays[f"{scenario}/{noise}/{key}"] = value
    np.savez_compressed(OUT, allow_pickle=False, **arrays)


if __name__ == "__main__":
    main()
