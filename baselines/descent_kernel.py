"""Compiled noise-free descent of one cage or squeeze field from many points (capture regions).

The planner's own numerical routine, on the environment's field kernel
(:func:`actuator_env.physics.kernel.field_at`): only the path matters here, not its timing, so it
takes the largest stable Euler steps rather than integrating time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from actuator_env.physics.kernel import GRAD_X, GRAD_Y, HESS_XX, HESS_XY, HESS_YY, field_at

F = TypeVar("F", bound=Callable[..., Any])
# Not cached on disk: numba's cache is keyed by this file alone, and would keep using the field law
# of an older actuator_env/physics/kernel.py after that file changed (compiling takes ~1 s).
jit_uncached = cast(Callable[[F], F], numba.njit(cache=False, error_model="numpy", nogil=True))

# Descent outcomes of descend_batch.
CAPTURED, ESCAPED, UNRESOLVED = 1, 0, -1


@jit_uncached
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
