"""The planner's vocabulary: its tuning, the kinds of step it takes and the codes of its refusals."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from baselines.capture import DescentSettings
from baselines.triangulation import PATH_COSTS, PathCost

StepKind = Literal["push", "cage", "squeeze", "convey", "final", "flyby", "correct", "hold"]
FailureCode = Literal[
    "", "start_outside", "goal_outside", "start_blocked", "goal_blocked", "no_path", "final_squeeze", "no_push",
    "simulation",
]  # fmt: skip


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
