"""Episodes of the comparison: run a policy on suite cases, record them, summarize with seed-level intervals.

Every policy, scripted or learned, is evaluated through the same policy boundary
(:mod:`actuator_env.control.interface`) and the rollout runner: :func:`run_cases` runs the cases of
one (family, task) at one noise level as the rows of one vector env; :func:`run_episode` runs one
case in a single env (the same episode as its row, tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.control.rollout import EpisodeRecord, rollout, rollout_batch
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.step.observation import ObservationKind
from baselines.statistics import case_interval, mcnemar_p, paired_difference, per_seed_rates, seed_interval
from training.comparison.suite import FAMILY_ORDER, Case

PolicyFactory = Callable[[Any], Any]
SIGNIFICANCE = 0.05  # McNemar's p below which (with a paired interval excluding 0) a cell is a win or a loss


@dataclass(frozen=True)
class Episode:
    """Measurements of one episode.

    Attributes:
        policy, variant: Which policy (``variant``: the training seed, ``""`` for scripted ones).
        family, task, index, noise: Which case and noise level.
        success: The task's success (reach: touched the goal; hold: held it for the hold time).
        ending: ``success``, ``collision``, ``hit_actuator``, ``exit``, ``time_limit`` or ``stopped``.
        collision, exited: Whether the episode hit an obstacle or actuator / left the workspace.
        steps, time: Environment steps taken, and ``steps * dt``.
        path_length: Distance travelled [units].
        energy: ``sum_t sum_i |a_i| dt`` [amplitude * time].
        final_distance: Obstacle-aware distance to the goal at the end [units].
        held_time: The longest time within the goal tolerance [time].
        reached: Whether the element was ever within the goal tolerance at a step end.
        goal_rate: The case's goal holdability rate [1/time].
        note: A scripted policy's remark (PCS: why it has no plan, ``""`` if it has one).
        trajectory: Element positions as ``[[x, y], ...]``.
        error: ``""``, or the exception that ended the episode (``Type: message``): a failure.
    """

    policy: str
    variant: str
    family: str
    task: str
    index: int
    noise: float
    success: bool
    ending: str
    collision: bool
    exited: bool
    steps: int
    time: float
    path_length: float
    energy: float
    final_distance: float
    held_time: float
    reached: bool
    goal_rate: float
    note: str
    trajectory: list[list[float]]
    error: str = ""

    @classmethod
    def crashed(cls, policy: str, variant: str, case: Case, noise: float, error: BaseException) -> Episode:
        """The record of an episode that raised ``error``: a failure, with the error kept."""
        return cls(
            policy=policy, variant=variant, family=case.family, task=case.task, index=case.index, noise=noise,
            success=False, ending="crashed", collision=False, exited=False, steps=0, time=0.0, path_length=0.0,
            energy=0.0, final_distance=math.nan, held_time=0.0, reached=False, goal_rate=case.goal_rate, note="",
            trajectory=[], error=f"{type(error).__name__}: {error}",
        )  # fmt: skip


def _episode(
    policy: str, variant: str, case: Case, noise: float, record: EpisodeRecord, dt: float, note: str
) -> Episode:
    infos = record.infos
    track = record.positions
    return Episode(
        policy=policy,
        variant=variant,
        family=case.family,
        task=case.task,
        index=case.index,
        noise=noise,
        success=record.success,
        ending=record.ending,
        collision=any(info["collision"] or info["hit_actuator"] for info in infos),
        exited=any(info["exited"] for info in infos),
        steps=record.steps,
        time=record.steps * dt,
        path_length=float(np.sum(np.linalg.norm(np.diff(track, axis=0), axis=1))),
        energy=float(sum(np.abs(info["amplitudes"]).sum() for info in infos)) * dt,
        final_distance=float(infos[-1]["distance"]) if infos else math.nan,
        held_time=max((info["held_time"] for info in infos), default=0.0),
        reached=any(info["held_time"] > 0.0 for info in infos),
        goal_rate=case.goal_rate,
        note=note,
        trajectory=track.round(3).tolist(),
    )


def _note(policy: Any, row: int) -> str:
    """A scripted policy's "no plan here" for the row (``ScriptedPolicy.reason``); ``""`` otherwise."""
    return str(policy.reason(row)) if isinstance(policy, ScriptedPolicy) else ""


def run_episode(
    policy_name: str,
    factory: PolicyFactory,
    case: Case,
    noise: float,
    variant: str = "",
    observation: ObservationKind = "vector",
) -> Episode:
    """Run ``factory(env)``'s policy on one case at one noise level, in a single env."""
    env = gym.make(
        "ActuatorNet-v0",
        scenario=case.scenario,
        noise=case.noise(noise),
        task=case.task,
        observation=observation,
    )
    policy = factory(env)
    record = rollout(env, policy, case.seed)
    env.close()
    return _episode(policy_name, variant, case, noise, record, float(env.unwrapped.dt), _note(policy, 0))  # type: ignore[attr-defined]


def run_cases(
    policy_name: str,
    factory: PolicyFactory,
    cases: Sequence[Case],
    noise: float,
    variant: str = "",
    observation: ObservationKind = "vector",
) -> list[Episode]:
    """Run ``factory(env)``'s policy on ``cases`` (one task, equal obstacle slots) as the rows of one
    vector env with the given observation kind; a crash of the policy or the env is returned as
    crashed episodes carrying the error."""
    task = cases[0].task
    try:
        env = ActuatorNetVectorEnv(
            len(cases),
            scenario=cases[0].scenario,
            noise=cases[0].noise(noise),  # the family's noise model at this level
            task=task,
            max_obstacles=max(len(c.scenario.obstacles) for c in cases),
            observation=observation,
        )
        policy = factory(env)
        records = rollout_batch(
            env, policy, seed=[c.seed for c in cases], options={"scenarios": [c.scenario for c in cases]}
        )
    except Exception as error:  # one bad policy or case must not hide the others: record and go on
        return [Episode.crashed(policy_name, variant, case, noise, error) for case in cases]
    dt = env.params.dynamics.dt
    return [
        _episode(policy_name, variant, case, noise, record, dt, _note(policy, row))
        for row, (case, record) in enumerate(zip(cases, records, strict=True))
    ]


def summarize(episodes: Sequence[Episode]) -> list[dict[str, Any]]:
    """One row per (policy, task, family, noise): per-seed success rates, their mean with the
    seed-level (stratified bootstrap) and case-level intervals, and the episode metrics."""
    groups: dict[tuple[str, str, str, float], list[Episode]] = {}
    for ep in episodes:
        groups.setdefault((ep.policy, ep.task, ep.family, ep.noise), []).append(ep)
    rows = []
    for (policy, task, family, noise), eps in groups.items():
        variants = sorted({e.variant for e in eps})
        indices = sorted({e.index for e in eps})
        scores = np.zeros((len(variants), len(indices)))
        for e in eps:
            scores[variants.index(e.variant), indices.index(e.index)] = float(e.success)
        seeds, cases = seed_interval(scores), case_interval(scores)
        successes = [e.time for e in eps if e.success]
        finished = [e.final_distance for e in eps if not e.error]
        rows.append(
            {
                "policy": policy,
                "task": task,
                "family": family,
                "noise": noise,
                "seeds": len(variants),
                "cases": len(indices),
                "errors": sum(bool(e.error) for e in eps),
                "success_rate": seeds.mean,
                "per_seed": per_seed_rates(scores),
                "seed_ci_low": seeds.low,
                "seed_ci_high": seeds.high,
                "case_ci_low": cases.low,
                "case_ci_high": cases.high,
                "reached_rate": float(np.mean([e.reached for e in eps])),
                "time_to_success": float(np.mean(successes)) if successes else math.nan,
                "collision_rate": float(np.mean([e.collision for e in eps])),
                "exit_rate": float(np.mean([e.exited for e in eps])),
                "energy": float(np.mean([e.energy for e in eps])),
                "final_distance": float(np.mean(finished)) if finished else math.nan,
            }
        )
    return rows


def _score_matrices(episodes: Sequence[Episode]) -> dict[tuple[str, str, str, float], dict[int, list[float]]]:
    """Per (policy, task, family, noise): each case's successes, one per seed."""
    cells: dict[tuple[str, str, str, float], dict[int, list[float]]] = {}
    for ep in episodes:
        cells.setdefault((ep.policy, ep.task, ep.family, ep.noise), {}).setdefault(ep.index, []).append(
            float(ep.success)
        )
    return cells


def paired_rows(episodes: Sequence[Episode], reference: str = "pcs") -> list[dict[str, Any]]:
    """Every other policy against ``reference`` on the cases both ran, per (task, family, noise): the
    mean difference in success with its paired 95% interval (:func:`paired_difference`), the
    discordant case counts, McNemar's exact p, and the verdict: ``"win"`` / ``"loss"`` only where the
    interval excludes 0 and McNemar's p is below ``SIGNIFICANCE``, else ``"tie"``."""
    cells = _score_matrices(episodes)
    rows = []
    for (policy, task, family, noise), mine in cells.items():
        theirs = cells.get((reference, task, family, noise))
        if policy == reference or theirs is None:
            continue
        shared = sorted(set(mine) & set(theirs))
        seeds = min(len(mine[c]) for c in shared)
        a = np.array([[mine[c][s] for c in shared] for s in range(seeds)])
        b = np.array([[float(np.mean(theirs[c])) for c in shared]])
        diff = paired_difference(a, b)
        case_a, case_b = a.mean(axis=0), b[0]
        only_mine, only_theirs = int((case_a > case_b).sum()), int((case_a < case_b).sum())
        # Both must agree: the percentile bootstrap of 50 cases can be narrow at the margin.
        p = mcnemar_p(only_mine, only_theirs)
        significant = p < SIGNIFICANCE
        verdict = "win" if diff.low > 0 and significant else "loss" if diff.high < 0 and significant else "tie"
        rows.append(
            {
                "policy": policy, "reference": reference, "task": task, "family": family, "noise": noise,
                "cases": len(shared), "difference": diff.mean, "low": diff.low, "high": diff.high,
                "only_policy": only_mine, "only_reference": only_theirs,
                "mcnemar_p": p, "verdict": verdict,
            }
        )  # fmt: skip
    return rows


def _matrix(rows: Sequence[dict[str, Any]], task: str, cell: Callable[[dict[str, Any] | None], str]) -> str:
    """Markdown: one line per policy, one column per family x noise of ``task``, ``cell(row)`` in each."""
    mine = [r for r in rows if r["task"] == task]
    columns = sorted({(r["family"], r["noise"]) for r in mine}, key=lambda c: (FAMILY_ORDER.get(c[0], 99), c[1]))
    cells = {(r["policy"], r["family"], r["noise"]): r for r in mine}
    lines = [
        "| policy | " + " | ".join(f"{family}, noise {noise:g}" for family, noise in columns) + " |",
        "|---|" + "---|" * len(columns),
    ]
    for policy in dict.fromkeys(r["policy"] for r in mine):
        lines.append(f"| {policy} | " + " | ".join(cell(cells.get((policy, f, n))) for f, n in columns) + " |")
    return "\n".join(lines)


def _paired_cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    text = f"{100 * row['difference']:+.0f} [{100 * row['low']:+.0f}, {100 * row['high']:+.0f}]"
    return text + (f" **{row['verdict']}**" if row["verdict"] != "tie" else "")


def paired_table(rows: Sequence[dict[str, Any]], task: str) -> str:
    """Markdown: each policy's paired difference to the reference (rows) per family x noise (columns):
    ``+12 [+4, +20] win``, in success percentage points."""
    return _matrix(rows, task, _paired_cell)


def _cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    text = f"{row['success_rate']:.0%} [{row['case_ci_low']:.0%}-{row['case_ci_high']:.0%}]"
    if row["seeds"] > 1:
        text += f" ({row['seed_ci_low']:.0%}-{row['seed_ci_high']:.0%})"
    if row["errors"]:
        text += f" ({row['errors']} crashed)"
    return text


def task_table(rows: Sequence[dict[str, Any]], task: str) -> str:
    """Markdown: success per policy (rows) and family x noise (columns) for ``task``.

    Cells: mean success [case-level 95% interval] (seed-level 95% interval, for several seeds).
    """
    return _matrix(rows, task, _cell)


def episode_record(episode: Episode) -> dict[str, Any]:
    """JSON-ready dict of an episode."""
    return asdict(episode)
