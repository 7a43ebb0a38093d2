"""Minari datasets of the scripted teachers' episodes, for offline RL and imitation on the same data.

Usage::

    python -m training.datasets                 # PCS and greedy-levels, both tasks, vector and set observations
    python -m training.datasets --quick         # 4 episodes of each (a smoke test)
    python -c "import minari; print(minari.load_dataset('actuatornet/random/pcs-reach-v0'))"

Each dataset is one teacher on one task with one observation kind, on random layouts of a family
(``random``: 8 actuators, one obstacle; hold: holdable goals, as the benchmark suite draws them) at
one noise level; ids read ``actuatornet/<family>/<teacher>-<task>[-set]-v0`` (the set observation
adds ``-set``). Episode ``k`` is reset with seed ``--seed + k`` (Minari records it), so replaying an
episode's actions in ``dataset.recover_environment()`` reset with that seed reproduces its
observations exactly. Datasets are written under Minari's folder (``MINARI_DATASETS_PATH``, default
``~/.minari/datasets``); an existing one is replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from typing import Any

import gymnasium as gym

import actuator_env  # noqa: F401  (registers the environments)
from actuator_env.cli import HelpFormatter, positive_int, progress, run_cli
from actuator_env.control.rollout import rollout
from actuator_env.errors import ConfigError
from actuator_env.scenarios.generators import FAMILY_NAMES
from actuator_env.step.observation import ObservationKind
from actuator_env.step.params import TASK_SPECS, TASKS, TaskKind
from baselines.registry import scripted_names
from training.agents.scripted import SCRIPTED_TEACHERS, scripted_policy

# The scripted teachers whose datasets are written by default (ScriptedSpec.dataset: pcs, greedy-levels);
# any of SCRIPTED_TEACHERS (imitation's scripted teachers, the same table) can be asked for.
DATASET_TEACHERS = scripted_names(dataset=True)
OBSERVATIONS: tuple[ObservationKind, ...] = ("vector", "set")
DATASET_SEED = 5_000_000  # episode seeds: apart from training, validation (3,000,000+) and the suite's splits
EPISODES = 200
QUICK_EPISODES = 4
NAMESPACE = "actuatornet"


def dataset_id(family: str, teacher: str, task: str, observation: str) -> str:
    """The Minari id of one dataset: ``actuatornet/<family>/<teacher>-<task>[-set]-v0``."""
    suffix = "" if observation == "vector" else f"-{observation}"
    return f"{NAMESPACE}/{family}/{teacher}-{task}{suffix}-v0"


def collect(
    family: str, teacher: str, task: TaskKind, observation: ObservationKind, episodes: int, seed: int, noise: float
) -> Any:
    """Run ``teacher`` for ``episodes`` episodes (reset seeds ``seed + k``) and write its dataset;
    returns the :class:`minari.MinariDataset`."""
    import minari  # only this command needs the datasets extra
    from minari.data_collector.episode_buffer import EpisodeBuffer

    env = gym.make(TASK_SPECS[task].env_id, scenario=family, noise=noise, observation=observation)
    policy = scripted_policy(teacher)
    buffers, successes = [], 0
    name = dataset_id(family, teacher, task, observation)
    for k in progress(range(episodes), episodes, name):
        record = rollout(env, policy, seed=seed + k, keep_observations=True)
        successes += record.success
        last = record.steps - 1
        ended = [t == last for t in range(record.steps)]  # only the last step ends the episode
        buffers.append(
            EpisodeBuffer(
                id=k, seed=seed + k, observations=list(record.observations or ()), actions=list(record.actions),
                rewards=record.rewards.tolist(), terminations=[record.terminated and e for e in ended],
                truncations=[record.truncated and e for e in ended],
            )
        )  # fmt: skip
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="`author_email` is set to None")  # none to give
        warnings.filterwarnings("ignore", message="`code_permalink` is set to None")  # the version is in the id
        dataset = minari.create_dataset_from_buffers(
            dataset_id=name,
            buffer=buffers,
            env=env.spec,
            eval_env=env.spec,
            algorithm_name=teacher,
            author="ActuatorNet (training.datasets)",
            description=(
                f"{teacher} on the {task} task, {family} layouts at noise {noise}, {observation} observation; "
                f"{episodes} episodes, reset seeds {seed}..{seed + episodes - 1}; {successes} successes"
            ),
        )
    env.close()
    return dataset


def main(argv: Sequence[str] | None = None) -> list[str]:
    """Write the datasets; returns their ids."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--family", choices=FAMILY_NAMES, default="random", help="scenario family of the layouts")
    parser.add_argument(
        "--teachers", nargs="+", choices=SCRIPTED_TEACHERS, default=list(DATASET_TEACHERS), help="scripted teachers"
    )
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS), help="tasks")
    parser.add_argument("--observations", nargs="+", choices=OBSERVATIONS, default=list(OBSERVATIONS),
                        help="observation kinds (one dataset each)")  # fmt: skip
    parser.add_argument("--episodes", type=positive_int, default=EPISODES, help="episodes per dataset")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_EPISODES} episodes per dataset")
    parser.add_argument("--noise", type=float, default=1.0, help="noise level of the episodes")
    parser.add_argument("--seed", type=int, default=DATASET_SEED, help="reset seed of the first episode")
    parser.add_argument("--force", action="store_true", help="replace datasets that exist")
    args = parser.parse_args(None if argv is None else list(argv))
    try:
        import minari
    except ModuleNotFoundError:
        raise ConfigError("the datasets need Minari: pip install -e '.[datasets]'") from None
    episodes = QUICK_EPISODES if args.quick else args.episodes
    jobs = [(t, task, o) for t in args.teachers for task in args.tasks for o in args.observations]
    ids = [dataset_id(args.family, *job) for job in jobs]
    existing = sorted(set(ids) & set(minari.list_local_datasets()))
    if existing and not args.force:
        raise ConfigError(f"datasets exist: {existing}; pass --force to replace them")
    for _, task, observation in jobs:  # a bad argument must fail before --force deletes anything
        gym.make(TASK_SPECS[task].env_id, scenario=args.family, noise=args.noise, observation=observation).close()
    for name in existing:
        minari.delete_dataset(name)
    for (teacher, task, observation), name in zip(jobs, ids, strict=True):
        dataset = collect(args.family, teacher, task, observation, episodes, args.seed, args.noise)
        print(f"wrote {name}: {dataset.total_episodes} episodes, {dataset.total_steps} steps", flush=True)
    return ids


if __name__ == "__main__":
    run_cli(main)
