"""Simple reference policies on the policy boundary (:mod:`actuator_env.control.interface`).

- :class:`RandomPolicy`: uniform random actions.
- :class:`AllOffPolicy`: every actuator off (the element only drifts with the noise).
- :class:`GreedyPusher`: each step, the single actuator at full amplitude whose noise-free step most
  reduces the obstacle-aware shortest-path distance to the goal (all off if none does); with
  ``levels``, the best of each actuator at each of several amplitudes (``"greedy-levels"`` in the
  comparison: fine steps near the goal, so it can also hold).
- :class:`GreedySqueeze`: the fine-level greedy pusher until the element is within a capture radius
  of the goal, then the goal's stiffest squeeze (:func:`~actuator_env.physics.holdability.holdability`)
  held (``"greedy-squeeze"``). Its action is a function of the position, the layout and the goal: a
  teacher a memoryless student can imitate, which holds where diffusion defeats fine pushes.
- :class:`SqueezeEndgame`: any policy, with :class:`GreedySqueeze`'s squeeze within its capture radius.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.control.interface import EnvView, ScriptedPolicy
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.actions import amplitude_floor, to_actions
from baselines.amplitudes import CORRECTION_FRACTION, corrections

FloatArray = NDArray[np.float64]


class RandomPolicy(ScriptedPolicy):
    """Uniform random amplitudes over the amplitude range, seeded."""

    def __init__(self, env: Any = None, seed: int = 0) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(seed)

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Uniform amplitudes in [0, 1] (repulsive, log) or [-1, 1] (mixed)."""
        low = amplitude_floor(view.params.amplitude_mode)
        return self._rng.uniform(low, 1.0, size=view.params.num_actuators)


class AllOffPolicy(ScriptedPolicy):
    """All amplitudes zero."""

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Zeros ``(n,)``."""
        return np.zeros(view.params.num_actuators)


# Amplitudes of the "greedy-levels" pusher: geometric, so that near the goal a step can be a
# fraction of a unit while far away the full push is still there.
FINE_LEVELS = (1.0, 0.3, 0.1, 0.03, 0.01)


class GreedyPusher(ScriptedPolicy):
    """One actuator at a time, chosen by a one-step noise-free look-ahead of the path distance.

    For a batch, every active row's ``n * len(levels)`` candidate pushes are simulated in one
    integration call.

    Args:
        env: Optional environment for ``predict``.
        levels: Amplitudes tried for every actuator (default: only 1, the full push).
    """

    def __init__(self, env: Any = None, levels: tuple[float, ...] = (1.0,)) -> None:
        super().__init__(env)
        if not levels or any(not 0.0 < level <= 1.0 for level in levels):
            raise ValueError(f"levels must be amplitudes in (0, 1], got {levels!r}")
        self.levels = np.asarray(levels, dtype=np.float64)

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: each active row's best single actuator at amplitude 1 (or all off)."""
        rows = np.flatnonzero(view.active)
        n = view.params.num_actuators
        # Candidate c of a row: actuator c % n alone at levels[c // n].
        candidates = (self.levels[:, None, None] * np.eye(n)[None]).reshape(-1, n)
        m = candidates.shape[0]
        amplitudes = np.zeros((view.batch, n))
        if rows.size:
            result = view.simulate(np.repeat(rows, m), np.tile(candidates, (rows.size, 1)))
            failed = (result.collided | result.exited | result.hit_actuator).reshape(rows.size, m)
            ends_at = result.positions.reshape(rows.size, m, 2)
            for k, r in enumerate(rows):
                path = view.paths[r]
                distance = np.where(failed[k], np.inf, path(ends_at[k]))
                best = int(np.argmin(distance))
                if distance[best] < path(view.positions[r][None])[0]:
                    amplitudes[r] = candidates[best]
        return to_actions(amplitudes, view.params.amplitude_mode)


# Distance from the goal [units] within which GreedySqueeze holds the goal's squeeze instead of
# pushing: in goal tolerances (the default tolerance is 1 unit). Chosen on the dev split.
CAPTURE_TOLERANCES = 2.0


class GreedySqueeze(ScriptedPolicy):
    """The greedy pusher over ``levels`` far from the goal; within ``capture`` goal tolerances of it,
    the goal's stiffest squeeze (the amplitudes that maximize the smallest Hessian eigenvalue of a
    minimum at the goal), where the goal has one (else the pusher everywhere), with PCS's hold
    feedback: beyond ``CORRECTION_FRACTION`` of the tolerance, the one-actuator correction whose
    noise-free step ends nearest the goal.

    PCS reaches its squeeze through cages along a plan; this policy has no plan and no memory, so a
    student network can imitate it from the state alone (``training.imitate --teacher greedy-squeeze``).

    Args:
        env: Optional environment for ``predict``.
        levels: The pusher's amplitudes (default: ``FINE_LEVELS``, as ``"greedy-levels"``).
        capture: Capture radius in goal tolerances.
    """

    def __init__(
        self, env: Any = None, levels: tuple[float, ...] = FINE_LEVELS, capture: float = CAPTURE_TOLERANCES
    ) -> None:
        super().__init__(env)
        if not capture > 0.0:
            raise ValueError(f"capture must be > 0 goal tolerances, got {capture!r}")
        self.pusher = GreedyPusher(levels=levels)
        self.capture = capture
        self._squeezes: dict[int, tuple[Scenario, FloatArray | None]] = {}

    def squeeze(self, scenario: Scenario, strength: float) -> FloatArray | None:
        """``(n,)`` the stiffest squeeze holding ``scenario``'s goal, or ``None`` (cached per scenario)."""
        cached = self._squeezes.get(id(scenario))
        if cached is not None and cached[0] is scenario:
            return cached[1]
        held = holdability(scenario.goal, scenario.actuators, strength)
        amplitudes = held.amplitudes if held.holdable else None
        if len(self._squeezes) >= SQUEEZE_CACHE:
            self._squeezes.clear()
        self._squeezes[id(scenario)] = (scenario, amplitudes)
        return amplitudes

    def captured(self, view: EnvView) -> dict[int, FloatArray]:
        """``{row: squeeze (n,)}`` of the active rows within the capture radius of a holdable goal."""
        radius = self.capture * view.params.goal_tolerance
        strength = view.params.dynamics.strength
        squeezes: dict[int, FloatArray] = {}
        for r in np.flatnonzero(view.active):
            scenario = view.scenarios[r]
            if float(np.linalg.norm(view.positions[r] - scenario.goal)) <= radius:
                amplitudes = self.squeeze(scenario, strength)
                if amplitudes is not None:
                    squeezes[int(r)] = amplitudes
        return squeezes

    def hold(self, view: EnvView, squeezes: dict[int, FloatArray], actions: NDArray[np.float32]) -> None:
        """Write the rows of ``squeezes`` (:meth:`captured`) into ``actions``: each squeeze, corrected."""
        if squeezes:
            rows = list(squeezes)
            held = np.stack([self.corrected(view, r, squeezes[r]) for r in rows])
            actions[rows] = to_actions(held, view.params.amplitude_mode)

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: in active rows within the capture radius the squeeze, corrected beyond
        ``CORRECTION_FRACTION`` of the tolerance; elsewhere the pusher's."""
        squeezes = self.captured(view)
        pushing = view.active.copy()
        pushing[list(squeezes)] = False
        actions = self.pusher.act(observation, replace(view, active=pushing))
        self.hold(view, squeezes, actions)
        return actions

    def corrected(self, view: EnvView, row: int, squeeze: FloatArray) -> FloatArray:
        """``squeeze``, or beyond ``CORRECTION_FRACTION`` of the tolerance from the goal its
        one-actuator correction (:func:`~baselines.amplitudes.corrections`) whose noise-free step ends
        nearest the goal."""
        goal = view.scenarios[row].goal
        if float(np.linalg.norm(view.positions[row] - goal)) <= CORRECTION_FRACTION * view.params.goal_tolerance:
            return squeeze
        candidates = corrections(squeeze)
        result = view.simulate(np.full(candidates.shape[0], row), candidates)
        failed = result.collided | result.exited | result.hit_actuator
        distance = np.where(failed, np.inf, np.linalg.norm(result.positions - goal, axis=1))
        return np.asarray(candidates[int(np.argmin(distance))])


class SqueezeEndgame:
    """``policy``'s actions, replaced within ``endgame``'s capture radius of a holdable goal by
    ``endgame``'s (the squeeze and its corrections): a learned approach with a scripted hold, to tell
    where a learned hold fails (``python -m training.diagnostics.endgame_probe``) and to label states for imitation.

    Args:
        policy: Any policy on the policy boundary (``act(observation, view)``).
        endgame: The squeeze and its capture radius (default ``GreedySqueeze()``).
    """

    def __init__(self, policy: Any, endgame: GreedySqueeze | None = None) -> None:
        self.policy = policy
        self.endgame = endgame or GreedySqueeze()

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``."""
        actions = np.asarray(self.policy.act(observation, view), dtype=np.float32)
        self.endgame.hold(view, self.endgame.captured(view), actions)
        return actions


SQUEEZE_CACHE = 4096  # scenarios whose squeeze GreedySqueeze keeps (a comparison worker sees ~700)
