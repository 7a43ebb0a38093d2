"""Squeezes that hold a point, over all actuators, and chains of them along a segment.

The paper squeezes with the three actuators of a triangle (:mod:`baselines.amplitudes`); the
extensions hold a point with the stiffest minimum any non-negative amplitudes make there (the
holdability LP), and *convey* the element along a segment by a chain of such squeezes.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics.geometry import segments_intersect_polygon
from actuator_env.scenarios.scenario import Scenario
from baselines.amplitudes import general_squeeze
from baselines.pcs.settings import StepKind

FloatArray = NDArray[np.float64]
CHAIN_SPACING = 3.0  # [units] between the waypoints of a chain of squeezes
CHAIN_MIN_RATE = 0.002  # [1/time] of a chain's intermediate squeezes: weaker ones crawl (~100 steps per e-fold)
CHAIN_HANDOVER = 1.5  # [units] from a waypoint at which a chain moves on to the next
WAYPOINT_LATTICE = 1.0  # [units]: intermediate waypoints are rounded to this lattice
SQUEEZE_CACHE = 1 << 16  # stiffest squeezes kept in memory (a few hundred per layout)
STAND_IN_RADII = (0.5, 0.75)  # of the goal tolerance: rings searched for a holdable stand-in goal
STAND_IN_ANGLES = 12  # points per ring


@dataclass(frozen=True)
class Waypoint:
    """A squeeze of a chain: ``amplitudes`` ``(n,)`` hold a minimum at ``point`` ``(2,)`` with ``rate``
    [1/time] (its smallest Hessian eigenvalue); ``kind``: the step kind it is labelled with when it
    ends a plan (``"final"`` for the paper's closed form, ``"lp_final"`` for the stiffest over all
    actuators, ``"stand_in"``)."""

    point: FloatArray
    amplitudes: FloatArray
    rate: float
    kind: StepKind = "lp_final"


@functools.lru_cache(maxsize=SQUEEZE_CACHE)
def _stiffest(actuators: bytes, count: int, strength: float, x: float, y: float) -> tuple[FloatArray, float] | None:
    """The stiffest squeeze (amplitudes ``(n,)``, rate) holding ``(x, y)`` for the layout whose actuator
    positions ``(count, 2)`` are the float64 ``actuators`` bytes; cached across controllers (an LP takes
    ~2 ms, and episodes on one layout, re-plans and noise levels ask for the same points)."""
    positions = np.frombuffer(actuators, dtype=np.float64).reshape(count, 2)
    squeeze = general_squeeze(positions, np.array([x, y]), strength)
    return None if squeeze is None else (squeeze.amplitudes, squeeze.min_eigenvalue)


def stiffest_squeeze(scenario: Scenario, strength: float, point: FloatArray) -> Waypoint | None:
    """The stiffest squeeze of ``scenario``'s actuators holding ``point`` (``None`` if none holds it)."""
    actuators = scenario.actuators
    held = _stiffest(actuators.tobytes(), actuators.shape[0], strength, float(point[0]), float(point[1]))
    return None if held is None else Waypoint(point, held[0], held[1])


def stand_in(scenario: Scenario, strength: float, tolerance: float) -> Waypoint | None:
    """The stiffest holdable point on rings of ``STAND_IN_RADII`` of ``tolerance`` around ``scenario``'s
    goal, labelled ``"stand_in"`` (for the reach task, where no minimum can sit at the goal: touching
    it is all the task asks); ``None`` if none of them is holdable."""
    angles = np.linspace(0.0, 2.0 * math.pi, STAND_IN_ANGLES, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    best: Waypoint | None = None
    for fraction in STAND_IN_RADII:
        for offset in ring:
            waypoint = stiffest_squeeze(scenario, strength, scenario.goal + fraction * tolerance * offset)
            if waypoint is not None and (best is None or waypoint.rate > best.rate):
                best = waypoint
    return None if best is None else dataclasses.replace(best, kind="stand_in")


def chain(scenario: Scenario, strength: float, start: FloatArray, target: FloatArray) -> tuple[Waypoint, ...] | None:
    """Squeezes at waypoints every ``CHAIN_SPACING`` units on the straight segment from ``start`` to
    ``target``, or ``None`` if the segment meets an obstacle or a waypoint before the target
    cannot be held at ``CHAIN_MIN_RATE`` or more."""
    if any(segments_intersect_polygon(start, target, poly) for poly in scenario.obstacles):
        return None
    count = max(1, math.ceil(float(np.linalg.norm(target - start)) / CHAIN_SPACING))
    waypoints = []
    for i in range(count, 0, -1):  # from the target back: most chains fail, if at all, near it
        point = start + (target - start) * (i / count)
        # Intermediate waypoints on a lattice: re-plans from nearby positions share their LPs.
        point = point if i == count else np.round(point / WAYPOINT_LATTICE) * WAYPOINT_LATTICE
        waypoint = stiffest_squeeze(scenario, strength, point)
        if waypoint is None or (i < count and waypoint.rate < CHAIN_MIN_RATE):
            return None
        waypoints.append(waypoint)
    return tuple(waypoints[::-1])
