"""Pushes: candidate fields and their noise-free search into a capture region on a path to the goal.

The paper pushes with one actuator, the vertex opposite the edge shared with the next triangle
(:meth:`Workspace.push_field`); the search below simulates any set of candidate pushes together and
says, for each, where it lands and how deep, so the controller can take the paper's push when it
works and search others (extension) when it does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from baselines.pcs.simulation import ACTUATOR_CLEARANCE, LookAhead
from baselines.pcs.workspace import Workspace

FloatArray = NDArray[np.float64]
PUSH_SCALES = (1.0, 0.5)  # first-step displacements of the pushes searched, in push_step
PAIR_ACTUATORS = 4  # nearest the element: pairs of them push together in the push search (extension)


@dataclass(frozen=True)
class PushTrial:
    """A noise-free push simulated from the current position.

    Attributes:
        depth: Deepest capture depth reached [units].
        steps: Environment steps to reach it.
        path: Triangle path from the landing triangle to the goal's.
        corridor: Triangles the push crossed on the way.
        amplitudes: ``(n,)`` the push's field.
    """

    depth: float
    steps: int
    path: list[int]
    corridor: frozenset[int]
    amplitudes: FloatArray


def push_fields(space: Workspace, x: FloatArray, actuators: list[int], pairs: bool = False) -> FloatArray:
    """Candidate push fields ``(C, n)`` from ``x``: each actuator at first-step displacements of
    ``PUSH_SCALES`` push steps, and with ``pairs`` (extension: the paper pushes with one actuator)
    the mean of two of the ``PAIR_ACTUATORS`` nearest, whose push points between theirs."""
    fields = [space.push_field(a, x, scale) for a in actuators for scale in PUSH_SCALES]
    if pairs:
        near = actuators[:PAIR_ACTUATORS]
        fields += [
            0.5 * (space.push_field(a, x) + space.push_field(b, x)) for i, a in enumerate(near) for b in near[i + 1 :]
        ]
    return np.stack(fields)


def search_pushes(
    space: Workspace,
    look: LookAhead,
    x: FloatArray,
    fields: FloatArray,
    target: int,
    exclude: int = -1,
    clearance: float = ACTUATOR_CLEARANCE,
) -> list[PushTrial | None]:
    """Simulate a noise-free push from ``x`` with each field of ``fields`` ``(C, n)`` into a capture
    region on a path to triangle ``target``, all candidates in one batch per step.

    The search runs ``search_steps`` steps, and on up to ``max_phase_steps`` while no candidate has
    landed. Landing in triangle ``exclude`` (the one being left) does not count. Each trial is the push's
    deepest capture point, or ``None`` if the push never gets the landing triangle's margin deep
    (``Workspace.landing_margins``). A candidate stops at a collision, an exit, leaving the hull
    (repulsive actuators cannot bring it back) or once past its deepest point.
    """
    tri, settings = space.triangulation, space.settings
    count = fields.shape[0]
    pos = np.repeat(x[None], count, axis=0)
    start = space.find(x)
    corridors: list[set[int]] = [{start} for _ in range(count)]
    best: list[PushTrial | None] = [None] * count
    paths: dict[int, list[int] | None] = {}  # triangle path to the goal, per landing triangle
    running = np.ones(count, dtype=bool)
    for steps in range(1, settings.max_phase_steps + 1):
        # Adaptive horizon: past search_steps only while nothing has been found (a distant
        # actuator pushes at a fraction of a unit per step).
        if steps > settings.search_steps and any(trial is not None for trial in best):
            break
        result = look.step(pos, fields, running)
        pos = result.positions
        here_all = tri.find(pos)
        running &= ~look.failed(result, clearance) & (here_all >= 0)
        live = np.flatnonzero(running)
        depths = np.zeros(count)
        for t in np.unique(here_all[live]):  # one capture-map lookup per triangle reached
            if not tri.blocked[t] and t != exclude:
                rows = live[here_all[live] == t]
                depths[rows] = space.capture_map(int(t)).depth_at(pos[rows])
        for c in live:
            here = int(here_all[c])
            corridors[c].add(here)
            if tri.blocked[here] or here == exclude:
                continue
            trial = best[c]
            if trial is not None and depths[c] < trial.depth:
                running[c] = False  # past the deepest point
                continue
            if depths[c] >= space.landing_margins[here]:
                if here not in paths:
                    paths[here] = space.path(here, target)
                path = paths[here]
                if path is not None:
                    best[c] = PushTrial(float(depths[c]), steps, list(path), frozenset(corridors[c]), fields[c])
        if not running.any():
            break
    return best
