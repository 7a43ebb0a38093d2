"""Record every shipped agent's actions on fixed observations (``python tests/data/make_shipped_actions.py``).

``shipped_actions.npz`` is this script's output: for each entry of ``agents/manifest.json`` (by its
file), the deterministic actions of :func:`training.agents.policies.make_policy` over ``STEPS`` steps of
``ROWS`` seeded episodes on its task and observation, in the comparison's repulsive envs.
``tests/test_recipes.py`` replays them and asserts the same actions, bit for bit: a change to how
agents are loaded (the recipes, the manifest) must leave what they do alone. Recorded on the code of
0.x..1.0.0 before training/recipes/ existed; a newly shipped agent is added to them as it ships
(``distill-mpc``, 1.0.0+). Re-record all (``--all``) only with a change that means to alter an agent.
"""

from __future__ import annotations

import argparse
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


def main(argv: list[str] | None = None) -> None:
    """Write ``OUT``: the agents it does not hold yet, added to the recorded ones (a newly shipped
    agent); with ``--all``, every agent recorded anew."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all", action="store_true", help="re-record every agent, not only the new ones")
    args = parser.parse_args(argv)
    recorded: dict[str, Any] = {} if args.all or not OUT.exists() else dict(np.load(OUT))
    added = [agent for agent in load_manifest() if Path(agent.file).name not in recorded]
    arrays = {**recorded, **{Path(agent.file).name: record(agent) for agent in added}}
    np.savez_compressed(OUT, **arrays)
    print(f"wrote {OUT}: {len(added)} agents recorded, {len(arrays) - len(added)} kept")


if __name__ == "__main__":
    main()
