"""The planner's vocabulary: its tuning, the kinds of step it takes and the codes of its refusals."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal, cast, get_args

from baselines.capture import DescentSettings
from baselines.triangulation import PATH_COSTS, PathCost

# The paper's steps: "push" (by the vertex opposite the shared edge), "cage", "squeeze", "final" (the
# closed-form squeeze of the goal's triangle). Extensions, each its own kind: "search_push" (a
# single-actuator push found by search), "pair_push" (two actuators together), "lp_final" (the
# stiffest final squeeze over all actuators), "stand_in" (a squeeze to a holdable point within the
# reach tolerance), "convey" (a squeeze of a chain), "flyby" (a push passing the goal), "correct"
# (hold feedback); "hold" (all off: no move from here).
StepKind = Literal[
    "push", "cage", "squeeze", "final", "search_push", "pair_push", "lp_final", "stand_in", "convey", "flyby",
    "correct", "hold",
]  # fmt: skip
PUSH_KINDS: tuple[StepKind, ...] = ("push", "search_push", "pair_push")
FINAL_KINDS: tuple[StepKind, ...] = ("final", "lp_final", "stand_in", "flyby", "correct")  # steps aimed at the goal
EXTENSIONS = (
    "searched_pushes", "lp_squeeze", "approach_neighbours", "conveying", "stand_in", "flyby", "hold_feedback",
    "checked_final", "replan_on_deviation", "phase_timeouts", "push_cap", "deep_handover",
)  # fmt: skip
# What the closed-loop controller did beyond following its plan, counted in PCSController.events:
# "replan" (noise took the element off its path and the controller re-planned), "off_path" (the
# same seen without replan_on_deviation: the phase went on), "timeout" (a phase outlasted its limit
# and re-planned), "capped_push" (a push started below full amplitude: push_cap, or a searched
# smaller step or pair), "deep_handover" (a push went on inside the next capture region instead of
# handing over at its entry), "hold_retry" (a controller holding still for want of a move searched
# again).
ControllerEvent = Literal["replan", "off_path", "timeout", "capped_push", "deep_handover", "hold_retry"]
CONTROLLER_EVENTS: tuple[ControllerEvent, ...] = (
    "replan", "off_path", "timeout", "capped_push", "deep_handover", "hold_retry",
)  # fmt: skip
FailureCode = Literal[
    "", "start_outside", "goal_outside", "start_blocked", "goal_blocked", "no_path", "final_squeeze", "no_push",
    "simulation",
]  # fmt: skip


FAILURE_CODES: frozenset[str] = frozenset(code for code in get_args(FailureCode) if code)


def tagged_reason(code: FailureCode, reason: str) -> str:
    """A refusal as a policy reports it (``ScriptedPolicy.reason``, hence an episode's note): the
    reason led by its code in brackets, ``"[final_squeeze] infeasible final squeeze: ..."``; ``""``
    for no refusal."""
    return f"[{code}] {reason}" if reason else ""


def reason_code(note: str) -> FailureCode | None:
    """The failure code a :func:`tagged_reason` leads with; ``None`` if ``note`` has none."""
    if note.startswith("[") and "] " in note:
        code = note[1 : note.index("] ")]
        if code in FAILURE_CODES:
            return cast(FailureCode, code)
    return None


class NoPlanError(Exception):
    """Raised inside the controller when PCS cannot guide the element; carries the reason."""

    def __init__(self, code: FailureCode, message: str) -> None:
        super().__init__(message)
        self.code: FailureCode = code


@dataclass(frozen=True)
class PCSSettings:
    """Tuning of the PCS controller.

    Attributes:
        cage_tolerance: Distance to the incenter at which a cage-and-squeeze ends, as a fraction of
            the triangle's inradius (so noise that keeps the element jittering around a weakly
            curved minimum does not stall it); never below ``min_cage_tolerance``.
        min_cage_tolerance: Lower bound of the cage tolerance [units].
        push_step: Largest displacement [units] the first environment step of a push should cause:
            with ``push_cap`` the amplitude of a push is lowered near its actuator to respect it (max
            1); searched and flyby pushes also try fractions of it.
        path_cost: ``"cycles"`` (fewest PCS cycles) or ``"length"`` (shortest incenter path).
        max_phase_steps: Environment steps a push or cage may last before the controller re-plans
            (with ``phase_timeouts``); also the horizon of the noise-free searches.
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
        capture_margin: Depth [units] inside the next capture region a searched push must reach to
            count as landing, and (with ``deep_handover``) at which a push hands over to the cage
            (earlier if the push starts to leave the region).
        capture_spacing: Grid spacing [units] of the capture maps.
        descent: Settings of the capture-region descent.
        searched_pushes: Extension (each of the following is one, on by default, off in
            :meth:`paper`): where the paper's push does not land noise-free, search pushes by other
            actuators, pairs and step sizes (adaptive horizon), detour around failed moves, and leave
            a blocked start triangle; else only the paper's push by the opposite vertex.
        lp_squeeze: The final squeeze may be the stiffest over all actuators (the holdability LP);
            else only the closed form of the goal's triangle.
        approach_neighbours: The final squeeze may start from a free neighbour's incenter; else only
            from the goal's own triangle.
        conveying: Chains of squeezes (to the goal, to a flyby's launch point, and as a recovery).
        stand_in: Reach task: a squeeze to a holdable point within the tolerance of an unholdable goal.
        flyby: Reach task: a push that passes the goal where no squeeze serves.
        hold_feedback: Hold task: one-actuator corrections during the final squeeze.
        checked_final: The final step must bring the element to the goal noise-free within
            ``final_steps`` (else it is not a plan, and a slow final phase re-plans); the paper only
            asks that the goal be a feasible minimum, and its final squeeze is held to the end.
        replan_on_deviation: Re-plan when noise takes the element off its path (a push leaves the
            triangles its noise-free run crossed, a cage loses the element from its basin); else
            the phase goes on, as the paper's loop does (the controller notes ``"off_path"``).
        phase_timeouts: A push or cage that lasts more than ``max_phase_steps`` steps (a final
            squeeze or flyby more than its own limit) re-plans; else a phase lasts until it ends.
        push_cap: A push's amplitude is lowered so that its first step moves the element at most
            ``push_step``; else the pushing actuator is at full amplitude 1.
        deep_handover: A push hands over to the cage ``capture_margin`` deep inside the next capture
            region (or once it starts to leave the region); else at the first step inside it, as
            the paper's Algorithm 1 (line 5) does.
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
    searched_pushes: bool = True
    lp_squeeze: bool = True
    approach_neighbours: bool = True
    conveying: bool = True
    stand_in: bool = True
    flyby: bool = True
    hold_feedback: bool = True
    checked_final: bool = True
    replan_on_deviation: bool = True
    phase_timeouts: bool = True
    push_cap: bool = True
    deep_handover: bool = True

    @classmethod
    def paper(cls, **overrides: Any) -> PCSSettings:
        """The paper's method alone (Schiff et al. 2008, Sec. IV-H): every extension off."""
        return cls(**{**dict.fromkeys(EXTENSIONS, False), **overrides})

    def without(self, extension: str) -> PCSSettings:
        """These settings with one extension (a name of :data:`EXTENSIONS`) switched off."""
        if extension not in EXTENSIONS:
            raise ValueError(f"unknown PCS extension {extension!r}; known: {list(EXTENSIONS)}")
        changes: dict[str, Any] = {extension: False}
        return dataclasses.replace(self, **changes)

    def __post_init__(self) -> None:
        for name in ("cage_tolerance", "min_cage_tolerance", "push_step", "capture_margin", "capture_spacing"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"PCSSettings.{name} must be a finite number > 0, got {value!r}")
        for name in ("max_phase_steps", "final_steps", "approach_candidates", "search_steps", "push_candidates"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"PCSSettings.{name} must be an integer >= 1, got {value!r}")
        for name in EXTENSIONS:
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"PCSSettings.{name} must be True or False, got {getattr(self, name)!r}")
        if self.path_cost not in PATH_COSTS:
            raise ValueError(f"PCSSettings.path_cost must be one of {list(PATH_COSTS)}, got {self.path_cost!r}")
