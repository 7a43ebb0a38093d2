"""The command line of ``python -m training.comparison``, checked before anything runs, and the
agents it brings: the shipped ones, a folder's (``--agents DIR``) and single model files
(``--agent [NAME=]PATH``), none of them written into ``agents/``."""

from __future__ import annotations

import argparse
import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from actuator_env.cli import HelpFormatter, noise_level, positive_int
from actuator_env.errors import ConfigError
from actuator_env.step.params import TASKS
from training.agents.loading import entry_of_path
from training.agents.manifest import check_name
from training.agents.policies import AGENTS_DIR, OPTIONAL, SCRIPTED, AgentEntry, load_manifest
from training.comparison.batches import check_address
from training.comparison.suite import FAMILIES, SPLITS

__all__ = [
    "DEFAULT_CASES",
    "LOCAL_JOBS",
    "PROG",
    "QUICK_CASES",
    "RETIRED",
    "Options",
    "parse_arguments",
    "path_agents",
    "user_agents",
]

PROG = "python -m training.comparison"
DEFAULT_CASES = 50
QUICK_CASES = 3
LOCAL_JOBS = min(2, os.cpu_count() or 1)  # the local pool's default size
# Policies that later ones superseded, and by what: agents/manifest.json keeps the agents (and their
# files), the registry the scripted ones, the published results have their rows, and the comparison
# runs them with --all or when --policies names them; by default it leaves them out (the main job's
# time: greedy's pooled success is below greedy-levels' at every noise level of both tasks).
RETIRED: dict[str, str] = {
    "greedy": "greedy-levels (the same pusher over finer amplitude levels)",
    "ppo": "the set agents (a vector observation: 4 of the 7 families)",
    "sac": "the set agents (a vector observation: 4 of the 7 families)",
    "sac-set": "ppo-set-ft-log",
    "dagger": "dagger-agent-squeeze-gate-2 and ppo-set-ft-log",
    "dagger-agent-squeeze-gate": "dagger-agent-squeeze-gate-2",
}


@dataclass(frozen=True)
class Options:
    """A checked command line: the parsed ``args``, every agent it may run (shipped first), the policy
    names it knows in the tables' order, the cases per family and task (``--quick`` or ``--cases``),
    and the retired policies it leaves out (:data:`RETIRED`: by default, not with ``--all`` or
    ``--policies``)."""

    args: argparse.Namespace
    agents: list[AgentEntry]
    known: list[str]
    cases_per_family: int
    retired: list[str] = dataclasses.field(default_factory=list)


def parse_arguments(argv: Sequence[str] | None = None, description: str = "") -> Options:
    """The command line, every option checked (argparse's errors exit with status 2); ``description``
    heads ``--help``.

    Raises:
        ConfigError: a folder or model file of agents that cannot be read or whose names clash,
            ``--jobs`` with ``--address``, or a malformed address.
    """
    # The agents are read first: their names are policies the choices of --policies must know.
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--agents", type=Path, nargs="+", default=[])
    pre.add_argument("--agent", action="append", default=[])
    early = pre.parse_known_args(None if argv is None else list(argv))[0]
    shipped = load_manifest()
    agents = shipped + [a for folder in early.agents for a in user_agents(folder, shipped)]
    agents += path_agents(early.agent, agents)
    names = list(dict.fromkeys(a.name for a in agents))
    everything = list(SCRIPTED) + names
    default = [name for name in everything if name not in RETIRED]
    known = everything + list(OPTIONAL)
    parser = argparse.ArgumentParser(prog=PROG, description=description, formatter_class=HelpFormatter)
    parser.add_argument("--split", choices=SPLITS, default="test",
                        help="suite split: test (reporting, the default) or dev (tuning)")  # fmt: skip
    parser.add_argument("--cases", type=positive_int, default=DEFAULT_CASES, help="cases per family and task")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_CASES} cases per family and task")
    parser.add_argument("--noise", type=noise_level, nargs="+", default=[0.0, 1.0, 2.0], help="noise levels (>= 0)")
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS), help="tasks")
    parser.add_argument("--families", nargs="+", choices=FAMILIES, default=list(FAMILIES), help="scenario families")
    parser.add_argument("--policies", nargs="+", choices=known, default=None, metavar="POLICY",
                        help=f"policies to compare (default: the scripted ones and the shipped agents but the retired "
                        f"{list(RETIRED)}; known besides: {list(OPTIONAL)})")  # fmt: skip
    parser.add_argument("--all", action="store_true",
                        help="the retired policies too (superseded, left out by default; the published results have "
                        "their rows): every default policy and shipped agent; not with --policies")  # fmt: skip
    parser.add_argument("--agents", type=Path, nargs="+", default=[], metavar="DIR",
                        help="folders of your own agents, each with the manifest.json that training.ship "
                        "--agents DIR writes: run beside the shipped ones")  # fmt: skip
    parser.add_argument("--agent", action="append", default=[], metavar="[NAME=]PATH",
                        help="one model file of yours (a run's model.zip, a checkpoint, a shipped file), read "
                        "with its run folder's args.json or the manifest beside it; repeat it, with one NAME, "
                        "for the seeds of one policy (default name: its recipe's)")  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    parser.add_argument("--jobs", type=positive_int, default=argparse.SUPPRESS,
                        help=f"worker processes of the local pool (default: min(2, the cores), {LOCAL_JOBS} here); "
                        "not with --address")  # fmt: skip
    parser.add_argument("--address", default=None, metavar="ADDRESS",
                        help="run the batches as Ray tasks on the running Ray cluster at ADDRESS instead of on "
                        "local processes: auto (the cluster `ray start --head` started on this machine) or "
                        "HOST:PORT; needs the ray extra")  # fmt: skip
    parser.add_argument("--merge", type=Path, nargs="+", default=[], metavar="DIR",
                        help="earlier runs' output folders on the same suite: their episodes of policies not run "
                        "now join this report (e.g. one policy re-run after a change)")  # fmt: skip
    args = parser.parse_args(None if argv is None else list(argv))
    if args.address is not None and hasattr(args, "jobs"):
        raise ConfigError(
            f"--jobs {args.jobs} with --address {args.address}: the cluster's CPUs run the batches; give one of the two"
        )
    if args.all and args.policies is not None:
        raise ConfigError(
            "--all with --policies: --all runs every default policy and shipped agent; give one of the two"
        )
    retired = [] if args.all or args.policies is not None else [name for name in everything if name in RETIRED]
    if args.policies is None:
        args.policies = everything if args.all else default
    left_out = sorted({a.name for a in agents if a not in shipped} - set(args.policies))
    if left_out:
        raise ConfigError(
            f"--agent/--agents bring {left_out}, but --policies leaves them out: add them to --policies "
            "(or drop --policies, whose default runs every agent)"
        )
    args.jobs = getattr(args, "jobs", LOCAL_JOBS)
    if args.address is not None:
        check_address(args.address)
    return Options(args, agents, known, QUICK_CASES if args.quick else args.cases, retired)


def user_agents(folder: Path, shipped: Sequence[AgentEntry]) -> list[AgentEntry]:
    """The agents of ``folder/manifest.json``, to run beside the ``shipped`` ones.

    Raises:
        ConfigError: there is no manifest, or one of its names is a shipped policy's or a scripted
            one's (the comparison would pool their seeds as one policy).
    """
    if folder.resolve() == AGENTS_DIR.resolve():
        return []  # the shipped agents are always there
    if not (folder / "manifest.json").exists():
        raise ConfigError(f"--agents {folder}: no manifest.json there (training.ship --agents {folder} writes one)")
    taken = set(SCRIPTED) | set(OPTIONAL) | {a.name for a in shipped}
    mine = load_manifest(folder)
    clashes = sorted({a.name for a in mine} & taken)
    if clashes:
        raise ConfigError(
            f"--agents {folder}: {clashes} also name shipped or scripted policies; ship yours under another name "
            f"(python -m training.ship --name ...)"
        )
    return mine


def path_agents(specs: Sequence[str], others: Sequence[AgentEntry]) -> list[AgentEntry]:
    """The agents of ``--agent [NAME=]PATH`` options, to run beside ``others`` (the shipped ones and
    those of ``--agents`` folders): each read as :func:`training.load_agent` reads a path, named
    ``NAME`` (else as its record names it); one name given several times is one policy of several
    seeds.

    Raises:
        ConfigError: a name that is not letters, digits and ``-``, one taken by a scripted, shipped or
            folder policy, or one seed of one name given twice.
        ModelFileError: a missing file, or one with no record of how it was trained.
    """
    kinds = {name: "a scripted" for name in [*SCRIPTED, *OPTIONAL]}
    kinds |= {a.name: "a shipped or --agents" for a in others}
    mine: list[AgentEntry] = []
    for spec in specs:
        name, equals, path = spec.partition("=")
        if not equals:
            name, path = "", spec
        entry = entry_of_path(Path(path))
        name = check_name(name or entry.name, f"--agent {spec}")
        if name in kinds:
            raise ConfigError(
                f"--agent {spec}: {name!r} is already {kinds[name]} policy (their seeds would pool); "
                f"name yours: --agent MY-NAME={path}"
            )
        same = [a for a in mine if a.name == name and a.seed == entry.seed and a.task == entry.task]
        if same:
            raise ConfigError(
                f"--agent {spec}: {name!r} already has a model of seed {entry.seed} for task {entry.task!r} "
                f"({same[0].file}); one file per training seed"
            )
        mine.append(dataclasses.replace(entry, name=name, record={**entry.record, "name": name}))
    return mine
