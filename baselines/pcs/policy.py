"""PCS on the policy boundary: one controller per row of a single or vector environment."""

from __future__ import annotations

import collections
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from baselines.pcs.controller import FEEDBACK_FRACTION, PCSController
from baselines.pcs.settings import FINAL_KINDS, ControllerEvent, NoPlanError, PCSSettings, StepKind, tagged_reason

FloatArray = NDArray[np.float64]
Trace = list[tuple[StepKind, int, FloatArray, FloatArray]]  # (kind, triangle, target (2,), amplitudes (n,))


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
        plan_cache: Take each row's controller from the process's cache of plans
            (:meth:`PCSController.planned`: the same episodes, a layout planned once); ``False`` builds
            every controller anew.

    With ``settings.hold_feedback`` (the hold task only; extension, labelled ``"correct"``): during the
    final squeeze, when the element is more than ``FEEDBACK_FRACTION`` of the goal tolerance from the
    goal, add the one actuator push (of ``FEEDBACK_LEVELS``) whose noise-free step ends nearest it.
    """

    def __init__(
        self, env: Any = None, settings: PCSSettings | None = None, strict: bool = False, plan_cache: bool = True
    ) -> None:
        super().__init__(env)
        self.settings = settings or PCSSettings()
        self.strict = strict
        self.plan_cache = plan_cache
        self.controllers: list[PCSController | None] = []
        self.traces: list[Trace] = []
        self.last_kind: StepKind | None = None

    def reason(self, row: int = 0) -> str:
        """Why PCS cannot guide the element in ``row``'s current episode, led by the failure code
        (:func:`~baselines.pcs.settings.tagged_reason`: ``"[no_path] ..."``; ``""`` if it can)."""
        controller = self.controllers[row] if row < len(self.controllers) else None
        return "" if controller is None else tagged_reason(controller.failure, controller.reason)

    def events(self, row: int = 0) -> collections.Counter[ControllerEvent]:
        """What ``row``'s controller did beyond its plan in the current episode
        (:attr:`PCSController.events`; empty before the episode's first step)."""
        controller = self.controllers[row] if row < len(self.controllers) else None
        return collections.Counter() if controller is None else collections.Counter(controller.events)

    def final_phase(self, row: int = 0) -> bool:
        """Whether ``row``'s last step aimed at the goal itself (a step of ``FINAL_KINDS``: the final
        squeeze, a stand-in, a flyby, a hold correction), not at a triangle on the way."""
        trace = self.traces[row] if row < len(self.traces) else []
        return bool(trace) and trace[-1][0] in FINAL_KINDS

    def start(self, view: EnvView, row: int) -> None:
        """A fresh controller for the row's scenario."""
        while len(self.controllers) < view.batch:
            self.controllers.append(None)
            self.traces.append([])
        params = view.params
        reach = params.task.kind == "reach"
        flyby = params.goal_tolerance if reach else None  # hold: a flyby is no use
        feedback = None if reach or not self.settings.hold_feedback else FEEDBACK_FRACTION * params.goal_tolerance
        make = PCSController.planned if self.plan_cache else PCSController
        self.controllers[row] = make(view.scenarios[row], params.dynamics, self.settings, flyby, feedback)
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
        target = view.scenarios[row].goal if kind in FINAL_KINDS else controller.incenters[triangle]
        self.traces[row].append((kind, triangle, np.asarray(target), amplitudes))
        self.last_kind = kind
        return amplitudes
