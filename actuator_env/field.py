"""The inverse-square potential field of an actuator network: one batched kernel.

Actuator ``i`` at ``x_i`` with amplitude ``a_i`` contributes ``U_i(x) = k a_i / |x - x_i|^2`` (paper
Eq. 1); the field is their sum (Eq. 2). Every function here is batched over points and is the single
implementation used by the environment, the vector environment and the planner's capture regions.

Shapes: ``points (B, 2)``; ``actuators (n, 2)`` shared by all points or ``(B, n, 2)`` one layout per
point; ``amplitudes (n,)`` or ``(B, n)``; ``strength`` is the field constant ``k`` [units^4/time].
The field is singular at an actuator: there the values are infinite, as the model says.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _offsets(points: ArrayLike, actuators: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Return ``x - x_i`` ``(B, n, 2)`` and the squared distances ``(B, n)``."""
    pts = np.asarray(points, dtype=np.float64)
    act = np.asarray(actuators, dtype=np.float64)
    delta = pts[:, None, :] - (act[None, :, :] if act.ndim == 2 else act)
    return delta, np.einsum("bnj,bnj->bn", delta, delta)


def _amplitudes(amplitudes: ArrayLike) -> FloatArray:
    """Broadcastable amplitudes ``(1, n)`` or ``(B, n)``."""
    amp = np.asarray(amplitudes, dtype=np.float64)
    return amp[None, :] if amp.ndim == 1 else amp


def potential(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Field value ``U(x) = k sum_i a_i / |x - x_i|^2`` at each point, shape ``(B,)``."""
    _, dist2 = _offsets(points, actuators)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(strength * np.sum(_amplitudes(amplitudes) / dist2, axis=1))


def gradient(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Gradient ``grad U(x) = -2k sum_i a_i (x - x_i) / |x - x_i|^4`` at each point, shape ``(B, 2)``.

    The element's noise-free velocity is ``-gradient``: radially away from a repulsive actuator at
    speed ``2 k a / d^3``.
    """
    delta, dist2 = _offsets(points, actuators)
    with np.errstate(divide="ignore", invalid="ignore"):
        weight = -2.0 * strength * _amplitudes(amplitudes) / (dist2 * dist2)  # (B, n)
    return np.asarray(np.einsum("bn,bnj->bj", weight, delta))


def hessian(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Hessian ``sum_i (2 k a_i / d_i^4)(4 u_i u_i^T - I)`` at each point, shape ``(B, 2, 2)``.

    ``u_i`` is the unit vector from actuator ``i`` to the point and ``d_i`` its distance.
    """
    delta, dist2 = _offsets(points, actuators)
    amp = _amplitudes(amplitudes)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = 2.0 * strength * amp / (dist2 * dist2)  # (B, n)
        outer = np.einsum("bni,bnj->bnij", delta, delta) / dist2[..., None, None]  # u u^T
    identity = np.eye(2)
    return np.asarray(np.einsum("bn,bnij->bij", scale, 4.0 * outer - identity))


def stiffness_bound(points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float) -> FloatArray:
    """Upper bound on the spectral norm of the Hessian at each point, shape ``(B,)``.

    Each term ``(2 k a_i / d_i^4)(4 u u^T - I)`` has eigenvalues ``3`` and ``-1`` times its scale, so
    ``sum_i 6 k |a_i| / d_i^4`` bounds the local Lipschitz constant of the velocity field. The
    integrator limits its substep so that this times the substep stays small (stable, accurate Euler).
    """
    _, dist2 = _offsets(points, actuators)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(6.0 * strength * np.sum(np.abs(_amplitudes(amplitudes)) / (dist2 * dist2), axis=1))


def nearest_distance(points: ArrayLike, actuators: ArrayLike) -> FloatArray:
    """Distance from each point to its nearest actuator, shape ``(B,)``."""
    _, dist2 = _offsets(points, actuators)
    return np.asarray(np.sqrt(np.min(dist2, axis=1)))


def flow_terms(
    points: ArrayLike, actuators: ArrayLike, amplitudes: ArrayLike, strength: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Gradient ``(B, 2)``, stiffness bound ``(B,)`` and nearest-actuator distance ``(B,)`` at once.

    The integrator needs all three every substep; this computes the offsets a single time. The values
    equal those of :func:`gradient`, :func:`stiffness_bound` and :func:`nearest_distance`.
    """
    delta, dist2 = _offsets(points, actuators)
    amp = _amplitudes(amplitudes)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_d4 = 1.0 / (dist2 * dist2)
    grad = np.einsum("bn,bnj->bj", -2.0 * strength * amp * inv_d4, delta)
    stiffness = 6.0 * strength * np.sum(np.abs(amp) * inv_d4, axis=1)
    return grad, stiffness, np.sqrt(np.min(dist2, axis=1))
