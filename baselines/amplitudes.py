"""Amplitudes that place a local minimum of the field at a chosen goal (Cage and Squeeze steps).

For a triangle of actuators ``x_1, x_2, x_3`` and a goal ``g`` inside it with barycentric
coordinates ``lambda_i`` and distances ``d_i``, ``grad U(g) = 0`` holds exactly when
``a_i = c lambda_i d_i^4`` (the null space of the paper's Eq. 6 in closed form). The Hessian there is
``2ck (4M - I)`` with ``M = sum_i lambda_i u_i u_i^T``, so ``g`` is a minimum iff ``lambda_min(M) > 1/4``.
With more than three actuators the amplitudes form a cone; :func:`general_squeeze` searches it (the
linear program of :func:`actuator_env.physics.holdability.holdability`) for a minimum that three
actuators cannot hold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from actuator_env.physics.field import gradient, hessian
from actuator_env.physics.holdability import holdability
from baselines.triangulation import barycentric

FloatArray = NDArray[np.float64]

MINIMUM_THRESHOLD = 0.25  # lambda_min(M) above this <=> positive-definite Hessian
STATIONARY_TOLERANCE = 1e-6  # |grad U(g)| relative to the largest single-actuator term
# Feedback against the drift while a squeeze holds the goal (PCS's hold-feedback extension and
# GreedySqueeze): corrections start beyond this fraction of the goal tolerance, with one actuator's
# amplitude raised or lowered by one of these levels (geometric: fractions of a unit near the goal).
CORRECTION_FRACTION = 0.5
CORRECTION_LEVELS = (0.3, 0.1, 0.03, 0.01)


def cage_amplitudes(corners: FloatArray, goal: ArrayLike) -> FloatArray:
    """Amplitudes ``(3,)`` of a triangle's actuators making ``goal`` a critical point, max 1.

    Args:
        corners: Triangle vertices ``(3, 2)`` [units].
        goal: A point ``(2,)`` strictly inside the triangle.

    Raises:
        ValueError: ``goal`` is not strictly inside the triangle.
    """
    g = np.asarray(goal, dtype=np.float64)
    lam = barycentric(corners, g)[0]
    if np.any(lam <= 0):
        raise ValueError(f"goal {g.tolist()} is not strictly inside the triangle {corners.tolist()}")
    weights = lam * np.sum((g - corners) ** 2, axis=1) ** 2
    return np.asarray(weights / weights.max())


def minimum_matrix(corners: FloatArray, goals: ArrayLike) -> FloatArray:
    """``M = sum_i lambda_i u_i u_i^T`` ``(B, 2, 2)`` at each goal ``(B, 2)`` of one triangle."""
    g = np.atleast_2d(np.asarray(goals, dtype=np.float64))
    lam = barycentric(corners, g)  # (B, 3)
    u = g[:, None, :] - corners[None]  # (B, 3, 2)
    with np.errstate(invalid="ignore", divide="ignore"):  # a goal on a vertex has no direction: NaN
        u /= np.linalg.norm(u, axis=2, keepdims=True)
    return np.asarray(np.einsum("bk,bki,bkj->bij", lam, u, u))


def minimum_margin(corners: FloatArray, goals: ArrayLike) -> FloatArray:
    """``lambda_min(M) - 1/4`` ``(B,)``: positive exactly where a 3-actuator cage holds the goal.

    Points outside the triangle get ``-inf`` (no positive amplitudes exist there).
    """
    g = np.atleast_2d(np.asarray(goals, dtype=np.float64))
    inside = np.all(barycentric(corners, g) > 0, axis=1)
    margin = np.full(g.shape[0], -np.inf)
    if inside.any():
        margin[inside] = np.linalg.eigvalsh(minimum_matrix(corners, g[inside]))[:, 0] - MINIMUM_THRESHOLD
    return margin


def feasible_region(corners: FloatArray, points: ArrayLike) -> NDArray[np.bool_]:
    """Whether a 3-actuator cage can hold a minimum at each point ``(B, 2)`` (no simulation needed)."""
    return np.asarray(minimum_margin(corners, points) > 0)


@dataclass(frozen=True)
class Squeeze:
    """Amplitudes that hold a strict local minimum at a goal.

    Attributes:
        amplitudes: ``(n,)`` for every actuator of the scenario (zero for those not used).
        min_eigenvalue: Smallest Hessian eigenvalue at the goal [1/time]; > 0.
    """

    amplitudes: FloatArray
    min_eigenvalue: float


def general_squeeze(
    actuators: FloatArray,
    goal: ArrayLike,
    strength: float,
    candidates: ArrayLike | None = None,
) -> Squeeze | None:
    """Non-negative amplitudes (max 1) with ``grad U(goal) = 0`` and the stiffest positive-definite
    Hessian: :func:`actuator_env.physics.holdability.holdability` over the ``candidates``, verified
    with the field kernel.

    Args:
        actuators: ``(n, 2)`` all actuator positions [units].
        goal: ``(2,)`` the point to hold.
        strength: Field constant ``k``.
        candidates: Indices of the actuators allowed to be on (default: all).

    Returns:
        A :class:`Squeeze`, or ``None`` when no such amplitudes exist among the candidates.
    """
    g = np.asarray(goal, dtype=np.float64)
    idx = np.arange(actuators.shape[0]) if candidates is None else np.asarray(candidates, dtype=np.int64)
    held = holdability(g, actuators[idx], strength)
    if not held.holdable:
        return None
    amplitudes = np.zeros(actuators.shape[0])
    amplitudes[idx] = held.amplitudes / held.amplitudes.max()
    return _verified(actuators, g, amplitudes, strength)


def squeeze_from_cage(actuators: FloatArray, simplex: ArrayLike, goal: ArrayLike, strength: float) -> Squeeze | None:
    """The closed-form 3-actuator squeeze of a triangle, verified, or ``None`` if infeasible."""
    tri = np.asarray(simplex, dtype=np.int64)
    g = np.asarray(goal, dtype=np.float64)
    corners = actuators[tri]
    if not feasible_region(corners, g[None])[0]:
        return None
    amplitudes = np.zeros(actuators.shape[0])
    amplitudes[tri] = cage_amplitudes(corners, g)
    return _verified(actuators, g, amplitudes, strength)


def _verified(actuators: FloatArray, goal: FloatArray, amplitudes: FloatArray, strength: float) -> Squeeze | None:
    """Check stationarity and positive curvature with the field kernel itself."""
    grad = gradient(goal[None], actuators, amplitudes, strength)[0]
    d2 = np.sum((goal - actuators) ** 2, axis=1)
    term_scale = np.max(2.0 * strength * np.abs(amplitudes) / d2**1.5)
    if np.linalg.norm(grad) > STATIONARY_TOLERANCE * term_scale:
        return None
    eig = float(np.linalg.eigvalsh(hessian(goal[None], actuators, amplitudes, strength)[0])[0])
    if eig <= 0:
        return None
    return Squeeze(amplitudes=amplitudes, min_eigenvalue=eig)


def corrections(squeeze: FloatArray, levels: tuple[float, ...] = CORRECTION_LEVELS) -> FloatArray:
    """``(1 + 2 n L, n)`` candidate amplitudes: ``squeeze (n,)`` itself, then with one actuator raised
    by each of the ``L`` levels, then lowered (lowering corrects too: the stiffest squeeze has
    actuators at 1 already), clipped to [0, 1]."""
    n = squeeze.shape[0]
    extra = (np.asarray(levels)[:, None, None] * np.eye(n)[None]).reshape(-1, n)
    return np.clip(np.vstack([squeeze[None], squeeze[None] + extra, squeeze[None] - extra]), 0.0, 1.0)
