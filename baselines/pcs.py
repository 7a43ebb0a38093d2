"""The Push-Cage-Squeeze planner (Schiff et al. 2008, Sec. IV) as a plan and a closed-loop policy.

Triangulate the actuators, exclude triangles touching obstacles, find a path of adjacent triangles
from the start's to the goal's, then repeat PCS cycles: **Push** with the vertex opposite the edge
shared with the next triangle (a radial push along its angle bisector, through the next incenter's
side), switch to the **Cage** of the next incenter as soon as the element is inside that incenter's
capture region, **Squeeze** it to the incenter, and finally squeeze it to the goal.

Extensions, each labelled by its step kind, take it to cases the paper's method refuses: a start in
a blocked triangle leaves by a searched push (one actuator or two, adaptive horizon); a goal whose
own triangle cannot serve is squeezed to from a free neighbour's incenter, or *conveyed* to by a
chain of squeezes (``"convey"``); the reach task ends with a stand-in goal or a *flyby*
(``"flyby"``) where no minimum can sit at the goal; the hold task corrects the drift during the final
squeeze (``"correct"``). Every final step is checked noise-free with the environment's integrator
within a time budget.

:class:`PCSController` holds this logic once; :class:`PCSPolicy` runs it in closed loop on the policy
boundary, re-planning when noise carries the element off the path; :func:`plan` is that policy's
noise-free rollout, recorded step by step.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.control.rollout import rollout
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.physics.dynamics import DynamicsParams, integrate
from actuator_env.physics.geometry import cross2, polygon_edges, segments_intersect_polygon
from actuator_env.scenarios.scenario import Scenario
from baselines.amplitudes import cage_amplitudes, general_squeeze, squeeze_from_cage
from baselines.capture import CaptureMap, DescentSettings
from baselines.triangulation import PATH_COSTS, PathCost, Triangulation

FloatArray = NDArray[np.float64]
StepKind = Literal["push", "cage", "squeeze", "convey", "final", "flyby", "correct", "hold"]
SQUEEZE_FRACTION = 0.5  # a cage is labelled "squeeze" once within this fraction of the inradius
FLYBY_SLACK = 2  # steps a flyby may run past its noise-free passage before the controller re-plans
# Hold feedback (extension): corrections start beyond this fraction of the goal tolerance, with one
# actuator's extra amplitude from these levels (geometric: fractions of a unit near the goal).
FEEDBACK_FRACTION = 0.5
FEEDBACK_LEVELS = (0.3, 0.1, 0.03, 0.01)
STAND_IN_RADII = (0.5, 0.75)  # of the goal tolerance: rings searched for a holdable stand-in goal
STAND_IN_ANGLES = 12  # points per ring
FLYBY_SCALES = (1.0, 0.5, 0.25)  # first-step displacements of flyby pushes, in push_step
FLYBY_MIXES = 17  # proportions (ends included) in which two actuators are mixed for a flyby push
FLYBY_REAIM = 5  # steps between the closed loop's checks that a flyby still passes the goal
ACTUATOR_CLEARANCE = 3.0  # actuator radii: searched pushes and chains passing closer are rejected
TIGHT_CLEARANCE = 1.5  # actuator radii: the clearance a recovery accepts when nothing keeps the wider one
FLYBY_LAUNCH = (3.0, 6.0, 10.0)  # [units] from the goal, on an actuator's ray: where a conveyed flyby starts
FLYBY_ACTUATORS = 4  # nearest the goal: the actuators whose rays a conveyed flyby is launched on
CHAIN_SPACING = 3.0  # [units] between the waypoints of a chain of squeezes
CHAIN_MIN_RATE = 0.002  # [1/time] of a chain's intermediate squeezes: weaker ones crawl (~100 steps per e-fold)
CHAIN_HANDOVER = 1.5  # [units] from a waypoint at which a chain moves on to the next
WAYPOINT_LATTICE = 1.0  # [units]: intermediate waypoints are rounded to this lattice
SQUEEZE_CACHE = 1 << 16  # stiffest squeezes kept in memory (a few hundred per layout)
PUSH_SCALES = (1.0, 0.5)  # first-step displacements of the pushes searched, in push_step
PAIR_ACTUATORS = 4  # nearest the element: pairs of them push together in the push search (extension)
HOLD_RETRY = 10  # steps a controller that found no move holds still before it searches again
CONVEY_TARGETS = 4  # incenters a recovery by conveying tries
MARGIN_FRACTION = 0.25  # of a thin triangle's inradius: the capture depth a push must reach there
DEPTH_CAP = 3.0  # capture depths beyond this many margins count as equally robust when ranking pushes


@dataclass(frozen=True)
class PCSSettings:
    """Tuning of the PCS controller.

    Attributes:
        cage_tolerance: Distance to the incenter at which a cage-and-squeeze ends, as a fraction of
            the triangle's inradius (so noise that keeps the element jittering around a weakly
            curved minimum does not stall it); never below ``min_cage_tolerance``.
        min_cage_tolerance: Lower bound of the cage tolerance [units].
        push_step: Largest displacement [units] one environment step of a push should cause; the
            push amplitude is lowered near the pushing actuator to respect it (max 1).
        path_cost: ``"cycles"`` (fewest PCS cycles) or ``"length"`` (shortest incenter path).
        max_phase_steps: Environment steps a phase may last before the controller re-plans.
        final_steps: Time budget of the final squeeze [environment steps]: a squeeze whose noise-free
            descent from the approach triangle's incenter does not come within ``descent.tolerance``
            of the goal in this many steps is not a plan (half the reach task's 400-step episode:
            the pushes and cages need the rest).
        approach_candidates: Obstacle-free triangles, nearest the goal first, whose incenters are
            tried as the start of the final squeeze (or flyby) when the goal's own triangle cannot
            serve (extension: the paper squeezes from the goal's triangle only).
        search_steps: Steps simulated per candidate when searching a push into a capture region (more,
            up to ``max_phase_steps``, while none has landed).
        push_candidates: Nearest actuators tried when searching a push (a distant one pushes with a
            speed that falls as ``1/d^3``; this keeps the search independent of the layout's size).
        capture_margin: Depth [units] inside the next capture region at which a push hands over to
            the cage (earlier if the push starts to leave the region).
        capture_spacing: Grid spacing [units] of the capture maps.
        descent: Settings of the capture-region descent.
    """

    cage_tolerance: float = 0.15
    min_cage_tolerance: float = 0.5
    push_step: float = 4.0
    path_cost: PathCost = "cycles"
    max_phase_steps: int = 150
    final_steps: int = 200
    approach_candidates: int = 6
    search_steps: int = 25
    push_candidates: int = 16
    capture_margin: float = 2.0
    capture_spacing: float = 1.0
    descent: DescentSettings = field(default_factory=DescentSettings)

    def __post_init__(self) -> None:
        for name in ("cage_tolerance", "min_cage_tolerance", "push_step", "capture_margin", "capture_spacing"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"PCSSettings.{name} must be a finite number > 0, got {value!r}")
        for name in ("max_phase_steps", "final_steps", "approach_candidates", "search_steps", "push_candidates"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"PCSSettings.{name} must be an integer >= 1, got {value!r}")
        if self.path_cost not in PATH_COSTS:
            raise ValueError(f"PCSSettings.path_cost must be one of {list(PATH_COSTS)}, got {self.path_cost!r}")


@dataclass(frozen=True)
class PlanStep:
    """One step of a PCS plan: hold ``amplitudes`` for ``duration``.

    Attributes:
        kind: ``"push"``, ``"cage"`` (pulling the element into the basin), ``"squeeze"`` (to the
            incenter), ``"final"`` (the final squeeze to the goal); extensions: ``"convey"`` (a
            squeeze of a chain), ``"flyby"`` (a push passing the goal), ``"correct"`` (hold feedback).
        triangle: Triangle the step acts in (the pushed-from one for a push).
        target: The point the step drives to ``(2,)``: next incenter, incenter, or goal.
        amplitudes: ``(n,)`` in [0, 1].
        steps: Environment steps the step lasts.
        duration: ``steps * dt`` [time].
    """

    kind: StepKind
    triangle: int
    target: FloatArray
    amplitudes: FloatArray
    steps: int
    duration: float


@dataclass(frozen=True)
class Plan:
    """A PCS plan: steps and the triangle path, or empty with the reason.

    Attributes:
        steps: The sequence of steps (empty when no plan exists).
        triangles: Triangle indices of the path from start to goal.
        reason: ``""`` for a valid plan, otherwise why there is none.
        failure: A short code of the reason (``"no_path"``, ``"final_squeeze"``, ...), ``""`` if none.
        reached: Whether the noise-free simulation of the plan ended at the goal.
    """

    steps: tuple[PlanStep, ...]
    triangles: tuple[int, ...]
    reason: str = ""
    reached: bool = False
    failure: FailureCode = ""

    def __bool__(self) -> bool:
        return bool(self.steps) and not self.reason

    @property
    def num_cycles(self) -> int:
        """Number of pushes (PCS cycles) in the plan."""
        return sum(1 for s in self.steps if s.kind == "push")


FailureCode = Literal[
    "", "start_outside", "goal_outside", "start_blocked", "goal_blocked", "no_path", "final_squeeze", "no_push",
    "simulation",
]  # fmt: skip


class NoPlanError(Exception):
    """Raised inside the controller when PCS cannot guide the element; carries the reason."""

    def __init__(self, code: FailureCode, message: str) -> None:
        super().__init__(message)
        self.code: FailureCode = code


@dataclass
class _Phase:
    """Controller state: what the controller is doing and since when."""

    kind: Literal["cage", "push", "convey", "final", "flyby", "hold"]
    index: int  # position in the path of the triangle caged in / pushed towards
    amplitudes: FloatArray  # (n,) held for the whole phase
    steps: int = 0
    limit: int = 0  # steps after which the phase re-plans (0: PCSSettings.max_phase_steps)
    replans: bool = True  # False: the phase never times out (the final squeeze with hold feedback)
    waypoint: int = 0  # the final or convey phase's place in its chain of squeezes
    chain: tuple[_Waypoint, ...] = ()  # a convey or final phase's squeezes
    last_depth: float = 0.0  # capture depth of the target at the previous push step
    switch_depth: float = np.inf  # a push hands over to the cage at this capture depth [units]
    corridor: frozenset[int] = frozenset()  # triangles a push may cross (from its noise-free simulation)


@dataclass(frozen=True)
class _Waypoint:
    """A squeeze of a chain: ``amplitudes`` ``(n,)`` hold a minimum at ``point`` ``(2,)`` with ``rate``
    [1/time] (its smallest Hessian eigenvalue)."""

    point: FloatArray
    amplitudes: FloatArray
    rate: float


@dataclass(frozen=True)
class _Approach:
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
    chain: tuple[_Waypoint, ...]
    flyby: FloatArray | None
    steps: int
    flyby_steps: int = 0


@dataclass(frozen=True)
class _PushTrial:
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


class PCSController:
    """Closed-loop Push-Cage-Squeeze for one scenario.

    Args:
        scenario: The deployment.
        dynamics: Field constant and step length (those of the environment it drives).
        settings: Controller tuning.
        flyby_tolerance: For the reach task, the goal tolerance [units]: when no minimum can sit at
            the goal, end at a stand-in goal within it or with a *flyby* — a push whose noise-free
            path has a step end within half this distance of the goal (extensions of the paper,
            which only squeezes). ``None`` (the hold task): neither.
        feedback_radius: For the hold task [units]: beyond this distance from the goal the final
            squeeze is corrected (:meth:`_correction`); ``None``: the static squeeze.

    Attributes:
        reason: ``""`` when PCS can guide the element, else why not (then :meth:`act` keeps all
            actuators off).
        failure: The reason's code (``""`` if none).
        path: Triangle path from the current triangle to :attr:`approach`.
    """

    def __init__(
        self,
        scenario: Scenario,
        dynamics: DynamicsParams,
        settings: PCSSettings | None = None,
        flyby_tolerance: float | None = None,
        feedback_radius: float | None = None,
    ) -> None:
        self.scenario = scenario
        self.feedback_radius = feedback_radius
        self.dynamics = dynamics
        self.settings = settings or PCSSettings()
        self.triangulation = Triangulation.of(scenario)
        self.incenters = self.triangulation.incenters
        self._inradii = [_inradius(corners) for corners in self.triangulation.corners]
        # Capture depth [units] a push must reach in each triangle: capture_margin, or less in a thin
        # one (MARGIN_FRACTION of its inradius; never below one grid cell).
        spacing, margin = self.settings.capture_spacing, self.settings.capture_margin
        self._landing_margins = [max(spacing, min(margin, MARGIN_FRACTION * r)) for r in self._inradii]
        starts, ends = polygon_edges(scenario.obstacles)
        self._edge_start, self._edge_end = starts[None], ends[None]  # (1, E, 2)
        self._bounds = np.asarray(scenario.bounds)[None]
        self.path: list[int] = []
        self.flyby_tolerance = flyby_tolerance
        self._ending: _Approach | None = None  # how the plan ends (None without a plan)
        self.reason = ""
        self.failure: FailureCode = ""
        self._phase: _Phase | None = None
        self._maps: dict[int, CaptureMap] = {}
        self._banned: frozenset[tuple[int, int]] = frozenset()
        try:
            self._prepare()
        except NoPlanError as exc:
            self.reason = str(exc)
            self.failure = exc.code

    @property
    def approach(self) -> int:
        """The free triangle whose cage precedes the final step (-1 without a plan)."""
        return -1 if self._ending is None else self._ending.triangle

    @property
    def chain(self) -> tuple[_Waypoint, ...]:
        """The final squeezes in order: one for the paper's final squeeze, more when conveying; the last
        holds the goal, a stand-in, or the flyby's launch point (empty without a plan or for a flyby
        from the incenter)."""
        return () if self._ending is None else self._ending.chain

    @property
    def flyby(self) -> FloatArray | None:
        """The flyby push ``(n,)`` when the plan ends with one, else ``None``."""
        return None if self._ending is None else self._ending.flyby

    # --- planning ---------------------------------------------------------------------------
    def _prepare(self) -> None:
        tri = self.triangulation
        start, goal = self.scenario.start, self.scenario.goal
        start_t, goal_t = (int(t) for t in tri.find(np.stack([start, goal])))
        if start_t < 0:
            raise NoPlanError("start_outside", "start lies outside the triangulation of the actuators")
        if goal_t < 0:
            raise NoPlanError("goal_outside", "goal lies outside the triangulation of the actuators")
        approach = self._approach(goal_t)
        self._ending = approach
        path = None if tri.blocked[start_t] else tri.path(start_t, approach.triangle, self.settings.path_cost)
        self.path = [approach.triangle] if path is None else path
        if path is None:
            # Extension: leave a blocked start triangle (or one cut off from the goal's) by a searched
            # push into a free triangle's capture region; the first act() takes it.
            self._phase = self._recover(start, leave=start_t)
            if self._phase.kind == "hold":
                code: FailureCode = "start_blocked" if tri.blocked[start_t] else "no_path"
                where = "touches an obstacle" if tri.blocked[start_t] else "has no obstacle-free path to the goal's"
                raise NoPlanError(
                    code,
                    f"start lies in triangle {start_t}, which {where}, and neither a push (one actuator or two) "
                    f"nor a chain of squeezes from it reaches a capture region on a path to triangle "
                    f"{approach.triangle}",
                )

    def _approach_triangles(self, goal_t: int) -> list[int]:
        """Obstacle-free triangles the final step may start from: the goal's own first (the paper's),
        then the others by their incenter's distance to the goal, ``approach_candidates`` in all."""
        tri = self.triangulation
        distances = np.linalg.norm(self.incenters - self.scenario.goal, axis=1)
        order = [int(t) for t in np.argsort(distances, kind="stable") if not tri.blocked[t] and t != goal_t]
        first = [] if tri.blocked[goal_t] else [goal_t]
        return (first + order)[: self.settings.approach_candidates]

    def _goal_squeezes(self, goal_t: int) -> list[_Waypoint]:
        """Squeezes holding the goal: the paper's closed-form one of its triangle (when that triangle
        is free and the goal feasible) and the stiffest over all actuators (the holdability LP)."""
        tri, goal = self.triangulation, self.scenario.goal
        squeezes = []
        if not tri.blocked[goal_t]:
            paper = squeeze_from_cage(tri.actuators, tri.simplices[goal_t], goal, self.dynamics.strength)
            if paper is not None:
                squeezes.append(_Waypoint(goal, paper.amplitudes, paper.min_eigenvalue))
        stiffest = self._waypoint(goal)
        if stiffest is not None:
            squeezes.append(stiffest)
        return squeezes

    def _approach(self, goal_t: int) -> _Approach:
        """How the plan ends, checked noise-free with the environment's own integrator (so every
        descent avoids the obstacles), within the ``final_steps`` budget:

        1. the paper's: a squeeze of the goal from a free triangle's incenter (the stiffest that
           arrives; the goal's own triangle first);
        2. extension, *conveying*: a chain of squeezes at waypoints every ``CHAIN_SPACING`` units on
           the segment from an incenter to the goal, each captured from the previous one;
        3. reach task only, where no minimum can sit at the goal, extensions: the same, to the
           stiffest holdable point within the goal tolerance (:meth:`_stand_in`); else a *flyby*, a
           push by one actuator or two from an incenter, or by one from a point conveyed to on its
           ray through the goal, that passes the goal (:meth:`_flyby`).
        """
        tri, goal = self.triangulation, self.scenario.goal
        triangles = self._approach_triangles(goal_t)
        if not triangles:
            raise NoPlanError("goal_blocked", "every triangle touches an obstacle: no cage can start a final squeeze")
        squeezes = self._goal_squeezes(goal_t)
        budget, radius = self.settings.final_steps, self.settings.descent.tolerance
        why: str
        if not squeezes:
            why = f"no non-negative amplitudes of the actuators hold a minimum at the goal {goal.tolist()}"
        else:
            found = self._squeeze_approach(triangles, squeezes, radius)
            if found is not None:
                return found
            rate = max(sq.rate for sq in squeezes)
            distance = float(np.linalg.norm(self.incenters[triangles[0]] - goal))
            settle = math.log(max(distance, radius) / radius) / rate / self.dynamics.dt
            why = (
                f"no squeeze of the goal {goal.tolist()} (stiffest rate {rate:.2e}/time: linearized settling "
                f"time {settle:.0f} steps from {distance:.1f} units), direct or conveyed, brings the element "
                f"from the incenters of triangles {triangles} within {radius} units of it in "
                f"final_steps={budget} steps"
            )
        if self.flyby_tolerance is None:
            code: FailureCode = "goal_blocked" if tri.blocked[goal_t] and squeezes else "final_squeeze"
            raise NoPlanError(code, f"infeasible final squeeze: {why}")
        if not squeezes:
            stand_in = self._stand_in()
            if stand_in is not None:
                slack = self.flyby_tolerance - float(np.linalg.norm(stand_in.point - goal))
                found = self._squeeze_approach(triangles, [stand_in], min(radius, slack))
                if found is not None:
                    return found
        return self._flyby(triangles, why)

    def _squeeze_approach(self, triangles: list[int], squeezes: list[_Waypoint], radius: float) -> _Approach | None:
        """The stiffest of ``squeezes`` (all holding one target point) whose noise-free descent from one
        of ``triangles``' incenters (in order) ends a step within ``radius`` of the target in the
        budget; else a chain of squeezes conveying it there; ``None`` if neither arrives."""
        by_rate = sorted(squeezes, key=lambda sq: -sq.rate)
        chains = [(t, (sq,)) for sq in by_rate for t in range(len(triangles))]
        found = self._first_arrival(self.incenters[triangles], chains, self.settings.final_steps, radius)
        if found is not None:
            t, chain, steps = found
            return _Approach(triangles[t], chain, None, steps)
        return self._conveyed(triangles, squeezes[0].point, radius)

    def _stand_in(self) -> _Waypoint | None:
        """Reach task, extension: the stiffest holdable point on rings of ``STAND_IN_RADII`` of the goal
        tolerance around a goal no minimum can sit at (touching the goal is all the task asks)."""
        assert self.flyby_tolerance is not None
        angles = np.linspace(0.0, 2.0 * math.pi, STAND_IN_ANGLES, endpoint=False)
        ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        best: _Waypoint | None = None
        for fraction in STAND_IN_RADII:
            for offset in ring:
                waypoint = self._waypoint(self.scenario.goal + fraction * self.flyby_tolerance * offset)
                if waypoint is not None and (best is None or waypoint.rate > best.rate):
                    best = waypoint
        return best

    def _conveyed(self, triangles: list[int], target: FloatArray, radius: float) -> _Approach | None:
        """The first of ``triangles`` (in order) from whose incenter a chain of squeezes
        (:meth:`_chain`) conveys the element noise-free within ``radius`` of ``target`` in the
        ``final_steps`` budget."""
        for t in triangles:
            start = self.incenters[t]
            chain = self._chain(start, target)
            if chain is None:
                continue
            steps = int(self._follow(start[None], [chain], self.settings.final_steps, radius)[0])
            if steps > 0:
                return _Approach(t, chain, None, steps)
        return None

    def _chain(self, start: FloatArray, target: FloatArray) -> tuple[_Waypoint, ...] | None:
        """Squeezes at waypoints every ``CHAIN_SPACING`` units on the straight segment from ``start`` to
        ``target``, or ``None`` if the segment meets an obstacle or a waypoint before the target
        cannot be held at ``CHAIN_MIN_RATE`` or more."""
        if any(segments_intersect_polygon(start, target, poly) for poly in self.scenario.obstacles):
            return None
        count = max(1, math.ceil(float(np.linalg.norm(target - start)) / CHAIN_SPACING))
        chain = []
        for i in range(count, 0, -1):  # from the target back: most chains fail, if at all, near it
            point = start + (target - start) * (i / count)
            # Intermediate waypoints on a lattice: re-plans from nearby positions share their LPs.
            point = point if i == count else np.round(point / WAYPOINT_LATTICE) * WAYPOINT_LATTICE
            waypoint = self._waypoint(point)
            if waypoint is None or (i < count and waypoint.rate < CHAIN_MIN_RATE):
                return None
            chain.append(waypoint)
        return tuple(chain[::-1])

    def _waypoint(self, point: FloatArray) -> _Waypoint | None:
        """The stiffest squeeze holding ``point`` (``None`` if none holds it)."""
        actuators = self.scenario.actuators
        held = _stiffest(
            actuators.tobytes(), actuators.shape[0], self.dynamics.strength, float(point[0]), float(point[1])
        )
        return None if held is None else _Waypoint(point, held[0], held[1])

    def _first_arrival(
        self, starts: FloatArray, chains: Sequence[tuple[int, tuple[_Waypoint, ...]]], steps: int, radius: float
    ) -> tuple[int, tuple[_Waypoint, ...], int] | None:
        """The first of ``chains`` (start index, waypoints), simulated together, whose noise-free run
        from its start ends a step within ``radius`` of its last waypoint within ``steps``:
        (start index, chain, steps)."""
        arrival = self._follow(starts[[t for t, _ in chains]], [c for _, c in chains], steps, radius)
        for (t, chain), took in zip(chains, arrival, strict=True):
            if took > 0:
                return t, chain, int(took)
        return None

    def _flyby(self, triangles: list[int], why: str) -> _Approach:
        """A push that passes the goal (extension, reach task only): from one of
        ``triangles``' incenters (every actuator, first-step displacements of ``FLYBY_SCALES`` push
        steps, and two actuators mixed), or else from a launch point ``FLYBY_LAUNCH`` units from the
        goal on an actuator's ray through it, conveyed to by a chain of squeezes; the soonest
        noise-free pass within half the flyby tolerance."""
        assert self.flyby_tolerance is not None
        goal = self.scenario.goal
        passing = 0.5 * self.flyby_tolerance
        rows = [(t, f) for t in triangles for f in self._flyby_fields(self.incenters[t])]
        starts = np.stack([self.incenters[t] for t, _ in rows])
        arrival = self._arrival(starts, np.stack([f for _, f in rows]), passing, self.settings.max_phase_steps)
        if (arrival > 0).any():
            best = int(np.argmin(np.where(arrival > 0, arrival, np.iinfo(np.int64).max)))
            return _Approach(rows[best][0], (), rows[best][1], int(arrival[best]), int(arrival[best]))
        distances = np.linalg.norm(self.scenario.actuators - goal, axis=1)
        for offset in FLYBY_LAUNCH:
            for a in np.argsort(distances, kind="stable")[:FLYBY_ACTUATORS]:
                if distances[a] <= offset + self.settings.min_cage_tolerance:
                    continue
                launch = goal + offset * (self.scenario.actuators[a] - goal) / distances[a]
                push = self.push_field(int(a), launch, passing / self.settings.push_step)
                if self._waypoint(launch) is None:
                    continue
                passes = int(self._arrival(launch[None], push[None], passing, self.settings.max_phase_steps)[0])
                if passes == 0:
                    continue
                conveyed = self._conveyed(triangles, launch, passing)
                if conveyed is not None:
                    return dataclasses.replace(conveyed, flyby=push, flyby_steps=passes)
        raise NoPlanError(
            "final_squeeze",
            f"{why}; and no push (one actuator or two) from them, nor from a launch point conveyed to, passes the goal",
        )

    def _flyby_fields(self, x: FloatArray) -> FloatArray:
        """Flyby candidates ``(C, n)`` from ``x``: every actuator at first-step displacements of
        ``FLYBY_SCALES`` push steps, and every pair mixed in ``FLYBY_MIXES`` proportions (which turns
        the push between their directions, so some mixture passes a goal no single ray meets)."""
        n = self.scenario.num_actuators
        fields = [self.push_field(a, x, scale) for scale in FLYBY_SCALES for a in range(n)]
        slow = [self.push_field(a, x, FLYBY_SCALES[-1]) for a in range(n)]
        weights = np.linspace(0.0, 1.0, FLYBY_MIXES)[1:-1]
        fields += [w * slow[a] + (1 - w) * slow[b] for a in range(n) for b in range(a + 1, n) for w in weights]
        return np.stack(fields)

    def _reaim(self, phase: _Phase, x: FloatArray) -> None:
        """Closed-loop flyby: every ``FLYBY_REAIM`` steps, if the current push's noise-free path from
        ``x`` no longer passes the goal, switch to the candidate of :meth:`_flyby_fields` that does
        soonest (noise bends a long flyby off its line)."""
        assert self.flyby_tolerance is not None
        passing, horizon = 0.5 * self.flyby_tolerance, self.settings.max_phase_steps
        if (
            phase.steps == 0
            or phase.steps % FLYBY_REAIM
            or self._arrival(x[None], phase.amplitudes[None], passing, horizon)[0]
        ):
            return
        fields = self._flyby_fields(x)
        arrival = self._arrival(np.repeat(x[None], fields.shape[0], axis=0), fields, passing, horizon)
        if (arrival > 0).any():
            best = int(np.argmin(np.where(arrival > 0, arrival, np.iinfo(np.int64).max)))
            phase.amplitudes = fields[best]
            phase.limit = phase.steps + int(arrival[best]) + FLYBY_SLACK

    def _arrival(self, starts: FloatArray, fields: FloatArray, radius: float, steps: int = 0) -> NDArray[np.int64]:
        """Noise-free steps ``(C,)`` of each push (start ``(C, 2)``, amplitudes ``(C, n)``) until it first
        ends a step within ``radius`` of the goal, within ``steps`` (0: ``search_steps``); 0 if never."""
        chains = [(_Waypoint(self.scenario.goal, f, 0.0),) for f in fields]
        return self._follow(starts, chains, steps or self.settings.search_steps, radius)

    def _follow(
        self, starts: FloatArray, chains: Sequence[tuple[_Waypoint, ...]], steps: int, radius: float
    ) -> NDArray[np.int64]:
        """Run each chain of fields noise-free from its start ``(C, 2)``: hold a waypoint's amplitudes
        until within ``CHAIN_HANDOVER`` of it, then the next; the steps ``(C,)`` after which a row first
        ends a step within ``radius`` of its last waypoint, 0 if it does not within ``steps`` or fails
        first (:meth:`_failed`: a collision, an exit, or within ``ACTUATOR_CLEARANCE`` of an actuator)."""
        count = len(chains)
        lengths = np.array([len(c) for c in chains])
        fields = np.zeros((count, int(lengths.max()), self.scenario.num_actuators))
        points = np.zeros((count, int(lengths.max()), 2))
        for r, chain in enumerate(chains):
            fields[r, : len(chain)] = [w.amplitudes for w in chain]
            points[r, : len(chain)] = [w.point for w in chain]
        rows = np.arange(count)
        pos = np.array(starts, dtype=np.float64)
        index = np.zeros(count, dtype=np.int64)
        arrival = np.zeros(count, dtype=np.int64)
        running = np.ones(count, dtype=bool)
        for step in range(1, steps + 1):
            result = self.simulate(pos, fields[rows, index], running)
            pos = result.positions
            running &= ~self._failed(result)
            distance = np.linalg.norm(pos - points[rows, index], axis=1)
            last = index == lengths - 1
            near = running & last & (distance <= radius)
            arrival[near] = step
            running &= ~near
            index = np.where(running & ~last & (distance <= CHAIN_HANDOVER), index + 1, index)
            if not running.any():
                break
        return arrival

    # --- field helpers ----------------------------------------------------------------------
    def cage_field(self, triangle: int) -> FloatArray:
        """Amplitudes ``(n,)`` holding the incenter of ``triangle``."""
        amplitudes = np.zeros(self.scenario.num_actuators)
        simplex = self.triangulation.simplices[triangle]
        amplitudes[simplex] = cage_amplitudes(self.triangulation.corners[triangle], self.incenters[triangle])
        return amplitudes

    def push_field(self, actuator: int, position: FloatArray, scale: float = 1.0) -> FloatArray:
        """Amplitudes ``(n,)`` of a single-actuator push, held for the whole push.

        A lone actuator moves the element radially with ``r^4 = r0^4 + 8 k a t``, so the amplitude
        that moves it ``push_step`` in the first ``dt`` is closed-form (capped at 1); later steps,
        farther away, move it less, so a push never jumps over a capture region. ``scale`` shrinks
        that first displacement (``scale * push_step``).
        """
        r0 = float(np.linalg.norm(position - self.triangulation.actuators[actuator]))
        step = scale * self.settings.push_step
        amplitude = ((r0 + step) ** 4 - r0**4) / (8.0 * self.dynamics.strength * self.dynamics.dt)
        amplitudes = np.zeros(self.scenario.num_actuators)
        amplitudes[actuator] = min(1.0, amplitude)
        return amplitudes

    def capture_map(self, triangle: int) -> CaptureMap:
        """The capture region of ``triangle``'s incenter cage (computed on first use)."""
        if triangle not in self._maps:
            corners = self.triangulation.corners[triangle]
            incenter = self.incenters[triangle]
            self._maps[triangle] = CaptureMap.build(
                corners, cage_amplitudes(corners, incenter), incenter, self.dynamics.strength,
                self.settings.capture_spacing, self.settings.descent,
            )  # fmt: skip
        return self._maps[triangle]

    def capture_depth(self, position: FloatArray, triangle: int) -> float:
        """How deep [units] ``position`` lies in ``triangle``'s incenter capture region (0 outside)."""
        return float(self.capture_map(triangle).depth_at(position[None])[0])

    def cage_tolerance(self, triangle: int) -> float:
        """Distance [units] to ``triangle``'s incenter that ends its cage."""
        inradius = self._inradii[triangle]
        return max(self.settings.min_cage_tolerance, self.settings.cage_tolerance * inradius)

    # --- the control law --------------------------------------------------------------------
    def act(self, position: FloatArray) -> tuple[StepKind, int, FloatArray]:
        """The step kind, triangle and amplitudes ``(n,)`` to apply at ``position``."""
        off = np.zeros(self.scenario.num_actuators)
        if self.reason:
            return "hold", -1, off
        x = np.asarray(position, dtype=np.float64)
        if self._phase is None:
            self._phase = self._recover(x)
        for _ in range(4):  # a phase may end at once and hand over to the next
            phase = self._phase
            decision = self._continue(phase, x)
            if decision is not None:
                phase.steps += 1
                return decision
        return "hold", -1, off

    def _continue(self, phase: _Phase, x: FloatArray) -> tuple[StepKind, int, FloatArray] | None:
        """Act in ``phase``, or switch ``self._phase`` and return ``None``."""
        triangle = self.path[phase.index]
        timed_out = phase.replans and phase.steps > (phase.limit or self.settings.max_phase_steps)
        if phase.kind == "hold" or timed_out:
            # A failed search is costly and, without noise, would fail again: retry every few steps.
            if phase.steps >= (HOLD_RETRY if phase.kind == "hold" else 1):
                self._phase = self._recover(x)
                return None
            return "hold", -1, phase.amplitudes
        if phase.kind == "final":
            return self._squeeze_to_goal(phase, x, triangle)
        if phase.kind == "flyby":
            self._reaim(phase, x)
            return phase.kind, triangle, phase.amplitudes
        if phase.kind == "convey":
            if _advance(phase, x) and self.capture_depth(x, triangle) > 0.0:
                self._phase = _Phase("cage", phase.index, self.cage_field(triangle))
                return None
            return "convey", triangle, phase.chain[phase.waypoint].amplitudes
        depth = self.capture_depth(x, triangle)
        if phase.kind == "push":
            # Cage once safely inside the next capture region, or once the push starts to leave it.
            if depth >= phase.switch_depth or 0.0 < depth < phase.last_depth:
                self._phase = _Phase("cage", phase.index, self.cage_field(triangle))
                return None
            phase.last_depth = depth
            here = int(self.triangulation.find(x[None])[0])
            if phase.steps > 0 and here not in phase.corridor:
                self._phase = self._recover(x)  # noise took it off the path
                return None
            return "push", triangle, phase.amplitudes
        # Cage and squeeze towards the incenter.
        distance = float(np.linalg.norm(x - self.incenters[triangle]))
        last = phase.index == len(self.path) - 1
        tolerance = self.cage_tolerance(triangle)
        if last and not self.chain and self.flyby_tolerance is not None:
            tolerance = min(tolerance, 0.5 * self.flyby_tolerance)  # a flyby misses by its start's offset
        if distance <= tolerance:
            if last:
                if self.chain:
                    # With hold feedback the final phase is where the episode should end: no re-plan.
                    replans = self.feedback_radius is None or self.flyby is not None
                    assert self._ending is not None
                    limit = max(self.settings.max_phase_steps, 2 * self._ending.steps)
                    self._phase = _Phase(
                        "final", phase.index, self.chain[0].amplitudes, limit=limit, replans=replans, chain=self.chain
                    )
                else:  # the reach task's flyby: a push through the goal (the env ends on touching it)
                    self._phase = self._flyby_phase(phase.index)
            else:
                self._phase = self._next_push(x, phase.index)
            return None
        if depth == 0.0:
            self._phase = self._recover(x)  # noise knocked it out of the basin
            return None
        inradius = self._inradii[triangle]
        kind: StepKind = "squeeze" if distance <= SQUEEZE_FRACTION * inradius else "cage"
        return kind, triangle, phase.amplitudes

    def _squeeze_to_goal(self, phase: _Phase, x: FloatArray, triangle: int) -> tuple[StepKind, int, FloatArray] | None:
        """The final phase: the chain's squeezes in turn (``"convey"`` until the last), then the goal's
        (``"final"``, with hold feedback ``"correct"`` steps) or the flyby from the launch point."""
        last = _advance(phase, x)
        waypoint = phase.chain[phase.waypoint]
        if not last:
            return "convey", triangle, waypoint.amplitudes
        if self.flyby is not None:
            if np.linalg.norm(x - waypoint.point) <= self.settings.descent.tolerance:
                self._phase = self._flyby_phase(phase.index)
                return None
            return "convey", triangle, waypoint.amplitudes
        radius = self.feedback_radius
        if radius is not None and float(np.linalg.norm(x - self.scenario.goal)) > radius:
            return "correct", triangle, self._correction(x, waypoint.amplitudes)
        return "final", triangle, waypoint.amplitudes

    def _flyby_phase(self, index: int) -> _Phase:
        ending = self._ending
        assert ending is not None
        assert ending.flyby is not None
        return _Phase("flyby", index, ending.flyby, limit=ending.flyby_steps + FLYBY_SLACK)

    def _next_push(self, x: FloatArray, index: int) -> _Phase:
        """The push out of ``path[index]``: the paper's, by the vertex opposite the shared edge, if its
        noise-free simulation gets ``capture_margin`` deep into the next capture region; otherwise
        the best push any actuator gives (as when recovering)."""
        triangle = self.path[index]
        while True:
            nxt = self.path[index + 1]
            actuator = self.triangulation.opposite_vertex(triangle, nxt)
            trials = self._search_pushes(x, self._push_fields(x, [actuator]), exclude=triangle)
            found = next((t for t in trials if t is not None and t.path[0] == nxt), None)  # the paper's step first
            if found is not None:
                margin = self._landing_margins[nxt]
                return _Phase("push", index + 1, found.amplitudes, switch_depth=margin, corridor=found.corridor)
            # This move fails even without noise: never plan it again, and route around it.
            self._banned = self._banned | {(triangle, nxt)}
            detour = self._path_from(triangle)
            if detour is None:
                return self._recover(x, leave=triangle)
            self.path, index = detour, 0

    def _path_from(self, triangle: int) -> list[int] | None:
        """Triangle path from ``triangle`` to the goal's, avoiding banned moves."""
        return self.triangulation.path(triangle, self.path[-1], self.settings.path_cost, self._banned)

    def _recover(self, x: FloatArray, leave: int = -1) -> _Phase:
        """Re-plan from ``x``: cage where it is if captured, else search a push into a capture region."""
        tri = self.triangulation
        here = int(tri.find(x[None])[0])
        if leave < 0 and here >= 0 and not tri.blocked[here]:
            path = self._path_from(here)
            if path is not None and self.capture_depth(x, here) > 0.0:
                self.path = path
                return _Phase("cage", 0, self.cage_field(here))
        # Rank pushes by the triangles left to cross (progress), then by how deep they get into a
        # capture region (robustness to noise), then by the steps taken.
        best: tuple[tuple[int, float, int], _PushTrial] | None = None
        fields = self._push_fields(x, self._nearest(x), pairs=True)
        for clearance in (ACTUATOR_CLEARANCE, TIGHT_CLEARANCE):  # close to an actuator only if nothing else
            for found in self._search_pushes(x, fields, exclude=leave, clearance=clearance):
                if found is None:
                    continue
                key = (len(found.path), -min(found.depth, DEPTH_CAP * self.settings.capture_margin), found.steps)
                if best is None or key < best[0]:
                    best = (key, found)
            if best is not None:
                break
        if best is None:
            conveyed = self._convey_from(x, leave)
            if conveyed is not None:
                return conveyed
            # Nothing works from here: hold still for a step (noise may help) and try again.
            return _Phase("hold", len(self.path) - 1, np.zeros(self.scenario.num_actuators))
        key, trial = best
        self.path = trial.path  # its first triangle is where the push ends: the push targets index 0
        return _Phase("push", 0, trial.amplitudes, switch_depth=-key[1], corridor=trial.corridor)

    def _convey_from(self, x: FloatArray, leave: int) -> _Phase | None:
        """Extension, when no push works: a chain of squeezes from ``x`` to the incenter of a free
        triangle (not ``leave``) on a path to the goal: the ``CONVEY_TARGETS`` with the fewest
        triangles left, then the nearest, the first whose noise-free run gets into its capture region
        within ``max_phase_steps``."""
        tri = self.triangulation
        options = []
        for t in range(tri.num_triangles):
            if tri.blocked[t] or t == leave:
                continue
            path = self._path_from(t)
            if path is not None:
                options.append((len(path), float(np.linalg.norm(self.incenters[t] - x)), t, path))
        for _, _, t, path in sorted(options)[:CONVEY_TARGETS]:
            chain = self._chain(x, self.incenters[t])
            if chain is None:
                continue
            if self._follow(x[None], [chain], self.settings.max_phase_steps, self.cage_tolerance(t))[0] > 0:
                self.path = path
                return _Phase("convey", 0, chain[0].amplitudes, chain=chain)
        return None

    def _nearest(self, x: FloatArray) -> list[int]:
        """The ``push_candidates`` actuators nearest ``x``, nearest first."""
        distances = np.linalg.norm(self.scenario.actuators - x, axis=1)
        return [int(a) for a in np.argsort(distances, kind="stable")[: self.settings.push_candidates]]

    def _push_fields(self, x: FloatArray, actuators: list[int], pairs: bool = False) -> FloatArray:
        """Candidate push fields ``(C, n)`` from ``x``: each actuator at first-step displacements of
        ``PUSH_SCALES`` push steps, and with ``pairs`` (extension: the paper pushes with one actuator)
        the mean of two of the ``PAIR_ACTUATORS`` nearest, whose push points between theirs."""
        fields = [self.push_field(a, x, scale) for a in actuators for scale in PUSH_SCALES]
        if pairs:
            near = actuators[:PAIR_ACTUATORS]
            fields += [
                0.5 * (self.push_field(a, x) + self.push_field(b, x)) for i, a in enumerate(near) for b in near[i + 1 :]
            ]
        return np.stack(fields)

    def _search_pushes(
        self, x: FloatArray, fields: FloatArray, exclude: int = -1, clearance: float = ACTUATOR_CLEARANCE
    ) -> list[_PushTrial | None]:
        """Simulate a noise-free push from ``x`` with each field of ``fields`` ``(C, n)`` into a capture
        region on a path to the goal, all candidates in one batch per step.

        The search runs ``search_steps`` steps, and on up to ``max_phase_steps`` while no candidate has
        landed. Landing in triangle ``exclude`` (the one being left) does not count. Each trial is the push's
        deepest capture point, or ``None`` if the push never gets the landing triangle's margin deep
        (``_landing_margins``). A candidate stops at a collision, an exit, leaving the hull
        (repulsive actuators cannot bring it back) or once past its deepest point.
        """
        tri = self.triangulation
        count = fields.shape[0]
        pos = np.repeat(x[None], count, axis=0)
        start = int(tri.find(x[None])[0])
        corridors: list[set[int]] = [{start} for _ in range(count)]
        best: list[_PushTrial | None] = [None] * count
        paths: dict[int, list[int] | None] = {}  # triangle path to the goal, per landing triangle
        running = np.ones(count, dtype=bool)
        for steps in range(1, self.settings.max_phase_steps + 1):
            # Adaptive horizon: past search_steps only while nothing has been found (a distant
            # actuator pushes at a fraction of a unit per step).
            if steps > self.settings.search_steps and any(trial is not None for trial in best):
                break
            result = self.simulate(pos, fields, running)
            pos = result.positions
            here_all = tri.find(pos)
            running &= ~self._failed(result, clearance) & (here_all >= 0)
            live = np.flatnonzero(running)
            depths = np.zeros(count)
            for t in np.unique(here_all[live]):  # one capture-map lookup per triangle reached
                if not tri.blocked[t] and t != exclude:
                    rows = live[here_all[live] == t]
                    depths[rows] = self.capture_map(int(t)).depth_at(pos[rows])
            for c in live:
                here = int(here_all[c])
                corridors[c].add(here)
                if tri.blocked[here] or here == exclude:
                    continue
                trial = best[c]
                if trial is not None and depths[c] < trial.depth:
                    running[c] = False  # past the deepest point
                    continue
                if depths[c] >= self._landing_margins[here]:
                    if here not in paths:
                        paths[here] = self._path_from(here)
                    path = paths[here]
                    if path is not None:
                        best[c] = _PushTrial(float(depths[c]), steps, list(path), frozenset(corridors[c]), fields[c])
            if not running.any():
                break
        return best

    def _correction(self, x: FloatArray, squeeze: FloatArray) -> FloatArray:
        """The squeeze plus at most one actuator's extra push (``FEEDBACK_LEVELS``) whose noise-free step
        ends nearest the goal (extension: feedback against the drift during the hold)."""
        n = self.scenario.num_actuators
        extra = (np.asarray(FEEDBACK_LEVELS)[:, None, None] * np.eye(n)[None]).reshape(-1, n)
        # Lowering an actuator is a correction too: the stiffest squeeze has actuators at 1 already.
        candidates = np.clip(np.vstack([squeeze[None], squeeze[None] + extra, squeeze[None] - extra]), 0.0, 1.0)
        result = self.simulate(np.repeat(x[None], candidates.shape[0], axis=0), candidates)
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, np.linalg.norm(result.positions - self.scenario.goal, axis=1))
        return np.asarray(candidates[int(np.argmin(distance))])

    def _failed(self, result: Any, clearance: float = ACTUATOR_CLEARANCE) -> NDArray[np.bool_]:
        """Rows of a simulated step that collided, left the workspace, hit an actuator or came within
        ``clearance`` actuator radii of one (noise would carry the element into it)."""
        gaps = np.linalg.norm(result.positions[:, None] - self.scenario.actuators[None], axis=2).min(axis=1)
        close = gaps < clearance * self.dynamics.actuator_radius
        return np.asarray(result.collided | result.exited | result.hit_actuator | close)

    def simulate(self, positions: FloatArray, amplitudes: FloatArray, active: Any = None) -> Any:
        """One noise-free environment step (the environment's own integrator) from ``positions``
        ``(2,)`` or ``(C, 2)`` with ``amplitudes`` ``(n,)`` or ``(C, n)``; rows not ``active`` stay."""
        pos = np.atleast_2d(positions)
        count = pos.shape[0]
        return integrate(
            pos, np.repeat(self.scenario.actuators[None], count, axis=0), np.atleast_2d(amplitudes), self.dynamics,
            np.repeat(self._bounds, count, axis=0), np.repeat(self._edge_start, count, axis=0),
            np.repeat(self._edge_end, count, axis=0), active=active,
        )  # fmt: skip


@functools.lru_cache(maxsize=SQUEEZE_CACHE)
def _stiffest(actuators: bytes, count: int, strength: float, x: float, y: float) -> tuple[FloatArray, float] | None:
    """The stiffest squeeze (amplitudes ``(n,)``, rate) holding ``(x, y)`` for the layout whose actuator
    positions ``(count, 2)`` are the float64 ``actuators`` bytes; cached across controllers (an LP takes
    ~2 ms, and episodes on one layout, re-plans and noise levels ask for the same points)."""
    positions = np.frombuffer(actuators, dtype=np.float64).reshape(count, 2)
    squeeze = general_squeeze(positions, np.array([x, y]), strength)
    return None if squeeze is None else (squeeze.amplitudes, squeeze.min_eigenvalue)


def _advance(phase: _Phase, x: FloatArray) -> bool:
    """Move ``phase`` on along its chain past every waypoint within ``CHAIN_HANDOVER`` of ``x``; whether
    it is now on the chain's last squeeze."""
    last = len(phase.chain) - 1
    while phase.waypoint < last and np.linalg.norm(x - phase.chain[phase.waypoint].point) <= CHAIN_HANDOVER:
        phase.waypoint += 1
    return phase.waypoint == last


def _inradius(corners: FloatArray) -> float:
    sides = np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)
    area = 0.5 * abs(float(cross2(corners[1] - corners[0], corners[2] - corners[0])))
    return 2.0 * area / float(sides.sum())


def plan(
    scenario: Scenario,
    dynamics: DynamicsParams | None = None,
    settings: PCSSettings | None = None,
    goal_tolerance: float = 1.0,
    max_steps: int = 2_000,
) -> Plan:
    """A PCS plan for ``scenario``: the controller run in a noise-free environment, step by step.

    Args:
        scenario: The deployment.
        dynamics: Field constant and step length (defaults: the environment's).
        settings: Controller tuning.
        goal_tolerance: Distance [units] to the goal that ends the plan, as in the environment.
        max_steps: Simulation budget in environment steps.

    Returns:
        A :class:`Plan`; empty, with ``reason`` set, when PCS cannot guide the element.
    """
    dyn = dynamics or DynamicsParams()
    env = ActuatorNetEnv(scenario=scenario, noise=0.0, dynamics=dyn, goal_tolerance=goal_tolerance)
    policy = PCSPolicy(settings=settings, strict=True)
    try:
        record = rollout(env, policy, seed=0, max_steps=max_steps)
    except NoPlanError as error:
        triangles = () if policy.controllers[0] is None else tuple(policy.controllers[0].path)
        return Plan(steps=(), triangles=triangles, reason=str(error), failure=error.code)
    controller = policy.controllers[0]
    assert controller is not None  # the rollout took at least one step, or raised
    triangles = tuple(controller.path)
    if record.ending in ("collision", "hit_actuator", "exit"):
        reason = f"noise-free simulation left the path at {record.positions[-1].tolist()}"
        return Plan(steps=(), triangles=triangles, reason=reason, failure="simulation")
    if not record.success:
        reason = f"the goal was not reached within {max_steps} steps"
        return Plan(steps=(), triangles=triangles, reason=reason, failure="simulation")
    return Plan(steps=_merge(policy.traces[0], dyn.dt), triangles=triangles, reached=True)


def _merge(records: list[tuple[StepKind, int, FloatArray, FloatArray]], dt: float) -> tuple[PlanStep, ...]:
    """Group consecutive environment steps with the same kind, triangle and amplitudes."""
    steps: list[PlanStep] = []
    for kind, triangle, target, amplitudes in records:
        last = steps[-1] if steps else None
        if (
            last is not None
            and last.kind == kind
            and last.triangle == triangle
            and np.array_equal(last.amplitudes, amplitudes)
        ):
            steps[-1] = dataclasses.replace(last, steps=last.steps + 1, duration=(last.steps + 1) * dt)
        else:
            steps.append(PlanStep(kind, triangle, target.copy(), amplitudes.copy(), 1, dt))
    return tuple(steps)


class PlanPolicy(ScriptedPolicy):
    """A plan replayed open loop: the amplitudes of its steps in order, then all off."""

    def __init__(self, plan_: Plan) -> None:
        super().__init__()
        self._schedule = [step.amplitudes for step in plan_.steps for _ in range(step.steps)]
        self._cursor = 0

    def start(self, view: EnvView, row: int) -> None:
        """Replay from the first step."""
        self._cursor = 0

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The next scheduled amplitudes."""
        if self._cursor >= len(self._schedule):
            return np.zeros(view.params.num_actuators)
        self._cursor += 1
        return np.asarray(self._schedule[self._cursor - 1])


def execute(plan_: Plan, env: Any, seed: int | None = None) -> tuple[bool, int]:
    """Replay a plan open loop from ``env.reset(seed=seed)``; returns (success, environment steps)."""
    record = rollout(env, PlanPolicy(plan_), seed, max_steps=sum(step.steps for step in plan_.steps))
    return record.success, record.steps


class PCSPolicy(ScriptedPolicy):
    """PCS as a closed-loop policy on the policy boundary, for one environment or a batch.

    At each row's episode start it builds a :class:`PCSController` from the row's scenario and the
    environment's dynamics (both from the :class:`~actuator_env.control.interface.EnvView`), so it works
    on random scenarios and on vector envs.

    Args:
        env: Optional environment for SB3-style :meth:`predict`.
        settings: Controller tuning.
        strict: Raise :class:`NoPlanError` when the controller has no move (``plan`` uses it) instead of
            switching everything off.
        feedback: Hold task only (extension, labelled ``"correct"``): during the final squeeze, when the
            element is more than ``FEEDBACK_FRACTION`` of the goal tolerance from the goal, add the one
            actuator push (of ``FEEDBACK_LEVELS``) whose noise-free step ends nearest the goal.
    """

    def __init__(
        self, env: Any = None, settings: PCSSettings | None = None, strict: bool = False, feedback: bool = True
    ) -> None:
        super().__init__(env)
        self.settings = settings or PCSSettings()
        self.strict = strict
        self.feedback = feedback
        self.controllers: list[PCSController | None] = []
        self.traces: list[list[tuple[StepKind, int, FloatArray, FloatArray]]] = []
        self.last_kind: StepKind | None = None

    @property
    def reason(self) -> str:
        """Why PCS cannot guide the element in row 0's current episode (``""`` if it can)."""
        controller = self.controllers[0] if self.controllers else None
        return "" if controller is None else controller.reason

    def start(self, view: EnvView, row: int) -> None:
        """A fresh controller for the row's scenario."""
        while len(self.controllers) < view.batch:
            self.controllers.append(None)
            self.traces.append([])
        params = view.params
        reach = params.task.kind == "reach"
        flyby = params.goal_tolerance if reach else None  # hold: a flyby is no use
        feedback = None if reach or not self.feedback else FEEDBACK_FRACTION * params.goal_tolerance
        self.controllers[row] = PCSController(view.scenarios[row], params.dynamics, self.settings, flyby, feedback)
        self.traces[row] = []

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The controller's amplitudes for the row's element position."""
        if row >= len(self.controllers) or self.controllers[row] is None:
            self.start(view, row)
        controller = self.controllers[row]
        assert controller is not None
        if self.strict and controller.reason:
            raise NoPlanError(controller.failure, controller.reason)
        position = view.positions[row]
        kind, triangle, amplitudes = controller.act(position)
        if kind == "hold" and self.strict:
            where = np.round(position, 3).tolist()
            raise NoPlanError(
                "no_push", f"neither a push nor a chain of squeezes brings the element at {where} into a capture region"
            )
        target = view.scenarios[row].goal if kind in ("final", "flyby", "correct") else controller.incenters[triangle]
        self.traces[row].append((kind, triangle, np.asarray(target), amplitudes))
        self.last_kind = kind
        return amplitudes
