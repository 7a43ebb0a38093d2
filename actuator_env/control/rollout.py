"""The rollout runner: (env, policy, seed) -> :class:`EpisodeRecord`, for one env or a batch.

:func:`rollout` runs one episode in a single env; :func:`rollout_batch` runs the first episode of
every row of a native vector env at once (one policy call and one transition per step for all rows).
Both produce the same :class:`EpisodeRecord`. The benchmark harness, the planner's ``plan`` and
``execute``, the figures, the failure counts, the PCS evaluation and the tests all run their episodes
through them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import Policy

FloatArray = NDArray[np.float64]
Ending = Literal["success", "collision", "hit_actuator", "exit", "time_limit", "stopped"]


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode as it happened.

    Attributes:
        seed: The reset seed.
        positions: ``(T + 1, 2)`` element positions [units], the start first.
        actions: ``(T, n)`` the actions taken.
        rewards: ``(T,)``.
        infos: The step infos (the reset info is not included).
        success: ``info["is_success"]`` of the last step.
        terminated, truncated: Of the last step.
        ending: Why the episode ended: ``"success"``, ``"collision"``, ``"hit_actuator"``, ``"exit"``,
            ``"time_limit"`` (truncated), or ``"stopped"`` (``max_steps`` reached, or terminated
            without one of those events).
        observations: The ``T + 1`` observations, the reset's first, when the rollout was asked to
            keep them (``None`` otherwise).
    """

    seed: int | None
    positions: FloatArray
    actions: NDArray[np.float32]
    rewards: FloatArray
    infos: tuple[dict[str, Any], ...]
    success: bool
    terminated: bool
    truncated: bool
    ending: Ending
    observations: tuple[Any, ...] | None = None

    @property
    def steps(self) -> int:
        """Number of steps taken."""
        return int(self.rewards.shape[0])

    @property
    def total_reward(self) -> float:
        """The undiscounted return."""
        return float(self.rewards.sum())


def ending_of(info: dict[str, Any], truncated: bool) -> Ending:
    """Why an episode whose last step reported ``info`` (and ``truncated``) ended."""
    if info.get("is_success"):
        return "success"
    if info.get("collision"):
        return "collision"
    if info.get("hit_actuator"):
        return "hit_actuator"
    if info.get("exited"):
        return "exit"
    return "time_limit" if truncated else "stopped"


def _batched(observation: Any) -> Any:
    if isinstance(observation, dict):
        return {key: np.asarray(value)[None] for key, value in observation.items()}
    return np.asarray(observation)[None]


def rollout(
    env: gym.Env[Any, Any],
    policy: Policy,
    seed: int | None,
    *,
    options: dict[str, Any] | None = None,
    max_steps: int | None = None,
    keep_observations: bool = False,
) -> EpisodeRecord:
    """Run one episode of ``policy`` in ``env`` from ``env.reset(seed=seed, options=options)``.

    The policy gets the observation as a batch of one and ``env.unwrapped.policy_view()``. The
    episode ends when the environment terminates or truncates it, or after ``max_steps`` steps.
    ``keep_observations`` keeps every observation in the record (datasets need them).
    """
    observation, _ = env.reset(seed=seed, options=options)
    observations = [observation] if keep_observations else None
    unwrapped: Any = env.unwrapped
    positions = [unwrapped.position]
    actions: list[NDArray[np.float32]] = []
    rewards: list[float] = []
    infos: list[dict[str, Any]] = []
    terminated = truncated = False
    while not (terminated or truncated) and (max_steps is None or len(rewards) < max_steps):
        action = np.asarray(policy.act(_batched(observation), unwrapped.policy_view()))[0]
        observation, reward, terminated, truncated, info = env.step(action)
        if observations is not None:
            observations.append(observation)
        positions.append(unwrapped.position)
        actions.append(action)
        rewards.append(float(reward))
        infos.append(info)
    last = infos[-1] if infos else {}
    return EpisodeRecord(
        seed=seed,
        positions=np.asarray(positions),
        actions=np.asarray(actions, dtype=np.float32).reshape(len(actions), -1),
        rewards=np.asarray(rewards),
        infos=tuple(infos),
        success=bool(last.get("is_success", False)),
        terminated=bool(terminated),
        truncated=bool(truncated),
        ending=ending_of(last, bool(truncated)) if infos else "stopped",
        observations=None if observations is None else tuple(observations),
    )


def _row_infos(info: dict[str, Any], rows: NDArray[np.int64]) -> list[dict[str, Any]]:
    """Rows of a vector env's info arrays as single-env infos (Gymnasium masks dropped).

    Each column is turned into Python values once (``tolist``), then indexed per row.
    """
    columns: dict[str, list[Any]] = {}
    for key, value in info.items():
        if key.startswith("_") or key in ("final_obs", "final_info", "reward_terms", "amplitudes"):
            continue
        columns[key] = value.tolist()
    terms = {name: column.tolist() for name, column in info["reward_terms"].items() if not name.startswith("_")}
    amplitudes = info["amplitudes"]
    out = []
    for row in rows:
        single = {key: column[row] for key, column in columns.items()}
        single["reward_terms"] = {name: column[row] for name, column in terms.items()}
        single["amplitudes"] = amplitudes[row].copy()
        out.append(single)
    return out


def rollout_batch(
    env: Any,
    policy: Policy,
    seed: int | Sequence[int],
    *,
    options: dict[str, Any] | None = None,
    max_steps: int | None = None,
) -> list[EpisodeRecord]:
    """The first episode of every row of a native vector env (``NEXT_STEP`` autoreset), all at once.

    ``env.reset(seed=seed, options=options)`` seeds row ``i`` with ``seed + i`` (or ``seed[i]`` for a
    list), so row ``i``'s record equals :func:`rollout` in a single env reset with that seed. A row that
    has ended is left out of the policy's view (``EnvView.active``) while the others go on; the runner
    stops when every row has ended (or after ``max_steps``).
    """
    unwrapped: Any = env.unwrapped
    count = unwrapped.num_envs
    seeds = [seed + row for row in range(count)] if isinstance(seed, int) else [int(s) for s in seed]
    observation, _ = env.reset(seed=seeds, options=options)
    positions: list[list[NDArray[np.float64]]] = [[p] for p in unwrapped.positions]
    actions: list[list[NDArray[np.float32]]] = [[] for _ in range(count)]
    rewards: list[list[float]] = [[] for _ in range(count)]
    infos: list[list[dict[str, Any]]] = [[] for _ in range(count)]
    ended = np.zeros(count, dtype=bool)
    last_terminated = np.zeros(count, dtype=bool)
    last_truncated = np.zeros(count, dtype=bool)
    steps = 0
    while not ended.all() and (max_steps is None or steps < max_steps):
        view = dataclasses.replace(unwrapped.policy_view(), active=~ended)
        action = np.asarray(policy.act(observation, view), dtype=np.float32)
        observation, reward, terminated, truncated, info = env.step(action)
        steps += 1
        now = unwrapped.positions
        live = np.flatnonzero(~ended)
        for row, row_info in zip(live, _row_infos(info, live), strict=True):
            positions[row].append(now[row])
            actions[row].append(action[row])
            rewards[row].append(float(reward[row]))
            infos[row].append(row_info)
        last_terminated |= terminated & ~ended
        last_truncated |= truncated & ~ended
        ended |= terminated | truncated
    records = []
    for index in range(count):
        last = infos[index][-1] if infos[index] else {}
        trunc = bool(last_truncated[index])
        records.append(
            EpisodeRecord(
                seed=seeds[index],
                positions=np.asarray(positions[index]),
                actions=np.asarray(actions[index], dtype=np.float32).reshape(len(actions[index]), -1),
                rewards=np.asarray(rewards[index]),
                infos=tuple(infos[index]),
                success=bool(last.get("is_success", False)),
                terminated=bool(last_terminated[index]),
                truncated=trunc,
                ending=ending_of(last, trunc) if infos[index] else "stopped",
            )
        )
    return records
