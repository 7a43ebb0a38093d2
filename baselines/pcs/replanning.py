"""Where the controller goes next: the paper's push to the next triangle, and re-planning from anywhere.

Each function returns a :class:`~baselines.pcs.phases.Phase` carrying the triangle path it serves
(a re-route is a new phase on a new path); the only state they change is the workspace's set of
banned moves (a push that fails even noise-free is never planned again).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from baselines.pcs.fields import chain
from baselines.pcs.phases import Phase
from baselines.pcs.push_search import PushTrial, push_fields, search_pushes
from baselines.pcs.settings import StepKind
from baselines.pcs.simulation import ACTUATOR_CLEARANCE, LookAhead
from baselines.pcs.workspace import Workspace

FloatArray = NDArray[np.float64]
TIGHT_CLEARANCE = 1.5  # actuator radii: the clearance a recovery accepts when nothing keeps the wider one
DEPTH_CAP = 3.0  # capture depths beyond this many margins count as equally robust when ranking pushes
CONVEY_TARGETS = 4  # incenters a recovery by conveying tries


def next_push(space: Workspace, look: LookAhead, x: FloatArray, path: tuple[int, ...], index: int) -> Phase:
    """The push out of ``path[index]``: the paper's, by the vertex opposite the shared edge, if its
    noise-free simulation gets ``capture_margin`` deep into the next capture region; otherwise the
    paper's push on a detour around the failed move, or the best push any actuator gives (as when
    recovering)."""
    triangle, target = path[index], path[-1]
    if not space.settings.searched_pushes:  # the paper's push, unchecked: it hands over once captured
        nxt = path[index + 1]
        field = space.push_field(space.triangulation.opposite_vertex(triangle, nxt), x)
        corridor = frozenset({triangle, nxt})
        return Phase("push", path, index + 1, field, switch_depth=space.landing_margins[nxt], corridor=corridor)
    while True:
        nxt = path[index + 1]
        actuator = space.triangulation.opposite_vertex(triangle, nxt)
        trials = search_pushes(space, look, x, push_fields(space, x, [actuator]), target, exclude=triangle)
        # The paper's step first: the opposite vertex at the full first step, then at PUSH_SCALES' others.
        found = next(((k, t) for k, t in enumerate(trials) if t is not None and t.path[0] == nxt), None)
        if found is not None:
            k, trial = found
            margin = space.landing_margins[nxt]
            return Phase(
                "push", path, index + 1, trial.amplitudes, switch_depth=margin, corridor=trial.corridor,
                label="push" if k == 0 else "search_push",
            )  # fmt: skip
        # This move fails even without noise: never plan it again, and route around it.
        space.ban((triangle, nxt))
        detour = space.path(triangle, target)
        if detour is None:
            return recover(space, look, x, path, leave=triangle)
        path, index = tuple(detour), 0


def recover(space: Workspace, look: LookAhead, x: FloatArray, path: tuple[int, ...], leave: int = -1) -> Phase:
    """Re-plan from ``x`` towards ``path``'s last triangle: cage where it is if captured, else the best
    searched push into a capture region (one actuator or two, extension), else a chain of squeezes
    (:func:`convey_from`); else hold still (noise may help) on ``path``. Without ``searched_pushes``
    (the paper's method): cage if captured, else the paper's push to the next triangle on the path
    from here, else hold still."""
    tri, target = space.triangulation, path[-1]
    here = space.find(x)
    hold = Phase("hold", path, len(path) - 1, np.zeros(space.scenario.num_actuators))
    if leave < 0 and here >= 0 and not tri.blocked[here]:
        route = space.path(here, target)
        if route is not None and space.capture_depth(x, here) > 0.0:
            return Phase("cage", tuple(route), 0, space.cage_field(here))
        if not space.settings.searched_pushes:  # the paper's: push on to the next triangle of the path
            return hold if route is None or len(route) < 2 else next_push(space, look, x, tuple(route), 0)
    if not space.settings.searched_pushes:
        return hold
    # Rank pushes by the triangles left to cross (progress), then by how deep they get into a
    # capture region (robustness to noise), then by the steps taken.
    best: tuple[tuple[int, float, int], PushTrial] | None = None
    fields = push_fields(space, x, space.nearest(x), pairs=True)
    for clearance in (ACTUATOR_CLEARANCE, TIGHT_CLEARANCE):  # close to an actuator only if nothing else
        for found in search_pushes(space, look, x, fields, target, exclude=leave, clearance=clearance):
            if found is None:
                continue
            key = (len(found.path), -min(found.depth, DEPTH_CAP * space.settings.capture_margin), found.steps)
            if best is None or key < best[0]:
                best = (key, found)
        if best is not None:
            break
    if best is None:
        conveyed = convey_from(space, look, x, target, leave) if space.settings.conveying else None
        return hold if conveyed is None else conveyed
    key, trial = best
    # The push targets index 0: its path's first triangle is where it lands.
    label: StepKind = "pair_push" if np.count_nonzero(trial.amplitudes) > 1 else "search_push"
    return Phase(
        "push", tuple(trial.path), 0, trial.amplitudes, switch_depth=-key[1], corridor=trial.corridor, label=label
    )


def convey_from(space: Workspace, look: LookAhead, x: FloatArray, target: int, leave: int) -> Phase | None:
    """Extension, when no push works: a chain of squeezes from ``x`` to the incenter of a free
    triangle (not ``leave``) on a path to ``target``: the ``CONVEY_TARGETS`` with the fewest
    triangles left, then the nearest, the first whose noise-free run gets into its capture region
    within ``max_phase_steps``."""
    tri = space.triangulation
    options = []
    for t in range(tri.num_triangles):
        if tri.blocked[t] or t == leave:
            continue
        route = space.path(t, target)
        if route is not None:
            options.append((len(route), float(np.linalg.norm(space.incenters[t] - x)), t, route))
    for _, _, t, route in sorted(options)[:CONVEY_TARGETS]:
        waypoints = chain(space.scenario, space.dynamics.strength, x, space.incenters[t])
        if waypoints is None:
            continue
        if look.follow(x[None], [waypoints], space.settings.max_phase_steps, space.cage_tolerance(t))[0] > 0:
            return Phase("convey", tuple(route), 0, waypoints[0].amplitudes, chain=waypoints)
    return None
