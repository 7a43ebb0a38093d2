"""Holdability: can non-negative amplitudes of a layout's actuators make a point a strict minimum?

At a point g, actuator i contributes the gradient ``-w_i a_i (g - x_i)`` and the Hessian
``w_i a_i (4 u_i u_i^T - I)`` with ``w_i = 2k / d_i^4`` and ``u_i = (g - x_i) / d_i`` — both linear in the
amplitudes. So "g is a minimum" is: ``sum_i w_i a_i (g - x_i) = 0`` (g is a critical point) and
``H(a)`` positive definite. :func:`holdability` maximizes the Hessian's smallest eigenvalue — the
*rate* at which the noise-free element returns to g, ``dx/dt ~ -H (x - g)`` — over all ``a`` in
[0, 1]^n (every actuator of the layout, not only a triangle's three) by a linear program: the
eigenvalue is bounded below by ``v^T H v`` over :data:`DIRECTIONS` unit vectors ``v`` spread over a half
turn, and the exact eigenvalue of the optimum is reported.

With repulsive amplitudes a minimum must lie inside the convex hull of the actuators that are on; near
a hull edge the normal eigenvalue turns negative. Points within ``min_distance`` of an actuator are
not holdable (the element would be inside or against it).

The LP is solved by HiGHS through its own Python interface (``highspy``): the solver and options
``scipy.optimize.linprog(method="highs")`` uses (dual simplex, presolve on), without linprog's
per-call checks, which cost three times the solve (planning solves thousands of these LPs per
layout). With highspy 1.12 (the HiGHS scipy 1.17 bundles) and 1.16 the solutions equal linprog's
bit for bit (``tests/test_holdability.py``).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import highspy
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

# Directions of the eigenvalue bound: 16 over a half turn bound lambda_min within cos(pi/32)-ish of
# the truth; the exact eigenvalue of the LP's optimum is what is reported.
DIRECTIONS = 16
# Rates below this [1/time] count as zero (the LP's own tolerance).
RATE_EPSILON = 1e-9
# HiGHS's simplex_strategy for the dual simplex (what scipy's linprog(method="highs") asks for).
DUAL_SIMPLEX = 1
_SOLVERS = threading.local()  # one HiGHS solver per thread (_solver)


@dataclass(frozen=True)
class Holdability:
    """Whether a point can be made a strict minimum, and how strongly.

    Attributes:
        point: ``(2,)`` [units].
        rate: The largest achievable smallest Hessian eigenvalue [1/time] (``<= 0``: not holdable).
        amplitudes: ``(n,)`` in [0, 1] achieving it (zeros when not holdable).
    """

    point: FloatArray
    rate: float
    amplitudes: FloatArray

    @property
    def holdable(self) -> bool:
        """True when some non-negative amplitudes make the point a strict minimum."""
        return self.rate > RATE_EPSILON

    @property
    def time_constant(self) -> float:
        """``1 / rate`` [time]: the noise-free distance to the point shrinks by e in this time (inf if
        not holdable)."""
        return 1.0 / self.rate if self.holdable else math.inf

    def settling_time(self, start_distance: float, tolerance: float) -> float:
        """Time [time] for the linearized noise-free descent to bring the element from
        ``start_distance`` to ``tolerance`` [units] of the point: ``ln(start / tolerance) / rate``."""
        if start_distance <= tolerance:
            return 0.0
        return math.log(start_distance / tolerance) / self.rate if self.holdable else math.inf


def field_terms(point: ArrayLike, actuators: ArrayLike, strength: float) -> tuple[FloatArray, FloatArray]:
    """Per-actuator gradient ``(2, n)`` and Hessian ``(n, 2, 2)`` at ``point`` for unit amplitudes.

    ``grad U(g) = G a`` and ``H(g) = sum_i a_i Hs[i]``.
    """
    g = np.asarray(point, dtype=np.float64)
    x = np.asarray(actuators, dtype=np.float64)
    offset = g[None] - x  # (n, 2)
    d2 = np.einsum("ij,ij->i", offset, offset)
    w = 2.0 * strength / (d2 * d2)  # 2k / d^4
    gradient = (-w[:, None] * offset).T  # (2, n)
    outer = np.einsum("ij,ik->ijk", offset, offset) / d2[:, None, None]
    hessians = w[:, None, None] * (4.0 * outer - np.eye(2)[None])
    return gradient, hessians


def holdability(point: ArrayLike, actuators: ArrayLike, strength: float, min_distance: float = 1.0) -> Holdability:
    """The largest minimum rate of ``point`` over non-negative amplitudes of all ``actuators (n, 2)``.

    Args:
        point: ``(2,)`` [units].
        actuators: ``(n, 2)`` [units].
        strength: Field constant ``k`` [units^4/time].
        min_distance: Points this close to an actuator [units] are not holdable.
    """
    g = np.asarray(point, dtype=np.float64)
    x = np.asarray(actuators, dtype=np.float64)
    n = x.shape[0]
    none = Holdability(g, 0.0, np.zeros(n))
    if np.min(np.linalg.norm(x - g, axis=1)) < min_distance:
        return none
    gradient, hessians = field_terms(g, x, strength)
    solution = max_last_variable(*rate_lp(gradient, hessians))
    if solution is None or solution[-1] <= RATE_EPSILON:
        return none
    amplitudes = np.clip(solution[:n], 0.0, 1.0)
    hessian = np.einsum("i,ijk->jk", amplitudes, hessians)
    rate = float(np.linalg.eigvalsh(hessian)[0])
    return Holdability(g, rate, amplitudes) if rate > RATE_EPSILON else none


def rate_lp(gradient: FloatArray, hessians: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The rate LP of :func:`holdability` from :func:`field_terms`' ``gradient (2, n)`` and
    ``hessians (n, 2, 2)``, as :func:`max_last_variable` takes it: ``upper (K, n + 1)`` and
    ``equality (2, n + 1)`` over the variables ``(a_1..a_n, t)``."""
    angles = np.linspace(0.0, math.pi, DIRECTIONS, endpoint=False)
    v = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (K, 2)
    curvature = np.einsum("kj,ijl,kl->ki", v, hessians, v)  # (K, n): v^T H_i v
    # Maximize t subject to t - v_k^T H(a) v_k <= 0, G a = 0, 0 <= a <= 1.
    scale = float(np.abs(curvature).max())  # keeps the LP well scaled across layouts and k
    upper = np.hstack([-curvature / scale, np.ones((DIRECTIONS, 1))])
    equality = np.hstack([gradient / np.abs(gradient).max(), np.zeros((2, 1))])
    return upper, equality


def _solver() -> highspy.Highs:
    """This thread's HiGHS solver, made once: building one costs half a solve. Each LP is passed
    anew and the solver's basis and solution cleared first, so no solve starts from another's."""
    solver: highspy.Highs | None = getattr(_SOLVERS, "solver", None)
    if solver is None:
        solver = highspy.Highs()
        solver.setOptionValue("output_flag", False)
        solver.setOptionValue("presolve", "on")
        solver.setOptionValue("simplex_strategy", DUAL_SIMPLEX)
        _SOLVERS.solver = solver
    return solver


def max_last_variable(upper: FloatArray, equality: FloatArray) -> FloatArray | None:
    """The solution ``(n + 1,)`` of: maximize ``x[-1]`` subject to ``upper @ x <= 0`` (``upper``:
    ``(K, n + 1)``), ``equality @ x = 0`` (``(E, n + 1)``), ``0 <= x[:n] <= 1`` and ``x[-1]`` free;
    ``None`` unless HiGHS reports an optimum."""
    n = upper.shape[1] - 1
    columns = np.vstack([upper, equality]).T  # (n + 1, rows): the matrix column by column
    rows = columns.shape[1]
    nonzero = columns != 0.0  # the explicit zeros left out, as scipy's sparse matrices leave them
    counts = nonzero.sum(axis=1)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n + 1, rows
    cost, lower, upper_bound = np.zeros(n + 1), np.zeros(n + 1), np.ones(n + 1)
    cost[n], lower[n], upper_bound[n] = -1.0, -highspy.kHighsInf, highspy.kHighsInf  # maximize the free x[n]
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = cost, lower, upper_bound
    row_lower = np.zeros(rows)
    row_lower[: upper.shape[0]] = -highspy.kHighsInf
    lp.row_lower_, lp.row_upper_ = row_lower, np.zeros(rows)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = n + 1, rows
    starts = np.zeros(n + 2, dtype=np.int64)
    np.cumsum(counts, out=starts[1:])
    lp.a_matrix_.start_ = starts
    lp.a_matrix_.index_ = np.nonzero(nonzero)[1]
    lp.a_matrix_.value_ = columns[nonzero]
    solver = _solver()
    solver.clearSolver()
    solver.passModel(lp)
    solver.run()
    if solver.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    return np.array(solver.getSolution().col_value)


def holdability_map(
    actuators: ArrayLike, strength: float, bounds: tuple[float, float, float, float], spacing: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rates on a grid over ``bounds`` with ``spacing`` [units]: x ``(W,)``, y ``(H,)``, rate ``(H, W)``."""
    xmin, ymin, xmax, ymax = bounds
    xs = np.arange(xmin + spacing / 2, xmax, spacing)
    ys = np.arange(ymin + spacing / 2, ymax, spacing)
    rates = np.array([[holdability((px, py), actuators, strength).rate for px in xs] for py in ys])
    return xs, ys, rates
