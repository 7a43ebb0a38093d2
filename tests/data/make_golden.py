"""Record reference trajectories of ``ActuatorNet-v0`` (``python tests/data/make_golden.py``).

``golden.npz`` is this script's output for the version in ``VERSION``; ``tests/test_transition.py``
replays the recorded actions and asserts the same positions, rewards and flags to round-off. A change
that moves trajectories (the integrator, the noise draws, a reward term) re-records the file in the
same commit, says why, and bumps the version. Recorded for 0.6.0: the noise is drawn in the transition
from a Philox stream per episode, whose key is one more draw from ``np_random`` at every reset (of
0.5.0's cases only ``paper/0.0/reach`` replayed unchanged: no noise and a fixed scenario; 0.5.0 was
recorded for the hold task's potential-based dwell term). Recorded for 1.0.0, the first release:
exact shaping (every shaping term discount * Phi(s') - Phi(s), Phi(s') = 0 on termination); against
0.6.0's file only the rewards changed, the actions, positions and flags replay unchanged.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import actuator_env  # noqa: F401

CASES = (
    ("paper", 1.0, "reach"), ("paper", 0.0, "reach"), ("paper-random", 1.0, "reach"), ("random", 1.0, "reach"),
    ("random", 0.0, "reach"), ("paper", 1.0, "hold"), ("random", 2.0, "hold"),
)  # fmt: skip
STEPS = 150
SEED = 7
VERSION = "1.0.0"
OUT = Path(__file__).with_name("golden.npz")


def record(scenario: str, noise: float, task: str) -> dict[str, np.ndarray]:
    """Positions, rewards and flags of ``STEPS`` steps with seeded uniform actions (resets included)."""
    env = gym.make("ActuatorNet-v0", scenario=scenario, noise=noise, task=task)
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
    """Write ``golden.npz``."""
    arrays: dict[str, np.ndarray] = {"version": np.asarray(VERSION)}
    for scenario, noise, task in CASES:
        for key, value in record(scenario, noise, task).items():
            arrays[f"{scenario}/{noise}/{task}/{key}"] = value
    np.savez_compressed(OUT, allow_pickle=False, **arrays)


if __name__ == "__main__":
    main()
