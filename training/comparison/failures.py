"""How episodes end, and why a planner refused them.

:func:`failure_counts` counts, per policy, the comparison's episodes by what limited them: a
refused episode by its planner's failure code (the note of a PCS refusal leads with it:
``start_outside``, ``goal_outside``, ``start_blocked``, ``goal_blocked``, ``no_path``,
``final_squeeze``, ``no_push``, ``simulation``; another planner's refusal is ``refused``), every
other episode by its :func:`ending`; :func:`failure_table` is the report's markdown of them.
:func:`paper_refusals` tells without running an episode what refuses the paper's method
(``PCSSettings.paper()``) on a family's layouts, and where their goals lie for its final squeeze
(``python -m training.comparison.failures --refusals 10000 --family random``).

``python -m training.comparison.failures [--episodes 30] [--policy ppo]`` runs every agent of
``agents/manifest.json`` named ``--policy`` (that runs on ``--task``) on ``--episodes`` cases of
``--family`` (a suite family; generator seeds 500000, 500001, ...: apart from training, validation
and the comparison suite) at ``--noise``, and counts the endings (success, exit, collision, time
limit), split by whether the obstacle lies on the straight line from start to goal (the shortest
path around it is longer).
"""

from __future__ import annotations

import argparse
import collections
import functools
from collections.abc import Callable, Hashable, Iterable

import numpy as np

from actuator_env.cli import HelpFormatter, positive_int, run_cli
from actuator_env.errors import ConfigError
from actuator_env.physics.dynamics import DynamicsParams
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.step.params import TASKS, TaskKind
from baselines.pcs import PCSController, PCSSettings
from baselines.pcs.settings import reason_code
from training.agents.policies import load_manifest, make_policy
from training.comparison.evaluation import Episode, run_episode
from training.comparison.suite import FAMILIES, Case, family_generator

FAILURE_SEED = 500_000
DETOUR = 0.5  # [units] a shortest path longer than the straight line by more than this goes around the obstacle
REFUSED = "refused"  # the outcome of a refusal whose note carries no failure code (another planner's)
ENDINGS = ("success", "exit", "collision", "time limit", "crashed")  # the outcomes of the episodes not refused
PLANNED = "planned"  # paper_refusals' count of the layouts the paper's method accepts
# Where a goal lies for the paper's final squeeze (the closed form of the goal's own triangle): outside
# the triangulation, in a triangle an obstacle touches, in a free triangle outside its feasible region
# (lambda_min(M) <= 1/4), or feasible.
GOAL_PLACES = ("outside", "blocked", "infeasible", "feasible")


def ending(episode: Episode) -> str:
    """How an episode ended (an actuator hit counts as a collision)."""
    return {"hit_actuator": "collision", "time_limit": "time limit", "stopped": "time limit"}.get(
        episode.ending, episode.ending
    )


def outcome(episode: Episode) -> str:
    """What limited ``episode``: the failure code of its planner's refusal (its note, e.g.
    ``"final_squeeze"``; ``REFUSED`` without one), else how it ended (:func:`ending`)."""
    if episode.note:
        return reason_code(episode.note) or REFUSED
    return ending(episode)


def _policy(episode: Episode) -> str:
    return episode.policy


def failure_counts(
    episodes: Iterable[Episode], key: Callable[[Episode], Hashable] = _policy
) -> dict[Hashable, collections.Counter[str]]:
    """Episodes counted by :func:`outcome`, per ``key`` (the policy; e.g. ``lambda e: (e.policy,
    e.task)`` splits by task), keys in the order they first appear: a policy's refusals by failure
    code next to its planned episodes' endings, e.g. ``{"pcs-paper": Counter({"final_squeeze": 31,
    "success": 4, "no_path": 2, "exit": 1})}``."""
    counts: dict[Hashable, collections.Counter[str]] = {}
    for episode in episodes:
        counts.setdefault(key(episode), collections.Counter())[outcome(episode)] += 1
    return counts


def failure_table(counts: dict[Hashable, collections.Counter[str]]) -> str:
    """Markdown: one line per key of :func:`failure_counts`, one column per outcome seen (the
    endings first, then the refusals, most frequent first), each cell a count and its share."""
    seen: collections.Counter[str] = collections.Counter()
    for row in counts.values():
        seen.update(row)
    endings = [name for name in ENDINGS if name in seen]
    refusals = [name for name, _ in seen.most_common() if name not in ENDINGS]
    columns = endings + refusals
    lines = ["| policy | episodes | " + " | ".join(columns) + " |", "|---|---|" + "---|" * len(columns)]
    for name, row in counts.items():
        total = sum(row.values())
        cells = [f"{row[c]} ({row[c] / total:.0%})" if row[c] else "-" for c in columns]
        label = " / ".join(map(str, name)) if isinstance(name, tuple) else str(name)
        lines.append(f"| {label} | {total} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def paper_refusals(
    family: str, task: TaskKind, layouts: int, seed: int = FAILURE_SEED
) -> tuple[collections.Counter[str], collections.Counter[str]]:
    """The paper's method (``PCSSettings.paper()``) on ``layouts`` scenarios of ``family`` for ``task``
    (generator seeds ``seed``, ``seed + 1``, ...), no episode run: its controller's refusal codes
    (``PLANNED`` where it accepts the case), and where each goal lies for its final squeeze
    (:data:`GOAL_PLACES`, whatever the start)."""
    generator = family_generator(family, task)
    dynamics, settings = DynamicsParams(), PCSSettings.paper()
    refusals: collections.Counter[str] = collections.Counter()
    places: collections.Counter[str] = collections.Counter()
    for k in range(layouts):
        scenario = generator(np.random.default_rng(seed + k))
        controller = PCSController(scenario, dynamics, settings)
        refusals[controller.failure or PLANNED] += 1
        tri = controller.triangulation
        goal_t = int(tri.find(scenario.goal[None])[0])
        if goal_t < 0:
            places["outside"] += 1
        elif tri.blocked[goal_t]:
            places["blocked"] += 1
        else:  # the paper's settings: the closed form of the goal's triangle alone
            places["feasible" if controller.endgame.goal_squeezes(goal_t) else "infeasible"] += 1
    return refusals, places


def _print_refusals(family: str, task: TaskKind, layouts: int) -> dict[str, int]:
    refusals, places = paper_refusals(family, task, layouts)
    print(f"pcs-paper on {layouts} {family} layouts ({task}; generator seeds {FAILURE_SEED}+), no episode run")
    print("| refusal | layouts |\n|---|---|")
    for name, count in refusals.most_common():
        print(f"| {name} | {count} ({count / layouts:.1%}) |")
    print("\n| the goal, for the closed-form final squeeze | layouts |\n|---|---|")
    for place in GOAL_PLACES:
        print(f"| {place} | {places[place]} ({places[place] / layouts:.1%}) |")
    return {**refusals, **{f"goal {place}": places[place] for place in GOAL_PLACES}}


def main(argv: list[str] | None = None) -> dict[tuple[str, bool], int] | dict[str, int]:
    """Run the episodes, print the counts and return them by (ending, detour); with ``--refusals``
    print and return :func:`paper_refusals`' counts instead."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument("--policy", default="ppo", help="a policy name of the manifest")
    parser.add_argument("--family", choices=FAMILIES, default="paper-random", help="scenario family of the layouts")
    parser.add_argument("--task", choices=TASKS, default="reach", help="task (the agent must run on it)")
    parser.add_argument("--episodes", type=positive_int, default=30, help="episodes per agent seed")
    parser.add_argument("--noise", type=float, default=1.0, help="noise level")
    parser.add_argument(
        "--refusals", type=positive_int, metavar="LAYOUTS",
        help="instead of running agents: what refuses pcs-paper on this many layouts of --family, and where "
        "their goals lie for its closed-form final squeeze",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.refusals is not None:
        return _print_refusals(args.family, args.task, args.refusals)
    layouts = family_generator(args.family, args.task)
    counts: collections.Counter[tuple[str, bool]] = collections.Counter()
    agents = [a for a in load_manifest() if a.name == args.policy and a.runs_on(args.task)]
    if not agents:
        raise ConfigError(f"no agent named {args.policy!r} for the {args.task} task in the manifest")
    for agent in agents:
        for k in range(args.episodes):
            seed = FAILURE_SEED + k
            scenario = layouts(np.random.default_rng(seed))
            detour = PathDistance(scenario)(scenario.start)[0] - np.linalg.norm(scenario.goal - scenario.start)
            factory = functools.partial(make_policy, args.policy, agent=agent)
            case = Case(args.family, args.task, k, scenario, seed, goal_rate=0.0)
            episode = run_episode(args.policy, factory, case, args.noise, f"s{agent.seed}", agent.observation)
            counts[(ending(episode), bool(detour > DETOUR))] += 1
    total = sum(counts.values())
    print(
        f"{args.policy} on {args.family} ({args.task}): {len(agents)} agents x {args.episodes} episodes at noise "
        f"{args.noise:g} ({total} episodes)"
    )
    print("| ending | all | obstacle in the way |\n|---|---|---|")
    for end in ("success", "exit", "collision", "time limit"):
        both = counts[(end, True)] + counts[(end, False)]
        print(f"| {end} | {both} ({both / total:.0%}) | {counts[(end, True)]} |")
    return dict(counts)


if __name__ == "__main__":
    run_cli(main)
