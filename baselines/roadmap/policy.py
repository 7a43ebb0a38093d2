"""``RoadmapPolicy``: a roadmap plan on the policy boundary, open loop (blind) or closed loop."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.physics.dynamics import NoiseParams
from actuator_env.step.params import TASK_SPECS
from baselines.roadmap.build import build_roadmap
from baselines.roadmap.graph import Roadmap, RoadmapPlan, RoadmapSettings
from baselines.roadmap.planning import plan_roadmap

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class RoadmapPolicy(ScriptedPolicy):
    """The roadmap planner on the policy boundary, for one environment or a batch.

    Open loop (``closed_loop=False``, the blind setting): at each row's episode start the roadmap of
    its layout and goal (built once per layout and goal, cached) and the plan from the known start;
    then the scheduled fields in turn, the goal's to the end. It never reads the element's position.
    Closed loop: the same, re-planned from the observed position at the end of every leg (and the
    plan's first leg then starts where the element is).

    Args:
        env: Optional environment for SB3-style :meth:`predict`.
        closed_loop: Re-plan from the observed position (needs a non-blind observation's setting).
        settings: Roadmap settings.
        noise: The noise model the roadmap's probabilities assume (default: the environment's own,
            read from its parameters at the first episode).
    """

    def __init__(
        self,
        env: Any = None,
        closed_loop: bool = False,
        settings: RoadmapSettings | None = None,
        noise: NoiseParams | None = None,
    ) -> None:
        super().__init__(env)
        self.closed_loop = closed_loop
        self.settings = settings or RoadmapSettings()
        self.noise = noise
        self._cache: dict[bytes, Roadmap] = {}
        self.plans: list[RoadmapPlan | None] = []
        self._leg: list[tuple[int, int]] = []  # (leg index, steps into it), per row
        self._elapsed: list[int] = []  # steps taken in the row's episode
        self._rng = np.random.default_rng(self.settings.seed + 2)

    def roadmap(self, view: EnvView, row: int) -> Roadmap:
        """The roadmap of the row's layout, goal, dynamics and noise (built on first use)."""
        scenario = view.scenarios[row]
        noise = self.noise or view.params.noise
        # The probabilities depend on the noise and the dynamics as much as on the layout and goal.
        key = b"".join([
            scenario.actuators.tobytes(), scenario.goal.tobytes(), *(p.tobytes() for p in scenario.obstacles),
            repr((noise, view.params.dynamics, view.params.task, view.params.goal_tolerance)).encode(),
        ])  # fmt: skip
        if key not in self._cache:
            reach = view.params.task.kind == "reach"
            tolerance = view.params.goal_tolerance if reach else None  # a stand-in goal serves a reach only
            self._cache[key] = build_roadmap(scenario, view.params.dynamics, noise, self.settings, tolerance)
        return self._cache[key]

    def reason(self, row: int) -> str:
        """Why the row has no plan (``""`` if it has one)."""
        plan = self.plans[row] if row < len(self.plans) else None
        return "" if plan is None else plan.reason

    def start(self, view: EnvView, row: int) -> None:
        """A plan for the row's new episode, from its scenario's start."""
        while len(self.plans) < view.batch:
            self.plans.append(None)
            self._leg.append((0, 0))
            self._elapsed.append(0)
        try:
            roadmap = self.roadmap(view, row)
        except ValueError as error:
            self.plans[row] = RoadmapPlan.empty(str(error))
        else:
            self.plans[row] = self._plan(view, roadmap, roadmap.scenario.start)
        self._leg[row] = (0, 0)
        self._elapsed[row] = 0

    def _plan(self, view: EnvView, roadmap: Roadmap, x: FloatArray, elapsed: int = 0) -> RoadmapPlan:
        """A plan from ``x`` that arrives in time: the task's episode limit less the steps already
        taken and the hold (:data:`actuator_env.step.params.TASK_SPECS`)."""
        params = view.params
        noise = self.noise or params.noise
        budget = TASK_SPECS[params.task.kind].max_episode_steps - params.hold_steps - elapsed
        return plan_roadmap(roadmap, x, params.dynamics, noise, self.settings, self._rng, budget=max(budget, 1))

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The scheduled field of the row's current leg (all off without a plan)."""
        plan = self.plans[row]
        if plan is None or not plan:
            return np.zeros(view.params.num_actuators)
        leg, steps = self._leg[row]
        if leg < len(plan.nodes) - 1 and steps >= plan.steps[leg]:
            leg, steps = leg + 1, 0
            if self.closed_loop:  # re-plan from where the element is
                position = np.asarray(view.positions[row])
                replanned = self._plan(view, self.roadmap(view, row), position, self._elapsed[row])
                if replanned:
                    plan = self.plans[row] = replanned
                    leg = 0
        self._leg[row] = (leg, steps + 1)
        self._elapsed[row] += 1
        return np.asarray(plan.fields[leg])
