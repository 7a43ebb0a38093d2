"""The closed-loop Push-Cage-Squeeze controller: a state machine over phases.

Each call of :meth:`PCSController.act` continues the current phase (push, cage, convey, final,
flyby, or hold still) or hands over to the next: a push hands over to the cage once inside the next
incenter's capture region (``deep_handover``: once ``capture_margin`` deep), a cage to the next
push (:func:`~baselines.pcs.replanning.next_push`) or to the final phase. With the extensions
``replan_on_deviation`` and ``phase_timeouts`` anything that noise took off its path, or that
outlasts its limit, re-plans (:func:`~baselines.pcs.replanning.recover`); without them (the
paper's Algorithm 1) a phase goes on until it ends. The searches return phases; only this class
assigns its state, and :attr:`PCSController.events` counts what it did beyond its plan.
"""

from __future__ import annotations

import collections
import functools

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics.dynamics import DynamicsParams, StepResult
from actuator_env.scenarios.scenario import Scenario
from baselines.amplitudes import CORRECTION_FRACTION, CORRECTION_LEVELS, corrections
from baselines.capture import CaptureMap
from baselines.pcs.endgame import Approach, Endgame
from baselines.pcs.fields import Waypoint
from baselines.pcs.phases import Phase
from baselines.pcs.replanning import next_push, recover
from baselines.pcs.settings import ControllerEvent, FailureCode, NoPlanError, PCSSettings, StepKind
from baselines.pcs.simulation import LookAhead
from baselines.pcs.workspace import Workspace
from baselines.triangulation import Triangulation

FloatArray = NDArray[np.float64]
SQUEEZE_FRACTION = 0.5  # a cage is labelled "squeeze" once within this fraction of the inradius
FLYBY_SLACK = 2  # steps a flyby may run past its noise-free passage before the controller re-plans
FLYBY_REAIM = 5  # steps between the closed loop's checks that a flyby still passes the goal
HOLD_RETRY = 10  # steps a controller that found no move holds still before it searches again
# Hold feedback (extension): baselines.amplitudes' corrections.
FEEDBACK_FRACTION = CORRECTION_FRACTION
FEEDBACK_LEVELS = CORRECTION_LEVELS
PLAN_CACHE = 256  # plans PCSController.planned keeps per process (the least recently used go first)


class PCSController:
    """Closed-loop Push-Cage-Squeeze for one scenario.

    Args:
        scenario: The deployment.
        dynamics: Field constant and step length (those of the environment it drives).
        settings: Controller tuning.
        flyby_tolerance: For the reach task, the goal tolerance [units]: when no minimum can sit at
            the goal, end at a stand-in goal within it or with a *flyby* (:class:`Endgame`).
            ``None`` (the hold task): neither.
        feedback_radius: For the hold task [units]: beyond this distance from the goal the final
            squeeze is corrected (:meth:`_correction`); ``None``: the static squeeze.

    Attributes:
        reason: ``""`` when PCS can guide the element, else why not (then :meth:`act` keeps all
            actuators off).
        failure: The reason's code (``""`` if none).
        events: How often the closed loop did what its plan did not say
            (:data:`~baselines.pcs.settings.ControllerEvent`: re-plans, time-outs, capped pushes,
            deep handovers, ...), since the controller was built.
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
        self.dynamics = dynamics
        self.settings = settings or PCSSettings()
        self.flyby_tolerance = flyby_tolerance
        self.feedback_radius = feedback_radius
        self.space = Workspace(scenario, dynamics, self.settings)
        self.look = LookAhead(scenario, dynamics)
        self.endgame = Endgame(self.space, self.look, flyby_tolerance)
        self.reason = ""
        self.failure: FailureCode = ""
        self.events: collections.Counter[ControllerEvent] = collections.Counter()
        self._ending: Approach | None = None  # how the plan ends (None without a plan)
        self._path: tuple[int, ...] = ()  # the planned path, until the first phase takes it over
        self._phase: Phase | None = None
        try:
            self._prepare()
        except NoPlanError as exc:
            self.reason = str(exc)
            self.failure = exc.code

    @classmethod
    def planned(
        cls,
        scenario: Scenario,
        dynamics: DynamicsParams,
        settings: PCSSettings | None = None,
        flyby_tolerance: float | None = None,
        feedback_radius: float | None = None,
    ) -> PCSController:
        """``PCSController(...)`` of the same arguments, its plan from this process's cache of
        :data:`PLAN_CACHE` plans: what the constructor computes (the triangulation, the approach and the
        path, a blocked start's way out, the capture maps) depends on these arguments alone, and the
        noise is not one of them, so the episodes of one layout at other noise levels, under other
        seeds or in another policy that runs PCS (a residual agent's base) plan it once. Each call
        returns a :meth:`fork` of the cached controller, which itself never acts: the same episodes
        as a controller built anew, step for step (``tests/test_pcs.py``); its :attr:`scenario` is the
        one given (the cached plan's is an equal one)."""
        controller = _plan(scenario, dynamics, settings or PCSSettings(), flyby_tolerance, feedback_radius).fork()
        controller.scenario = scenario
        return controller

    def fork(self) -> PCSController:
        """A controller in this one's state that goes on independently: its phase, its banned moves and
        its event counts are its own; the scenario's geometry, the plan's ending and the capture maps
        (never changed once computed) are shared."""
        twin = object.__new__(PCSController)
        twin.__dict__.update(self.__dict__)
        twin.space = self.space.fork()
        twin.endgame = Endgame(twin.space, self.look, self.flyby_tolerance)
        twin.events = collections.Counter(self.events)
        twin._phase = None if self._phase is None else self._phase.fork()
        return twin

    # --- what the controller knows ----------------------------------------------------------
    @property
    def triangulation(self) -> Triangulation:
        """The triangulated workspace."""
        return self.space.triangulation

    @property
    def incenters(self) -> FloatArray:
        """``(T, 2)`` the triangles' incenters."""
        return self.space.incenters

    @property
    def path(self) -> tuple[int, ...]:
        """Triangle path from the current triangle to :attr:`approach` (the current phase's)."""
        return self._path if self._phase is None else self._phase.path

    @property
    def approach(self) -> int:
        """The free triangle whose cage precedes the final step (-1 without a plan)."""
        return -1 if self._ending is None else self._ending.triangle

    @property
    def chain(self) -> tuple[Waypoint, ...]:
        """The final squeezes in order: one for the paper's final squeeze, more when conveying; the last
        holds the goal, a stand-in, or the flyby's launch point (empty without a plan or for a flyby
        from the incenter)."""
        return () if self._ending is None else self._ending.chain

    @property
    def flyby(self) -> FloatArray | None:
        """The flyby push ``(n,)`` when the plan ends with one, else ``None``."""
        return None if self._ending is None else self._ending.flyby

    def capture_map(self, triangle: int) -> CaptureMap:
        """The capture region of ``triangle``'s incenter cage (computed on first use)."""
        return self.space.capture_map(triangle)

    def simulate(self, positions: FloatArray, amplitudes: FloatArray, active: object = None) -> StepResult:
        """One noise-free environment step (:meth:`LookAhead.step`)."""
        return self.look.step(positions, amplitudes, active)

    # --- planning ---------------------------------------------------------------------------
    def _prepare(self) -> None:
        tri = self.space.triangulation
        start, goal = self.scenario.start, self.scenario.goal
        start_t, goal_t = (int(t) for t in tri.find(np.stack([start, goal])))
        if start_t < 0:
            raise NoPlanError("start_outside", "start lies outside the triangulation of the actuators")
        if goal_t < 0:
            raise NoPlanError("goal_outside", "goal lies outside the triangulation of the actuators")
        approach = self.endgame.approach(goal_t)
        self._ending = approach
        path = None if tri.blocked[start_t] else self.space.path(start_t, approach.triangle)
        self._path = (approach.triangle,) if path is None else tuple(path)
        if path is None:
            # Extension: leave a blocked start triangle (or one cut off from the goal's) by a searched
            # push into a free triangle's capture region; the first act() takes it.
            self._phase = recover(self.space, self.look, start, self._path, leave=start_t)
            if self._phase.kind == "hold":
                code: FailureCode = "start_blocked" if tri.blocked[start_t] else "no_path"
                where = "touches an obstacle" if tri.blocked[start_t] else "has no obstacle-free path to the goal's"
                escape = (
                    "neither a push (one actuator or two) nor a chain of squeezes from it reaches a capture region"
                    if self.settings.searched_pushes
                    else "the paper's method has no move out of it (searched pushes are an extension)"
                )
                raise NoPlanError(
                    code, f"start lies in triangle {start_t}, which {where}, and {escape} on a path to triangle "
                    f"{approach.triangle}",
                )  # fmt: skip

    # --- the control law --------------------------------------------------------------------
    def act(self, position: FloatArray) -> tuple[StepKind, int, FloatArray]:
        """The step kind, triangle and amplitudes ``(n,)`` to apply at ``position``."""
        off = np.zeros(self.scenario.num_actuators)
        if self.reason:
            return "hold", -1, off
        x = np.asarray(position, dtype=np.float64)
        if self._phase is None:
            self._phase = recover(self.space, self.look, x, self._path)
        for _ in range(4):  # a phase may end at once and hand over to the next
            phase = self._phase
            decision = self._continue(phase, x)
            if decision is not None:
                phase.steps += 1
                return decision
        return "hold", -1, off

    def _continue(self, phase: Phase, x: FloatArray) -> tuple[StepKind, int, FloatArray] | None:
        """Act in ``phase``, or switch ``self._phase`` and return ``None``."""
        space, triangle, settings = self.space, phase.triangle, self.settings
        limit = phase.limit or settings.max_phase_steps
        timed_out = settings.phase_timeouts and phase.replans and phase.steps > limit
        if phase.kind == "hold" or timed_out:
            # A failed search is costly and, without noise, would fail again: retry every few steps.
            if phase.steps >= (HOLD_RETRY if phase.kind == "hold" else 1):
                self.events["hold_retry" if phase.kind == "hold" else "timeout"] += 1
                self._phase = recover(space, self.look, x, phase.path)
                return None
            return "hold", -1, phase.amplitudes
        if phase.kind == "final":
            return self._squeeze_to_goal(phase, x)
        if phase.kind == "flyby":
            if phase.steps > 0 and phase.steps % FLYBY_REAIM == 0:
                aim = self.endgame.reaim(x, phase.amplitudes)
                if aim is not None:
                    phase.amplitudes, phase.limit = aim[0], phase.steps + aim[1] + FLYBY_SLACK
            return phase.kind, triangle, phase.amplitudes
        if phase.kind == "convey":
            if phase.advance(x) and space.capture_depth(x, triangle) > 0.0:
                self._phase = Phase("cage", phase.path, phase.index, space.cage_field(triangle))
                return None
            return "convey", triangle, phase.chain[phase.waypoint].amplitudes
        depth = space.capture_depth(x, triangle)
        if phase.kind == "push":
            return self._push(phase, x, depth)
        return self._cage(phase, x, depth)

    def _note(self, phase: Phase, event: ControllerEvent) -> None:
        """Count ``event`` once for ``phase``."""
        if event not in phase.noted:
            phase.noted.add(event)
            self.events[event] += 1

    def _push(self, phase: Phase, x: FloatArray, depth: float) -> tuple[StepKind, int, FloatArray] | None:
        """Push towards ``phase``'s triangle (``depth``: the element's capture depth there); hand over
        to its cage once captured (the paper's: at the first step inside the capture region; with
        ``deep_handover``: once safely inside, or once the push starts to leave it)."""
        triangle, space = phase.triangle, self.space
        if phase.steps == 0 and float(phase.amplitudes.max()) < 1.0:
            self._note(phase, "capped_push")
        if self.settings.deep_handover:
            handover = depth >= phase.switch_depth or 0.0 < depth < phase.last_depth
            if depth > 0.0 and not handover:
                self._note(phase, "deep_handover")  # inside, but pushed on
        else:
            handover = depth > 0.0
        if handover:
            self._phase = Phase("cage", phase.path, phase.index, space.cage_field(triangle))
            return None
        phase.last_depth = depth
        if phase.steps > 0 and space.find(x) not in phase.corridor:  # noise took it off the path
            if self.settings.replan_on_deviation:
                self.events["replan"] += 1
                self._phase = recover(space, self.look, x, phase.path)
                return None
            self._note(phase, "off_path")
        return phase.label, triangle, phase.amplitudes

    def _cage(self, phase: Phase, x: FloatArray, depth: float) -> tuple[StepKind, int, FloatArray] | None:
        """Cage and squeeze towards the incenter of ``phase``'s triangle (``depth``: the element's
        capture depth there); at the incenter, hand over to the next push or the final phase."""
        triangle = phase.triangle
        distance = float(np.linalg.norm(x - self.incenters[triangle]))
        tolerance = self.space.cage_tolerance(triangle)
        if phase.last and not self.chain and self.flyby_tolerance is not None:
            tolerance = min(tolerance, 0.5 * self.flyby_tolerance)  # a flyby misses by its start's offset
        if distance <= tolerance:
            if not phase.last:
                self._phase = next_push(self.space, self.look, x, phase.path, phase.index)
            elif self.chain:
                # With hold feedback the final phase is where the episode should end: no re-plan.
                # Without the noise-free check there is no time to exceed: the paper holds its squeeze.
                replans = (self.feedback_radius is None or self.flyby is not None) and self.settings.checked_final
                assert self._ending is not None
                limit = max(self.settings.max_phase_steps, 2 * self._ending.steps)
                self._phase = Phase(
                    "final", phase.path, phase.index, self.chain[0].amplitudes, limit=limit, replans=replans,
                    chain=self.chain,
                )  # fmt: skip
            else:  # the reach task's flyby: a push through the goal (the env ends on touching it)
                self._phase = self._flyby_phase(phase)
            return None
        if depth == 0.0:  # noise knocked it out of the basin
            if self.settings.replan_on_deviation:
                self.events["replan"] += 1
                self._phase = recover(self.space, self.look, x, phase.path)
                return None
            self._note(phase, "off_path")
        kind: StepKind = "squeeze" if distance <= SQUEEZE_FRACTION * self.space.inradii[triangle] else "cage"
        return kind, triangle, phase.amplitudes

    def _squeeze_to_goal(self, phase: Phase, x: FloatArray) -> tuple[StepKind, int, FloatArray] | None:
        """The final phase: the chain's squeezes in turn (``"convey"`` until the last), then the goal's
        (``"final"``, with hold feedback ``"correct"`` steps) or the flyby from the launch point."""
        last = phase.advance(x)
        waypoint = phase.chain[phase.waypoint]
        if not last:
            return "convey", phase.triangle, waypoint.amplitudes
        if self.flyby is not None:
            if np.linalg.norm(x - waypoint.point) <= self.settings.descent.tolerance:
                self._phase = self._flyby_phase(phase)
                return None
            return "convey", phase.triangle, waypoint.amplitudes
        radius = self.feedback_radius
        if radius is not None and float(np.linalg.norm(x - self.scenario.goal)) > radius:
            return "correct", phase.triangle, self._correction(x, waypoint.amplitudes)
        return waypoint.kind, phase.triangle, waypoint.amplitudes

    def _flyby_phase(self, phase: Phase) -> Phase:
        ending = self._ending
        assert ending is not None
        assert ending.flyby is not None
        return Phase("flyby", phase.path, phase.index, ending.flyby, limit=ending.flyby_steps + FLYBY_SLACK)

    def _correction(self, x: FloatArray, squeeze: FloatArray) -> FloatArray:
        """The squeeze plus at most one actuator's correction (:func:`~baselines.amplitudes.corrections`)
        whose noise-free step ends nearest the goal (extension: feedback against the drift during the
        hold)."""
        candidates = corrections(squeeze)
        result = self.look.step(np.repeat(x[None], candidates.shape[0], axis=0), candidates)
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, np.linalg.norm(result.positions - self.scenario.goal, axis=1))
        return np.asarray(candidates[int(np.argmin(distance))])


@functools.lru_cache(maxsize=PLAN_CACHE)
def _plan(
    scenario: Scenario,
    dynamics: DynamicsParams,
    settings: PCSSettings,
    flyby_tolerance: float | None,
    feedback_radius: float | None,
) -> PCSController:
    """The cached controller of :meth:`PCSController.planned` (keyed by value: a scenario hashes its
    plain data)."""
    return PCSController(scenario, dynamics, settings, flyby_tolerance, feedback_radius)
