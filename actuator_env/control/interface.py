"""The policy boundary: what a policy may read of an environment, for one env or a batch.

A policy acts on B rows at once (B = 1 for a single environment). It receives the observation and an
:class:`EnvView` — the environment's parameters, each row's scenario and shortest-path structure, the
element's position and whether the row's episode has just begun — openly, through
``env.unwrapped.policy_view()``, never through private attributes. Learned policies read the
observation; scripted ones (PCS, the greedy pusher) read the view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

# Re-exported: the look-ahead simulators lived here before control/simulate.py split them off.
from actuator_env.control.simulate import FOLLOW_MODES as FOLLOW_MODES
from actuator_env.control.simulate import FollowMode as FollowMode
from actuator_env.control.simulate import RepeatedLayout as RepeatedLayout
from actuator_env.control.simulate import follow_layout as follow_layout
from actuator_env.control.simulate import simulate_layouts as simulate_layouts
from actuator_env.physics.dynamics import StepResult
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.actions import to_actions
from actuator_env.step.params import EnvParams

if TYPE_CHECKING:
    from actuator_env.step.transition import Rows

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class EnvView:
    """B rows of an environment as a policy may see them.

    Attributes:
        params: The environment's parameters (dynamics, task, amplitude mode, ...).
        scenarios: Each row's current scenario (B).
        paths: Each row's obstacle-aware shortest-path structure to its goal (B).
        positions: ``(B, 2)`` element positions [units].
        episode_starts: ``(B,)`` True where no step has been taken in the row's episode yet.
        held_time: ``(B,)`` time [time] the element has stayed within the goal tolerance so far.
        active: ``(B,)`` rows that need an action (a batch rollout leaves finished rows out: policies
            may return anything there and need not compute it).
    """

    params: EnvParams
    scenarios: tuple[Scenario, ...]
    paths: tuple[PathDistance, ...]
    positions: FloatArray
    episode_starts: BoolArray
    held_time: FloatArray
    active: BoolArray

    @classmethod
    def of_rows(cls, rows: Rows) -> EnvView:
        """The view of an environment's :class:`~actuator_env.step.transition.Rows`."""
        scenarios = tuple(rows.scenario(i) for i in range(rows.batch))
        return cls(
            params=rows.params,
            scenarios=scenarios,
            paths=tuple(rows.prepare(s) for s in scenarios),
            positions=rows.positions.copy(),
            episode_starts=rows.elapsed == 0,
            held_time=rows.held.astype(np.float64) * rows.params.dynamics.dt,
            active=np.ones(rows.batch, dtype=bool),
        )

    @property
    def batch(self) -> int:
        """``B``."""
        return len(self.scenarios)

    def simulate(
        self, rows: Sequence[int] | NDArray[np.int64], amplitudes: FloatArray, positions: FloatArray | None = None
    ) -> StepResult:
        """One noise-free step of candidate fields: candidate ``c`` holds ``amplitudes[c]`` ``(C, n)``
        in row ``rows[c]``'s layout, from ``positions[c]`` ``(C, 2)`` (default: that row's element
        position). The environment's own integrator, without its noise
        (:func:`~actuator_env.control.simulate.simulate_layouts`)."""
        index = np.asarray(rows, dtype=np.int64)
        start = self.positions[index] if positions is None else positions
        return simulate_layouts([self.scenarios[r] for r in index], start, amplitudes, self.params.dynamics)


@runtime_checkable
class Policy(Protocol):
    """Anything that maps an observation batch and an :class:`EnvView` to actions ``(B, n)``."""

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)`` in the action space for the B rows of ``view``."""
        ...


class ScriptedPolicy:
    """Base of policies that compute amplitudes from the :class:`EnvView`, row by row.

    Subclasses implement :meth:`amplitudes` (and :meth:`start` when they keep per-episode state).
    ``predict`` gives the SB3 interface for a single environment passed at construction.

    Args:
        env: Optional environment for :meth:`predict` (its ``unwrapped.policy_view()`` is read).
    """

    def __init__(self, env: Any = None) -> None:
        self.env = env

    def start(self, view: EnvView, row: int) -> None:
        """A new episode begins in ``row`` (called before its first :meth:`amplitudes`)."""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """The amplitudes ``(n,)`` for ``row``."""
        raise NotImplementedError

    def reason(self, row: int) -> str:
        """Why the policy has no plan for ``row``'s current episode (``""``: it has one, or plans none)."""
        return ""

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: :meth:`amplitudes` of every active row (zeros elsewhere), as actions of the
        env's amplitude mode."""
        amplitudes = np.zeros((view.batch, view.params.num_actuators))
        for row in np.flatnonzero(view.active):
            if view.episode_starts[row]:
                self.start(view, int(row))
            amplitudes[row] = self.amplitudes(view, int(row))
        return to_actions(amplitudes, view.params.amplitude_mode)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """``(action, state)`` like an SB3 model's ``predict``, for the environment given at construction."""
        if self.env is None:
            raise TypeError(f"{type(self).__name__}.predict needs the environment: pass env= at construction")
        view = self.env.unwrapped.policy_view()
        actions = self.act(observation, view)
        batched = np.asarray(observation["achieved_goal"] if isinstance(observation, dict) else observation).ndim == 2
        return (actions if batched else actions[0]), state
