"""How a plan ends: the final squeeze to the goal and, where the paper's cannot serve, its extensions.

:meth:`Endgame.approach` returns an :class:`Approach` (the triangle whose cage precedes the final
step, the squeezes to hold in turn and, for the reach task, a flyby) or raises
:class:`~baselines.pcs.settings.NoPlanError` with the reason; it assigns nothing. The closed loop's
flyby re-aim (:meth:`Endgame.reaim`) lives here too.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from baselines.amplitudes import squeeze_from_cage
from baselines.pcs.fields import Waypoint, chain, stand_in, stiffest_squeeze
from baselines.pcs.settings import FailureCode, NoPlanError
from baselines.pcs.simulation import LookAhead
from baselines.pcs.workspace import Workspace

FloatArray = NDArray[np.float64]
FLYBY_SCALES = (1.0, 0.5, 0.25)  # first-step displacements of flyby pushes, in push_step
FLYBY_MIXES = 17  # proportions (ends included) in which two actuators are mixed for a flyby push
FLYBY_LAUNCH = (3.0, 6.0, 10.0)  # [units] from the goal, on an actuator's ray: where a conveyed flyby starts
FLYBY_ACTUATORS = 4  # nearest the goal: the actuators whose rays a conveyed flyby is launched on


@dataclass(frozen=True)
class Approach:
    """How a plan ends, from ``triangle``'s incenter.

    Attributes:
        triangle: The obstacle-free triangle whose cage precedes the final step.
        chain: Squeezes held in turn, the last at the goal (or at the flyby's launch point); empty for
            a flyby straight from the incenter.
        flyby: ``(n,)`` the push passing the goal after the chain (reach task), or ``None``.
        steps: Noise-free environment steps from the incenter through the chain (to the goal for a
            flyby from the incenter).
        flyby_steps: Noise-free steps of the flyby push until it passes the goal (0: no flyby).
    """

    triangle: int
    chain: tuple[Waypoint, ...]
    flyby: FloatArray | None
    steps: int
    flyby_steps: int = 0


class Endgame:
    """The final step's searches for one scenario.

    Args:
        space: The workspace.
        look: The noise-free look-ahead.
        flyby_tolerance: For the reach task, the goal tolerance [units]: when no minimum can sit at
            the goal, end at a stand-in goal within it or with a *flyby* — a push whose noise-free
            path has a step end within half this distance of the goal (extensions of the paper,
            which only squeezes). ``None`` (the hold task): neither.
    """

    def __init__(self, space: Workspace, look: LookAhead, flyby_tolerance: float | None) -> None:
        self.space = space
        self.look = look
        self.flyby_tolerance = flyby_tolerance
        self.goal = space.scenario.goal
        self.strength = space.dynamics.strength

    def approach(self, goal_t: int) -> Approach:
        """How the plan ends, checked noise-free with the environment's own integrator (so every
        descent avoids the obstacles), within the ``final_steps`` budget:

        1. the paper's: a squeeze of the goal from a free triangle's incenter (the stiffest that
           arrives; the goal's own triangle first);
        2. extension, *conveying*: a chain of squeezes at waypoints every ``CHAIN_SPACING`` units on
           the segment from an incenter to the goal, each captured from the previous one;
        3. reach task only, where no minimum can sit at the goal, extensions: the same, to the
           stiffest holdable point within the goal tolerance (:meth:`stand_in`); else a *flyby*, a
           push by one actuator or two from an incenter, or by one from a point conveyed to on its
           ray through the goal, that passes the goal (:meth:`flyby`).
        """
        tri, goal, settings = self.space.triangulation, self.goal, self.space.settings
        triangles = self.approach_triangles(goal_t)
        if not triangles:
            where = "every triangle" if settings.approach_neighbours else "the goal's triangle"
            raise NoPlanError("goal_blocked", f"{where} touches an obstacle: no cage can start a final squeeze")
        squeezes = self.goal_squeezes(goal_t)
        budget, radius = settings.final_steps, settings.descent.tolerance
        why: str
        if not squeezes and not settings.lp_squeeze:
            why = (
                f"the goal {goal.tolist()} is not a minimum the closed-form squeeze of its triangle can hold "
                f"(the paper's feasible region, lambda_min(M) > 1/4)"
            )
        elif not squeezes:
            why = f"no non-negative amplitudes of the actuators hold a minimum at the goal {goal.tolist()}"
        else:
            found = self.squeeze_approach(triangles, squeezes, radius)
            if found is not None:
                return found
            rate = max(sq.rate for sq in squeezes)
            distance = float(np.linalg.norm(self.space.incenters[triangles[0]] - goal))
            settle = math.log(max(distance, radius) / radius) / rate / self.space.dynamics.dt
            why = (
                f"no squeeze of the goal {goal.tolist()} (stiffest rate {rate:.2e}/time: linearized settling "
                f"time {settle:.0f} steps from {distance:.1f} units), direct or conveyed, brings the element "
                f"from the incenters of triangles {triangles} within {radius} units of it in "
                f"final_steps={budget} steps"
            )
        if self.flyby_tolerance is None or not (settings.stand_in or settings.flyby):
            code: FailureCode = "goal_blocked" if tri.blocked[goal_t] and squeezes else "final_squeeze"
            raise NoPlanError(code, f"infeasible final squeeze: {why}")
        if not squeezes and settings.stand_in:
            stand_in = self.stand_in()
            if stand_in is not None:
                slack = self.flyby_tolerance - float(np.linalg.norm(stand_in.point - goal))
                found = self.squeeze_approach(triangles, [stand_in], min(radius, slack))
                if found is not None:
                    return found
        if not settings.flyby:
            raise NoPlanError("final_squeeze", f"infeasible final squeeze: {why}; and no stand-in goal arrives")
        return self.flyby(triangles, why)

    def approach_triangles(self, goal_t: int) -> list[int]:
        """Obstacle-free triangles the final step may start from: the goal's own first (the paper's),
        then (extension) the others by their incenter's distance to the goal, ``approach_candidates``
        in all."""
        tri = self.space.triangulation
        first = [] if tri.blocked[goal_t] else [goal_t]
        if not self.space.settings.approach_neighbours:
            return first
        distances = np.linalg.norm(self.space.incenters - self.goal, axis=1)
        order = [int(t) for t in np.argsort(distances, kind="stable") if not tri.blocked[t] and t != goal_t]
        return (first + order)[: self.space.settings.approach_candidates]

    def goal_squeezes(self, goal_t: int) -> list[Waypoint]:
        """Squeezes holding the goal: the paper's closed-form one of its triangle (when that triangle
        is free and the goal feasible) and the stiffest over all actuators (the holdability LP)."""
        tri, goal = self.space.triangulation, self.goal
        squeezes = []
        if not tri.blocked[goal_t]:
            paper = squeeze_from_cage(tri.actuators, tri.simplices[goal_t], goal, self.strength)
            if paper is not None:
                squeezes.append(Waypoint(goal, paper.amplitudes, paper.min_eigenvalue, kind="final"))
        if self.space.settings.lp_squeeze:
            stiffest = stiffest_squeeze(self.space.scenario, self.strength, goal)
            if stiffest is not None:
                squeezes.append(stiffest)
        return squeezes

    def squeeze_approach(self, triangles: list[int], squeezes: list[Waypoint], radius: float) -> Approach | None:
        """The stiffest of ``squeezes`` (all holding one target point) whose noise-free descent from one
        of ``triangles``' incenters (in order) ends a step within ``radius`` of the target in the
        budget; else a chain of squeezes conveying it there; ``None`` if neither arrives."""
        by_rate = sorted(squeezes, key=lambda sq: -sq.rate)
        if not self.space.settings.checked_final:  # the paper's: a feasible minimum is enough
            return Approach(triangles[0], (by_rate[0],), None, 0)
        chains = [(t, (sq,)) for sq in by_rate for t in range(len(triangles))]
        starts = self.space.incenters[triangles]
        found = self.first_arrival(starts, chains, self.space.settings.final_steps, radius)
        if found is not None:
            t, waypoints, steps = found
            return Approach(triangles[t], waypoints, None, steps)
        return self.conveyed(triangles, squeezes[0].point, radius) if self.space.settings.conveying else None

    def stand_in(self) -> Waypoint | None:
        """Reach task, extension: the stiffest holdable point within the goal tolerance
        (:func:`~baselines.pcs.fields.stand_in`)."""
        assert self.flyby_tolerance is not None
        return stand_in(self.space.scenario, self.strength, self.flyby_tolerance)

    def conveyed(self, triangles: list[int], target: FloatArray, radius: float) -> Approach | None:
        """The first of ``triangles`` (in order) from whose incenter a chain of squeezes
        (:func:`~baselines.pcs.fields.chain`) conveys the element noise-free within ``radius`` of
        ``target`` in the ``final_steps`` budget."""
        for t in triangles:
            start = self.space.incenters[t]
            waypoints = chain(self.space.scenario, self.strength, start, target)
            if waypoints is None:
                continue
            steps = int(self.look.follow(start[None], [waypoints], self.space.settings.final_steps, radius)[0])
            if steps > 0:
                return Approach(t, waypoints, None, steps)
        return None

    def first_arrival(
        self, starts: FloatArray, chains: Sequence[tuple[int, tuple[Waypoint, ...]]], steps: int, radius: float
    ) -> tuple[int, tuple[Waypoint, ...], int] | None:
        """The first of ``chains`` (start index, waypoints), simulated together, whose noise-free run
        from its start ends a step within ``radius`` of its last waypoint within ``steps``:
        (start index, chain, steps)."""
        arrival = self.look.follow(starts[[t for t, _ in chains]], [c for _, c in chains], steps, radius, "first")
        for (t, waypoints), took in zip(chains, arrival, strict=True):
            if took > 0:
                return t, waypoints, int(took)
        return None

    def flyby(self, triangles: list[int], why: str) -> Approach:
        """A push that passes the goal (extension, reach task only): from one of
        ``triangles``' incenters (every actuator, first-step displacements of ``FLYBY_SCALES`` push
        steps, and two actuators mixed), or else from a launch point ``FLYBY_LAUNCH`` units from the
        goal on an actuator's ray through it, conveyed to by a chain of squeezes; the soonest
        noise-free pass within half the flyby tolerance."""
        assert self.flyby_tolerance is not None
        space, goal, horizon = self.space, self.goal, self.space.settings.max_phase_steps
        passing = 0.5 * self.flyby_tolerance
        rows = [(t, f) for t in triangles for f in self.flyby_fields(space.incenters[t])]
        starts = np.stack([space.incenters[t] for t, _ in rows])
        arrival = self.look.arrival(starts, np.stack([f for _, f in rows]), passing, horizon, "soonest")
        if (arrival > 0).any():
            best = int(np.argmin(np.where(arrival > 0, arrival, np.iinfo(np.int64).max)))
            return Approach(rows[best][0], (), rows[best][1], int(arrival[best]), int(arrival[best]))
        actuators = space.scenario.actuators
        distances = np.linalg.norm(actuators - goal, axis=1)
        for offset in FLYBY_LAUNCH if space.settings.conveying else ():
            for a in np.argsort(distances, kind="stable")[:FLYBY_ACTUATORS]:
                if distances[a] <= offset + space.settings.min_cage_tolerance:
                    continue
                launch = goal + offset * (actuators[a] - goal) / distances[a]
                push = space.push_field(int(a), launch, passing / space.settings.push_step)
                if stiffest_squeeze(space.scenario, self.strength, launch) is None:
                    continue
                passes = int(self.look.arrival(launch[None], push[None], passing, horizon)[0])
                if passes == 0:
                    continue
                conveyed = self.conveyed(triangles, launch, passing)
                if conveyed is not None:
                    return dataclasses.replace(conveyed, flyby=push, flyby_steps=passes)
        raise NoPlanError(
            "final_squeeze",
            f"{why}; and no push (one actuator or two) from them, nor from a launch point conveyed to, passes the goal",
        )

    def flyby_fields(self, x: FloatArray) -> FloatArray:
        """Flyby candidates ``(C, n)`` from ``x``: every actuator at first-step displacements of
        ``FLYBY_SCALES`` push steps, and every pair mixed in ``FLYBY_MIXES`` proportions (which turns
        the push between their directions, so some mixture passes a goal no single ray meets)."""
        space = self.space
        n = space.scenario.num_actuators
        fields = [space.push_field(a, x, scale) for scale in FLYBY_SCALES for a in range(n)]
        slow = np.stack([space.push_field(a, x, FLYBY_SCALES[-1]) for a in range(n)])
        weights = np.linspace(0.0, 1.0, FLYBY_MIXES)[1:-1, None]
        first, second = np.triu_indices(n, 1)  # every pair (a, b), a < b, in order
        mixed = weights * slow[first][:, None] + (1 - weights) * slow[second][:, None]  # (pairs, mixes, n)
        return np.concatenate([np.stack(fields), mixed.reshape(-1, n)])

    def reaim(self, x: FloatArray, amplitudes: FloatArray) -> tuple[FloatArray, int] | None:
        """Closed-loop flyby: if the push ``amplitudes`` ``(n,)`` no longer passes the goal noise-free
        from ``x`` (noise bends a long flyby off its line), the candidate of :meth:`flyby_fields`
        that does soonest and its steps to the pass; ``None`` to keep the push."""
        assert self.flyby_tolerance is not None
        passing, horizon = 0.5 * self.flyby_tolerance, self.space.settings.max_phase_steps
        if self.look.arrival(x[None], amplitudes[None], passing, horizon)[0]:
            return None
        fields = self.flyby_fields(x)
        arrival = self.look.arrival(np.repeat(x[None], fields.shape[0], axis=0), fields, passing, horizon, "soonest")
        if not (arrival > 0).any():
            return None
        best = int(np.argmin(np.where(arrival > 0, arrival, np.iinfo(np.int64).max)))
        return fields[best], int(arrival[best])
