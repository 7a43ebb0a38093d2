"""The Push-Cage-Squeeze planner (Schiff et al. 2008, Sec. IV) as a plan and a closed-loop policy.

Triangulate the actuators, exclude triangles touching obstacles, find a path of adjacent triangles
from the start's to the goal's, then repeat PCS cycles: **Push** with the vertex opposite the edge
shared with the next triangle (a radial push along its angle bisector, through the next incenter's
side), switch to the **Cage** of the next incenter as soon as the element is inside that incenter's
capture region, **Squeeze** it to the incenter, and finally squeeze it to the goal.

:class:`PCSController` holds this logic once; :class:`PCSPolicy` runs it in closed loop on the policy
boundary, re-planning when noise carries the element off the path; :func:`plan` is that policy's
noise-free rollout, recorded step by step.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.control.rollout import rollout
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.physics.dynamics import DynamicsParams, integrate
from actuator_env.physics.geometry import cross2, polygon_edges
from actuator_env.scenarios.scenario import Scenario
from baselines.amplitudes import Squeeze, cage_amplitudes, general_squeeze, squeeze_from_cage
from baselines.capture import CaptureMap, DescentSettings, in_capture_region
from baselines.triangulation import PathCost, Triangulation

FloatArray = NDArray[np.float64]
StepKind = Literal["push", "cage", "squeeze", "final", "flyby", "correct", "hold"]
SQUEEZE_FRACTION = 0.5  # a cage is labelled "squeeze" once within this fraction of the inradius
FLYBY_SLACK = 2  # steps a flyby may run past its noise-free passage before the controller re-plans
# Hold feedback (extension): corrections start beyond this fraction of the goal tolerance, with one
# actuator's extra amplitude from these levels (geometric: fractions of a unit near the goal).
FEEDBACK_FRACTION = 0.5
FEEDBACK_LEVELS = (0.3, 0.1, 0.03, 0.01)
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
        squeeze_candidates: Nearest actuators the generalized final squeeze may use.
        min_squeeze_rate: Smallest acceptable Hessian eigenvalue [1/time] of the final squeeze: a
            weaker minimum takes longer than ``1 / min_squeeze_rate`` to settle (and noise spreads
            the element around it).
        search_steps: Steps simulated per actuator when searching a push into a capture region.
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
    squeeze_candidates: int = 8
    min_squeeze_rate: float = 2e-3
    search_steps: int = 25
    push_candidates: int = 16
    capture_margin: float = 2.0
    capture_spacing: float = 1.0
    descent: DescentSettings = field(default_factory=DescentSettings)


@dataclass(frozen=True)
class PlanStep:
    """One step of a PCS plan: hold ``amplitudes`` for ``duration``.

    Attributes:
        kind: ``"push"``, ``"cage"`` (pulling the element into the basin), ``"squeeze"`` (to the
            incenter) or ``"final"`` (the final squeeze to the goal).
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

    kind: Literal["cage", "push", "final", "flyby", "hold"]
    index: int  # position in the path of the triangle caged in / pushed towards
    amplitudes: FloatArray  # (n,) held for the whole phase
    steps: int = 0
    limit: int = 0  # steps after which the phase re-plans (0: PCSSettings.max_phase_steps)
    replans: bool = True  # False: the phase never times out (the final squeeze with hold feedback)
    last_depth: float = 0.0  # capture depth of the target at the previous push step
    switch_depth: float = np.inf  # a push hands over to the cage at this capture depth [units]
    corridor: frozenset[int] = frozenset()  # triangles a push may cross (from its noise-free simulation)


@dataclass(frozen=True)
class _PushTrial:
    """A noise-free push simulated from the current position.

    Attributes:
        depth: Deepest capture depth reached [units].
        steps: Environment steps to reach it.
        path: Triangle path from the landing triangle to the goal's.
        corridor: Triangles the push crossed on the way.
    """

    depth: float
    steps: int
    path: list[int]
    corridor: frozenset[int]


class PCSController:
    """Closed-loop Push-Cage-Squeeze for one scenario.

    Args:
        scenario: The deployment.
        dynamics: Field constant and step length (those of the environment it drives).
        settings: Controller tuning.
        flyby_tolerance: For the reach task [units]: when no squeeze can hold the goal, end with a
            *flyby* instead — a single-actuator push from the goal triangle's incenter whose noise-free
            path has a step end within half this distance of the goal (an extension of the paper,
            which only squeezes). ``None`` (the hold task): no flyby.

    Attributes:
        reason: ``""`` when PCS can guide the element, else why not (then :meth:`act` keeps all
            actuators off).
        flyby: The flyby push ``(n,)`` when the plan ends with one, else ``None``.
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
        starts, ends = polygon_edges(scenario.obstacles)
        self._edge_start, self._edge_end = starts[None], ends[None]  # (1, E, 2)
        self._bounds = np.asarray(scenario.bounds)[None]
        self.path: list[int] = []
        self.final: Squeeze | None = None
        self.flyby_tolerance = flyby_tolerance
        self.flyby: FloatArray | None = None
        self._flyby_steps = 0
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

    # --- planning ---------------------------------------------------------------------------
    def _prepare(self) -> None:
        tri = self.triangulation
        start_t, goal_t = (int(t) for t in tri.find(np.stack([self.scenario.start, self.scenario.goal])))
        if start_t < 0:
            raise NoPlanError("start_outside", "start lies outside the triangulation of the actuators")
        if goal_t < 0:
            raise NoPlanError("goal_outside", "goal lies outside the triangulation of the actuators")
        if tri.blocked[start_t]:
            raise NoPlanError("start_blocked", f"start lies in triangle {start_t}, which touches an obstacle")
        if tri.blocked[goal_t]:
            raise NoPlanError("goal_blocked", f"goal lies in triangle {goal_t}, which touches an obstacle")
        path = tri.path(start_t, goal_t, self.settings.path_cost)
        if path is None:
            raise NoPlanError(
                "no_path", f"no path of obstacle-free adjacent triangles from triangle {start_t} to triangle {goal_t}"
            )
        try:
            self.final = self._final_squeeze(goal_t)
        except NoPlanError as no_squeeze:
            if self.flyby_tolerance is None:
                raise
            self.flyby, self._flyby_steps = self._flyby_push(goal_t, str(no_squeeze))
        self.path = path

    def _flyby_push(self, goal_t: int, why: str) -> tuple[FloatArray, int]:
        """The push from ``goal_t``'s incenter (and its step count) whose noise-free path comes within
        half the flyby tolerance of the goal soonest, over the ``push_candidates`` nearest actuators."""
        assert self.flyby_tolerance is not None
        x = self.incenters[goal_t]
        order = np.argsort(np.linalg.norm(self.scenario.actuators - x, axis=1), kind="stable")
        candidates = [int(a) for a in order[: self.settings.push_candidates]]
        count = len(candidates)
        amplitudes = np.stack([self.push_field(a, x) for a in candidates])
        pos = np.repeat(x[None], count, axis=0)
        running = np.ones(count, dtype=bool)
        for steps in range(1, self.settings.search_steps + 1):
            result = self.simulate(pos, amplitudes, running)
            pos = result.positions
            running &= ~(result.collided | result.exited | result.hit_actuator)
            near = running & (np.linalg.norm(pos - self.scenario.goal, axis=1) <= 0.5 * self.flyby_tolerance)
            if near.any():
                return amplitudes[int(np.flatnonzero(near)[0])], steps
            if not running.any():
                break
        raise NoPlanError("final_squeeze", f"{why}; and no single-actuator push from the incenter passes the goal")

    def _final_squeeze(self, goal_t: int) -> Squeeze:
        """The squeeze holding the goal, checked to capture the element from the incenter."""
        tri, k = self.triangulation, self.dynamics.strength
        goal, simplex = self.scenario.goal, tri.simplices[goal_t]
        squeeze = squeeze_from_cage(tri.actuators, simplex, goal, k)
        if squeeze is None or not self._usable(squeeze, goal_t):
            order = np.argsort(np.linalg.norm(tri.actuators - goal, axis=1))
            squeeze = general_squeeze(tri.actuators, goal, k, order[: self.settings.squeeze_candidates])
        if squeeze is None:
            raise NoPlanError(
                "final_squeeze",
                f"infeasible final squeeze: no non-negative amplitudes of the {self.settings.squeeze_candidates} "
                f"nearest actuators hold a minimum at the goal {goal.tolist()}",
            )
        if squeeze.min_eigenvalue < self.settings.min_squeeze_rate:
            raise NoPlanError(
                "final_squeeze",
                f"infeasible final squeeze: the strongest minimum at the goal {goal.tolist()} has Hessian "
                f"eigenvalue {squeeze.min_eigenvalue:.2e} < min_squeeze_rate={self.settings.min_squeeze_rate}",
            )
        if not self._squeeze_captures(squeeze, goal_t):
            raise NoPlanError(
                "final_squeeze",
                f"infeasible final squeeze: the incenter of triangle {goal_t} is outside the capture region "
                f"of the goal {goal.tolist()}",
            )
        return squeeze

    def _usable(self, squeeze: Squeeze, goal_t: int) -> bool:
        return squeeze.min_eigenvalue >= self.settings.min_squeeze_rate and self._squeeze_captures(squeeze, goal_t)

    def _squeeze_captures(self, squeeze: Squeeze, goal_t: int) -> bool:
        on = squeeze.amplitudes > 0
        return in_capture_region(
            self.incenters[goal_t],
            self.triangulation.actuators[on],
            squeeze.amplitudes[on],
            self.scenario.goal,
            self.dynamics.strength,
            self.triangulation.corners[goal_t],
            self.settings.descent,
        )

    # --- field helpers ----------------------------------------------------------------------
    def cage_field(self, triangle: int) -> FloatArray:
        """Amplitudes ``(n,)`` holding the incenter of ``triangle``."""
        amplitudes = np.zeros(self.scenario.num_actuators)
        simplex = self.triangulation.simplices[triangle]
        amplitudes[simplex] = cage_amplitudes(self.triangulation.corners[triangle], self.incenters[triangle])
        return amplitudes

    def push_field(self, actuator: int, position: FloatArray) -> FloatArray:
        """Amplitudes ``(n,)`` of a single-actuator push, held for the whole push.

        A lone actuator moves the element radially with ``r^4 = r0^4 + 8 k a t``, so the amplitude
        that moves it ``push_step`` in the first ``dt`` is closed-form (capped at 1); later steps,
        farther away, move it less, so a push never jumps over a capture region.
        """
        r0 = float(np.linalg.norm(position - self.triangulation.actuators[actuator]))
        step = self.settings.push_step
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
        inradius = _inradius(self.triangulation.corners[triangle])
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
            if phase.steps > 0:
                self._phase = self._recover(x)
                return None
            return "hold", -1, phase.amplitudes
        radius = self.feedback_radius
        if phase.kind == "final" and radius is not None and float(np.linalg.norm(x - self.scenario.goal)) > radius:
            return "correct", triangle, self._correction(x, phase.amplitudes)
        if phase.kind in ("final", "flyby"):
            return phase.kind, triangle, phase.amplitudes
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
        if distance <= self.cage_tolerance(triangle):
            if phase.index == len(self.path) - 1:
                if self.final is not None:
                    # With hold feedback the final phase is where the episode should end: no re-plan.
                    replans = self.feedback_radius is None
                    self._phase = _Phase("final", phase.index, self.final.amplitudes, replans=replans)
                else:  # the reach task's flyby: a push through the goal (the env ends on touching it)
                    assert self.flyby is not None
                    self._phase = _Phase("flyby", phase.index, self.flyby, limit=self._flyby_steps + FLYBY_SLACK)
            else:
                self._phase = self._next_push(x, phase.index)
            return None
        if depth == 0.0:
            self._phase = self._recover(x)  # noise knocked it out of the basin
            return None
        inradius = _inradius(self.triangulation.corners[triangle])
        kind: StepKind = "squeeze" if distance <= SQUEEZE_FRACTION * inradius else "cage"
        return kind, triangle, phase.amplitudes

    def _next_push(self, x: FloatArray, index: int) -> _Phase:
        """The push out of ``path[index]``: the paper's, by the vertex opposite the shared edge, if its
        noise-free simulation gets ``capture_margin`` deep into the next capture region; otherwise
        the best push any actuator gives (as when recovering)."""
        triangle = self.path[index]
        while True:
            nxt = self.path[index + 1]
            actuator = self.triangulation.opposite_vertex(triangle, nxt)
            found = self._search_pushes(x, [actuator], exclude=triangle)[0]
            if found is not None and found.path[0] == nxt:
                push = self.push_field(actuator, x)
                margin = self.settings.capture_margin
                return _Phase("push", index + 1, push, switch_depth=margin, corridor=found.corridor)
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
        best: tuple[tuple[int, float, int], int, _PushTrial] | None = None
        distances = np.linalg.norm(self.scenario.actuators - x, axis=1)
        candidates = [int(a) for a in np.argsort(distances, kind="stable")[: self.settings.push_candidates]]
        for actuator, found in zip(candidates, self._search_pushes(x, candidates, exclude=leave), strict=True):
            if found is None:
                continue
            key = (len(found.path), -min(found.depth, DEPTH_CAP * self.settings.capture_margin), found.steps)
            if best is None or key < best[0]:
                best = (key, int(actuator), found)
        if best is None:
            # Nothing works from here: hold still for a step (noise may help) and try again.
            return _Phase("hold", len(self.path) - 1, np.zeros(self.scenario.num_actuators))
        key, actuator, trial = best
        self.path = trial.path  # its first triangle is where the push ends: the push targets index 0
        push = self.push_field(actuator, x)
        return _Phase("push", 0, push, switch_depth=-key[1], corridor=trial.corridor)

    def _search_pushes(self, x: FloatArray, actuators: list[int], exclude: int = -1) -> list[_PushTrial | None]:
        """Simulate a noise-free push from ``x`` by each of ``actuators`` into a capture region on a path
        to the goal, all candidates in one batch per step.

        Landing in triangle ``exclude`` (the one being left) does not count. Each trial is the push's
        deepest capture point, or ``None`` if the push never gets ``capture_margin`` deep. A candidate
        stops at a collision, an exit, leaving the hull (repulsive actuators cannot bring it back) or
        once past its deepest point.
        """
        tri = self.triangulation
        count = len(actuators)
        amplitudes = np.stack([self.push_field(a, x) for a in actuators])  # (C, n)
        pos = np.repeat(x[None], count, axis=0)
        start = int(tri.find(x[None])[0])
        corridors: list[set[int]] = [{start} for _ in range(count)]
        best: list[_PushTrial | None] = [None] * count
        paths: dict[int, list[int] | None] = {}  # triangle path to the goal, per landing triangle
        running = np.ones(count, dtype=bool)
        for steps in range(1, self.settings.search_steps + 1):
            result = self.simulate(pos, amplitudes, running)
            pos = result.positions
            here_all = tri.find(pos)
            running &= ~(result.collided | result.exited | result.hit_actuator) & (here_all >= 0)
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
                if depths[c] >= self.settings.capture_margin:
                    if here not in paths:
                        paths[here] = self._path_from(here)
                    path = paths[here]
                    if path is not None:
                        best[c] = _PushTrial(float(depths[c]), steps, list(path), frozenset(corridors[c]))
            if not running.any():
                break
        return best

    def _correction(self, x: FloatArray, squeeze: FloatArray) -> FloatArray:
        """The squeeze plus at most one actuator's extra push (``FEEDBACK_LEVELS``) whose noise-free step
        ends nearest the goal (extension: feedback against the drift during the hold)."""
        n = self.scenario.num_actuators
        extra = (np.asarray(FEEDBACK_LEVELS)[:, None, None] * np.eye(n)[None]).reshape(-1, n)
        candidates = np.minimum(np.vstack([squeeze[None], squeeze[None] + extra]), 1.0)
        result = self.simulate(np.repeat(x[None], candidates.shape[0], axis=0), candidates)
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, np.linalg.norm(result.positions - self.scenario.goal, axis=1))
        return np.asarray(candidates[int(np.argmin(distance))])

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
            raise NoPlanError("no_push", f"no single-actuator push brings the element at {where} into a capture region")
        target = view.scenarios[row].goal if kind in ("final", "flyby", "correct") else controller.incenters[triangle]
        self.traces[row].append((kind, triangle, np.asarray(target), amplitudes))
        self.last_kind = kind
        return amplitudes
