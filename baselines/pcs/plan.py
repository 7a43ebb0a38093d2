"""A PCS plan: the controller's noise-free rollout recorded step by step, and its open-loop replay."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.control.rollout import rollout
from actuator_env.envs.single import ActuatorNetEnv
from actuator_env.physics.dynamics import DynamicsParams
from actuator_env.scenarios.scenario import Scenario
from baselines.pcs.policy import PCSPolicy, Trace
from baselines.pcs.settings import (
    PUSH_KINDS,
    ControllerEvent,
    FailureCode,
    NoPlanError,
    PCSSettings,
    StepKind,
    tagged_reason,
)

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PlanStep:
    """One step of a PCS plan: hold ``amplitudes`` for ``duration``.

    Attributes:
        kind: The rule that produced it (:data:`~baselines.pcs.settings.StepKind`): the paper's
            ``"push"``, ``"cage"`` (pulling the element into the basin), ``"squeeze"`` (to the
            incenter), ``"final"`` (the closed-form squeeze to the goal); extensions
            ``"search_push"``, ``"pair_push"``, ``"lp_final"``, ``"stand_in"``, ``"convey"``,
            ``"flyby"``, ``"correct"``.
        triangle: Triangle the step acts in (for a push: the triangle pushed into).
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
        events: What the controller did beyond its plan while the plan was simulated
            (:attr:`PCSController.events <baselines.pcs.controller.PCSController>`: capped pushes,
            deep handovers, re-plans, ...), by event.
    """

    steps: tuple[PlanStep, ...]
    triangles: tuple[int, ...]
    reason: str = ""
    reached: bool = False
    failure: FailureCode = ""
    events: Mapping[ControllerEvent, int] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return bool(self.steps) and not self.reason

    @property
    def num_cycles(self) -> int:
        """Number of pushes (PCS cycles) in the plan."""
        return sum(1 for s in self.steps if s.kind in PUSH_KINDS)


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
        controller = policy.controllers[0]
        triangles = () if controller is None else tuple(controller.path)
        events = {} if controller is None else dict(controller.events)
        return Plan(steps=(), triangles=triangles, reason=str(error), failure=error.code, events=events)
    controller = policy.controllers[0]
    assert controller is not None  # the rollout took at least one step, or raised
    triangles, events = tuple(controller.path), dict(controller.events)
    if record.ending in ("collision", "hit_actuator", "exit"):
        reason = f"noise-free simulation left the path at {record.positions[-1].tolist()}"
        return Plan(steps=(), triangles=triangles, reason=reason, failure="simulation", events=events)
    if not record.success:
        reason = f"the goal was not reached within {max_steps} steps"
        return Plan(steps=(), triangles=triangles, reason=reason, failure="simulation", events=events)
    return Plan(steps=_merge(policy.traces[0], dyn.dt), triangles=triangles, reached=True, events=events)


def _merge(records: Trace, dt: float) -> tuple[PlanStep, ...]:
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


class PCSReplayPolicy(ScriptedPolicy):
    """PCS open loop, for any scenario: at each row's episode start the noise-free plan of its
    scenario (:func:`plan`), replayed step by step, its last field then held to the episode's end (a
    final squeeze keeps holding the goal). Blind by construction: it never reads the element's
    position; all off where PCS has no plan (:meth:`reason` says why).

    Args:
        env: Optional environment for SB3-style :meth:`predict`.
        settings: Controller tuning of the plans.
    """

    def __init__(self, env: Any = None, settings: PCSSettings | None = None) -> None:
        super().__init__(env)
        self.settings = settings
        self._schedules: list[list[FloatArray]] = []
        self._reasons: list[str] = []
        self._cursor: list[int] = []

    def start(self, view: EnvView, row: int) -> None:
        """Plan the row's scenario noise-free."""
        while len(self._schedules) <= row:
            self._schedules.append([])
            self._reasons.append("")
            self._cursor.append(0)
        params = view.params
        result = plan(view.scenarios[row], params.dynamics, self.settings, params.goal_tolerance)
        self._schedules[row] = [step.amplitudes for step in result.steps for _ in range(step.steps)]
        self._reasons[row] = tagged_reason(result.failure, result.reason)
        self._cursor[row] = 0

    def reason(self, row: int) -> str:
        """Why the row's scenario has no PCS plan, led by the failure code (``"[no_path] ..."``; ``""``
        if it has one)."""
        return self._reasons[row] if row < len(self._reasons) else ""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The next scheduled field; the last one once the schedule is done; all off without a plan."""
        schedule = self._schedules[row]
        if not schedule:
            return np.zeros(view.params.num_actuators)
        k = min(self._cursor[row], len(schedule) - 1)
        self._cursor[row] += 1
        return np.asarray(schedule[k])


def execute(plan_: Plan, env: Any, seed: int | None = None) -> tuple[bool, int]:
    """Replay a plan open loop from ``env.reset(seed=seed)``; returns (success, environment steps)."""
    record = rollout(env, PlanPolicy(plan_), seed, max_steps=sum(step.steps for step in plan_.steps))
    return record.success, record.steps
