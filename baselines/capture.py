"""Capture regions: which points the noise-free descent of a cage field brings to its goal.

One batched descent (:func:`baselines.descent_kernel.descend_batch`, on the environment's field kernel)
moves all query points. Only the path
matters, not its timing, so the descent takes the largest stable Euler steps: each moves at most
``max_step`` units and satisfies ``h ||H(x)|| <= step_fraction`` with the exact Hessian, which lets a
point near the minimum converge in a handful of steps instead of hundreds of time units. A point
stops early once it is within ``tolerance`` of the goal (captured) or leaves the triangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import distance_transform_edt

from baselines import descent_kernel
from baselines.descent_kernel import CAPTURED, ESCAPED, UNRESOLVED
from baselines.triangulation import barycentric, barycentric_matrix

FloatArray = NDArray[np.float64]

__all__ = ["CAPTURED", "ESCAPED", "UNRESOLVED", "CaptureMap", "DescentSettings", "descend"]


@dataclass(frozen=True)
class DescentSettings:
    """Numerical settings of the capture-region descent.

    Attributes:
        max_step: Largest displacement of one step [units].
        step_fraction: Bound on ``h ||H||`` per step (< 2 for a stable Euler step near the minimum).
        tolerance: Distance to the goal [units] that counts as captured.
        exit_margin: Barycentric coordinate below ``-exit_margin`` counts as having left the triangle.
        max_steps: Steps after which a point still moving is reported unresolved.
    """

    max_step: float = 0.5
    step_fraction: float = 0.5
    tolerance: float = 0.5
    exit_margin: float = 1e-9
    max_steps: int = 2_000


def descend(
    points: ArrayLike,
    actuators: FloatArray,
    amplitudes: ArrayLike,
    goal: ArrayLike,
    strength: float,
    region: FloatArray,
    settings: DescentSettings | None = None,
) -> NDArray[np.int64]:
    """Follow the noise-free descent of a cage or squeeze field from every point ``(B, 2)``.

    Args:
        points: Start points ``(B, 2)`` [units].
        actuators: Positions ``(m, 2)`` of the actuators that are on (the others add nothing).
        amplitudes: Their amplitudes ``(m,)``.
        goal: The minimum ``(2,)`` the field holds.
        strength: Field constant ``k``.
        region: The triangle ``(3, 2)`` a point must stay in to count as captured.
        settings: Numerical settings.

    Returns:
        ``(B,)`` :data:`CAPTURED`, :data:`ESCAPED` (left the triangle) or :data:`UNRESOLVED`.
    """
    cfg = settings or DescentSettings()
    return np.asarray(
        descent_kernel.descend_batch(
            np.ascontiguousarray(np.array(points, dtype=np.float64, ndmin=2)),
            np.ascontiguousarray(actuators, dtype=np.float64),
            np.ascontiguousarray(amplitudes, dtype=np.float64),
            np.asarray(goal, dtype=np.float64),
            float(strength),
            barycentric_matrix(np.asarray(region, dtype=np.float64)),
            cfg.max_step,
            cfg.step_fraction,
            cfg.tolerance,
            cfg.exit_margin,
            cfg.max_steps,
        )
    )


@dataclass(frozen=True)
class CaptureMap:
    """The capture region of one cage on a grid, with each point's depth inside it.

    ``depth`` is the distance [units] from a grid point to the nearest grid point that is not
    captured (0 outside the region): a controller that switches to a cage only at some depth is
    robust to noise of that size.

    Attributes:
        xs, ys: Grid coordinates ``(C,)`` and ``(R,)`` [units], evenly spaced.
        interior: ``(R, C)`` booleans, True inside the triangle.
        captured: ``(R, C)`` booleans.
        depth: ``(R, C)`` [units].
    """

    xs: FloatArray
    ys: FloatArray
    interior: NDArray[np.bool_]
    captured: NDArray[np.bool_]
    depth: FloatArray

    @property
    def fraction(self) -> float:
        """Fraction of the triangle's interior grid points that are captured."""
        return float(self.captured.sum() / max(int(self.interior.sum()), 1))

    @classmethod
    def build(
        cls,
        corners: FloatArray,
        amplitudes: ArrayLike,
        goal: ArrayLike,
        strength: float,
        spacing: float = 1.0,
        settings: DescentSettings | None = None,
    ) -> CaptureMap:
        """One batched descent over a grid of ``spacing`` [units] covering the triangle."""
        lo, hi = corners.min(axis=0) - spacing, corners.max(axis=0) + spacing
        xs = np.arange(lo[0], hi[0] + spacing, spacing)
        ys = np.arange(lo[1], hi[1] + spacing, spacing)
        grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        status = np.full(grid.shape[0], ESCAPED, dtype=np.int64)
        inside = np.all(barycentric(corners, grid) > 0, axis=1)
        status[inside] = descend(grid[inside], corners, amplitudes, goal, strength, corners, settings)
        captured = (status == CAPTURED).reshape(ys.size, xs.size)
        depth = distance_transform_edt(captured) * spacing
        interior = inside.reshape(ys.size, xs.size)
        return cls(xs=xs, ys=ys, interior=interior, captured=captured, depth=np.asarray(depth, dtype=np.float64))

    def depth_at(self, points: ArrayLike) -> FloatArray:
        """Depth ``(B,)`` [units] at the grid cell nearest each point; 0 off the grid."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        spacing = self.xs[1] - self.xs[0]
        col = np.rint((pts[:, 0] - self.xs[0]) / spacing).astype(np.int64)
        row = np.rint((pts[:, 1] - self.ys[0]) / spacing).astype(np.int64)
        on_grid = (col >= 0) & (col < self.xs.size) & (row >= 0) & (row < self.ys.size)
        out = np.zeros(pts.shape[0])
        out[on_grid] = self.depth[row[on_grid], col[on_grid]]
        return out
