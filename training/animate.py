"""An agent's episode as an animated GIF: ``python -m training.animate``.

By default the first shipped ``ppo-set`` reach agent (trained on 8-actuator layouts) drives the
element on a 12-actuator layout it never saw: the ``random-12`` family drawn with the first
validation seed (:data:`training.rl.validation.VALIDATION_SEED`), episode seed the same, noise 1. The
frames show the field of every step's amplitudes (:func:`actuator_env.render.animation.animate_episode`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import training.networks.set_policy  # noqa: F401  (registers the "SetPolicy" name)
from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.control.rollout import rollout
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.errors import ConfigError
from actuator_env.render.animation import animate_episode
from actuator_env.scenarios.generators import PRESETS, resolve_scenario
from actuator_env.step.params import TASKS
from training.agents.policies import AGENTS_DIR, AgentEntry, load_manifest, make_policy
from training.rl.validation import VALIDATION_SEED

DEFAULT_AGENT = "ppo-set"
DRAW_EVERY = 2  # steps per frame


def agent_entry(name: str, task: str, seed: int) -> AgentEntry:
    """The manifest's agent ``name`` for ``task`` and ``seed``."""
    for entry in load_manifest(AGENTS_DIR):
        if entry.name == name and entry.runs_on(task) and entry.seed == seed:
            return entry
    raise ConfigError(f"no agent {name!r} for task {task!r} with seed {seed} in {AGENTS_DIR / 'manifest.json'}")


def main(argv: list[str] | None = None) -> None:
    """Write the GIF."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--agent", default=DEFAULT_AGENT, help="agent name in agents/manifest.json")
    parser.add_argument("--task", default="reach", choices=TASKS, help="task of the agent and the episode")
    parser.add_argument("--seed", type=int, default=0, help="training seed of the shipped agent")
    parser.add_argument("--scenario", default="random-12", choices=sorted(PRESETS), help="layout family")
    parser.add_argument("--layout", type=int, default=0, help="layout k: drawn with VALIDATION_SEED + k")
    parser.add_argument("--noise", type=float, default=1.0, help="noise level")
    parser.add_argument("--every", type=positive_int, default=DRAW_EVERY, help="steps per frame")
    parser.add_argument("--out", type=Path, default=None, help="the GIF (default figures/<agent>_<scenario>.gif)")
    args = parser.parse_args(argv)
    agent = agent_entry(args.agent, args.task, args.seed)
    seed = VALIDATION_SEED + args.layout
    scenario = resolve_scenario(args.scenario)(np.random.default_rng(seed))
    env = ActuatorNetEnv(scenario=scenario, noise=args.noise, task=args.task, observation=agent.observation)
    record = rollout(env, make_policy(agent.name, env, agent), seed=seed)  # a residual agent runs its base too
    title = (
        f"{args.agent} ({args.task}, trained on 8 actuators) on {args.scenario}: "
        f"{scenario.num_actuators} actuators, noise {args.noise:g}; {record.ending} after {record.steps} steps"
    )
    out = args.out or Path("figures") / f"{args.agent}_{args.scenario}.gif"
    out.parent.mkdir(parents=True, exist_ok=True)
    amplitudes = [info["amplitudes"] for info in record.infos]
    animate_episode(out, scenario, record.positions, amplitudes, env.params.dynamics.strength, title, args.every)
    print(f"wrote {out} ({record.ending} after {record.steps} steps)")


if __name__ == "__main__":
    run_cli(main)
