"""The batched transition that every ActuatorNet environment runs, and the B-row state it advances.

:func:`transition` is the pure step: ``(params, scenario batch, state, amplitudes, noise)`` ->
:class:`~actuator_env.physics.kernel.Outputs` (new state, observation, reward terms, terminated,
truncated, success, collision / exit / actuator-hit flags), computed by one call of the compiled
kernel. :class:`Rows` holds B episodes' arrays between steps and builds the info arrays; the single
environment is ``Rows`` with B = 1, the vector environments B = N. No environment computes a reward,
a termination, a success or an info entry of its own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.errors import ScenarioError
from actuator_env.params import EnvParams
from actuator_env.physics import kernel
from actuator_env.physics.dynamics import NoiseParams
from actuator_env.physics.field import nearest_distance
from actuator_env.physics.path_distance import PathDistance
from actuator_env.rewards import TERM_NAMES
from actuator_env.scenarios.batch import ScenarioBatch
from actuator_env.scenarios.scenario import Scenario

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

# Steps of noise drawn from a row's generator at once. Blocks keep the number of generator calls per
# step small for large batches; an episode's first step starts a fresh block, so a seeded reset
# always gives the same episode.
NOISE_BLOCK = 64
# From this many rows on, the threaded build of the transition runs (measured in
# benchmarks/run.py: below it, starting the threads costs more than they save).
PARALLEL_MIN_BATCH = 128
# Scenarios whose checked, prepared form is kept (a fixed scenario is prepared once).
PREPARED_CACHE = 64

assert len(TERM_NAMES) == kernel.TERM_COUNT, "rewards.TERM_NAMES and the kernel's term columns disagree"

# info keys of the step flags, by kernel column.
FLAG_INFO = (
    ("collision", kernel.COLLIDED),
    ("hit_actuator", kernel.HIT_ACTUATOR),
    ("exited", kernel.EXITED),
    ("integration_truncated", kernel.INTEGRATION_TRUNCATED),
)


def transition(
    params: EnvParams,
    rules: kernel.Rules,
    scenarios: ScenarioBatch,
    state: kernel.State,
    amplitudes: FloatArray,
    noise: kernel.Noise,
    active: BoolArray,
    out: kernel.Outputs,
) -> kernel.Outputs:
    """One step of the ``active`` rows, written into ``out`` (inactive rows are left as they are).

    Args:
        params: The environment's parameters (dynamics and the layout of the observation).
        rules: ``params.rules(...)``, computed once by the caller.
        scenarios: The rows' layouts, obstacles and goals.
        state: Positions, path distances, hold counters and step counts before the step.
        amplitudes: ``(B, n)`` held over the step.
        noise: This step's heading ``(B,)`` and drift ``(B, 2)``.
        active: ``(B,)`` rows that step.
        out: Buffers for the results, holding the state's values in inactive rows.
    """
    step = kernel.transition_parallel if active.shape[0] >= PARALLEL_MIN_BATCH else kernel.transition_serial
    step(params.dynamics.kernel(), rules, scenarios.layouts(), state, amplitudes, noise, active, out)
    return out


class NoiseBuffer:
    """Per-row blocks of noise drawn from each row's own generator, :data:`NOISE_BLOCK` steps at a time.

    Args:
        noise: The noise levels.
        dt: Step length [time] (the drift's variance depends on it).
        batch: Number of rows ``B``.
    """

    def __init__(self, noise: NoiseParams, dt: float, batch: int) -> None:
        self.noise = noise
        self.dt = dt
        self._heading = np.zeros((batch, NOISE_BLOCK))
        self._drift = np.zeros((batch, NOISE_BLOCK, 2))
        self._cursor = np.full(batch, NOISE_BLOCK, dtype=np.int64)
        self._rows = np.arange(batch)

    def discard(self, row: int) -> None:
        """Drop ``row``'s unused noise (at a reset), so its next step draws a fresh block."""
        self._cursor[row] = NOISE_BLOCK

    def take(self, generators: Sequence[np.random.Generator], active: BoolArray) -> kernel.Noise:
        """This step's heading ``(B,)`` and drift ``(B, 2)``; the values of inactive rows are unspecified.

        Args:
            generators: Row ``i`` draws from ``generators[i]`` when its block is used up.
            active: ``(B,)`` rows that step (only they use up noise).
        """
        if self.noise.is_deterministic:
            return kernel.Noise(self._heading[:, 0], self._drift[:, 0])  # zeros: nothing is ever drawn
        refill = active & (self._cursor >= NOISE_BLOCK)
        if refill.any():
            for row in refill.nonzero()[0]:
                self._heading[row], self._drift[row] = self.noise.sample(generators[int(row)], NOISE_BLOCK, self.dt)
                self._cursor[row] = 0
        cursor = np.minimum(self._cursor, NOISE_BLOCK - 1)
        self._cursor += active
        return kernel.Noise(self._heading[self._rows, cursor], self._drift[self._rows, cursor])


class Rows:
    """B episodes as arrays: their scenarios, element state, last observations and noise.

    Args:
        params: Shared by all rows.
        batch: ``B``.
        max_episode_steps: Truncation inside the transition (``None``: none; the single environment
            leaves it to Gymnasium's ``TimeLimit``).
    """

    def __init__(self, params: EnvParams, batch: int, max_episode_steps: int | None = None) -> None:
        self.params = params
        self.batch = batch
        self.rules = params.rules(max_episode_steps)
        n, size = params.num_actuators, params.layout.size
        self.arrays = ScenarioBatch.empty(batch, params.layout)
        self.scenarios: list[Scenario | None] = [None] * batch
        self.noise = NoiseBuffer(params.noise, params.dynamics.dt, batch)
        self.positions = np.zeros((batch, 2))
        self.distance = np.zeros(batch)
        self.held = np.zeros(batch, dtype=np.int64)
        self.elapsed = np.zeros(batch, dtype=np.int64)
        self.waypoints = np.zeros((batch, 2))
        self.amplitudes = np.zeros((batch, n))
        self.observations = np.zeros((batch, size), dtype=np.float32)
        self._prepared: dict[int, tuple[Scenario, PathDistance]] = {}

    # --- scenarios ------------------------------------------------------------------------------
    def prepare(self, scenario: Scenario) -> PathDistance:
        """Check that ``scenario`` fits these parameters; its shortest-path structure (cached).

        Raises:
            ScenarioError: it does not fit the observation layout, the start is inside an actuator's
                radius, or the goal cannot be reached from the start.
        """
        cached = self._prepared.get(id(scenario))
        if cached is not None and cached[0] is scenario:
            return cached[1]
        self.params.layout.check(scenario)
        radius = self.params.dynamics.actuator_radius
        if float(nearest_distance(scenario.start[None], scenario.actuators)[0]) < radius:
            raise ScenarioError(
                f"scenario {scenario.name!r}: start {scenario.start.tolist()} lies within "
                f"dynamics.actuator_radius={radius} of an actuator"
            )
        path = PathDistance(scenario)
        if not math.isfinite(float(path(scenario.start)[0])):
            raise ScenarioError(f"scenario {scenario.name!r}: the goal cannot be reached from the start")
        if len(self._prepared) >= PREPARED_CACHE:
            self._prepared.clear()
        self._prepared[id(scenario)] = (scenario, path)
        return path

    def start(self, rows: Sequence[int] | IntArray, scenarios: Sequence[Scenario]) -> None:
        """Begin a new episode in each of ``rows`` with the matching scenario (its start position)."""
        index = np.asarray(rows, dtype=np.int64)
        for row, scenario in zip(index, scenarios, strict=True):
            if scenario is not self.scenarios[row]:
                self.arrays.set_row(int(row), scenario, self.prepare(scenario), self.params.layout)
                self.scenarios[row] = scenario
            self.noise.discard(int(row))
            self.positions[row] = scenario.start
        self.amplitudes[index] = 0.0
        self.held[index] = 0
        self.elapsed[index] = 0
        fresh = np.zeros(self.batch, dtype=bool)
        fresh[index] = True
        distance, waypoint = self.arrays.path_to_goal(self.positions, fresh)
        self.distance[index], self.waypoints[index] = distance[index], waypoint[index]
        self.arrays.observe_rows(self.params.layout, self.positions, self.waypoints, index, self.observations)

    def scenario(self, row: int) -> Scenario:
        """The current scenario of ``row``."""
        scenario = self.scenarios[row]
        if scenario is None:
            raise ScenarioError("no episode has started in this row yet: call reset() first")
        return scenario

    # --- stepping -------------------------------------------------------------------------------
    def step(
        self, amplitudes: FloatArray, generators: Sequence[np.random.Generator], active: BoolArray
    ) -> kernel.Outputs:
        """Advance the ``active`` rows by one step with ``amplitudes (B, n)``; the step's outputs."""
        out = kernel.Outputs(
            positions=self.positions.copy(),
            distance=self.distance.copy(),
            waypoints=self.waypoints.copy(),
            held=self.held.copy(),
            elapsed=self.elapsed.copy(),
            observations=self.observations.copy(),
            terms=np.zeros((self.batch, kernel.TERM_COUNT)),
            rewards=np.zeros(self.batch),
            flags=np.zeros((self.batch, kernel.FLAG_COUNT), dtype=np.bool_),
            evaluations=np.zeros(self.batch, dtype=np.int64),
        )
        noise = self.noise.take(generators, active)
        state = kernel.State(self.positions, self.distance, self.held, self.elapsed)
        transition(self.params, self.rules, self.arrays, state, amplitudes, noise, active, out)
        self.positions, self.distance, self.waypoints = out.positions, out.distance, out.waypoints
        self.held, self.elapsed, self.observations = out.held, out.elapsed, out.observations
        self.amplitudes = np.where(active[:, None], amplitudes, self.amplitudes)
        return out

    def info(self, out: kernel.Outputs | None, clipped: BoolArray) -> dict[str, Any]:
        """The info arrays ``(B,)`` of a step (``out``) or of a reset (``None``: no events yet).

        ``is_success``, ``distance`` [units] (shortest path to the goal), ``held_time`` [time] (time
        spent within the tolerance so far, at step ends), ``reward_terms`` (a dict of arrays, keys
        :data:`~actuator_env.rewards.TERM_NAMES`), ``collision``, ``hit_actuator``, ``exited``,
        ``field_evaluations``, ``integration_truncated``, ``action_clipped``, ``amplitudes (B, n)``.
        """
        b = self.batch
        false = np.zeros(b, dtype=bool)
        info: dict[str, Any] = {
            "is_success": false.copy() if out is None else out.flags[:, kernel.SUCCESS].copy(),
            "distance": self.distance.copy(),
            "held_time": self.held.astype(np.float64) * self.params.dynamics.dt,
            "reward_terms": {
                name: np.zeros(b) if out is None else out.terms[:, j].copy() for j, name in enumerate(TERM_NAMES)
            },
        }
        for key, column in FLAG_INFO:
            info[key] = false.copy() if out is None else out.flags[:, column].copy()
        info["field_evaluations"] = np.zeros(b, dtype=np.int64) if out is None else out.evaluations.copy()
        info["action_clipped"] = np.asarray(clipped, dtype=bool).copy()
        info["amplitudes"] = self.amplitudes.copy()
        return info


def row_info(info: dict[str, Any], row: int) -> dict[str, Any]:
    """One row of :meth:`Rows.info` as Python scalars (``amplitudes`` stays an array ``(n,)``)."""
    single: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            single[key] = {name: float(column[row]) for name, column in value.items()}
        elif value.ndim > 1:
            single[key] = value[row].copy()
        else:
            single[key] = value[row].item()
    return single
