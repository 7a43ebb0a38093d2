"""Batched planar geometry: segments against polygon edges, points in polygons, polygon checks.

Polygons are ``(m, 2)`` vertex arrays in order (either orientation), implicitly closed. Obstacle edges
are stored as start and end points ``(E, 2)`` each, or ``(B, E, 2)`` when every batch row has its own
obstacles (padded rows are masked out with ``edge_mask (B, E)``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from actuator_env.physics import kernel

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
# Relative tolerance of the on-edge test in points_in_polygon (rounding in the cross product).
ON_EDGE_TOLERANCE = 1e-12


def cross2(a: FloatArray, b: FloatArray) -> FloatArray:
    """z-component of the cross product of 2-vectors along the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def polygon_edges(polygons: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Start and end points ``(E, 2)`` of every edge of the polygons, concatenated."""
    if not polygons:
        empty = np.zeros((0, 2))
        return empty, empty.copy()
    starts = np.concatenate([np.asarray(p, dtype=np.float64) for p in polygons])
    ends = np.concatenate([np.roll(np.asarray(p, dtype=np.float64), -1, axis=0) for p in polygons])
    return starts, ends


def segment_hits(
    p: ArrayLike,
    q: ArrayLike,
    edge_start: ArrayLike,
    edge_end: ArrayLike,
    edge_mask: ArrayLike | None = None,
) -> FloatArray:
    """First parameter ``t`` in [0, 1] where segment ``p + t (q - p)`` meets an edge, else ``inf``.

    Args:
        p, q: Segment endpoints ``(B, 2)``.
        edge_start, edge_end: Edges ``(E, 2)`` shared by all rows, or ``(B, E, 2)``.
        edge_mask: ``(B, E)`` booleans, False for padding edges; ``None`` means all edges are real.

    Returns:
        ``(B,)`` the smallest ``t`` of a proper or touching intersection. Collinear overlaps (moving
        along an edge) do not count as entering the obstacle.
    """
    p = np.atleast_2d(np.asarray(p, dtype=np.float64))
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    a = np.asarray(edge_start, dtype=np.float64)
    b = np.asarray(edge_end, dtype=np.float64)
    batch, edges = p.shape[0], a.shape[-2]
    mask = np.ones((batch, edges), dtype=bool) if edge_mask is None else np.asarray(edge_mask, dtype=bool)
    return np.asarray(
        kernel.first_hits_batch(
            p,
            q,
            np.broadcast_to(a, (batch, edges, 2)),
            np.broadcast_to(b, (batch, edges, 2)),
            np.broadcast_to(mask, (batch, edges)),
        )
    )


def points_in_polygon(points: ArrayLike, polygon: ArrayLike) -> BoolArray:
    """Whether each point ``(B, 2)`` lies in the closed ``polygon (m, 2)``: inside or on its boundary.

    The one containment rule of the project: obstacles are closed sets. The kernel stops an element
    that touches an edge (a collision), scenario validation rejects a start or goal on an edge, and
    the generators never draw one there. Interior by the even-odd rule; boundary by exact
    collinearity within the edge's extent (up to :data:`ON_EDGE_TOLERANCE` of the edge's squared length).
    """
    pts = np.asarray(points, dtype=np.float64)
    poly = np.asarray(polygon, dtype=np.float64)
    x, y = pts[:, 0:1], pts[:, 1:2]  # (B, 1)
    x0, y0 = poly[:, 0], poly[:, 1]  # (m,)
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    straddles = (y0 > y) != (y1 > y)  # (B, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    crossings = straddles & (x < x_cross)
    interior = np.count_nonzero(crossings, axis=1) % 2 == 1
    ex, ey = x1 - x0, y1 - y0
    cross = ex * (y - y0) - ey * (x - x0)
    within = (
        (np.minimum(x0, x1) <= x) & (x <= np.maximum(x0, x1)) & (np.minimum(y0, y1) <= y) & (y <= np.maximum(y0, y1))
    )
    on_edge = (np.abs(cross) <= ON_EDGE_TOLERANCE * (ex * ex + ey * ey)) & within
    return np.asarray(interior | on_edge.any(axis=1))


def points_in_any_polygon(points: ArrayLike, polygons: Sequence[FloatArray]) -> BoolArray:
    """Whether each point ``(B, 2)`` lies inside at least one of ``polygons``."""
    pts = np.asarray(points, dtype=np.float64)
    inside = np.zeros(pts.shape[0], dtype=bool)
    for poly in polygons:
        inside |= points_in_polygon(pts, poly)
    return inside


def signed_area(polygon: ArrayLike) -> float:
    """Signed area of a polygon ``(m, 2)``: positive when its vertices run counter-clockwise."""
    poly = np.asarray(polygon, dtype=np.float64)
    return 0.5 * float(np.sum(cross2(poly, np.roll(poly, -1, axis=0))))


def self_intersection(polygon: ArrayLike) -> tuple[int, int] | None:
    """The first pair of non-adjacent edges of ``polygon (m, 2)`` that meet, or ``None`` if simple."""
    poly = np.asarray(polygon, dtype=np.float64)
    m = poly.shape[0]
    starts, ends = poly, np.roll(poly, -1, axis=0)
    for i in range(m):
        t = _edge_pair_hits(starts[i], ends[i], starts, ends)
        for j in np.flatnonzero(t):
            adjacent = j == i or (j - i) % m in (1, m - 1)
            if not adjacent:
                return (i, int(j))
    return None


def _edge_pair_hits(p: FloatArray, q: FloatArray, a: FloatArray, b: FloatArray) -> BoolArray:
    """Whether segment ``p q`` meets each segment ``a_j b_j``, collinear overlaps included."""
    r, s = q - p, b - a
    ap = a - p
    denom = cross2(np.broadcast_to(r, s.shape), s)
    num_t, num_u = cross2(ap, s), cross2(ap, np.broadcast_to(r, s.shape))
    with np.errstate(divide="ignore", invalid="ignore"):
        t, u = num_t / denom, num_u / denom
    proper = (denom != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    # Collinear: both cross products vanish; overlap when projections intersect.
    collinear = (denom == 0.0) & (num_u == 0.0)
    rr = float(r @ r)
    if rr > 0.0:
        t0 = (ap @ r) / rr
        t1 = ((b - p) @ r) / rr
        overlap = (np.maximum(t0, t1) >= 0.0) & (np.minimum(t0, t1) <= 1.0)
    else:
        overlap = np.zeros(a.shape[0], dtype=bool)
    return np.asarray(proper | (collinear & overlap))


def segments_intersect_polygon(p: FloatArray, q: FloatArray, polygon: FloatArray) -> bool:
    """Whether the closed segment ``p q`` touches the closed polygon (edge contact or inside)."""
    starts, ends = polygon, np.roll(polygon, -1, axis=0)
    if bool(np.any(_edge_pair_hits(p, q, starts, ends))):
        return True
    return bool(points_in_polygon(np.stack([p, q]), polygon).any())


def triangle_intersects_polygon(triangle: ArrayLike, polygon: ArrayLike) -> bool:
    """Exact test: does the closed triangle ``(3, 2)`` share any point with the closed polygon?

    True when an edge of one meets an edge of the other, or one contains a vertex of the other.
    """
    tri = np.asarray(triangle, dtype=np.float64)
    poly = np.asarray(polygon, dtype=np.float64)
    for i in range(3):
        if segments_intersect_polygon(tri[i], tri[(i + 1) % 3], poly):
            return True
    return bool(points_in_polygon(poly[:1], tri).any())
