"""The planner's noise-free look-ahead: the environment's own integrator stepped over candidate fields.

Every search of the planner (pushes, chains, flybys, hold corrections) simulates its candidates
here, all of them in one batch per step, so what it plans is what the environment does without
noise, obstacles and actuators included.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.simulate import FollowMode, RepeatedLayout, follow_layout
from actuator_env.physics import kernel
from actuator_env.physics.dynamics import DynamicsParams, StepResult
from actuator_env.scenarios.scenario import Scenario
from baselines.pcs.fields import CHAIN_HANDOVER, Waypoint

FloatArray = NDArray[np.float64]
ACTUATOR_CLEARANCE = 3.0  # actuator radii: searched pushes and chains passing closer are rejected


class LookAhead:
    """Noise-free steps of ``scenario`` under ``dynamics`` for batches of candidate fields."""

    def __init__(self, scenario: Scenario, dynamics: DynamicsParams) -> None:
        self.scenario = scenario
        self.dynamics = dynamics
        self.layout = RepeatedLayout(scenario)  # its repeated arrays kept across the searches' steps

    def step(self, positions: FloatArray, amplitudes: FloatArray, active: Any = None) -> StepResult:
        """One noise-free environment step (the environment's own integrator) from ``positions``
        ``(2,)`` or ``(C, 2)`` with ``amplitudes`` ``(n,)`` or ``(C, n)``; rows not ``active`` stay."""
        pos = np.atleast_2d(positions)
        fields = np.atleast_2d(amplitudes)
        if fields.shape[0] == 1 and pos.shape[0] > 1:
            fields = np.repeat(fields, pos.shape[0], axis=0)
        return self.layout.step(pos, fields, self.dynamics, active=active)

    def failed(self, result: StepResult, clearance: float = ACTUATOR_CLEARANCE) -> NDArray[np.bool_]:
        """Rows of a simulated step that collided, left the workspace, hit an actuator or came within
        ``clearance`` actuator radii of one (noise would carry the element into it)."""
        close = kernel.near_actuators_batch(
            np.ascontiguousarray(result.positions), self.scenario.actuators, clearance * self.dynamics.actuator_radius
        )  # the rule follow_layout's chains use, compiled once
        return np.asarray(result.collided | result.exited | result.hit_actuator | close)

    def follow(
        self,
        starts: FloatArray,
        chains: Sequence[tuple[Waypoint, ...]],
        steps: int,
        radius: float,
        until: FollowMode = "all",
    ) -> NDArray[np.int64]:
        """Run each chain of fields noise-free from its start ``(C, 2)``: hold a waypoint's amplitudes
        until within ``CHAIN_HANDOVER`` of it, then the next; the steps ``(C,)`` after which a row first
        ends a step within ``radius`` of its last waypoint, 0 if it does not within ``steps`` or fails
        first (:meth:`failed`: a collision, an exit, or within ``ACTUATOR_CLEARANCE`` of an actuator).
        ``until`` ("all", "first", "soonest") skips chains a search cannot choose
        (:func:`~actuator_env.control.simulate.follow_layout`)."""
        count = len(chains)
        lengths = np.array([len(c) for c in chains], dtype=np.int64)
        fields = np.zeros((count, int(lengths.max()), self.scenario.num_actuators))
        points = np.zeros((count, int(lengths.max()), 2))
        for r, waypoints in enumerate(chains):
            fields[r, : len(waypoints)] = [w.amplitudes for w in waypoints]
            points[r, : len(waypoints)] = [w.point for w in waypoints]
        return follow_layout(
            self.scenario, np.asarray(starts, dtype=np.float64), fields, points, lengths, self.dynamics,
            steps, radius, CHAIN_HANDOVER, ACTUATOR_CLEARANCE * self.dynamics.actuator_radius, until,
        )  # fmt: skip

    def arrival(
        self, starts: FloatArray, fields: FloatArray, radius: float, steps: int, until: FollowMode = "all"
    ) -> NDArray[np.int64]:
        """Noise-free steps ``(C,)`` of each push (start ``(C, 2)``, amplitudes ``(C, n)``) until it first
        ends a step within ``radius`` of the goal, within ``steps``; 0 if never (``until``: :meth:`follow`):
        each push a chain of one waypoint at the goal, its arrays made at once (a flyby search has
        thousands)."""
        count = fields.shape[0]
        return follow_layout(
            self.scenario, np.asarray(starts, dtype=np.float64), np.asarray(fields, dtype=np.float64)[:, None, :],
            np.broadcast_to(self.scenario.goal, (count, 1, 2)), np.ones(count, dtype=np.int64), self.dynamics,
            steps, radius, CHAIN_HANDOVER, ACTUATOR_CLEARANCE * self.dynamics.actuator_radius, until,
        )  # fmt: skip
