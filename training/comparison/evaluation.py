"""Episodes of the comparison: a policy run on suite cases and recorded.

Every policy, scripted or learned, is evaluated through the same policy boundary
(:mod:`actuator_env.control.interface`) and the rollout runner: :func:`run_cases` runs the cases of
one (family, task) at one noise level as the rows of one vector env; :func:`run_episode` runs one
case in a single env (the same episode as its row, tested). Their summaries and the paired tests
against PCS are :mod:`training.comparison.analysis`'s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np

from actuator_env.control.interface import ScriptedPolicy
from actuator_env.control.rollout import EpisodeRecord, rollout, rollout_batch
from actuator_env.envs.vector import ActuatorNetVectorEnv
from actuator_env.step.observation import ObservationKind
from training.comparison.suite import Case

PolicyFactory = Callable[[Any], Any]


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


def episode_record(episode: Episode) -> dict[str, Any]:
    """JSON-ready dict of an episode: its fields by name (what ``dataclasses.asdict`` gives, without
    copying the trajectory's lists point by point: the dict holds the episode's own lists)."""
    return {f.name: getattr(episode, f.name) for f in fields(episode)}
