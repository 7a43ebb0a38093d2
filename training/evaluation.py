"""The held-out evaluation suite, the episode runner and the metrics of the comparison harness.

Every policy, scripted or learned, is evaluated through the same policy boundary
(:mod:`actuator_env.control.interface`) and the one rollout runner, on the same seeded cases.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from actuator_env import MAX_EPISODE_STEPS, RandomScenarioGenerator, Scenario
from actuator_env.control.rollout import rollout
from actuator_env.scenarios.generators import RandomEndpointsGenerator, paper_scenario
from baselines.statistics import wilson_interval

# Seeds far from those training draws from (training layouts come from the environments' own
# streams), so the suite's scenarios are held out.
PAPER_SUITE_SEED = 900_000
RANDOM_SUITE_SEED = 1_000_000

PolicyFactory = Callable[[gym.Env], Any]


@dataclass(frozen=True)
class Case:
    """One evaluation scenario with its episode seed."""

    family: str
    index: int
    scenario: Scenario
    seed: int


def default_suite(episodes_per_family: int = 10) -> list[Case]:
    """Paper layout with random start/goal pairs, and random 8-actuator layouts with one obstacle."""
    cases: list[Case] = []
    paper = RandomEndpointsGenerator(paper_scenario())
    layouts = RandomScenarioGenerator(num_actuators=8, num_obstacles=1)
    for i in range(episodes_per_family):
        cases.append(Case("paper", i, paper(np.random.default_rng(PAPER_SUITE_SEED + i)), PAPER_SUITE_SEED + i))
    for i in range(episodes_per_family):
        scenario = layouts(np.random.default_rng(RANDOM_SUITE_SEED + i))
        cases.append(Case("random", i, scenario, RANDOM_SUITE_SEED + i))
    return cases


@dataclass(frozen=True)
class Episode:
    """Measurements of one episode.

    Attributes:
        policy, family, index, noise: Which run this is.
        success, collision, exited: How it ended (``collision`` includes entering an actuator).
        steps: Environment steps taken.
        time: ``steps * dt`` [time].
        path_length: Distance travelled by the element [units].
        energy: ``sum_t sum_i |a_i| dt`` [amplitude * time].
        final_distance: Obstacle-aware distance to the goal at the end [units].
        trajectory: Element positions, one per step, as ``[[x, y], ...]``.
        error: Empty, or the exception that ended the episode (``Type: message``); such an episode
            counts as a failure and is listed by the harness.
    """

    policy: str
    family: str
    index: int
    noise: float
    success: bool
    collision: bool
    exited: bool
    steps: int
    time: float
    path_length: float
    energy: float
    final_distance: float
    trajectory: list[list[float]]
    error: str = ""

    @classmethod
    def crashed(cls, policy: str, case: Case, noise: float, error: BaseException) -> Episode:
        """The record of an episode that raised ``error``: a failure, with the error kept."""
        return cls(
            policy=policy, family=case.family, index=case.index, noise=noise, success=False, collision=False,
            exited=False, steps=0, time=0.0, path_length=0.0, energy=0.0, final_distance=math.nan,
            trajectory=[], error=f"{type(error).__name__}: {error}",
        )  # fmt: skip


def run_episode(policy_name: str, factory: PolicyFactory, case: Case, noise: float) -> Episode:
    """Run ``factory(env)``'s policy on one case at one noise level (through :func:`rollout`)."""
    env = gym.make("ActuatorNet-v0", scenario=case.scenario, noise=noise, max_episode_steps=MAX_EPISODE_STEPS)
    record = rollout(env, factory(env), case.seed)
    env.close()
    dt = float(env.unwrapped.dt)  # type: ignore[attr-defined]
    track = record.positions
    last = record.infos[-1]
    return Episode(
        policy=policy_name,
        family=case.family,
        index=case.index,
        noise=noise,
        success=record.success,
        collision=any(info["collision"] or info["hit_actuator"] for info in record.infos),
        exited=any(info["exited"] for info in record.infos),
        steps=record.steps,
        time=record.steps * dt,
        path_length=float(np.sum(np.linalg.norm(np.diff(track, axis=0), axis=1))),
        energy=float(sum(np.abs(info["amplitudes"]).sum() for info in record.infos)) * dt,
        final_distance=float(last["distance"]),
        trajectory=track.round(3).tolist(),
    )


def run_episode_reporting_errors(policy_name: str, factory: PolicyFactory, case: Case, noise: float) -> Episode:
    """:func:`run_episode`, but an exception raised by the policy or the environment is returned as
    a crashed :class:`Episode` (a failure carrying the error) so one bad episode cannot hide the rest."""
    try:
        return run_episode(policy_name, factory, case, noise)
    except Exception as error:
        return Episode.crashed(policy_name, case, noise, error)


METRICS = (
    "errors",
    "success_rate",
    "success_ci_low",
    "success_ci_high",
    "time_to_goal",
    "path_length",
    "energy",
    "collision_rate",
    "exit_rate",
    "final_distance",
)


def summarize(episodes: Sequence[Episode], by_family: bool = False) -> list[dict[str, Any]]:
    """One row per (policy, noise) over all families, or per (policy, noise, family) when ``by_family``:
    every metric of :data:`METRICS`.

    ``time_to_goal`` averages successful episodes only (NaN without success); the other means are
    over all episodes.
    """
    groups: dict[tuple[str, float, str], list[Episode]] = {}
    for ep in episodes:
        groups.setdefault((ep.policy, ep.noise, ep.family if by_family else "all"), []).append(ep)
    rows = []
    for (policy, noise, family), eps in groups.items():
        wins = sum(e.success for e in eps)
        lo, hi = wilson_interval(wins, len(eps))
        successes = [e.time for e in eps if e.success]
        rows.append(
            {
                "policy": policy,
                "noise": noise,
                "family": family,
                "episodes": len(eps),
                "errors": sum(bool(e.error) for e in eps),
                "success_rate": wins / len(eps),
                "success_ci_low": lo,
                "success_ci_high": hi,
                "time_to_goal": float(np.mean(successes)) if successes else math.nan,
                "path_length": float(np.mean([e.path_length for e in eps])),
                "energy": float(np.mean([e.energy for e in eps])),
                "collision_rate": float(np.mean([e.collision for e in eps])),
                "exit_rate": float(np.mean([e.exited for e in eps])),
                "final_distance": _mean_of_finished([e.final_distance for e in eps if not e.error]),
            }
        )
    return rows


def _mean_of_finished(values: list[float]) -> float:
    """Mean over the episodes that ran to their end (NaN if every one crashed)."""
    return float(np.mean(values)) if values else math.nan


def family_table(rows: Sequence[dict[str, Any]]) -> str:
    """Success rate (95% CI) per policy (rows) and family x noise (columns), from ``by_family`` rows."""
    columns = sorted({(r["family"], r["noise"]) for r in rows})
    cells = {(r["policy"], r["family"], r["noise"]): r for r in rows}
    lines = [
        "| policy | " + " | ".join(f"{family}, noise {noise:g}" for family, noise in columns) + " |",
        "|---|" + "---|" * len(columns),
    ]
    for policy in dict.fromkeys(r["policy"] for r in rows):
        entries = []
        for family, noise in columns:
            r = cells.get((policy, family, noise))
            entries.append(
                "-" if r is None else f"{r['success_rate']:.0%} ({r['success_ci_low']:.0%}-{r['success_ci_high']:.0%})"
            )
        lines.append(f"| {policy} | " + " | ".join(entries) + " |")
    return "\n".join(lines)


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """The summary rows as a markdown table."""
    header = (
        "| policy | noise | episodes | success (95% CI) | time to goal | path length | energy | "
        "collision | exit | final distance |"
    )
    lines = [header, "|" + "---|" * 10]
    for r in rows:
        ttg = "-" if math.isnan(r["time_to_goal"]) else f"{r['time_to_goal']:.0f}"
        crashed = f" ({r['errors']} crashed)" if r.get("errors") else ""
        lines.append(
            f"| {r['policy']} | {r['noise']:g} | {r['episodes']}{crashed} | {r['success_rate']:.0%} "
            f"({r['success_ci_low']:.0%}-{r['success_ci_high']:.0%}) | {ttg} | {r['path_length']:.1f} | "
            f"{r['energy']:.0f} | {r['collision_rate']:.0%} | {r['exit_rate']:.0%} | {r['final_distance']:.1f} |"
        )
    return "\n".join(lines)


def episode_record(episode: Episode) -> dict[str, Any]:
    """JSON-ready dict of an episode."""
    return asdict(episode)
