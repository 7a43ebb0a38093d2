"""The inverse-square potential field of an actuator network, evaluated by the compiled kernel.

Actuator ``i`` at ``x_i`` with amplitude ``a_i`` contributes ``U_i(x) = k a_i / |x - x_i|^2`` (paper
Eq. 1); the field is their sum (Eq. 2). The values come from :func:`actuator_env.physics.kernel.field_at`,
the single implementation used by the environment, the vector environment and the planner.

Shapes: ``points (B, 2)``; ``actuators (n, 2)`` shared by all points or ``(B, n, 2)`` one layout per
point; ``amplitudes (n,)`` or ``(B, n)``; ``strength`` is the field constant ``k`` [units^4/time].
The field is singular at an actuator that is on: there the values are infinite (or NaN for the
direction of the gradient), as the model says. An actuator that is off contributes nothing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from actuator_env.physics import kernel

FloatArray = NDArray[np.float64]


def _evaluate(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """The kernel's values ``(B, kernel.FIELD_VALUES)`` at each point."""
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    act = np.asarray(actuators, dtype=np.float64)
    amp = np.asarray(amplitudes, dtype=np.float64)
    batch = pts.shape[0]
    act = np.broadcast_to(act, (batch, *act.shape[-2:]))
    amp = np.broadcast_to(amp, (batch, amp.shape[-1]))
    return np.asarray(kernel.field_batch(pts, act, amp, float(strength)))


def potential(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Field value ``U(x) = k sum_i a_i / |x - x_i|^2`` at each point, shape ``(B,)``."""
    return _evaluate(points, actuators, amplitudes, strength)[:, kernel.POTENTIAL].copy()


def gradient(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Gradient ``grad U(x) = -2k sum_i a_i (x - x_i) / |x - x_i|^4`` at each point, shape ``(B, 2)``.

    The element's noise-free velocity is ``-gradient``: radially away from a repulsive actuator at
    speed ``2 k a / d^3``.
    """
    return _evaluate(points, actuators, amplitudes, strength)[:, kernel.GRAD_X : kernel.GRAD_Y + 1].copy()


def hessian(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Hessian ``sum_i (2 k a_i / d_i^4)(4 u_i u_i^T - I)`` at each point, shape ``(B, 2, 2)``.

    ``u_i`` is the unit vector from actuator ``i`` to the point and ``d_i`` its distance.
    """
    values = _evaluate(points, actuators, amplitudes, strength)
    xx, xy, yy = values[:, kernel.HESS_XX], values[:, kernel.HESS_XY], values[:, kernel.HESS_YY]
    return np.stack([np.stack([xx, xy], axis=1), np.stack([xy, yy], axis=1)], axis=1)


def stiffness_bound(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Upper bound ``sum_i 6 k |a_i| / d_i^4`` on the Hessian's spectral norm at each point, ``(B,)``.

    Each term ``(2 k a_i / d_i^4)(4 u u^T - I)`` has eigenvalues ``3`` and ``-1`` times its scale, so
    the sum bounds the local Lipschitz constant of the velocity field. The integrator limits its
    substep so that this times the substep stays small (stable, accurate Euler).
    """
    return _evaluate(points, actuators, amplitudes, strength)[:, kernel.STIFFNESS].copy()


def nearest_distance(points: ArrayLike, actuators: ArrayLike) -> FloatArray:
    """Distance from each point to its nearest actuator, shape ``(B,)``."""
    act = np.asarray(actuators, dtype=np.float64)
    values = _evaluate(points, act, np.zeros(act.shape[-2]), 0.0)
    return np.sqrt(values[:, kernel.NEAREST_SQ])
