"""``MPCPolicy``: sampling model-predictive control on the policy boundary, around a base policy."""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from actuator_env.control.interface import EnvView, Policy, ScriptedPolicy
from actuator_env.control.lookahead import FAILED, NOISE_COLUMNS, OPEN, SUCCESS, Lookahead, LookaheadResult
from actuator_env.physics.holdability import holdability
from actuator_env.step.actions import amplitudes_of, to_actions
from baselines.mpc.settings import MPCSettings

FloatArray = NDArray[np.float64]


@dataclass
class _Row:
    """One row's planner state for its current episode."""

    lookahead: Lookahead
    rng: np.random.Generator
    anchor: FloatArray | None  # (n,) the continuation field: the goal's stiffest squeeze (hold), or None
    hull: FloatArray  # (m, 3) the actuators' convex hull: unit outward normal and offset of each facet
    plan: FloatArray | None = None  # (H, n) amplitudes of the last solution
    since: int = 0  # steps of ``plan`` applied
    decisions: int = 0  # look-aheads taken this episode
    deviations: int = 0  # decisions that applied another field than the base's
    idle: int = 0  # steps in a row, this one included, that the base applied no field


def score(
    result: LookaheadResult, hold_steps: int, tolerance: float, goal: FloatArray, settings: MPCSettings
) -> FloatArray:
    """The task's own score of each rollout ``(C, K)``, in [0, 1]: a success 1 less
    ``settings.earliness`` per horizon of steps it took, a failure (collision, hit, exit) 0, a rollout
    still open at the horizon ``settings.open_weight`` times its progress — in the hold task the run
    within the tolerance at the end (with a distance term below one step's worth), in the reach task
    ``tolerance / (tolerance + distance)``."""
    horizon = max(int(result.steps.max()), 1)
    distance = np.hypot(result.positions[..., 0] - goal[0], result.positions[..., 1] - goal[1])
    closeness = tolerance / (tolerance + distance)
    run = (np.minimum(result.held, hold_steps) + closeness) / (hold_steps + 1)
    progress = run if hold_steps > 1 else closeness
    values = settings.open_weight * progress
    values = np.where(result.outcome == SUCCESS, 1.0 - settings.earliness * result.steps / horizon, values)
    return np.where(result.outcome == FAILED, 0.0, values)


def choose(scores: FloatArray, confidence: float) -> int:
    """The candidate (row of ``scores`` ``(C, K)``) whose paired advantage over candidate 0 (the base)
    has the largest lower confidence bound (mean less ``confidence`` standard errors), 0 unless that
    bound is positive: over many candidates the best mean alone is biased upward (the winner's curse),
    so the base is left only for a difference the draws support."""
    difference = scores - scores[0]
    draws = scores.shape[1]
    bound = difference.mean(axis=1) - confidence * difference.std(axis=1, ddof=1) / math.sqrt(draws)
    best = int(np.argmax(bound))
    return best if bound[best] > 0.0 else 0


def _depth(hull: FloatArray, points: FloatArray) -> FloatArray:
    """How deep inside the convex hull ``hull`` ``(m, 3)`` (unit outward normals and offsets) each of
    ``points`` ``(..., 2)`` lies [units]: the distance to the nearest facet's line, negative outside."""
    return np.asarray(-np.max(points @ hull[:, :2].T + hull[:, 2], axis=-1), dtype=np.float64)


def _pushes(field: FloatArray, levels: FloatArray) -> FloatArray:
    """``field`` ``(n,)`` with one actuator set to each of ``levels``: ``(n L, n)``, actuator by actuator."""
    n = field.shape[0]
    pushes = np.repeat(field[None], n * levels.size, axis=0)
    pushes[np.arange(n * levels.size), np.repeat(np.arange(n), levels.size)] = np.tile(levels, n)
    return pushes


class MPCPolicy(ScriptedPolicy):
    """Sampling-based model-predictive control on the env's own transition, around a base policy.

    Every step the base policy (PCS by default) is asked for its field, so its own state follows the
    episode; then one of two look-aheads, each rolling candidate fields out from the element's
    position by :class:`~actuator_env.control.lookahead.Lookahead` (the environments' integrator and
    the task's rule) under noise draws from the planner's own generator with the environment's noise
    law (never the environment's stream: the episode's future noise is not observable):

    - **At the goal** (within ``engage_radius``, and in the base's final phase): candidate sequences
      over the task's horizon, each ending in the continuation field (the hold task's stiffest
      squeeze of the goal, a feedback law by itself; the base's field in the reach task) — the
      base's field, the last solution shifted one step, the continuation alone, the continuation
      with one actuator set to each of ``push_levels``, perturbations in log amplitude, random
      fields — under common draws, scored by the task's own criterion (:func:`score`); the first
      field of the chosen one (:func:`choose`, or MPPI's weighted average) is applied.
    - **On the way**, the shield (in the hold task; in the reach task too with ``shield_reach``): the
      base's field held for ``shield_horizon`` steps; where it fails under some draws (collision,
      actuator hit, exit), the strongest scaled copy that fails less.
    - **Where the base refuses the episode** (``take_refused``; PCS without a plan keeps every
      actuator off): the goal phase at every step, wherever the element is.

    Where no candidate is better, the base's field is applied unchanged (with every candidate but the
    base removed, the policy is the base policy: tested).

    Args:
        env: Optional environment for SB3-style :meth:`predict`.
        base: Any policy on the boundary (``act(observation, view)``: a scripted policy, a learned
            agent's :class:`~training.agents.policies.ModelPolicy`, ...) whose field is the first candidate
            and the continuation (default: PCS with this project's extensions). A base with
            ``final_phase(row)`` (PCS) is planned for at the goal only in its final phase.
        settings: Planner tuning.
    """

    def __init__(self, env: Any = None, base: Policy | None = None, settings: MPCSettings | None = None) -> None:
        super().__init__(env)
        if base is None:
            from baselines.pcs import PCSPolicy  # PCS imports much; only the default base needs it

            base = PCSPolicy()
        self.base = base
        self.settings = settings or MPCSettings()
        self._rows: list[_Row | None] = []
        # (B,) the rows whose last action a look-ahead chose instead of the base's (imitation weighs them).
        self.deviated: NDArray[np.bool_] = np.zeros(0, dtype=bool)

    def reason(self, row: int = 0) -> str:
        """The base policy's refusal for the row (``""`` if it has a plan or plans none, or where
        ``take_refused`` has the planner guide the element instead)."""
        return "" if self.settings.take_refused else self._refusal(row)

    def _refusal(self, row: int) -> str:
        """The base policy's refusal for the row (``""`` if it has a plan or plans none)."""
        reason = getattr(self.base, "reason", None)
        return str(reason(row)) if reason is not None else ""

    def statistics(self, row: int = 0) -> tuple[int, int]:
        """``(decisions, deviations)`` of the row's current episode: look-aheads taken and those that
        applied another field than the base's."""
        state = self._rows[row] if row < len(self._rows) else None
        return (0, 0) if state is None else (state.decisions, state.deviations)

    def start(self, view: EnvView, row: int) -> None:
        """A look-ahead of the row's scenario and a generator keyed by it (the base starts its own
        episode in its ``act``)."""
        while len(self._rows) < view.batch:
            self._rows.append(None)
        scenario = view.scenarios[row]
        params = view.params
        key = zlib.crc32(b"".join([scenario.actuators.tobytes(), scenario.start.tobytes(), scenario.goal.tobytes()]))
        self._rows[row] = _Row(
            lookahead=Lookahead(scenario, params.dynamics, params.goal_tolerance, params.hold_steps),
            rng=np.random.default_rng([self.settings.seed, key]),
            anchor=self._anchor(view, row),
            hull=np.asarray(ConvexHull(scenario.actuators).equations, dtype=np.float64),
        )

    @staticmethod
    def _anchor(view: EnvView, row: int) -> FloatArray | None:
        """The hold task's continuation: the goal's stiffest squeeze over all actuators (the
        holdability LP), a feedback law by itself; ``None`` in the reach task or at a goal that is
        not holdable (the base's field continues instead)."""
        params = view.params
        scenario = view.scenarios[row]
        if params.hold_steps <= 1:
            return None
        hold = holdability(scenario.goal, scenario.actuators, params.dynamics.strength)
        return hold.amplitudes if hold.holdable else None

    def act(self, observation: Any, view: EnvView) -> NDArray[np.float32]:
        """Actions ``(B, n)``: the base's, each active row's replaced where a look-ahead chose another
        field (the base's own actions are returned unchanged elsewhere)."""
        actions = np.array(self.base.act(observation, view), dtype=np.float32)
        mode = view.params.amplitude_mode
        self.deviated = np.zeros(view.batch, dtype=bool)
        for row in np.flatnonzero(view.active):
            if view.episode_starts[row] or row >= len(self._rows) or self._rows[row] is None:
                self.start(view, int(row))
            base = amplitudes_of(actions[row], mode)
            chosen = self._refine(view, int(row), base)
            if chosen is not None:
                actions[row] = to_actions(chosen, mode)
                self.deviated[row] = True
        return actions

    def amplitudes(self, view: EnvView, row: int) -> FloatArray:
        """Not used: the planner acts on the whole batch around its base's actions (:meth:`act`)."""
        raise TypeError("MPCPolicy acts through act(observation, view): its base needs the observation")

    def _refine(self, view: EnvView, row: int, base: FloatArray) -> FloatArray | None:
        """The field for the row where a look-ahead chose one other than the base's ``base`` ``(n,)``
        (the goal phase's, or the shield's); ``None`` to keep the base's action."""
        state = self._rows[row]
        assert state is not None
        position = view.positions[row]
        goal = view.scenarios[row].goal
        staged = getattr(self.base, "final_phase", None)
        in_final = staged is None or bool(staged(row))  # a base without phases: any step may aim at the goal
        distance = math.hypot(position[0] - goal[0], position[1] - goal[1])
        away = distance > self.settings.engage_radius or (self.settings.final_only and not in_final)
        state.idle = 0 if base.any() else state.idle + 1
        idle = distance <= self.settings.idle_radius and state.idle > self.settings.idle_after
        if away and not idle and not (self.settings.take_refused and self._refusal(row)):
            state.plan = None
            shield = self.settings.shield_draws and (self.settings.shield_reach or view.params.hold_steps > 1)
            return self._shield(view, row, state, base, hull=not in_final) if shield else None
        if state.plan is not None and state.since < min(self.settings.replan_every, state.plan.shape[0]):
            state.since += 1
            return np.asarray(state.plan[state.since - 1], dtype=np.float64)
        return self._decide(view, row, state, base)

    def _shield(self, view: EnvView, row: int, state: _Row, base: FloatArray, hull: bool) -> FloatArray | None:
        """On the way: the base's field unless, held for ``shield_horizon`` steps, it fails (collides,
        hits, exits; with ``shield_hull`` and ``hull``, also: ends outside the actuators' hull less
        ``hull_margin``, the element being inside it now) under some of ``shield_draws`` noise draws;
        then the first of its scaled copies (strongest first) that fails least often, the base kept
        where none fails less."""
        settings = self.settings
        horizon = settings.shield_horizon
        mode = view.params.amplitude_mode
        fields = np.concatenate([base[None], np.asarray(settings.shield_scales)[:, None] * base[None]])
        if settings.shield_pushes:
            fields = np.concatenate([fields, _pushes(base, np.asarray(settings.push_levels))])
        fields = amplitudes_of(to_actions(fields, mode), mode)
        sequences = np.repeat(fields[:, None, :], horizon, axis=1)
        normals = state.rng.standard_normal((settings.shield_draws, horizon, NOISE_COLUMNS))
        held = round(view.held_time[row] / view.params.dynamics.dt)
        result = state.lookahead.rollout(view.positions[row], held, sequences, normals, view.params.noise)
        failed = result.outcome == FAILED
        if settings.shield_hull and hull and _depth(state.hull, view.positions[row][None])[0] >= 0.0:
            failed |= (result.outcome == OPEN) & (_depth(state.hull, result.positions) < settings.hull_margin)
        failures = failed.sum(axis=1)
        if failures[0] == 0:
            return None
        state.decisions += 1
        best = int(np.argmin(failures))  # the first (strongest) among the least failing
        if failures[best] >= failures[0]:
            return None
        state.deviations += 1
        return np.asarray(fields[best], dtype=np.float64)

    def candidates(self, view: EnvView, state: _Row, base: FloatArray) -> FloatArray:
        """Candidate sequences ``(C, H, n)`` [amplitudes] of one decision, as the environment will apply
        them (rounded through its action encoding). Each ends in the continuation field (the hold
        task's goal squeeze, else the base's field), held: the base's field for ``first_steps`` then
        the continuation; the last solution shifted; the continuation held from now; perturbations of
        the base's field for ``first_steps`` then the continuation, and of the continuation held;
        random fields for ``first_steps`` then the continuation."""
        settings = self.settings
        horizon = settings.horizon(view.params.hold_steps > 1)
        first = min(settings.first_steps, horizon)
        n = base.shape[0]
        rest = base if state.anchor is None else state.anchor
        tail = np.broadcast_to(rest, (horizon, n))

        def lead(fields: FloatArray) -> FloatArray:  # (k, n) fields for `first` steps, then the tail
            sequences = np.repeat(tail[None], fields.shape[0], axis=0)
            sequences[:, :first] = fields[:, None, :]
            return sequences

        shifted = tail.copy()
        if state.plan is not None:
            left = state.plan[state.since :][:horizon]
            shifted[: left.shape[0]] = left
        perturb = state.rng.standard_normal((2, settings.perturbations, n)) * settings.sigma
        around_base = amplitudes_of(np.clip(to_actions(base, "log") + perturb[0], -1.0, 1.0), "log")
        around_rest = amplitudes_of(np.clip(to_actions(rest, "log") + perturb[1], -1.0, 1.0), "log")
        random = amplitudes_of(state.rng.uniform(-1.0, 1.0, (settings.random, n)), "log")
        pushes = _pushes(rest, np.asarray(settings.push_levels))
        sequences = np.concatenate([
            lead(base[None]), shifted[None], tail[None], lead(around_base),
            np.repeat(around_rest[:, None, :], horizon, axis=1), lead(random), lead(pushes),
        ])  # fmt: skip
        mode = view.params.amplitude_mode
        return amplitudes_of(to_actions(sequences, mode), mode)

    def _decide(self, view: EnvView, row: int, state: _Row, base: FloatArray) -> FloatArray:
        settings = self.settings
        sequences = self.candidates(view, state, base)
        normals = state.rng.standard_normal((settings.draws, sequences.shape[1], NOISE_COLUMNS))
        held = round(view.held_time[row] / view.params.dynamics.dt)
        result = state.lookahead.rollout(view.positions[row], held, sequences, normals, view.params.noise)
        scores = score(result, view.params.hold_steps, view.params.goal_tolerance, view.scenarios[row].goal, settings)
        state.decisions += 1
        if settings.temperature > 0.0:
            mean = scores.mean(axis=1)
            weights = np.exp((mean - mean.max()) / settings.temperature)
            weights /= weights.sum()
            first = to_actions(sequences[:, 0], "log").astype(np.float64)
            chosen = int(np.argmax(mean))
            plan = sequences[chosen].copy()
            plan[0] = amplitudes_of(weights @ first, "log")
        else:
            chosen = choose(scores, settings.confidence)
            plan = sequences[chosen]
        state.deviations += int(not np.array_equal(plan[0], sequences[0, 0]))
        state.plan = plan
        state.since = 1
        return np.asarray(plan[0], dtype=np.float64)
