"""The controller's state: a phase of the plan, carrying the triangle path it serves."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from baselines.pcs.fields import CHAIN_HANDOVER, Waypoint
from baselines.pcs.settings import StepKind

FloatArray = NDArray[np.float64]
PhaseKind = Literal["cage", "push", "convey", "final", "flyby", "hold"]


@dataclass
class Phase:
    """What the controller is doing, on which path, and since when.

    The path is the phase's own: a search that re-routes returns a new phase with the new path, so
    ``index`` always points into the path it was made for.
    """

    kind: PhaseKind
    path: tuple[int, ...]  # triangles from the current one to the approach triangle
    index: int  # position in the path of the triangle caged in / pushed towards
    amplitudes: FloatArray  # (n,) held for the whole phase
    steps: int = 0
    limit: int = 0  # steps after which the phase re-plans (0: PCSSettings.max_phase_steps)
    replans: bool = True  # False: the phase never times out (the final squeeze with hold feedback)
    waypoint: int = 0  # the final or convey phase's place in its chain of squeezes
    chain: tuple[Waypoint, ...] = ()  # a convey or final phase's squeezes
    last_depth: float = 0.0  # capture depth of the target at the previous push step
    switch_depth: float = np.inf  # a push hands over to the cage at this capture depth [units]
    corridor: frozenset[int] = frozenset()  # triangles a push may cross (from its noise-free simulation)
    label: StepKind = "push"  # a push phase's step kind: the paper's "push", a "search_push" or a "pair_push"
    noted: set[str] = field(default_factory=set)  # the controller events already counted for this phase

    def fork(self) -> Phase:
        """A copy to go on from independently: its counters and its set of noted events its own (the
        arrays and tuples it holds are never changed in place, so they are shared)."""
        return dataclasses.replace(self, noted=set(self.noted))

    @property
    def triangle(self) -> int:
        """The triangle the phase acts towards: ``path[index]``."""
        return self.path[self.index]

    @property
    def last(self) -> bool:
        """Whether the phase's triangle is the path's last (the approach triangle)."""
        return self.index == len(self.path) - 1

    def advance(self, x: FloatArray) -> bool:
        """Move on along the chain past every waypoint within ``CHAIN_HANDOVER`` of ``x``; whether the
        phase is now on the chain's last squeeze."""
        last = len(self.chain) - 1
        while self.waypoint < last and np.linalg.norm(x - self.chain[self.waypoint].point) <= CHAIN_HANDOVER:
            self.waypoint += 1
        return self.waypoint == last
