"""The planner's map of one scenario: triangles, their incenters, capture regions and paths.

Everything here is geometry the controller looks up, computed once per scenario (capture maps on
first use); the one thing that changes during an episode is the set of banned moves, pushes between
adjacent triangles that failed even noise-free and are never planned again.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics.dynamics import DynamicsParams
from actuator_env.physics.geometry import cross2
from actuator_env.scenarios.scenario import Scenario
from baselines.amplitudes import cage_amplitudes
from baselines.capture import CaptureMap
from baselines.pcs.settings import PCSSettings
from baselines.triangulation import Triangulation

FloatArray = NDArray[np.float64]
MARGIN_FRACTION = 0.25  # of a thin triangle's inradius: the capture depth a push must reach there


def inradius(corners: FloatArray) -> float:
    """Radius [units] of the circle inscribed in the triangle ``corners`` ``(3, 2)``."""
    sides = np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)
    area = 0.5 * abs(float(cross2(corners[1] - corners[0], corners[2] - corners[0])))
    return 2.0 * area / float(sides.sum())


class Workspace:
    """The triangulated workspace of ``scenario`` as the controller sees it.

    Attributes:
        triangulation: Delaunay triangles of the actuators, with the blocked ones.
        incenters: ``(T, 2)`` the triangles' incenters (the cages' minima).
        inradii: ``(T,)`` [units].
        landing_margins: ``(T,)`` capture depth [units] a push must reach in each triangle:
            ``capture_margin``, or less in a thin one (``MARGIN_FRACTION`` of its inradius; never
            below one grid cell).
        banned: Moves ``(from, to)`` between adjacent triangles that paths avoid.
    """

    def __init__(self, scenario: Scenario, dynamics: DynamicsParams, settings: PCSSettings) -> None:
        self.scenario = scenario
        self.dynamics = dynamics
        self.settings = settings
        self.triangulation = Triangulation.of(scenario)
        self.incenters = self.triangulation.incenters
        self.inradii = [inradius(corners) for corners in self.triangulation.corners]
        spacing, margin = settings.capture_spacing, settings.capture_margin
        self.landing_margins = [max(spacing, min(margin, MARGIN_FRACTION * r)) for r in self.inradii]
        self.banned: frozenset[tuple[int, int]] = frozenset()
        self._maps: dict[int, CaptureMap] = {}

    def fork(self) -> Workspace:
        """A workspace in this one's state (its banned moves) that shares its geometry and its capture
        maps, the maps computed by either from then on included: both are functions of the scenario,
        the dynamics and the settings alone, never changed once made. Only the banned moves are the
        fork's own (an episode's state)."""
        twin = object.__new__(Workspace)
        twin.__dict__.update(self.__dict__)  # banned is a frozenset: ban() replaces it, in the twin alone
        return twin

    def ban(self, move: tuple[int, int]) -> None:
        """Never plan the push ``move = (from, to)`` again."""
        self.banned = self.banned | {move}

    def path(self, triangle: int, target: int) -> list[int] | None:
        """Triangle path from ``triangle`` to ``target``, avoiding banned moves (``None``: none)."""
        return self.triangulation.path(triangle, target, self.settings.path_cost, self.banned)

    def find(self, x: FloatArray) -> int:
        """The triangle holding the point ``x`` ``(2,)`` (-1 outside the triangulation)."""
        return int(self.triangulation.find(x[None])[0])

    def nearest(self, x: FloatArray) -> list[int]:
        """The ``push_candidates`` actuators nearest ``x``, nearest first."""
        distances = np.linalg.norm(self.scenario.actuators - x, axis=1)
        return [int(a) for a in np.argsort(distances, kind="stable")[: self.settings.push_candidates]]

    def cage_field(self, triangle: int) -> FloatArray:
        """Amplitudes ``(n,)`` holding the incenter of ``triangle``."""
        amplitudes = np.zeros(self.scenario.num_actuators)
        simplex = self.triangulation.simplices[triangle]
        amplitudes[simplex] = cage_amplitudes(self.triangulation.corners[triangle], self.incenters[triangle])
        return amplitudes

    def push_field(self, actuator: int, position: FloatArray, scale: float = 1.0) -> FloatArray:
        """Amplitudes ``(n,)`` of a single-actuator push, held for the whole push.

        With ``push_cap`` (extension): a lone actuator moves the element radially with
        ``r^4 = r0^4 + 8 k a t``, so the amplitude that moves it ``push_step`` in the first ``dt`` is
        closed-form (capped at 1); later steps, farther away, move it less, so a push never jumps
        over a capture region. Without it the full push (``scale`` 1) is the paper's: amplitude 1.
        ``scale`` < 1 shrinks that first displacement to ``scale * push_step`` (the searched and
        flyby pushes' smaller steps, which are theirs with or without the cap).
        """
        amplitudes = np.zeros(self.scenario.num_actuators)
        if scale >= 1.0 and not self.settings.push_cap:
            amplitudes[actuator] = 1.0
            return amplitudes
        r0 = float(np.linalg.norm(position - self.triangulation.actuators[actuator]))
        step = scale * self.settings.push_step
        amplitude = ((r0 + step) ** 4 - r0**4) / (8.0 * self.dynamics.strength * self.dynamics.dt)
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
        return max(self.settings.min_cage_tolerance, self.settings.cage_tolerance * self.inradii[triangle])
