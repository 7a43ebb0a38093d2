"""The policy boundary: what a policy may read of an environment, for one env or a batch.

A policy acts on B rows at once (B = 1 for a single environment). It receives the observation and an
:class:`EnvView` — the environment's parameters, each row's scenario and shortest-path structure, the
element's position and whether the row's episode has just begun — openly, through
``env.unwrapped.policy_view()``, never through private attributes. Learned policies read the
observation; scripted ones (PCS, the greedy pusher) read the view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams, StepResult, integrate
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.actions import to_actions
from actuator_env.step.params import EnvParams

if TYPE_CHECKING:
    from actuator_env.step.transition import Rows

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class RepeatedLayout:
    """One scenario's arrays repeated for a batch of candidates, for the noise-free look-ahead and for
    noisy rollouts in one layout (kept per batch size: a search steps one batch size many times)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self._repeated: dict[int, tuple[FloatArray, FloatArray, FloatArray, FloatArray]] = {}

    def arrays(self, count: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Actuators ``(C, n, 2)``, bounds ``(C, 4)`` and obstacle edge starts and ends ``(C, E, 2)``."""
        if count not in self._repeated:
            start, end = self.scenario.edges
            self._repeated[count] = (
                np.repeat(self.scenario.actuators[None], count, axis=0),
                np.repeat(np.asarray(self.scenario.bounds, dtype=np.float64)[None], count, axis=0),
                np.repeat(start[None], count, axis=0), np.repeat(end[None], count, axis=0),
            )  # fmt: skip
        return self._repeated[count]

    def step(
        self,
        positions: FloatArray,
        amplitudes: FloatArray,
        dynamics: DynamicsParams,
        active: BoolArray | None = None,
        heading: FloatArray | None = None,
        drift: FloatArray | None = None,
    ) -> StepResult:
        """One environment step of ``C`` candidates from ``positions (C, 2)`` under ``amplitudes
        (C, n)``: noise-free, or with the noise draws ``heading (C,)`` and ``drift (C, 2)``."""
        actuators, bounds, starts, ends = self.arrays(positions.shape[0])
        return integrate(
            positions, actuators, amplitudes, dynamics, bounds, starts, ends, heading=heading, drift=drift,
            active=active,
        )  # fmt: skip


# follow_layout's modes: every chain, until the first arrives, or only as long as one could arrive soonest.
FollowMode = Literal["all", "first", "soonest"]
FOLLOW_MODES: tuple[FollowMode, ...] = ("all", "first", "soonest")


def follow_layout(
    scenario: Scenario,
    starts: FloatArray,
    fields: FloatArray,
    points: FloatArray,
    lengths: NDArray[np.int64],
    dynamics: DynamicsParams,
    steps: int,
    radius: float,
    handover: float,
    clearance: float,
    until: FollowMode = "all",
) -> NDArray[np.int64]:
    """Noise-free chains of held fields in ``scenario``'s layout, stepped by the environments' own
    integrator (compiled: :func:`actuator_env.physics.kernel.follow_batch`).

    Chain ``c`` starts at ``starts[c]`` ``(C, 2)`` and holds the amplitudes ``fields[c, i]``
    ``(C, L, n)`` of its waypoint ``i`` until a step ends within ``handover`` [units] of
    ``points[c, i]`` ``(C, L, 2)``, then its next, up to its ``lengths[c]`` ``(C,)``-th. Returns the
    steps ``(C,)`` after which a chain first ends a step within ``radius`` [units] of its last
    waypoint, 0 if it does not within ``steps`` or first collides, exits, hits an actuator or ends a
    step within ``clearance`` [units] of an actuator's center.

    ``until`` saves the work a search does not need: ``"first"`` runs the chains in order until one
    arrives (the later ones return 0); ``"soonest"`` runs a chain only as long as it could still
    arrive strictly sooner than every earlier one (the soonest chain, the first among equals, and its
    steps are exact; a later chain that cannot beat it returns 0). The chosen chain and its steps are
    those of ``"all"``.
    """
    if until not in FOLLOW_MODES:
        raise ValueError(f"follow_layout: until must be one of {FOLLOW_MODES}, got {until!r}")
    count = starts.shape[0]
    if fields.shape[:2] != points.shape[:2] or fields.shape[0] != count or lengths.shape != (count,):
        raise ValueError(
            f"follow_layout: starts {starts.shape}, fields {fields.shape}, points {points.shape} and "
            f"lengths {lengths.shape} must agree on the chains (C) and waypoints (L)"
        )
    if count and (lengths.min() < 1 or lengths.max() > fields.shape[1]):
        raise ValueError(f"follow_layout: lengths must be in [1, {fields.shape[1]}], got {lengths.tolist()}")
    edge_start, edge_end = scenario.edges
    return kernel.follow_batch(  # type: ignore[no-any-return]
        np.ascontiguousarray(starts, dtype=np.float64), np.ascontiguousarray(fields, dtype=np.float64),
        np.ascontiguousarray(points, dtype=np.float64), np.ascontiguousarray(lengths, dtype=np.int64),
        int(steps), float(radius), float(handover), float(clearance), scenario.actuators,
        np.asarray(scenario.bounds, dtype=np.float64), edge_start, edge_end,
        np.ones(edge_start.shape[0], dtype=bool), dynamics.kernel(), FOLLOW_MODES.index(until),
    )  # fmt: skip


def simulate_layouts(
    scenarios: Sequence[Scenario],
    positions: FloatArray,
    amplitudes: FloatArray,
    dynamics: DynamicsParams,
    active: BoolArray | None = None,
) -> StepResult:
    """One noise-free environment step (the environments' own integrator) of ``C`` candidates:
    candidate ``c`` starts at ``positions[c]`` ``(C, 2)`` in ``scenarios[c]``'s layout and holds
    ``amplitudes[c]`` ``(C, n)``; rows not ``active`` stay. The look-ahead of PCS's searches and the
    greedy pushers; the roadmap's noisy rollouts step a :class:`RepeatedLayout` the same way.

    Obstacle edges are padded to the longest layout's count and masked, so layouts with different
    obstacles share one call; a single layout passes its edges unpadded.
    """
    count = len(scenarios)
    if count == 0:
        raise ValueError("simulate_layouts needs at least one candidate")
    first = scenarios[0]
    if all(s is first for s in scenarios):  # one layout: its arrays repeated, no mask needed
        return RepeatedLayout(first).step(positions, amplitudes, dynamics, active=active)
    edges = [s.edges for s in scenarios]
    width = max(e[0].shape[0] for e in edges)
    starts = np.zeros((count, width, 2))
    ends = np.zeros((count, width, 2))
    mask = np.zeros((count, width), dtype=bool)
    for c, (e_start, e_end) in enumerate(edges):
        starts[c, : e_start.shape[0]] = e_start
        ends[c, : e_end.shape[0]] = e_end
        mask[c, : e_start.shape[0]] = True
    return integrate(
        positions, np.stack([s.actuators for s in scenarios]), amplitudes, dynamics,
        np.array([s.bounds for s in scenarios], dtype=np.float64), starts, ends, mask, active=active,
    )  # fmt: skip


@dataclass(frozen=True)
class EnvView:
    """B rows of an environment as a policy may see them.

    Attributes:
        params: The environment's parameters (dynamics, task, amplitude mode, ...).
        scenarios: Each row's current scenario (B).
        paths: Each row's obstacle-aware shortest-path structure to its goal (B).
        positions: ``(B, 2)`` element positions [units].
        episode_starts: ``(B,)`` True where no step has been taken in the row's episode yet.
        held_time: ``(B,)`` time [time] the element has stayed within the goal tolerance so far.
        active: ``(B,)`` rows that need an action (a batch rollout leaves finished rows out: policies
            may return anything there and need not compute it).
    """

    params: EnvParams
    scenarios: tuple[Scenario, ...]
    paths: tuple[PathDistance, ...]
    positions: FloatArray
    episode_starts: BoolArray
    held_time: FloatArray
    active: BoolArray

    @classmethod
    def of_rows(cls, rows: Rows) -> EnvView:
        """The view of an environment's :class:`~actuator_env.step.transition.Rows`."""
        scenarios = tuple(rows.scenario(i) for i in range(rows.batch))
        return cls(
            params=rows.params,
            scenarios=scenarios,
            paths=tuple(rows.prepare(s) for s in scenarios),
            positions=rows.positions.copy(),
            episode_starts=rows.elapsed == 0,
            held_time=rows.held.astype(np.float64) * rows.params.dynamics.dt,
            active=np.ones(rows.batch, dtype=bool),
        )

    @property
    def batch(self) -> int:
        """``B``."""
        return len(self.scenarios)

    def simulate(
        self, rows: Sequence[int] | NDArray[np.int64], amplitudes: FloatArray, positions: FloatArray | None = None
    ) -> StepResult:
        """One noise-free step of candidate fields: candidate ``c`` holds ``amplitudes[c]`` ``(C, n)``
        in row ``rows[c]``'s layout, from ``positions[c]`` ``(C, 2)`` (default: that row's element
        position). The environment's own integrator, without its noise (:func:`simulate_layouts`)."""
        index = np.asarray(rows, dtype=np.int64)
        start = self.positions[index] if positions is None else positions
        return simulate_layouts([self.scenarios[r] for r in index], start, amplitudes, self.params.dynamics)


@runtime_checkable
class Policy(Protocol):
    """Anything that maps an observation batch and an :class:`EnvView` to actions ``(B, n)``."""

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)`` in the action space for the B rows of ``view``."""
        ...


class ScriptedPolicy:
    """Base of policies that compute amplitudes from the :class:`EnvView`, row by row.

    Subclasses implement :meth:`amplitudes` (and :meth:`start` when they keep per-episode state).
    ``predict`` gives the SB3 interface for a single environment passed at construction.

    Args:
        env: Optional environment for :meth:`predict` (its ``unwrapped.policy_view()`` is read).
    """

    def __init__(self, env: Any = None) -> None:
        self.env = env

    def start(self, view: EnvView, row: int) -> None:
        """A new episode begins in ``row`` (called before its first :meth:`amplitudes`)."""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The amplitudes ``(n,)`` for ``row``."""
        raise NotImplementedError

    def reason(self, row: int) -> str:
        """Why the policy has no plan for ``row``'s current episode (``""``: it has one, or plans none)."""
        return ""

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: :meth:`amplitudes` of every active row (zeros elsewhere), as actions of the
        env's amplitude mode."""
        amplitudes = np.zeros((view.batch, view.params.num_actuators))
        for row in np.flatnonzero(view.active):
            if view.episode_starts[row]:
                self.start(view, int(row))
            amplitudes[row] = self.amplitudes(view, int(row))
        return to_actions(amplitudes, view.params.amplitude_mode)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """``(action, state)`` like an SB3 model's ``predict``, for the environment given at construction."""
        if self.env is None:
            raise TypeError(f"{type(self).__name__}.predict needs the environment: pass env= at construction")
        view = self.env.unwrapped.policy_view()
        actions = self.act(observation, view)
        batched = np.asarray(observation["achieved_goal"] if isinstance(observation, dict) else observation).ndim == 2
        return (actions if batched else actions[0]), state
