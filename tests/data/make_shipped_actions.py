"""Record every shipped agent's actions on fixed observations (``python tests/data/make_shipped_actions.py``).

``shipped_actions.npz`` is this script's output: for each entry of ``agents/manifest.json`` (by its
file), the deterministic actions of :func:`training.agents.policies.make_policy` over ``STEPS`` steps of
``ROWS`` seeded episodes on its task and observation, in the comparison's repulsive envs.
``tests/test_recipes.py`` replays them and asserts the same actions, bit for bit: a change to how
agents are loaded (the recipes, the manifest) must leave what they do alone. Recorded on the code of
0.x..1.0.0 before training/recipes/ existed; re-record only with a change that means to alter an agent.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from actuator_env.envs.vector import ActuatorNetVectorEnv
from training.agents.policies import AgentEntry, load_manifest, make_policy

ROWS = 2
STEPS = 6
SEED = 21
OUT = Path(__file__).with_name("shipped_actions.npz")


def record(agent: AgentEntry) -> np.ndarray:
    """``agent``'s actions ``(STEPS, ROWS, n)`` from seeded resets, each step the env stepped by them."""
    scenario = "paper-random" if agent.observation == "vector" else "random"
    env = ActuatorNetVectorEnv(ROWS, scenario=scenario, task=agent.task or "reach", observation=agent.observation)
    policy = make_policy(agent.name, env, agent)
    observation, _ = env.reset(seed=[SEED + i for i in range(ROWS)])
    actions = []
    for _ in range(STEPS):
        action = np.asarray(policy.act(observation, env.policy_view()), dtype=np.float32)
        actions.append(action)
        observation, *_ = env.step(action)
    env.close()
    return np.stack(actions)


def main() -> None:
    """Write ``OUT``."""
    arrays: dict[str, Any] = {Path(agent.file).name: record(agent) for agent in load_manifest()}
    np.savez_compressed(OUT, **arrays)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
