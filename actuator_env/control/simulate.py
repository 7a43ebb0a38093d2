"""Noise-free (or given-noise) look-ahead in a scenario's layout, with the environments' own integrator.

What scripted policies simulate before they act: :class:`RepeatedLayout` (one scenario's arrays for a
batch of candidates), :func:`follow_layout` (chains of held fields, compiled:
:func:`actuator_env.physics.kernel.follow_batch`) and :func:`simulate_layouts` (one step of candidates
in their own layouts; :meth:`actuator_env.control.interface.EnvView.simulate` calls it). The noisy
look-ahead of candidate sequences is :mod:`actuator_env.control.lookahead`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams, StepResult, integrate
from actuator_env.scenarios.scenario import Scenario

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
