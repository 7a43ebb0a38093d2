"""Compiled physics kernel: the inverse-square field, the integrator and the geometry it needs.

Every quantity of the model is computed here exactly once, per point, inside loops compiled by numba:

- :func:`field_at` evaluates the field of a layout at one point (potential, gradient, Hessian,
  stiffness bound, nearest actuator);
- :func:`integrate_row` steps an element with adaptive Euler substeps (paper Eq. 3);
- :func:`first_hit` intersects a segment with obstacle edges;
- :func:`path_row` and :func:`dense_dijkstra` give the obstacle-aware shortest-path distance to the
  goal;
- :func:`encode_row` writes an observation vector;
- :func:`env_step` is one environment step of ``B`` elements (integration, path distance, success,
  observation): the pure step function the single and the vector environment share;
- :func:`descend_batch` follows the noise-free descent of a cage field (capture regions).

:mod:`actuator_env.physics.field`, :mod:`actuator_env.physics.dynamics`, :mod:`actuator_env.physics.geometry`,
:mod:`actuator_env.physics.path_distance` and :mod:`baselines.capture` are the typed numpy-facing wrappers;
the single environment, the vector environment and the planner all go through them. Compilation is
cached on disk (``cache=True``), so only the first import on a machine pays for it.

Arrays are float64 and C-ordered per row; batched inputs always carry the batch axis first:
points ``(B, 2)``, actuators ``(B, n, 2)``, amplitudes ``(B, n)``, edges ``(B, E, 2)`` with a mask
``(B, E)``. Division by zero follows IEEE (``error_model="numpy"``): at an actuator the field is
infinite, as the model says.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

F = TypeVar("F", bound=Callable[..., Any])

# numba is untyped: this keeps the decorated functions' signatures visible to mypy.
jit = cast(Callable[[F], F], numba.njit(cache=True, error_model="numpy", nogil=True))

# Indices of the values returned by field_at, and their count.
POTENTIAL, GRAD_X, GRAD_Y, HESS_XX, HESS_XY, HESS_YY, STIFFNESS, NEAREST_SQ = range(8)
FIELD_VALUES = 8

# Descent outcomes of descend_batch.
CAPTURED, ESCAPED, UNRESOLVED = 1, 0, -1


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
def integrate_row(
    b: int,
    positions: Any,
    actuators: Any,
    amplitudes: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    heading: Any,
    drift: Any,
    duration: float,
    strength: float,
    max_displacement: float,
    stiffness_fraction: float,
    actuator_radius: float,
    max_speed: float,
    max_substeps: int,
    backoff: float,
    out: Any,
    flags: Any,
    substeps: Any,
) -> None:
    """Integrate row ``b`` (see :func:`integrate_batch`), writing ``out[b]``, ``flags[b]``, ``substeps[b]``."""
    radius_sq = actuator_radius * actuator_radius
    x = positions[b, 0]
    y = positions[b, 1]
    c = math.cos(heading[b])
    s = math.sin(heading[b])
    box = bounds[b]
    remaining = duration
    steps = 0
    while remaining > 0.0 and steps < max_substeps:
        values = field_at(x, y, actuators[b], amplitudes[b], strength)
        gx = values[GRAD_X]
        gy = values[GRAD_Y]
        vx = -(c * gx - s * gy) + drift[b, 0]
        vy = -(s * gx + c * gy) + drift[b, 1]
        speed = math.sqrt(vx * vx + vy * vy)
        if speed > max_speed:
            vx *= max_speed / speed
            vy *= max_speed / speed
            speed = max_speed
        h = min(max_displacement / speed, stiffness_fraction / values[STIFFNESS])
        if h >= remaining:
            h = remaining
        qx = x + h * vx
        qy = y + h * vy
        t_wall = first_hit(x, y, qx, qy, edge_start[b], edge_end[b], edge_mask[b])
        t_exit = _exit_fraction(x, y, qx, qy, box)
        steps += 1
        if t_wall <= t_exit and t_wall < math.inf:
            t = max(t_wall - backoff / (h * speed), 0.0)
            flags[b, 0] = True
            remaining = 0.0
        elif t_exit < math.inf:
            t = t_exit
            flags[b, 2] = True
            remaining = 0.0
        else:
            t = 1.0
            remaining -= h
        # The clip makes a boundary landing exact despite rounding.
        x = min(max(x + t * (qx - x), box[0]), box[2])
        y = min(max(y + t * (qy - y), box[1]), box[3])
        near = math.inf
        for i in range(actuators.shape[1]):
            dx = x - actuators[b, i, 0]
            dy = y - actuators[b, i, 1]
            near = min(near, dx * dx + dy * dy)
        if near < radius_sq:
            flags[b, 1] = True
            remaining = 0.0
    out[b, 0] = x
    out[b, 1] = y
    substeps[b] = steps
    flags[b, 3] = remaining > 0.0


@jit
def integrate_batch(
    positions: Any,
    actuators: Any,
    amplitudes: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    heading: Any,
    drift: Any,
    active: Any,
    duration: float,
    strength: float,
    max_displacement: float,
    stiffness_fraction: float,
    actuator_radius: float,
    max_speed: float,
    max_substeps: int,
    backoff: float,
) -> Any:
    """Integrate ``duration`` of ``dx/dt = R(heading) (-grad U) + drift`` for the rows where ``active``.

    A substep moves at most ``max_displacement`` and keeps ``h * stiffness <= stiffness_fraction``.
    Its segment is tested against the obstacle edges and the bounds: a wall stops the element
    ``backoff`` before it (collided), the bounds stop it on them (exited). Entering
    ``actuator_radius`` of an actuator stops it (hit). ``max_speed`` caps the speed (``inf``: no cap).

    Returns positions ``(B, 2)``, flags ``(B, 4)`` (collided, hit actuator, exited, truncated) and
    substep counts ``(B,)``; inactive rows keep their positions with zero flags.
    """
    batch = positions.shape[0]
    out = positions.copy()
    flags = np.zeros((batch, 4), dtype=np.bool_)
    substeps = np.zeros(batch, dtype=np.int64)
    for b in range(batch):
        if active[b]:
            integrate_row(
                b, positions, actuators, amplitudes, bounds, edge_start, edge_end, edge_mask, heading, drift,
                duration, strength, max_displacement, stiffness_fraction, actuator_radius, max_speed,
                max_substeps, backoff, out, flags, substeps,
            )  # fmt: skip
    return out, flags, substeps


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
            if best >= 0:
                waypoint[b, 0] = nodes[b, best, 0]
                waypoint[b, 1] = nodes[b, best, 1]
    return dist, waypoint


@jit
def _normalized(value: float, low: float, high: float) -> float:
    """``value`` mapped from ``[low, high]`` to [-1, 1] and clipped there (the clip removes rounding)."""
    return min(max((2.0 * value - (low + high)) / (high - low), -1.0), 1.0)


@jit
def encode_row(
    b: int, positions: Any, actuators: Any, bounds: Any, static: Any, goals: Any, waypoints: Any, out: Any
) -> None:
    """Observation row ``out[b]`` (float32): position, [goal, waypoint,] actuator offsets, static block.

    Goal and waypoint are written when ``goals`` has a row for ``b`` (``goals.shape[0] > 0``). Layout
    and normalization are those of :class:`actuator_env.observation.ObservationLayout`.
    """
    box = bounds[b]
    x = positions[b, 0]
    y = positions[b, 1]
    k = 0
    out[b, k] = _normalized(x, box[0], box[2])
    out[b, k + 1] = _normalized(y, box[1], box[3])
    k += 2
    if goals.shape[0] > 0:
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
    positions: Any, actuators: Any, bounds: Any, static: Any, goals: Any, waypoints: Any, rows: Any, out: Any
) -> None:
    """:func:`encode_row` for every index in ``rows``, into ``out (B, size)``."""
    for b in rows:
        encode_row(b, positions, actuators, bounds, static, goals, waypoints, out)


@jit
def env_step(
    positions: Any,
    actuators: Any,
    amplitudes: Any,
    bounds: Any,
    edge_start: Any,
    edge_end: Any,
    edge_mask: Any,
    heading: Any,
    drift: Any,
    active: Any,
    nodes: Any,
    node_to_goal: Any,
    goals: Any,
    static: Any,
    observe_goal: bool,
    observation_size: int,
    goal_tolerance: float,
    duration: float,
    strength: float,
    max_displacement: float,
    stiffness_fraction: float,
    actuator_radius: float,
    max_speed: float,
    max_substeps: int,
    backoff: float,
) -> Any:
    """One environment step of the active rows: the pure step function of ActuatorNet.

    Integrates (:func:`integrate_batch`), then finds the shortest-path distance and waypoint
    (:func:`path_query_batch`), success (within ``goal_tolerance`` of the goal) and the observation
    (:func:`encode_row`, with goal and waypoint when ``observe_goal``).

    Returns positions ``(B, 2)``, flags ``(B, 4)``, substeps ``(B,)``, distances ``(B,)``, waypoints
    ``(B, 2)``, success ``(B,)`` and observations ``(B, observation_size)`` float32; inactive rows
    keep their positions and get ``inf``, their goal, False and unspecified observations.
    """
    out, flags, substeps = integrate_batch(
        positions, actuators, amplitudes, bounds, edge_start, edge_end, edge_mask, heading, drift, active,
        duration, strength, max_displacement, stiffness_fraction, actuator_radius, max_speed, max_substeps,
        backoff,
    )  # fmt: skip
    dist, waypoint = path_query_batch(out, nodes, node_to_goal, edge_start, edge_end, edge_mask, goals, active)
    batch = positions.shape[0]
    success = np.zeros(batch, dtype=np.bool_)
    obs = np.zeros((batch, observation_size), dtype=np.float32)
    shown_goals = goals if observe_goal else goals[:0]
    for b in range(batch):
        if active[b]:
            success[b] = math.hypot(out[b, 0] - goals[b, 0], out[b, 1] - goals[b, 1]) <= goal_tolerance
            encode_row(b, out, actuators, bounds, static, shown_goals, waypoint, obs)
    return out, flags, substeps, dist, waypoint, success, obs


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
def descend_batch(
    points: Any,
    actuators: Any,
    amplitudes: Any,
    goal: Any,
    strength: float,
    to_barycentric: Any,
    max_step: float,
    step_fraction: float,
    tolerance: float,
    exit_margin: float,
    max_steps: int,
) -> Any:
    """Follow the noise-free descent of one field from every point ``(B, 2)``; statuses ``(B,)``.

    ``actuators (m, 2)`` and ``amplitudes (m,)`` are shared by all points. ``to_barycentric (3, 3)``
    maps ``(x, y, 1)`` to the point's barycentric coordinates in the region it must stay in. Each
    step moves at most ``max_step`` and keeps ``h ||H|| <= step_fraction`` with the Hessian's exact
    spectral norm. :data:`CAPTURED` within ``tolerance`` of ``goal``; :data:`ESCAPED` once a
    coordinate is below ``-exit_margin`` or on an actuator; :data:`UNRESOLVED` after ``max_steps``.
    """
    status = np.full(points.shape[0], UNRESOLVED, dtype=np.int64)
    for b in range(points.shape[0]):
        x = points[b, 0]
        y = points[b, 1]
        for _ in range(max_steps + 1):
            if math.sqrt((x - goal[0]) ** 2 + (y - goal[1]) ** 2) <= tolerance:
                status[b] = CAPTURED
                break
            outside = False
            for k in range(3):
                lam = to_barycentric[k, 0] * x + to_barycentric[k, 1] * y + to_barycentric[k, 2]
                if lam < -exit_margin:
                    outside = True
            if outside:
                status[b] = ESCAPED
                break
            values = field_at(x, y, actuators, amplitudes, strength)
            a = values[HESS_XX]
            c = values[HESS_YY]
            curvature = abs(0.5 * (a + c)) + math.hypot(0.5 * (a - c), values[HESS_XY])
            if not math.isfinite(curvature):
                status[b] = ESCAPED  # on an actuator: no descent is defined
                break
            gx = values[GRAD_X]
            gy = values[GRAD_Y]
            h = min(max_step / math.sqrt(gx * gx + gy * gy), step_fraction / curvature)
            x -= h * gx
            y -= h * gy
    return status
