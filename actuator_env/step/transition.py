"""The batched transition that every ActuatorNet environment runs, and the B-row state it advances.

:func:`transition` is the pure step: ``(params, scenario batch, state, actions, noise)`` -> the next
:class:`~actuator_env.physics.kernel.State` (positions, observation, reward terms, terminated,
truncated, success, collision / exit / actuator-hit flags), computed by one call of the compiled
kernel. :class:`Rows` holds B episodes' arrays between steps and builds the info arrays; the single
environment is ``Rows`` with B = 1, the vector environments B = N. No environment computes a reward,
a termination, a success or an info entry of its own.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from actuator_env.errors import ActionError, ScenarioError
from actuator_env.physics import kernel
from actuator_env.physics.field import nearest_distance
from actuator_env.physics.holdability import holdability
from actuator_env.scenarios.path_distance import PathDistance
from actuator_env.scenarios.scenario import Scenario
from actuator_env.step.batch import ScenarioBatch

# Re-exported: these lived here before step/builds.py and step/noise_streams.py split by concern.
from actuator_env.step.builds import COMPILE_NOTICE as COMPILE_NOTICE
from actuator_env.step.builds import PARALLEL_MIN_BATCH as PARALLEL_MIN_BATCH
from actuator_env.step.builds import PROBE_EVERY as PROBE_EVERY
from actuator_env.step.builds import TIMING_MEMORY as TIMING_MEMORY
from actuator_env.step.builds import AdaptiveBuild as AdaptiveBuild
from actuator_env.step.builds import _FastCall as _FastCall
from actuator_env.step.builds import cached_on_disk as cached_on_disk
from actuator_env.step.builds import notice_compile as notice_compile
from actuator_env.step.builds import threaded_pays
from actuator_env.step.noise_streams import KEY_BOUND as KEY_BOUND
from actuator_env.step.noise_streams import NoiseStreams as NoiseStreams
from actuator_env.step.noise_streams import draw_key as draw_key
from actuator_env.step.params import EnvParams
from actuator_env.step.rewards import TERM_NAMES

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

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
    rules: kernel.Rules,
    dynamics: kernel.Dynamics,
    scenarios: ScenarioBatch,
    state: kernel.State,
    actions: FloatArray,
    noise: kernel.NoiseStream,
    active: BoolArray,
    out: kernel.State,
) -> kernel.State:
    """One step of the ``active`` rows from ``state`` into ``out`` (the other rows copied, no events).

    Args:
        rules: The step rules, :meth:`~actuator_env.step.params.EnvParams.rules`.
        dynamics: The integrator's constants, :meth:`~actuator_env.physics.dynamics.DynamicsParams.kernel`.
        scenarios: The rows' layouts, obstacles and goals.
        state: The rows before the step.
        actions: ``(B, n)`` float64, finite (clipped to [-1, 1] inside).
        noise: Each row's noise stream (its counter advanced for the active rows).
        active: ``(B,)`` rows that step.
        out: Written with the rows after the step.
    """
    step = kernel.transition_parallel if threaded_pays(active.shape[0]) else kernel.transition_serial
    step(dynamics, rules, scenarios.layouts(), state, actions, noise, active, out)
    return out


def empty_state(batch: int, num_actuators: int, observation_size: int) -> kernel.State:
    """Zeroed arrays of a :class:`~actuator_env.physics.kernel.State` of ``batch`` rows."""
    return kernel.State(
        positions=np.zeros((batch, 2)),
        distance=np.zeros(batch),
        waypoints=np.zeros((batch, 2)),
        held=np.zeros(batch, dtype=np.int64),
        elapsed=np.zeros(batch, dtype=np.int64),
        observations=np.zeros((batch, observation_size), dtype=np.float32),
        amplitudes=np.zeros((batch, num_actuators)),
        terms=np.zeros((batch, kernel.TERM_COUNT)),
        rewards=np.zeros(batch),
        flags=np.zeros((batch, kernel.FLAG_COUNT), dtype=np.bool_),
        evaluations=np.zeros(batch, dtype=np.int64),
    )


class Rows:
    """B episodes as arrays: their scenarios, element state, last observations and noise.

    Args:
        params: Shared by all rows.
        batch: ``B``.

    Episodes are truncated inside the transition at ``params.max_episode_steps``.
    """

    def __init__(self, params: EnvParams, batch: int) -> None:
        self.params = params
        self.batch = batch
        self.rules = params.rules()
        self.dynamics = params.dynamics.kernel()
        n, size = params.num_actuators, params.layout.size
        self.arrays = ScenarioBatch.empty(batch, params.layout)
        self.scenarios: list[Scenario | None] = [None] * batch
        self.noise = NoiseStreams(params.noise, params.dynamics.dt, batch, params.noise_range)
        self.state = empty_state(batch, n, size)
        self._spare = empty_state(batch, n, size)
        self._all = np.ones(batch, dtype=bool)
        serial = _FastCall(kernel.transition_serial)
        self._step: Callable[..., None] = (
            AdaptiveBuild(serial, _FastCall(kernel.transition_parallel)) if threaded_pays(batch) else serial
        )
        self._begin = _FastCall(kernel.begin_rows)
        self._prepared: dict[int, tuple[Scenario, PathDistance, FloatArray | None]] = {}

    # --- the current state, by name ---------------------------------------------------------------
    @property
    def positions(self) -> FloatArray:
        """``(B, 2)`` element positions [units] (the live array)."""
        return np.asarray(self.state.positions)

    @property
    def observations(self) -> NDArray[np.float32]:
        """``(B, *layout.shape)`` the last observations (a view of the live array)."""
        return np.asarray(self.state.observations).reshape((self.batch, *self.params.layout.shape))

    @property
    def amplitudes(self) -> FloatArray:
        """``(B, n)`` amplitudes of the last step (zeros after a reset; the live array)."""
        return np.asarray(self.state.amplitudes)

    @property
    def elapsed(self) -> IntArray:
        """``(B,)`` steps taken in each row's episode (the live array)."""
        return np.asarray(self.state.elapsed)

    @property
    def held(self) -> IntArray:
        """``(B,)`` consecutive step ends within the goal tolerance (the live array)."""
        return np.asarray(self.state.held)

    # --- scenarios ------------------------------------------------------------------------------
    def prepare(self, scenario: Scenario) -> PathDistance:
        """Check that ``scenario`` fits these parameters; its shortest-path structure (cached).

        Raises:
            ScenarioError: it does not fit the observation layout, the start or the goal lies within
                an actuator's radius (its rim included), or the goal cannot be reached from the start.
        """
        return self._prepare(scenario)[0]

    def _prepare(self, scenario: Scenario) -> tuple[PathDistance, FloatArray | None]:
        """:meth:`prepare`'s path structure and, for the ``"set-squeeze"`` observation, the goal's
        squeeze amplitudes ``(n,)`` (zeros where it cannot be held); cached per scenario."""
        cached = self._prepared.get(id(scenario))
        if cached is not None and cached[0] is scenario:
            return cached[1], cached[2]
        self.params.layout.check(scenario)
        radius = self.params.dynamics.actuator_radius
        for name in ("start", "goal"):
            point = getattr(scenario, name)
            # An actuator's disk is closed, as obstacles are: an element on its rim has hit it.
            if float(nearest_distance(point[None], scenario.actuators)[0]) <= radius:
                raise ScenarioError(
                    f"scenario {scenario.name!r}: {name} {point.tolist()} lies within "
                    f"dynamics.actuator_radius={radius} of an actuator (on the rim included)"
                )
        path = PathDistance(scenario)
        if not math.isfinite(float(path(scenario.start)[0])):
            raise ScenarioError(f"scenario {scenario.name!r}: the goal cannot be reached from the start")
        squeeze = None
        if self.params.layout.kind == "set-squeeze":
            squeeze = holdability(scenario.goal, scenario.actuators, self.params.dynamics.strength).amplitudes
        if len(self._prepared) >= PREPARED_CACHE:
            self._prepared.clear()
        self._prepared[id(scenario)] = (scenario, path, squeeze)
        return path, squeeze

    def start(
        self,
        rows: Sequence[int] | IntArray,
        scenarios: Sequence[Scenario],
        generators: Sequence[np.random.Generator | None] | None = None,
    ) -> None:
        """Begin a new episode in each of ``rows`` with the matching scenario (its start position) and
        a noise stream keyed from the matching generator (drawn after the scenario; ``None``: a zero
        key, for a state set up before any reset)."""
        index = np.ascontiguousarray(rows, dtype=np.int64)  # the one array type _FastCall was typed for
        listed = index.tolist()
        for row, scenario in zip(listed, scenarios, strict=True):
            if scenario is not self.scenarios[row]:
                path, squeeze = self._prepare(scenario)
                self.arrays.set_row(row, scenario, path, self.params.layout, squeeze)
                self.scenarios[row] = scenario
        self.noise.seed(listed, generators if generators is not None else [None] * len(listed))
        starts = np.array([scenario.start for scenario in scenarios], dtype=np.float64).reshape(len(listed), 2)
        self._begin(self.dynamics, self.rules, self.arrays.layouts(), self.state, index, starts)

    def scenario(self, row: int) -> Scenario:
        """The current scenario of ``row``."""
        scenario = self.scenarios[row]
        if scenario is None:
            raise ScenarioError("no episode has started in this row yet: call reset() first")
        return scenario

    # --- stepping -------------------------------------------------------------------------------
    def step(
        self,
        actions: FloatArray,
        active: BoolArray | None = None,
        name: str = "actions",
    ) -> kernel.State:
        """Advance the ``active`` rows (all when ``None``) by one step with ``actions (B, n)``.

        ``actions`` must be C-contiguous float64 of shape ``(B, n)`` (see
        :func:`actuator_env.step.actions.validate_actions`). Returns the new state, valid until the next
        step (the two state buffers are swapped, never reallocated).

        ``name`` is what the error calls the array (a single env says ``"action"`` and indexes ``(n,)``).

        Raises:
            ActionError: a NaN or infinite action component of an active row (the state is unchanged).
        """
        moving = self._all if active is None else active
        out = self._spare
        self._step(
            self.dynamics, self.rules, self.arrays.layouts(), self.state, actions, self.noise.stream, moving, out
        )
        invalid = out.flags[:, kernel.INVALID]
        if invalid[0] if self.batch == 1 else invalid.any():
            row, column = (int(i) for i in np.argwhere(~np.isfinite(actions) & moving[:, None])[0])
            where = [row, column] if name == "actions" else [column]  # a single env's action is (n,)
            raise ActionError(f"{name}{where} must be finite, got {float(actions[row, column])}")
        self._spare, self.state = self.state, out
        return out

    def info(self) -> dict[str, Any]:
        """The info arrays ``(B,)`` of the last step (after a reset: no events yet).

        ``is_success``, ``distance`` [units] (shortest path to the goal), ``held_time`` [time] (time
        spent within the tolerance so far, at step ends), ``reward_terms`` (a dict of arrays, keys
        :data:`~actuator_env.step.rewards.TERM_NAMES`), ``collision``, ``hit_actuator``, ``exited``,
        ``field_evaluations``, ``integration_truncated``, ``action_clipped``, ``amplitudes (B, n)``.
        """
        state = self.state
        # One copy of the flags and one of the terms, their columns handed out as views: the state
        # buffers are reused by the next step, the copies are not.
        flags = state.flags.copy()
        terms = state.terms.copy()
        info: dict[str, Any] = {
            "is_success": flags[:, kernel.SUCCESS],
            "distance": state.distance.copy(),
            "held_time": state.held * self.params.dynamics.dt,
            "reward_terms": {name: terms[:, j] for j, name in enumerate(TERM_NAMES)},
        }
        for key, column in FLAG_INFO:
            info[key] = flags[:, column]
        info["field_evaluations"] = state.evaluations.copy()
        info["action_clipped"] = flags[:, kernel.CLIPPED]
        info["amplitudes"] = state.amplitudes.copy()
        return info

    def row_info(self, row: int) -> dict[str, Any]:
        """:meth:`info` of one row as Python scalars (``amplitudes`` an array ``(n,)``), built directly.

        The single environment's info at every step: written out key by key, because a generic
        conversion of :meth:`info` costs more than the step's physics.
        """
        state = self.state
        flags = state.flags[row].tolist()
        return {
            "is_success": flags[kernel.SUCCESS],
            "distance": state.distance.item(row),
            "held_time": state.held.item(row) * self.params.dynamics.dt,
            "reward_terms": dict(zip(TERM_NAMES, state.terms[row].tolist(), strict=True)),
            "collision": flags[kernel.COLLIDED],
            "hit_actuator": flags[kernel.HIT_ACTUATOR],
            "exited": flags[kernel.EXITED],
            "integration_truncated": flags[kernel.INTEGRATION_TRUNCATED],
            "field_evaluations": state.evaluations.item(row),
            "action_clipped": flags[kernel.CLIPPED],
            "amplitudes": state.amplitudes[row].copy(),
        }
