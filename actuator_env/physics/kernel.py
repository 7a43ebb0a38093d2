"""Compiled physics kernel: the whole step of ActuatorNet, compiled by numba, in one file.

One file on purpose: numba's disk cache is keyed by the file of each compiled function alone, so a
function calling into another file keeps a stale compiled copy when that file changes. It reads as a
map instead: one block of constants, the argument bundles, then banner-commented sections in the
order of a step, each helper beside its user and each ``*_batch`` function (the typed wrappers' entry
points, :mod:`actuator_env.physics.dynamics`, ``field``, ``geometry``) beside the row it loops over.

- **Constants**: the field's values (:data:`POTENTIAL` ... :data:`NEAREST_SQ`), the columns of
  ``State.flags`` and ``State.terms``, the amplitude maps, Philox's words, the integrator's step-size
  control, the set observation's width and decades, the look-ahead's modes and outcome codes.
- **Arguments**: :class:`Dynamics`, :class:`Rules`, :class:`Layouts`, :class:`State`,
  :class:`NoiseStream`, :class:`Noise`, NamedTuples numba passes as typed tuples.
- **1. Amplitudes**: :func:`amplitude_of` maps a clipped action to an amplitude.
- **2. Noise**: :func:`philox4x32` and :func:`standard_normals` draw each row's noise from its own
  counter-based stream (Philox4x32-10), inside the step.
- **3. Field**: :func:`field_at` evaluates the field of a layout at one point (potential, gradient,
  Hessian, stiffness bound, nearest actuator); :func:`gradient_at` the gradient alone.
- **4. Geometry**: :func:`first_hit` intersects a segment with obstacle edges, ``_exit_fraction``
  with the bounds, :func:`disk_entry` with the actuator disks.
- **5. Integrator**: :func:`integrate_row` integrates one element over one environment step with an
  embedded Bogacki-Shampine 3(2) pair under error control (paper Eq. 3), every substep's chord tested
  against obstacle edges, actuator disks and the bounds.
- **6. Path distance**: :func:`dense_dijkstra` gives the nodes' distances to the goal (once per
  scenario), :func:`path_row` a point's obstacle-aware shortest-path distance and first node.
- **7. Observation encoders**: :func:`encode_row` (the vector), :func:`encode_set_row`,
  :func:`encode_blind_row`, and :func:`observe_row`, which picks the one the rules ask for.
- **8. The transition**: :func:`begin_rows` begins episodes; :func:`transition_row` is one row's step
  (:func:`shaping` its potential-based terms); :func:`transition_serial` / :func:`transition_parallel`
  are **the** step of ActuatorNet for ``B`` rows: integration, path distance, the task's success rule,
  reward terms, termination, time limit and observation. The single env is a batch of one, the
  vector envs a batch of N; nothing outside this function decides a reward, a termination or a
  success.
- **9. Planners' look-ahead**: :func:`follow_batch` (noise-free chains of held fields, PCS's search)
  and :func:`lookahead_batch` (noisy rollouts of candidate sequences), both stepped by the
  integrator of section 5, as an environment step.

Compilation is cached on disk (``cache=True``), so only the first import on a machine pays for it.
Arrays are float64 and C-ordered per row; batched inputs carry the batch axis first: points
``(B, 2)``, actuators ``(B, n, 2)``, amplitudes ``(B, n)``, edges ``(B, E, 2)`` with a mask ``(B, E)``.
Division by zero follows IEEE (``error_model="numpy"``): at an actuator the field is infinite, as the
model says, and the integrator rejects a substep whose stages meet such a point.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple, TypeVar, cast

import numba
import numpy as np

F = TypeVar("F", bound=Callable[..., Any])

# numba is untyped: this keeps the decorated functions' signatures visible to mypy.
jit = cast(Callable[[F], F], numba.njit(cache=True, error_model="numpy", nogil=True))

# ==================================================================================================
# Constants: every module-level constant of the kernel (indices and columns first, then by section)
# ==================================================================================================

# Indices of the values returned by field_at, and their count.
POTENTIAL, GRAD_X, GRAD_Y, HESS_XX, HESS_XY, HESS_YY, STIFFNESS, NEAREST_SQ = range(8)
FIELD_VALUES = 8
# Columns of State.flags.
SUCCESS, TERMINATED, TRUNCATED, COLLIDED, HIT_ACTUATOR, EXITED, INTEGRATION_TRUNCATED, CLIPPED, INVALID = range(9)
FLAG_COUNT = 9
# Columns of the integrator's event flags (a prefix-free subset, in this order).
EVENT_COLLIDED, EVENT_HIT, EVENT_EXITED, EVENT_TRUNCATED = range(4)
# Columns of State.terms: the reward terms, in the order of actuator_env.step.rewards.TERM_NAMES.
T_PROGRESS, T_PROXIMITY, T_DWELL, T_SUCCESS, T_COLLISION, T_EXIT, T_ENERGY = range(7)
TERM_COUNT = 7

# How an action in [-1, 1] becomes an amplitude (actuator_env.step.actions.AMPLITUDE_MODES, in order).
REPULSIVE_MAP = 0  # (action + 1) / 2 in [0, 1], the paper's
MIXED_MAP = 1  # the action itself, in [-1, 1] (negative: attractive)
LOG_MAP = 2  # (10^(D (action + 1) / 2) - 1) / (10^D - 1) in [0, 1]: exactly 0 at -1, 1 at 1

# Philox4x32-10 (Salmon, Moraes, Dror and Shaw 2011, "Parallel random numbers: as easy as 1, 2, 3"):
# multipliers and Weyl key increments of the reference implementation, Random123.
PHILOX_M0 = 0xD2511F53
PHILOX_M1 = 0xCD9E8D57
PHILOX_W0 = 0x9E3779B9
PHILOX_W1 = 0xBB67AE85
PHILOX_ROUNDS = 10
WORD = 0xFFFFFFFF  # 32-bit mask
TWO_PI = 2.0 * math.pi
DOUBLE_53 = 1.0 / 9007199254740992.0  # 2**-53: two 32-bit words -> a double in [0, 1)

# Bogacki-Shampine 3(2) step-size control: safety factor and the bounds of one step-size change.
BS_SAFETY = 0.9
BS_GROW = 5.0
BS_SHRINK = 0.2
REJECT_SHRINK = 0.25  # step-size factor after a substep whose stages met a singular point
INITIAL_STEP_SAFETY = 2.0  # measured: fewer evaluations than 1 or 4 at the same accuracy
TINY = 1e-300  # keeps the first step-size guess finite in a field-free region

# Columns of the set observation, declared in actuator_env.step.observation.SET_COLUMNS (which
# checks its length against this width). Row 0 is the element's, rows 1..n one per actuator.
SET_FEATURES = 10
# Logarithmic columns, so that a tenth of a unit near the goal is as visible as ten units far away:
# log10 of the waypoint distance [units] / 2 (0.01 to 100 units span [-1, 1]) and log10 of an
# actuator's step length at amplitude 1 [units] / 3 (0.001 to 1000 units).
LOG_DISTANCE_DECADES = 2.0
LOG_STEP_DECADES = 3.0

# How far follow_batch runs its chains (actuator_env.control.simulate.FOLLOW_MODES, in order).
FOLLOW_ALL = 0  # every chain to its end
FOLLOW_FIRST = 1  # chains in order until one arrives; the later ones are not run (0)
FOLLOW_SOONEST = 2  # a chain only as long as it could still arrive sooner than every earlier one

# What a look-ahead rollout ended with (lookahead_batch's outcome codes).
LOOKAHEAD_OPEN = 0  # neither success nor failure within the horizon
LOOKAHEAD_SUCCESS = 1  # the task's success rule met
LOOKAHEAD_FAILED = 2  # a collision, an actuator hit or an exit


# ==================================================================================================
# The arguments: bundles numba passes as typed tuples
# ==================================================================================================
class Dynamics(NamedTuple):
    """Constants of the integrator (see :class:`actuator_env.physics.dynamics.DynamicsParams`)."""

    duration: float  # time integrated per call [time]
    strength: float  # k [units^4/time]
    max_displacement: float  # largest chord of one substep [units]
    tolerance: float  # local error allowed per substep [units]
    chord_tolerance: float  # largest distance between a substep's path and its chord [units]
    actuator_radius: float  # [units]
    max_speed: float  # speed cap [units/time] (inf: none)
    max_substeps: int  # attempted substeps per call before giving up
    backoff: float  # a collided element stops this far before the wall [units]


class Rules(NamedTuple):
    """The step rules: task, termination, time limit, reward weights and observation switches."""

    goal_tolerance: float  # [units]
    hold_steps: int  # consecutive step ends within the tolerance that make a success (1: reach)
    terminate_on_collision: bool
    max_episode_steps: int  # truncation after this many steps (0: none)
    observe_goal: bool  # the observation holds the goal and the waypoint
    observe_set: bool  # the per-actuator rows of ObservationLayout(kind="set") instead of the vector
    observe_squeeze: bool  # kind "set-squeeze": an actuator row's last column is its squeeze amplitude
    observe_blind: bool  # ObservationLayout(kind="blind"): the static block and the elapsed steps only
    blind_elapsed_steps: float  # elapsed steps at which the blind observation's clock entry reaches 1
    amplitude_map: int  # REPULSIVE_MAP, MIXED_MAP or LOG_MAP (actuator_env.step.actions' modes)
    log_decades: float  # D of LOG_MAP
    dt: float  # [time], for the energy term
    weights: Any  # (TERM_COUNT,) float64: each term's weight, by its column T_PROGRESS ... T_ENERGY
    discount: float  # the learner's gamma, for which the shaping terms are potential-based


class Layouts(NamedTuple):
    """B scenarios as padded arrays (see :class:`actuator_env.step.batch.ScenarioBatch`)."""

    actuators: Any  # (B, n, 2) [units]
    bounds: Any  # (B, 4) xmin, ymin, xmax, ymax
    goals: Any  # (B, 2) [units]
    edge_start: Any  # (B, E, 2)
    edge_end: Any  # (B, E, 2)
    edge_mask: Any  # (B, E) False for padding
    nodes: Any  # (B, V, 2) visibility-graph nodes
    node_to_goal: Any  # (B, V) [units], inf for padding
    static: Any  # (B, S) the obstacle block of the observation
    squeeze: Any  # (B, n) each actuator's amplitude in the goal's stiffest squeeze (observation "set-squeeze")


class State(NamedTuple):
    """B rows before or after a step: what a row carries to the next step, and what the step did.

    The environments keep two of these and swap them: a step reads one and writes the other, so no
    array is allocated per step.
    """

    positions: Any  # (B, 2) [units]
    distance: Any  # (B,) shortest-path distance to the goal [units]
    waypoints: Any  # (B, 2) first waypoint of that path [units]
    held: Any  # (B,) int64 consecutive step ends within the goal tolerance
    elapsed: Any  # (B,) int64 steps taken in the episode
    observations: Any  # (B, D) float32
    amplitudes: Any  # (B, n) held over the last step
    terms: Any  # (B, TERM_COUNT) reward terms of the last step
    rewards: Any  # (B,) their sum
    flags: Any  # (B, FLAG_COUNT) bool, columns SUCCESS ... INVALID
    evaluations: Any  # (B,) int64 field evaluations of the last step


class NoiseStream(NamedTuple):
    """Each row's noise as a counter-based stream: step ``t`` of an episode draws its heading and drift
    from ``philox4x32(counter=(t, j, 0, 0), key=key[b])``, so nothing is drawn ahead and a row's noise
    depends on its key and step alone (not on the batch, the threads or the other rows)."""

    key: Any  # (B, 2) uint64, each < 2**32: the row's Philox key, drawn from its np_random at a reset
    counter: Any  # (B,) int64 steps of the episode so far; the transition advances it for active rows
    scale: Any  # (B, 2) float64: each row's heading std [rad] and drift std sqrt(diffusion / dt) [units/time]


class Noise(NamedTuple):
    """The noise of one step for every row (the integrator's own input)."""

    heading: Any  # (B,) [rad]
    drift: Any  # (B, 2) [units/time]


# ==================================================================================================
# 1. Amplitudes: an action in [-1, 1] becomes an amplitude
# ==================================================================================================
@jit
def amplitude_of(action: float, amplitude_map: int, log_decades: float) -> float:
    """The amplitude of a clipped ``action`` under ``amplitude_map``."""
    if amplitude_map == REPULSIVE_MAP:
        return (action + 1.0) / 2.0
    if amplitude_map == MIXED_MAP:
        return action
    amplitude: float = (10.0 ** (log_decades * (action + 1.0) / 2.0) - 1.0) / (10.0**log_decades - 1.0)
    return amplitude


# ==================================================================================================
# 2. Noise: each row's counter-based stream (Philox4x32-10) and its standard normals
# ==================================================================================================
@jit
def philox4x32(c0: int, c1: int, c2: int, c3: int, k0: int, k1: int) -> Any:
    """Philox4x32-10 of the counter ``(c0, c1, c2, c3)`` under the key ``(k0, k1)``: four 32-bit words.

    All arguments are integers below 2**32; the words come back as uint64 (each below 2**32).
    """
    mask = np.uint64(WORD)
    m0, m1 = np.uint64(PHILOX_M0), np.uint64(PHILOX_M1)
    w0, w1 = np.uint64(PHILOX_W0), np.uint64(PHILOX_W1)
    shift = np.uint64(32)
    x0, x1, x2, x3 = np.uint64(c0), np.uint64(c1), np.uint64(c2), np.uint64(c3)
    y0, y1 = np.uint64(k0), np.uint64(k1)
    for _ in range(PHILOX_ROUNDS):
        p0 = m0 * x0
        p1 = m1 * x2
        x0, x1, x2, x3 = (p1 >> shift) ^ x1 ^ y0, p1 & mask, (p0 >> shift) ^ x3 ^ y1, p0 & mask
        y0 = (y0 + w0) & mask
        y1 = (y1 + w1) & mask
    return x0, x1, x2, x3


@jit
def _unit(high: Any, low: Any) -> float:
    """A double in [0, 1) from two 32-bit words (their top 27 and 26 bits: 53 bits)."""
    return float((high >> np.uint64(5)) * np.uint64(67108864) + (low >> np.uint64(6))) * DOUBLE_53


@jit
def standard_normals(k0: int, k1: int, step: int) -> Any:
    """Three independent standard normal draws for ``step`` of the stream keyed ``(k0, k1)``.

    Two Philox blocks (counters ``(step, 0, 0, 0)`` and ``(step, 1, 0, 0)``) give four 53-bit
    uniforms; Box-Muller turns each pair into two normals (the fourth normal is not used). The
    stream's period is 2**32 steps per key.
    """
    a0, a1, a2, a3 = philox4x32(step, 0, 0, 0, k0, k1)
    b0, b1, b2, b3 = philox4x32(step, 1, 0, 0, k0, k1)
    u1 = 1.0 - _unit(a0, a1)  # in (0, 1]: the logarithm stays finite
    u2 = _unit(a2, a3)
    u3 = 1.0 - _unit(b0, b1)
    u4 = _unit(b2, b3)
    r = math.sqrt(-2.0 * math.log(u1))
    z0 = r * math.cos(TWO_PI * u2)
    z1 = r * math.sin(TWO_PI * u2)
    z2 = math.sqrt(-2.0 * math.log(u3)) * math.cos(TWO_PI * u4)
    return z0, z1, z2


# ==================================================================================================
# 3. Field: potential, gradient, Hessian and stiffness bound of a layout at a point
# ==================================================================================================
@jit
def field_at(x: float, y: float, actuators: Any, amplitudes: Any, strength: float) -> Any:
    """The field of one layout at ``(x, y)``: a tuple indexed by :data:`POTENTIAL` ... :data:`NEAREST_SQ`.

    ``U = k sum a_i / d_i^2``; ``grad U = -2k sum a_i (x - x_i) / d_i^4``;
    ``H = sum (2 k a_i / d_i^4)(4 u_i u_i^T - I)``; the stiffness bound ``sum 6 k |a_i| / d_i^4`` bounds
    ``||H||`` (each term's eigenvalues are 3 and -1 times its scale); ``NEAREST_SQ`` is the squared
    distance to the nearest actuator.
    """
    pot = 0.0
    gx = 0.0
    gy = 0.0
    hxx = 0.0
    hxy = 0.0
    hyy = 0.0
    stiff = 0.0
    near = math.inf
    for i in range(actuators.shape[0]):
        dx = x - actuators[i, 0]
        dy = y - actuators[i, 1]
        d2 = dx * dx + dy * dy
        near = min(near, d2)
        a = amplitudes[i]
        if a == 0.0:
            continue  # an actuator that is off adds nothing, even at its own position
        inv_d2 = 1.0 / d2
        w = 2.0 * strength * a * inv_d2 * inv_d2  # 2 k a / d^4
        pot += strength * a * inv_d2
        gx -= w * dx
        gy -= w * dy
        hxx += w * (4.0 * dx * dx * inv_d2 - 1.0)
        hxy += w * 4.0 * dx * dy * inv_d2
        hyy += w * (4.0 * dy * dy * inv_d2 - 1.0)
        stiff += 3.0 * abs(w)
    return pot, gx, gy, hxx, hxy, hyy, stiff, near


@jit
def field_batch(points: Any, actuators: Any, amplitudes: Any, strength: float) -> Any:
    """:func:`field_at` at every point: ``(B, FIELD_VALUES)``."""
    out = np.empty((points.shape[0], FIELD_VALUES))
    for b in range(points.shape[0]):
        values = field_at(points[b, 0], points[b, 1], actuators[b], amplitudes[b], strength)
        for j in range(FIELD_VALUES):
            out[b, j] = values[j]
    return out


@jit
def gradient_at(x: float, y: float, actuators: Any, amplitudes: Any, strength: float) -> Any:
    """``grad U`` of one layout at ``(x, y)``: ``(gx, gy)``, computed exactly as in :func:`field_at`.

    The integrator's stages need the gradient alone; :func:`field_at` sums the potential, the
    Hessian and the stiffness bound beside it, which the compiler does not drop (measured: 20 against
    52 ns per evaluation of 8 actuators). The same operations in the same order give the same bits
    (tested against :func:`field_at`).
    """
    gx = 0.0
    gy = 0.0
    for i in range(actuators.shape[0]):
        a = amplitudes[i]
        if a == 0.0:
            continue  # as in field_at
        dx = x - actuators[i, 0]
        dy = y - actuators[i, 1]
        d2 = dx * dx + dy * dy
        inv_d2 = 1.0 / d2
        w = 2.0 * strength * a * inv_d2 * inv_d2  # 2 k a / d^4
        gx -= w * dx
        gy -= w * dy
    return gx, gy


# ==================================================================================================
# 4. Geometry: a chord against the obstacle edges, the bounds and the actuator disks
# ==================================================================================================
@jit
def first_hit(px: float, py: float, qx: float, qy: float, starts: Any, ends: Any, mask: Any) -> float:
    """Smallest ``t`` in [0, 1] where segment ``p + t (q - p)`` meets an unmasked edge, else ``inf``.

    Touching counts; a segment parallel to an edge (moving along it) does not enter the obstacle.
    """
    rx = qx - px
    ry = qy - py
    best = math.inf
    for e in range(starts.shape[0]):
        if not mask[e]:
            continue
        ax = starts[e, 0] - px
        ay = starts[e, 1] - py
        sx = ends[e, 0] - starts[e, 0]
        sy = ends[e, 1] - starts[e, 1]
        denom = rx * sy - ry * sx
        if denom == 0.0:
            continue
        t = (ax * sy - ay * sx) / denom
        u = (ax * ry - ay * rx) / denom
        if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0 and t < best:
            best = t
    return best


@jit
def first_hits_batch(p: Any, q: Any, starts: Any, ends: Any, mask: Any) -> Any:
    """:func:`first_hit` for every row: segments ``(B, 2)`` to ``(B, 2)``, edges ``(B, E, 2)``; ``(B,)``."""
    out = np.empty(p.shape[0])
    for b in range(p.shape[0]):
        out[b] = first_hit(p[b, 0], p[b, 1], q[b, 0], q[b, 1], starts[b], ends[b], mask[b])
    return out


@jit
def _exit_fraction(px: float, py: float, qx: float, qy: float, bounds: Any) -> float:
    """Fraction ``t`` of segment ``p q`` at which it leaves the box ``(xmin, ymin, xmax, ymax)``, else inf."""
    t = math.inf
    if qx < bounds[0]:
        t = min(t, (bounds[0] - px) / (qx - px))
    if qx > bounds[2]:
        t = min(t, (bounds[2] - px) / (qx - px))
    if qy < bounds[1]:
        t = min(t, (bounds[1] - py) / (qy - py))
    if qy > bounds[3]:
        t = min(t, (bounds[3] - py) / (qy - py))
    return max(t, 0.0) if t <= 1.0 else math.inf


@jit
def disk_entry(px: float, py: float, qx: float, qy: float, actuators: Any, radius_sq: float) -> float:
    """Smallest ``t`` in [0, 1] where segment ``p + t (q - p)`` enters an actuator's disk, else ``inf``.

    Exact for the segment (not only its endpoints), so a long substep cannot jump over an actuator.
    """
    rx = qx - px
    ry = qy - py
    a = rx * rx + ry * ry
    best = math.inf
    for i in range(actuators.shape[0]):
        fx = px - actuators[i, 0]
        fy = py - actuators[i, 1]
        c = fx * fx + fy * fy - radius_sq
        if c <= 0.0:
            return 0.0  # already inside
        half_b = fx * rx + fy * ry
        if a == 0.0 or half_b >= 0.0:
            continue  # not moving, or moving away from this actuator
        disc = half_b * half_b - a * c
        if disc < 0.0:
            continue
        t = (-half_b - math.sqrt(disc)) / a
        if t <= 1.0 and t < best:
            best = t
    return best


# ==================================================================================================
# 5. Integrator: one environment step of one element (Bogacki-Shampine 3(2) under error control)
# ==================================================================================================
@jit
def drifted(
    gx: float, gy: float, cos_h: float, sin_h: float, wx: float, wy: float, max_speed: float
) -> tuple[float, float]:
    """The element's velocity ``R(heading) (-grad U) + drift`` of the gradient ``(gx, gy)``, capped at
    ``max_speed``."""
    vx = -(cos_h * gx - sin_h * gy) + wx
    vy = -(sin_h * gx + cos_h * gy) + wy
    speed = math.sqrt(vx * vx + vy * vy)
    if speed > max_speed:
        vx *= max_speed / speed
        vy *= max_speed / speed
    return vx, vy


@jit
def velocity(
    x: float,
    y: float,
    actuators: Any,
    amplitudes: Any,
    strength: float,
    cos_h: float,
    sin_h: float,
    wx: float,
    wy: float,
    max_speed: float,
) -> tuple[float, float]:
    """The element's velocity at ``(x, y)``: :func:`drifted` of :func:`gradient_at`."""
    gx, gy = gradient_at(x, y, actuators, amplitudes, strength)
    return drifted(gx, gy, cos_h, sin_h, wx, wy, max_speed)


@jit
def _step_factor(ratio: float) -> float:
    """Step-size factor after a substep whose error ratio (error / tolerance) is ``ratio``."""
    if ratio <= 0.0:
        return BS_GROW
    return float(min(BS_GROW, max(BS_SHRINK, BS_SAFETY * ratio ** (-1.0 / 3.0))))


@jit
def integrate_row(
    x: float,
    y: float,
    actuators: Any,
    amplitudes: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    heading: float,
    wx: float,
    wy: float,
    dyn: Dynamics,
) -> Any:
    """Integrate ``dyn.duration`` of ``dx/dt = R(heading) (-grad U) + w`` from ``(x, y)`` for one layout.

    Bogacki-Shampine 3(2) (three new field evaluations per substep; the last stage is the next
    substep's first). A substep is accepted when its local error estimate is within
    ``dyn.tolerance``, its path stays within ``dyn.chord_tolerance`` of its chord (estimated from the
    end velocities) and the chord is at most ``dyn.max_displacement`` long; otherwise it is retried
    shorter. A substep whose stages meet an actuator (a non-finite value) is retried 4x shorter. The
    accepted chord is tested exactly against the obstacle edges (the element stops ``dyn.backoff``
    before the wall: collided), the actuator disks (it stops on the disk: hit) and the bounds (it
    stops on them: exited).

    Returns ``(x, y, collided, hit_actuator, exited, truncated, evaluations)``; ``truncated`` when
    ``dyn.max_substeps`` attempts did not cover the duration.
    """
    radius_sq = dyn.actuator_radius * dyn.actuator_radius
    c = math.cos(heading)
    s = math.sin(heading)
    k = dyn.strength
    cap = dyn.max_speed
    remaining = dyn.duration
    # The first stage also gives the stiffness bound, for the first step size; the others the gradient alone.
    values = field_at(x, y, actuators, amplitudes, k)
    stiffness = values[STIFFNESS]
    k1x, k1y = drifted(values[GRAD_X], values[GRAD_Y], c, s, wx, wy, cap)
    evaluations = 1
    speed = math.sqrt(k1x * k1x + k1y * k1y)
    # First guess: the pair's error grows like h^4 |v| L^3 (L: the stiffness bound), so aim at the
    # tolerance with that model; later substeps use the error estimate instead.
    h = min(remaining, INITIAL_STEP_SAFETY * (dyn.tolerance / (speed * stiffness**3 + TINY)) ** 0.25)
    if speed * h > dyn.max_displacement:
        h = dyn.max_displacement / speed
    collided = False
    hit = False
    exited = False
    attempts = 0
    while remaining > 0.0 and attempts < dyn.max_substeps:
        attempts += 1
        h = min(h, remaining)
        k2x, k2y = velocity(x + 0.5 * h * k1x, y + 0.5 * h * k1y, actuators, amplitudes, k, c, s, wx, wy, cap)
        k3x, k3y = velocity(x + 0.75 * h * k2x, y + 0.75 * h * k2y, actuators, amplitudes, k, c, s, wx, wy, cap)
        nx = x + h * (2.0 / 9.0 * k1x + 1.0 / 3.0 * k2x + 4.0 / 9.0 * k3x)
        ny = y + h * (2.0 / 9.0 * k1y + 1.0 / 3.0 * k2y + 4.0 / 9.0 * k3y)
        k4x, k4y = velocity(nx, ny, actuators, amplitudes, k, c, s, wx, wy, cap)
        evaluations += 3
        ex = h * (-5.0 / 72.0 * k1x + 1.0 / 12.0 * k2x + 1.0 / 9.0 * k3x - 1.0 / 8.0 * k4x)
        ey = h * (-5.0 / 72.0 * k1y + 1.0 / 12.0 * k2y + 1.0 / 9.0 * k3y - 1.0 / 8.0 * k4y)
        dx = nx - x
        dy = ny - y
        chord = math.sqrt(dx * dx + dy * dy)
        # A path whose velocity turns from k1 to k4 bulges about h |(k4 - k1) x chord| / (8 |chord|).
        sag = h * abs((k4x - k1x) * dy - (k4y - k1y) * dx) / (8.0 * chord) if chord > 0.0 else 0.0
        ratio = max(math.sqrt(ex * ex + ey * ey) / dyn.tolerance, sag / dyn.chord_tolerance)
        if not (math.isfinite(ratio) and math.isfinite(k4x) and math.isfinite(k4y)):
            h *= REJECT_SHRINK
            continue
        if ratio > 1.0 or chord > dyn.max_displacement:
            factor = _step_factor(ratio) if ratio > 1.0 else 1.0
            if chord > dyn.max_displacement:
                factor = min(factor, BS_SAFETY * dyn.max_displacement / chord)
            h *= factor
            continue
        t_wall = first_hit(x, y, nx, ny, edge_start, edge_end, edge_mask)
        t_hit = disk_entry(x, y, nx, ny, actuators, radius_sq)
        t_exit = _exit_fraction(x, y, nx, ny, bounds)
        if t_wall < math.inf and t_wall <= t_hit and t_wall <= t_exit:
            t = max(t_wall - dyn.backoff / chord, 0.0)
            collided = True
        elif t_hit < math.inf and t_hit <= t_exit:
            t = t_hit
            hit = True
        elif t_exit < math.inf:
            t = t_exit
            exited = True
        else:
            t = 1.0
        # The clip makes a boundary landing exact despite rounding.
        x = min(max(x + t * dx, bounds[0]), bounds[2])
        y = min(max(y + t * dy, bounds[1]), bounds[3])
        if collided or hit or exited:
            remaining = 0.0
            break
        remaining -= h
        k1x, k1y = k4x, k4y
        h *= _step_factor(ratio)
        speed = math.sqrt(k1x * k1x + k1y * k1y)
        if speed * h > dyn.max_displacement:
            h = dyn.max_displacement / speed
    return x, y, collided, hit, exited, remaining > 0.0, evaluations


@jit
def integrate_batch(
    positions: Any,
    actuators: Any,
    amplitudes: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    noise: Noise,
    active: Any,
    dyn: Dynamics,
) -> Any:
    """:func:`integrate_row` for the active rows: positions ``(B, 2)``, events ``(B, 4)`` (columns
    ``EVENT_COLLIDED ... EVENT_TRUNCATED``) and field evaluations ``(B,)``; inactive rows keep their
    positions with no events."""
    batch = positions.shape[0]
    out = positions.copy()
    events = np.zeros((batch, 4), dtype=np.bool_)
    evaluations = np.zeros(batch, dtype=np.int64)
    for b in range(batch):
        if active[b]:
            x, y, collided, hit, exited, truncated, count = integrate_row(
                positions[b, 0], positions[b, 1], actuators[b], amplitudes[b], bounds[b], edge_start[b],
                edge_end[b], edge_mask[b], noise.heading[b], noise.drift[b, 0], noise.drift[b, 1], dyn,
            )  # fmt: skip
            out[b, 0] = x
            out[b, 1] = y
            events[b, EVENT_COLLIDED] = collided
            events[b, EVENT_HIT] = hit
            events[b, EVENT_EXITED] = exited
            events[b, EVENT_TRUNCATED] = truncated
            evaluations[b] = count
    return out, events, evaluations


# ==================================================================================================
# 6. Path distance: node distances to the goal (at a reset), then a point's distance and waypoint
# ==================================================================================================
@jit
def dense_dijkstra(weights: Any, source: int) -> Any:
    """Shortest-path lengths ``(V,)`` from ``source`` in a dense graph ``weights (V, V)`` (``inf``: no edge).

    O(V^2) Dijkstra: the visibility graphs here have tens of nodes, where this beats a sparse solver.
    """
    count = weights.shape[0]
    dist = np.full(count, math.inf)
    done = np.zeros(count, dtype=np.bool_)
    dist[source] = 0.0
    for _ in range(count):
        u = -1
        best = math.inf
        for v in range(count):
            if not done[v] and dist[v] < best:
                best = dist[v]
                u = v
        if u < 0:
            break  # the rest is unreachable
        done[u] = True
        for v in range(count):
            candidate = best + weights[u, v]
            if candidate < dist[v]:
                dist[v] = candidate
    return dist


@jit
def path_row(
    px: float, py: float, nodes: Any, node_to_goal: Any, edge_start: Any, edge_end: Any, edge_mask: Any
) -> Any:
    """Shortest obstacle-avoiding distance from ``(px, py)`` to the goal and the first node's index.

    ``nodes (V, 2)`` are visibility-graph nodes (convex obstacle corners and the goal) with their
    graph distance to the goal ``node_to_goal (V,)`` (``inf`` for padding or unreachable nodes).
    Returns ``(inf, -1)`` when no node is in sight.
    """
    dist = math.inf
    best = -1
    for v in range(nodes.shape[0]):
        rest = node_to_goal[v]
        if not rest < math.inf:
            continue
        nx = nodes[v, 0]
        ny = nodes[v, 1]
        total = math.sqrt((nx - px) ** 2 + (ny - py) ** 2) + rest
        if total >= dist:
            continue
        if first_hit(px, py, nx, ny, edge_start, edge_end, edge_mask) < math.inf:
            continue
        dist = total
        best = v
    return dist, best


@jit
def first_waypoint(nodes: Any, node: int, goal: Any) -> tuple[float, float]:
    """The first waypoint of a :func:`path_row` answer: node ``node`` of ``nodes (V, 2)``, or ``goal (2,)``
    when no node is in sight (``node`` -1)."""
    if node >= 0:
        return nodes[node, 0], nodes[node, 1]
    return goal[0], goal[1]


@jit
def path_query_batch(
    points: Any,
    nodes: Any,
    node_to_goal: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    goals: Any,
    active: Any,
) -> Any:
    """:func:`path_row` for the active rows: distances ``(B,)`` and first waypoints ``(B, 2)``.

    The waypoint is the chosen node, or the row's goal ``goals (B, 2)`` when none is in sight (the
    distance is then ``inf``). Inactive rows get ``inf`` and their goal.
    """
    batch = points.shape[0]
    dist = np.full(batch, math.inf)
    waypoint = goals.copy()
    for b in range(batch):
        if active[b]:
            d, best = path_row(
                points[b, 0], points[b, 1], nodes[b], node_to_goal[b], edge_start[b], edge_end[b], edge_mask[b]
            )
            dist[b] = d
            waypoint[b, 0], waypoint[b, 1] = first_waypoint(nodes[b], best, goals[b])
    return dist, waypoint


# ==================================================================================================
# 7. Observation encoders: the vector, the set rows and the blind vector
# ==================================================================================================
@jit
def _normalized(value: float, low: float, high: float) -> float:
    """``value`` mapped from ``[low, high]`` to [-1, 1] and clipped there (the clip removes rounding)."""
    return min(max((2.0 * value - (low + high)) / (high - low), -1.0), 1.0)


@jit
def encode_row(
    b: int,
    positions: Any,
    actuators: Any,
    bounds: Any,
    static: Any,
    goals: Any,
    waypoints: Any,
    with_goal: bool,
    out: Any,
) -> None:
    """Observation row ``out[b]`` (float32): position, [goal, waypoint,] actuator offsets, static block.

    Goal and waypoint are written when ``with_goal``. Layout and normalization are those of
    :class:`actuator_env.step.observation.ObservationLayout`.
    """
    box = bounds[b]
    x = positions[b, 0]
    y = positions[b, 1]
    k = 0
    out[b, k] = _normalized(x, box[0], box[2])
    out[b, k + 1] = _normalized(y, box[1], box[3])
    k += 2
    if with_goal:
        out[b, k] = _normalized(goals[b, 0], box[0], box[2])
        out[b, k + 1] = _normalized(goals[b, 1], box[1], box[3])
        out[b, k + 2] = _normalized(waypoints[b, 0], box[0], box[2])
        out[b, k + 3] = _normalized(waypoints[b, 1], box[1], box[3])
        k += 4
    width = box[2] - box[0]
    height = box[3] - box[1]
    for i in range(actuators.shape[1]):
        out[b, k] = min(max((actuators[b, i, 0] - x) / width, -1.0), 1.0)
        out[b, k + 1] = min(max((actuators[b, i, 1] - y) / height, -1.0), 1.0)
        k += 2
    for j in range(static.shape[1]):
        out[b, k + j] = min(max(static[b, j], -1.0), 1.0)


@jit
def encode_batch(
    positions: Any,
    actuators: Any,
    bounds: Any,
    static: Any,
    goals: Any,
    waypoints: Any,
    with_goal: bool,
    rows: Any,
    out: Any,
) -> None:
    """:func:`encode_row` for every index in ``rows``, into ``out (B, size)``."""
    for b in rows:
        encode_row(b, positions, actuators, bounds, static, goals, waypoints, with_goal, out)


@jit
def _clip_unit(value: float) -> float:
    return min(max(value, -1.0), 1.0)


@jit
def encode_set_row(
    b: int,
    positions: Any,
    distance: Any,
    waypoints: Any,
    layouts: Layouts,
    goal_tolerance: float,
    strength: float,
    dt: float,
    squeeze: bool,
    out: Any,
) -> None:
    """Set observation row ``out[b]`` (float32, ``(n + 1) * SET_FEATURES`` long, row-major rows).

    Offsets and lengths are divided by ``L``, the larger side of the workspace; every entry is
    clipped to [-1, 1]. See :class:`actuator_env.step.observation.ObservationLayout` for the table.
    """
    box = layouts.bounds[b]
    x = positions[b, 0]
    y = positions[b, 1]
    scale = max(box[2] - box[0], box[3] - box[1])
    diagonal = math.hypot(box[2] - box[0], box[3] - box[1])
    gx = layouts.goals[b, 0] - x
    gy = layouts.goals[b, 1] - y
    wx = waypoints[b, 0] - x
    wy = waypoints[b, 1] - y
    w_norm = math.hypot(wx, wy)
    row = out[b]
    row[0] = _normalized(x, box[0], box[2])
    row[1] = _normalized(y, box[1], box[3])
    row[2] = _clip_unit(gx / scale)
    row[3] = _clip_unit(gy / scale)
    row[4] = _clip_unit(wx / scale)
    row[5] = _clip_unit(wy / scale)
    row[6] = _clip_unit(math.log10(max(w_norm, TINY)) / LOG_DISTANCE_DECADES)
    row[7] = _clip_unit(distance[b] / scale) if math.isfinite(distance[b]) else 1.0
    row[8] = 1.0 if math.hypot(gx, gy) <= goal_tolerance else 0.0
    row[9] = 0.0
    actuators = layouts.actuators[b]
    for i in range(actuators.shape[0]):
        k = (i + 1) * SET_FEATURES
        dx = x - actuators[i, 0]
        dy = y - actuators[i, 1]
        r = max(math.hypot(dx, dy), TINY)
        ux = dx / r
        uy = dy / r
        step = 2.0 * strength / (r * r * r) * dt  # length of one step at amplitude 1 [units]
        hit = first_hit(
            x, y, x + ux * diagonal, y + uy * diagonal, layouts.edge_start[b], layouts.edge_end[b],
            layouts.edge_mask[b],
        )  # fmt: skip
        leave = _exit_fraction(x, y, x + ux * diagonal, y + uy * diagonal, box)
        row[k] = _clip_unit(-dx / scale)
        row[k + 1] = _clip_unit(-dy / scale)
        row[k + 2] = ux
        row[k + 3] = uy
        row[k + 4] = _clip_unit(math.log10(step) / LOG_STEP_DECADES)
        row[k + 5] = (ux * wx + uy * wy) / w_norm if w_norm > 0.0 else 0.0
        row[k + 6] = _clip_unit((actuators[i, 0] - layouts.goals[b, 0]) / scale)
        row[k + 7] = _clip_unit((actuators[i, 1] - layouts.goals[b, 1]) / scale)
        row[k + 8] = _clip_unit(min(hit, leave, 1.0) * diagonal / scale)
        row[k + 9] = layouts.squeeze[b, i] if squeeze else 1.0


@jit
def encode_blind_row(b: int, static: Any, elapsed: int, scale: float, out: Any) -> None:
    """Blind observation row ``out[b]``: the episode's static block (start, goal, actuators,
    obstacles; :class:`actuator_env.step.observation.ObservationLayout`) and the elapsed steps, never the
    element's position."""
    size = static.shape[1]
    for j in range(size):
        out[b, j] = min(max(static[b, j], -1.0), 1.0)
    out[b, size] = 2.0 * min(elapsed / scale, 1.0) - 1.0


@jit
def observe_row(
    b: int,
    dyn: Dynamics,
    rules: Rules,
    layouts: Layouts,
    positions: Any,
    distance: Any,
    waypoints: Any,
    elapsed: Any,
    out: Any,
) -> None:
    """Row ``b`` of the observation the rules ask for: the vector, the set rows, or the blind vector."""
    if rules.observe_blind:
        encode_blind_row(b, layouts.static, elapsed[b], rules.blind_elapsed_steps, out)
    elif rules.observe_set:
        encode_set_row(
            b, positions, distance, waypoints, layouts, rules.goal_tolerance, dyn.strength, rules.dt,
            rules.observe_squeeze, out,
        )  # fmt: skip
    else:
        encode_row(
            b, positions, layouts.actuators, layouts.bounds, layouts.static, layouts.goals, waypoints,
            rules.observe_goal, out,
        )  # fmt: skip


# ==================================================================================================
# 8. The transition: a row's begin, its step (success rule, reward terms, termination), the batch
# ==================================================================================================
@jit
def _copy_row(b: int, source: State, target: State) -> None:
    """Row ``b`` of ``source`` into ``target``, with no events (a row that does not step)."""
    target.positions[b] = source.positions[b]
    target.distance[b] = source.distance[b]
    target.waypoints[b] = source.waypoints[b]
    target.held[b] = source.held[b]
    target.elapsed[b] = source.elapsed[b]
    target.observations[b] = source.observations[b]
    target.amplitudes[b] = source.amplitudes[b]
    target.terms[b] = 0.0
    target.rewards[b] = 0.0
    target.flags[b] = False
    target.evaluations[b] = 0


@jit
def locate_row(b: int, x: float, y: float, layouts: Layouts, out: State) -> float:
    """Row ``b``'s shortest-path distance from ``(x, y)`` and its first waypoint (the goal when no node
    is in sight) into ``out``; returns the distance."""
    distance, node = path_row(
        x, y, layouts.nodes[b], layouts.node_to_goal[b], layouts.edge_start[b], layouts.edge_end[b],
        layouts.edge_mask[b],
    )  # fmt: skip
    out.distance[b] = distance
    out.waypoints[b, 0], out.waypoints[b, 1] = first_waypoint(layouts.nodes[b], node, layouts.goals[b])
    return float(distance)


@jit
def begin_rows(dyn: Dynamics, rules: Rules, layouts: Layouts, state: State, rows: Any, starts: Any) -> None:
    """Row ``rows[j]`` of ``state`` begins an episode at ``starts[j]`` (``(k,)`` and ``(k, 2)``): no steps
    taken, no events, zero amplitudes; its path distance, waypoint and observation computed here."""
    for j in range(rows.shape[0]):
        b = rows[j]
        x = starts[j, 0]
        y = starts[j, 1]
        state.positions[b, 0] = x
        state.positions[b, 1] = y
        state.amplitudes[b] = 0.0
        state.held[b] = 0
        state.elapsed[b] = 0
        state.terms[b] = 0.0
        state.rewards[b] = 0.0
        state.flags[b] = False
        state.evaluations[b] = 0
        locate_row(b, x, y, layouts, state)
        observe_row(
            b, dyn, rules, layouts, state.positions, state.distance, state.waypoints, state.elapsed, state.observations
        )


@jit
def shaping(potential: float, next_potential: float, discount: float, terminated: bool) -> float:
    """The potential-based shaping reward ``discount * Phi(s') - Phi(s)`` of one step (Ng, Harada and
    Russell 1999), ``Phi(s') = 0`` when the step ``terminated`` (``next_potential`` is then not read, so
    an infinite one does no harm)."""
    if terminated:
        return -potential
    return discount * next_potential - potential


@jit
def transition_row(
    b: int,
    dyn: Dynamics,
    rules: Rules,
    layouts: Layouts,
    state: State,
    actions: Any,
    noise: NoiseStream,
    out: State,
) -> None:
    """One step of row ``b``: action, motion, path distance, success rule, reward terms, termination,
    observation.

    The action is clipped to [-1, 1] (``CLIPPED`` says so) and mapped to amplitudes; a NaN or infinite
    component sets ``INVALID`` and nothing else happens (the caller raises and discards ``out``; the
    row's noise counter is not advanced). The task's rule:
    a step end within ``rules.goal_tolerance`` of the goal extends the row's run of consecutive such
    step ends (``held``); any other step end resets it to 0. Success is a run of ``rules.hold_steps``
    (1 for the reach task: touching the goal at a step end). ``terminated`` on success, and on a
    collision, an actuator hit or an exit when ``rules.terminate_on_collision``.
    """
    amp = out.amplitudes[b]
    for i in range(amp.shape[0]):
        if not math.isfinite(actions[b, i]):
            out.flags[b, INVALID] = True
            return
    out.flags[b, INVALID] = False
    clipped = False
    for i in range(amp.shape[0]):
        a = actions[b, i]
        if a < -1.0 or a > 1.0:
            clipped = True
            a = min(max(a, -1.0), 1.0)
        amp[i] = amplitude_of(a, rules.amplitude_map, rules.log_decades)
    z0, z1, z2 = standard_normals(noise.key[b, 0], noise.key[b, 1], noise.counter[b])
    noise.counter[b] += 1
    x, y, collided, hit, exited, integration_truncated, evaluations = integrate_row(
        state.positions[b, 0], state.positions[b, 1], layouts.actuators[b], amp, layouts.bounds[b],
        layouts.edge_start[b], layouts.edge_end[b], layouts.edge_mask[b], noise.scale[b, 0] * z0,
        noise.scale[b, 1] * z1, noise.scale[b, 1] * z2, dyn,
    )  # fmt: skip
    out.positions[b, 0] = x
    out.positions[b, 1] = y
    out.evaluations[b] = evaluations
    distance = locate_row(b, x, y, layouts, out)

    inside = math.hypot(x - layouts.goals[b, 0], y - layouts.goals[b, 1]) <= rules.goal_tolerance
    held = state.held[b] + 1 if inside else 0
    success = held >= rules.hold_steps
    elapsed = state.elapsed[b] + 1
    crashed = collided or hit
    out.held[b] = held
    out.elapsed[b] = elapsed
    flags = out.flags[b]
    flags[SUCCESS] = success
    flags[TERMINATED] = success or (rules.terminate_on_collision and (crashed or exited))
    flags[TRUNCATED] = rules.max_episode_steps > 0 and elapsed >= rules.max_episode_steps
    flags[COLLIDED] = collided
    flags[HIT_ACTUATOR] = hit
    flags[EXITED] = exited
    flags[INTEGRATION_TRUNCATED] = integration_truncated
    flags[CLIPPED] = clipped

    previous = state.distance[b]
    energy = 0.0
    for i in range(amp.shape[0]):
        energy += abs(amp[i])
    terms = out.terms[b]
    w = rules.weights
    # The shaping terms, each exactly potential-based: discount * Phi(s') - Phi(s), with Phi(s') = 0 when
    # the step terminates (the episode's absorbing state; a truncation keeps Phi(s'): the learner
    # bootstraps there). The distance a terminating step ends at is never read.
    terminated = flags[TERMINATED]
    terms[T_PROGRESS] = shaping(-w[T_PROGRESS] * previous, -w[T_PROGRESS] * distance, rules.discount, terminated)
    terms[T_PROXIMITY] = shaping(
        -w[T_PROXIMITY] * math.log1p(previous), -w[T_PROXIMITY] * math.log1p(distance), rules.discount, terminated
    )
    # Phi = dwell weight * held: leaving gives back what staying earned, and so does completing.
    hold_task = rules.hold_steps > 1
    dwell = shaping(w[T_DWELL] * state.held[b], w[T_DWELL] * held, rules.discount, terminated)
    terms[T_DWELL] = dwell if hold_task else 0.0
    terms[T_SUCCESS] = w[T_SUCCESS] if success else 0.0
    terms[T_COLLISION] = -w[T_COLLISION] if crashed else 0.0
    terms[T_EXIT] = -w[T_EXIT] if exited else 0.0
    terms[T_ENERGY] = -w[T_ENERGY] * energy * rules.dt
    total = 0.0
    for j in range(TERM_COUNT):
        total += terms[j]
    out.rewards[b] = total
    observe_row(b, dyn, rules, layouts, out.positions, out.distance, out.waypoints, out.elapsed, out.observations)


@jit
def transition_serial(
    dyn: Dynamics,
    rules: Rules,
    layouts: Layouts,
    state: State,
    actions: Any,
    noise: NoiseStream,
    active: Any,
    out: State,
) -> None:
    """:func:`transition_row` for every active row, from ``state`` into ``out``; the other rows are
    copied unchanged, with no events."""
    for b in range(active.shape[0]):
        if active[b]:
            transition_row(b, dyn, rules, layouts, state, actions, noise, out)
        else:
            _copy_row(b, state, out)


# A function of its own, not a second compilation of transition_serial: numba's on-disk cache is
# keyed by the function, so one Python function compiled twice shares one cache entry, and the
# "threaded" build silently loaded the serial one (what kept an earlier threaded build from paying).
@cast(Callable[[F], F], numba.njit(cache=True, error_model="numpy", nogil=True, parallel=True))
def transition_parallel(
    dyn: Dynamics,
    rules: Rules,
    layouts: Layouts,
    state: State,
    actions: Any,
    noise: NoiseStream,
    active: Any,
    out: State,
) -> None:
    """:func:`transition_serial` with the rows spread over threads (``prange``).

    Rows are independent and write only their own slices of ``out`` and ``noise.counter``, so this
    gives exactly the serial build's results.
    """
    for b in numba.prange(active.shape[0]):
        if active[b]:
            transition_row(b, dyn, rules, layouts, state, actions, noise, out)
        else:
            _copy_row(b, state, out)


# ==================================================================================================
# 9. Planners' look-ahead: noise-free chains of held fields (PCS) and noisy rollouts of sequences
# ==================================================================================================
@jit
def near_actuator(x: float, y: float, actuators: Any, clearance: float) -> bool:
    """Whether ``(x, y)`` is closer than ``clearance`` [units] to an actuator's center (the look-ahead's
    rejection of a path that noise would carry into an actuator)."""
    for a in range(actuators.shape[0]):
        ax = x - actuators[a, 0]
        ay = y - actuators[a, 1]
        if math.sqrt(ax * ax + ay * ay) < clearance:
            return True
    return False


@jit
def near_actuators_batch(positions: Any, actuators: Any, clearance: float) -> Any:
    """:func:`near_actuator` for every row of ``positions (C, 2)`` in one layout ``actuators (n, 2)``: ``(C,)``."""
    out = np.zeros(positions.shape[0], dtype=np.bool_)
    for c in range(positions.shape[0]):
        out[c] = near_actuator(positions[c, 0], positions[c, 1], actuators, clearance)
    return out


@jit
def follow_batch(
    starts: Any,
    fields: Any,
    points: Any,
    lengths: Any,
    steps: int,
    radius: float,
    handover: float,
    clearance: float,
    actuators: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    dyn: Dynamics,
    until: int,
) -> Any:
    """Noise-free chains of held fields in one layout: the steps ``(C,)`` after which each chain arrives.

    Chain ``c`` starts at ``starts[c]`` ``(C, 2)`` and holds ``fields[c, i]`` ``(C, L, n)`` until a
    step ends within ``handover`` of ``points[c, i]`` ``(C, L, 2)``, then the next of its
    ``lengths[c]`` waypoints; it arrives at the first step (of ``steps``) ending within ``radius`` of
    its last waypoint. 0 where it does not, or first collides, exits, hits an actuator or ends a step
    closer than ``clearance`` [units] to an actuator's center. Chains are independent, so each runs
    to its end before the next (one :func:`integrate_row` per step, as an environment step).
    ``until`` (:data:`FOLLOW_ALL`, :data:`FOLLOW_FIRST`, :data:`FOLLOW_SOONEST`) skips the work a
    search does not need: the first arriving chain, or the soonest (the first among equals), and its
    steps are those of :data:`FOLLOW_ALL` either way.
    """
    count = starts.shape[0]
    arrival = np.zeros(count, dtype=np.int64)
    budget = steps
    for c in range(count):
        if budget < 1:
            break
        x = starts[c, 0]
        y = starts[c, 1]
        index = 0
        for step in range(1, budget + 1):
            x, y, collided, hit, exited, _, _ = integrate_row(
                x, y, actuators, fields[c, index], bounds, edge_start, edge_end, edge_mask, 0.0, 0.0, 0.0, dyn
            )
            if collided or hit or exited:
                break
            if near_actuator(x, y, actuators, clearance):
                break
            px = x - points[c, index, 0]
            py = y - points[c, index, 1]
            distance = math.sqrt(px * px + py * py)
            if index == lengths[c] - 1:
                if distance <= radius:
                    arrival[c] = step
                    break
            elif distance <= handover:
                index += 1
        if arrival[c] > 0:
            if until == FOLLOW_FIRST:
                break
            if until == FOLLOW_SOONEST:
                budget = arrival[c] - 1  # a later chain is chosen only if it arrives strictly sooner
    return arrival


@jit
def lookahead_batch(
    x0: float,
    y0: float,
    held0: int,
    sequences: Any,
    normals: Any,
    heading_std: float,
    drift_std: float,
    actuators: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    goal: Any,
    tolerance: float,
    hold_steps: int,
    dyn: Dynamics,
) -> Any:
    """Noisy rollouts of candidate amplitude sequences in one layout: the planners' lean look-ahead.

    Candidate ``c`` holds ``sequences[c, t]`` ``(C, H, n)`` [amplitudes] at step ``t`` from ``(x0, y0)``
    with ``held0`` step ends already within ``tolerance`` of ``goal``, under each noise draw ``k`` of
    ``normals`` ``(K, H, 3)`` (standard normals: heading ``heading_std * z0`` [rad], drift
    ``drift_std * (z1, z2)`` [units/time], as :func:`transition_row` draws them), stepped by
    :func:`integrate_row`: the environments' own integrator. The task's rule as the transition's: a
    step end within ``tolerance`` extends the run of such step ends, any other resets it; success at
    a run of ``hold_steps``; failure at a collision, an actuator hit or an exit. No observation, no
    path distance, no reward: what a planner's score needs and no more.

    Returns ``(outcome, steps, held, x, y)``, each ``(C, K)``: the ``LOOKAHEAD_*`` code, the steps
    taken (the horizon when open), the run at the end and the final position.
    """
    count = sequences.shape[0]
    horizon = sequences.shape[1]
    draws = normals.shape[0]
    outcome = np.zeros((count, draws), dtype=np.int8)
    steps = np.full((count, draws), horizon, dtype=np.int64)
    held_end = np.zeros((count, draws), dtype=np.int64)
    end_x = np.empty((count, draws))
    end_y = np.empty((count, draws))
    for c in range(count):
        for k in range(draws):
            x = x0
            y = y0
            held = held0
            for t in range(horizon):
                x, y, collided, hit, exited, _, _ = integrate_row(
                    x, y, actuators, sequences[c, t], bounds, edge_start, edge_end, edge_mask,
                    heading_std * normals[k, t, 0], drift_std * normals[k, t, 1], drift_std * normals[k, t, 2], dyn,
                )  # fmt: skip
                # math.hypot, as the transition's rule, so a boundary case decides alike.
                held = held + 1 if math.hypot(x - goal[0], y - goal[1]) <= tolerance else 0
                if held >= hold_steps:
                    outcome[c, k] = LOOKAHEAD_SUCCESS
                elif collided or hit or exited:
                    outcome[c, k] = LOOKAHEAD_FAILED
                if outcome[c, k] != LOOKAHEAD_OPEN:
                    steps[c, k] = t + 1
                    break
            held_end[c, k] = held
            end_x[c, k] = x
            end_y[c, k] = y
    return outcome, steps, held_end, end_x, end_y
