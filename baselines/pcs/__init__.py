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

The modules, lowest first: :mod:`~baselines.pcs.settings` (tuning, step kinds, refusal codes),
:mod:`~baselines.pcs.workspace` (triangles, incenters, capture regions, paths),
:mod:`~baselines.pcs.fields` (squeezes over all actuators and chains of them),
:mod:`~baselines.pcs.simulation` (the noise-free look-ahead), :mod:`~baselines.pcs.phases` (the
controller's state), :mod:`~baselines.pcs.push_search` (pushes), :mod:`~baselines.pcs.replanning`
(the next push, recovery), :mod:`~baselines.pcs.endgame` (the final squeeze and its extensions),
:mod:`~baselines.pcs.controller` (the state machine), :mod:`~baselines.pcs.policy` (the policy
boundary) and :mod:`~baselines.pcs.plan` (the noise-free plan and its open-loop replay).
"""

from baselines.pcs.controller import FEEDBACK_FRACTION, FEEDBACK_LEVELS, PCSController
from baselines.pcs.fields import CHAIN_SPACING, WAYPOINT_LATTICE, Waypoint
from baselines.pcs.plan import PCSReplayPolicy, Plan, PlanPolicy, PlanStep, execute, plan
from baselines.pcs.policy import PCSPolicy
from baselines.pcs.settings import FailureCode, NoPlanError, PCSSettings, StepKind

__all__ = [
    "CHAIN_SPACING",
    "FEEDBACK_FRACTION",
    "FEEDBACK_LEVELS",
    "WAYPOINT_LATTICE",
    "FailureCode",
    "NoPlanError",
    "PCSController",
    "PCSPolicy",
    "PCSReplayPolicy",
    "PCSSettings",
    "Plan",
    "PlanPolicy",
    "PlanStep",
    "StepKind",
    "Waypoint",
    "execute",
    "plan",
]
