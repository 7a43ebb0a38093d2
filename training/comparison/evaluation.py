"""Episodes of the comparison: run a policy on suite cases, record them, summarize, compare to PCS.

Every policy, scripted or learned, is evaluated through the same policy boundary
(:mod:`actuator_env.control.interface`) and the rollout runner: :func:`run_cases` runs the cases of
one (family, task) at one noise level as the rows of one vector env; :func:`run_episode` runs one
case in a single env (the same episode as its row, tested).

:func:`summarize` gives each cell's success with its Wilson (case) and bootstrap (seed) intervals;
:func:`paired_rows` compares every policy with the reference per cell, Holm-corrected over the cells
of each (task, noise) table; :func:`aggregate_rows` does it per (task, noise) pooled over the
families, Holm-corrected over all of them (the statistics: :mod:`baselines.statistics`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.control.rollout import EpisodeRecord, rollout, rollout_batch
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.step.observation import ObservationKind
from baselines.statistics import (
    SIGNIFICANCE,
    PairedComparison,
    holm,
    minimum_detectable_difference,
    paired_comparison,
    per_seed_rates,
    rate_interval,
    seed_interval,
)
from training.comparison.suite import FAMILY_ORDER, Case

PolicyFactory = Callable[[Any], Any]
NO_DIFFERENCE = "no difference detected"  # the verdict where Holm's adjusted p is not below SIGNIFICANCE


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


def _score_matrix(eps: Sequence[Episode]) -> tuple[list[str], list[int], NDArray[np.float64]]:
    """The variants, the case indices and the success matrix ``(variants, cases)`` of one cell's episodes."""
    variants = sorted({e.variant for e in eps})
    indices = sorted({e.index for e in eps})
    scores = np.zeros((len(variants), len(indices)))
    for e in eps:
        scores[variants.index(e.variant), indices.index(e.index)] = float(e.success)
    return variants, indices, scores


def summarize(episodes: Sequence[Episode]) -> list[dict[str, Any]]:
    """One row per (policy, task, family, noise): per-seed success rates, their mean with the
    seed-level and case-level intervals, and the episode metrics.

    ``seed_ci_low/high``: rliable's stratified bootstrap over seeds (:func:`seed_interval`; a point
    for one seed). ``case_ci_low/high``: the 95% Wilson interval of the success rate with n = the
    number of cases (:func:`rate_interval`; for one seed the plain Wilson interval of successes /
    cases, for several the seed-mean rate at n = cases): how much the figure depends on which cases
    the suite drew. It does not collapse at 0% or 100%."""
    groups: dict[tuple[str, str, str, float], list[Episode]] = {}
    for ep in episodes:
        groups.setdefault((ep.policy, ep.task, ep.family, ep.noise), []).append(ep)
    rows = []
    for (policy, task, family, noise), eps in groups.items():
        variants, indices, scores = _score_matrix(eps)
        seeds = seed_interval(scores)
        cases = rate_interval(float(scores.mean()), len(indices))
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


Cell = tuple[str, str, str, float]  # (policy, task, family, noise)


def _runs(episodes: Sequence[Episode]) -> dict[Cell, dict[str, dict[int, float]]]:
    """Per (policy, task, family, noise): per variant (seed), each case's success."""
    cells: dict[Cell, dict[str, dict[int, float]]] = {}
    for ep in episodes:
        cells.setdefault((ep.policy, ep.task, ep.family, ep.noise), {}).setdefault(ep.variant, {})[ep.index] = float(
            ep.success
        )
    return cells


def _paired_matrices(
    mine: dict[str, dict[int, float]], theirs: dict[str, dict[int, float]]
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """``(policy (S, C), reference (R, C))`` on the cases every seed of both ran (``None`` if none)."""
    shared = set.intersection(*(set(v) for v in (*mine.values(), *theirs.values())))
    cases = sorted(shared)
    if not cases:
        return None
    a = np.array([[runs[c] for c in cases] for _, runs in sorted(mine.items())])
    b = np.array([[runs[c] for c in cases] for _, runs in sorted(theirs.items())])
    return a, b


def _comparison_fields(result: PairedComparison, seeds: int, runs: int) -> dict[str, Any]:
    return {
        "cases": result.cases,
        "seeds": seeds,
        "reference_runs": runs,
        "policy_success": result.policy_success,
        "reference_success": result.reference_success,
        "difference": result.difference.mean,
        "low": result.difference.low,
        "high": result.difference.high,
        "improvement_probability": result.improvement.mean,
        "improvement_low": result.improvement.low,
        "improvement_high": result.improvement.high,
        "cases_policy_higher": result.policy_higher,
        "cases_reference_higher": result.reference_higher,
        "p": result.p,
        "null_sd": result.null_sd,
    }


def verdict(difference: float, p_holm: float, alpha: float = SIGNIFICANCE) -> str:
    """``"ahead"`` / ``"behind"`` where the Holm-adjusted p is below ``alpha`` (by the difference's
    sign), else ``"no difference detected"``."""
    if p_holm < alpha:
        return "ahead" if difference > 0 else "behind"
    return NO_DIFFERENCE


def _correct(rows: list[dict[str, Any]], family: Callable[[dict[str, Any]], Any]) -> None:
    """Add ``p_holm``, ``holm_tests``, ``mdd`` and ``verdict`` to ``rows``, Holm within each ``family(row)``."""
    families: dict[Any, list[dict[str, Any]]] = {}
    for row in rows:
        families.setdefault(family(row), []).append(row)
    for members in families.values():
        for row, adjusted in zip(members, holm([r["p"] for r in members]), strict=True):
            row["p_holm"] = adjusted
            row["holm_tests"] = len(members)
            sd = row["null_sd"]
            row["mdd"] = minimum_detectable_difference(sd, len(members)) if sd > 0 else None
            row["verdict"] = verdict(row["difference"], adjusted)


def paired_rows(episodes: Sequence[Episode], reference: str = "pcs") -> list[dict[str, Any]]:
    """Every other policy against ``reference`` per (task, family, noise) cell, on the cases both ran
    (:func:`baselines.statistics.paired_comparison`, one stratum).

    Fields (``results/paired.json``): ``policy``, ``reference``, ``task``, ``family``, ``noise``;
    ``cases``, ``seeds`` (the policy's), ``reference_runs``; ``policy_success``,
    ``reference_success``; ``difference`` [``low``, ``high``]: mean difference in success with its
    95% paired bootstrap interval (cases resampled, and each drawn case's seeds); ``improvement_probability``
    [``improvement_low``, ``improvement_high``]: P(policy > reference), = (1 + difference) / 2 for
    success/failure; ``cases_policy_higher`` / ``cases_reference_higher``: cases whose seed mean is
    above / below the reference's (for reading, not a test); ``p``: the permutation test's two-sided
    p (runs exchanged within each case; exact); ``p_holm``: Holm-adjusted over the ``holm_tests``
    cells of the cell's table (same task and noise level: every policy x family); ``null_sd``: the
    permutation null's SD of the difference; ``mdd``: :func:`minimum_detectable_difference` at the
    table's Bonferroni level and 80% power (``None`` where the two agree on every case);
    ``verdict``: ``"ahead"`` / ``"behind"`` where ``p_holm < SIGNIFICANCE``, else
    ``"no difference detected"``."""
    cells = _runs(episodes)
    rows = []
    for (policy, task, family, noise), mine in cells.items():
        theirs = cells.get((reference, task, family, noise))
        if policy == reference or theirs is None:
            continue
        matrices = _paired_matrices(mine, theirs)
        if matrices is None:
            continue
        a, b = matrices
        result = paired_comparison([(a, b)])
        rows.append(
            {"policy": policy, "reference": reference, "task": task, "family": family, "noise": noise}
            | _comparison_fields(result, a.shape[0], b.shape[0])
        )
    _correct(rows, lambda r: (r["task"], r["noise"]))
    return rows


def aggregate_rows(episodes: Sequence[Episode], reference: str = "pcs") -> list[dict[str, Any]]:
    """Every other policy against ``reference`` per (task, noise), pooled over the families both ran
    (``results/aggregate.json``): the fields of :func:`paired_rows` without ``family`` and with
    ``families`` (the families pooled, in the suite's order). The bootstrap is stratified by family
    (cases resampled within their family, then each drawn case's seeds); the permutation test
    exchanges runs within each case of every family; the probability of improvement averages over
    all pooled cases (each case weighs the same). Holm's family is every row of the run's aggregate
    (every policy x task x noise level)."""
    cells = _runs(episodes)
    pooled: dict[tuple[str, str, float], list[tuple[str, NDArray[np.float64], NDArray[np.float64]]]] = {}
    for (policy, task, family, noise), mine in cells.items():
        theirs = cells.get((reference, task, family, noise))
        if policy == reference or theirs is None:
            continue
        matrices = _paired_matrices(mine, theirs)
        if matrices is not None:
            pooled.setdefault((policy, task, noise), []).append((family, *matrices))
    rows = []
    for (policy, task, noise), strata in pooled.items():
        strata.sort(key=lambda s: FAMILY_ORDER.get(s[0], len(FAMILY_ORDER)))
        result = paired_comparison([(a, b) for _, a, b in strata])
        rows.append(
            {"policy": policy, "reference": reference, "task": task, "noise": noise,
             "families": [family for family, _, _ in strata]}
            | _comparison_fields(result, min(a.shape[0] for _, a, _ in strata), min(b.shape[0] for *_, b in strata))
        )  # fmt: skip
    _correct(rows, lambda r: "all")
    return rows


def _columns(mine: Sequence[dict[str, Any]], noise: float | None) -> list[tuple[str, float]]:
    """The (family, noise) columns of a table: every family x noise, or the families at ``noise``."""
    keys = {(r["family"], r["noise"]) for r in mine if noise is None or r["noise"] == noise}
    return sorted(keys, key=lambda c: (FAMILY_ORDER.get(c[0], len(FAMILY_ORDER)), c[1]))


def _matrix(
    rows: Sequence[dict[str, Any]], task: str, cell: Callable[[dict[str, Any] | None], str], noise: float | None
) -> str:
    """Markdown: one line per policy, one column per family (at ``noise``; every family x noise for
    ``None``) of ``task``, ``cell(row)`` in each."""
    mine = [r for r in rows if r["task"] == task and (noise is None or r["noise"] == noise)]
    columns = _columns(mine, noise)
    cells = {(r["policy"], r["family"], r["noise"]): r for r in mine}
    names = [family if noise is not None else f"{family}, noise {level:g}" for family, level in columns]
    lines = ["| policy | " + " | ".join(names) + " |", "|---|" + "---|" * len(columns)]
    for policy in dict.fromkeys(r["policy"] for r in mine):
        lines.append(f"| {policy} | " + " | ".join(cell(cells.get((policy, f, n))) for f, n in columns) + " |")
    return "\n".join(lines)


def points(value: float) -> int:
    """A fraction in percentage points, rounded to the nearest integer (Python's ``round``: half to even)."""
    return round(100 * value)


ZERO = 1e-9  # a signed value within this of 0 is 0 (a mean difference's rounding error), not a negative


def signed_points(value: float) -> str:
    """A signed fraction in percentage points: ``+12``, ``-3``, and ``-0`` for a negative value that
    rounds to 0 (``-0.003``), so that an interval ``[-7, -0]`` lies below zero as its value does;
    ``+0`` for 0 itself and for a positive value that rounds to 0."""
    rounded = points(value)
    return "-0" if rounded == 0 and value < -ZERO else f"{rounded:+d}"


def difference_text(row: Mapping[str, Any]) -> str:
    """``+12 [+4, +20]``: a row's difference and interval in signed percentage points (:func:`signed_points`)."""
    return f"{signed_points(row['difference'])} [{signed_points(row['low'])}, {signed_points(row['high'])}]"


def _paired_cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    return difference_text(row) + (f" **{row['verdict']}**" if row["verdict"] != NO_DIFFERENCE else "")


def paired_table(rows: Sequence[dict[str, Any]], task: str, noise: float | None = None) -> str:
    """Markdown: each policy's paired difference to the reference (rows) per family (columns) at
    ``noise`` (``None``: every family x noise): ``+12 [+4, +20] **ahead**``, in success percentage
    points, the verdict shown where it is not "no difference detected"."""
    return _matrix(rows, task, _paired_cell, noise)


def _cell(row: dict[str, Any] | None) -> str:
    if row is None:
        return "-"
    text = f"{points(row['success_rate'])}% [{points(row['case_ci_low'])}-{points(row['case_ci_high'])}]"
    if row["seeds"] > 1:
        text += f" ({points(row['seed_ci_low'])}-{points(row['seed_ci_high'])})"
    if row["errors"]:
        text += f" ({row['errors']} crashed)"
    return text


def task_table(rows: Sequence[dict[str, Any]], task: str, noise: float | None = None) -> str:
    """Markdown: success per policy (rows) and family (columns) at ``noise`` for ``task`` (``None``:
    a column per family x noise).

    Cells: ``86% [75-93]``, mean success [its 95% Wilson interval over the cases], then for several
    seeds ``(79-84)``, the seed-level 95% interval (stratified bootstrap), all in percent.
    """
    return _matrix(rows, task, _cell, noise)


def episode_record(episode: Episode) -> dict[str, Any]:
    """JSON-ready dict of an episode."""
    return asdict(episode)
