"""First-order gradient-flow dynamics of the moving element, integrated with adaptive Euler substeps.

The element obeys ``dx/dt = R(theta) (-grad U(x)) + w`` (paper Eq. 3), where ``R(theta)`` rotates the
steepest-descent direction by the heading noise ``theta`` and ``w`` is a diffusion drift; both are
drawn once per environment step and held over it, so a step is an ordinary ODE that the integrator
solves deterministically. Substeps adapt to the field: none moves the element more than
``max_substep_displacement``, and ``h * L <= stiffness_fraction`` where ``L`` bounds the Hessian's norm,
so Euler stays stable and accurate next to an actuator where ``|grad U|`` grows like ``1/d^3``. Every
substep's segment is tested against the obstacle edges, so the element cannot tunnel through a wall.

All functions are batched over ``B`` elements and shared by the single and the vector environment;
the arithmetic is :func:`actuator_env.physics.kernel.integrate_batch`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.physics import kernel
from actuator_env.config import check_fields, require_finite
from actuator_env.errors import ConfigError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

# k such that an amplitude-1 actuator moves the element at 1 unit/time at distance 30: 2k/30^3 = 1.
PAPER_STRENGTH = 30.0**3 / 2.0
# duration, k, max substep displacement, stiffness fraction, actuator radius, speed cap, max substeps, backoff
KernelConstants = tuple[float, float, float, float, float, float, int, float]
# A collided element is left this far [units] before the wall it hit, so it is never inside.
COLLISION_BACKOFF = 1e-6


@dataclass(frozen=True)
class DynamicsParams:
    """Physical and numerical constants of the element's motion.

    Attributes:
        strength: Field constant ``k`` [units^4/time] in ``U_i = k a_i / d^2``.
        dt: Time integrated by one environment step [time].
        actuator_radius: Physical radius of an actuator [units]; entering it is a collision.
        max_speed: Optional cap on the element's speed [units/time]; ``None`` means no cap.
        max_substep_displacement: Largest distance one Euler substep may move the element [units].
        stiffness_fraction: Bound on ``h * L`` per substep (``L``: Hessian norm bound) [-].
        max_substeps: Substeps per environment step after which integration stops and reports it.
    """

    strength: float = PAPER_STRENGTH
    dt: float = 5.0
    actuator_radius: float = 1.0
    max_speed: float | None = None
    max_substep_displacement: float = 0.5
    stiffness_fraction: float = 0.05
    max_substeps: int = 100_000

    def kernel_constants(self, duration: float | None = None) -> KernelConstants:
        """The trailing arguments of the compiled integrators: duration (default ``dt``), ``k``, the
        substep limits, actuator radius, speed cap (``inf`` for none), ``max_substeps``, wall backoff."""
        return (
            float(self.dt if duration is None else duration),
            self.strength,
            self.max_substep_displacement,
            self.stiffness_fraction,
            self.actuator_radius,
            math.inf if self.max_speed is None else self.max_speed,
            self.max_substeps,
            COLLISION_BACKOFF,
        )

    def __post_init__(self) -> None:
        check_fields(
            self,
            "dynamics",
            positive=("strength", "dt", "actuator_radius", "max_substep_displacement", "stiffness_fraction"),
            integers={"max_substeps": 1},
        )
        if self.max_speed is not None:
            object.__setattr__(self, "max_speed", require_finite("dynamics.max_speed", self.max_speed, positive=True))
        if self.max_substep_displacement > self.actuator_radius:
            # The actuator test looks at substep endpoints: a longer substep could jump over one.
            raise ConfigError(
                "dynamics.max_substep_displacement must not exceed dynamics.actuator_radius, got "
                f"{self.max_substep_displacement!r} > {self.actuator_radius!r}"
            )
        if self.stiffness_fraction > 1.0:
            raise ConfigError(
                f"dynamics.stiffness_fraction must be <= 1 for a stable Euler step, got {self.stiffness_fraction!r}"
            )


@dataclass(frozen=True)
class NoiseParams:
    """Deviation from steepest descent (the paper's trajectory-uncertainty cone).

    Both noises take one value per environment step, held for that step; the environments draw them
    from their ``np_random`` in blocks (:class:`actuator_env.scenarios.batch.NoiseBuffer`), a new block at
    every reset.

    Attributes:
        heading_std: Standard deviation of the angle [rad] by which the descent direction is rotated.
        diffusion: Variance rate [units^2/time] of an additive drift: over one step of length ``dt`` the
            displacement it adds has per-axis variance ``diffusion * dt``.
    """

    heading_std: float = 0.15
    diffusion: float = 0.01

    def __post_init__(self) -> None:
        check_fields(self, "noise", nonneg=("heading_std", "diffusion"))

    @property
    def is_deterministic(self) -> bool:
        """True when both noise levels are zero."""
        return self.heading_std == 0.0 and self.diffusion == 0.0

    def scaled(self, level: float) -> NoiseParams:
        """These noise parameters with both standard deviations multiplied by ``level``."""
        level = require_finite("noise level", level, nonneg=True)
        return NoiseParams(heading_std=self.heading_std * level, diffusion=self.diffusion * level**2)

    def sample(self, rng: np.random.Generator, batch: int, dt: float) -> tuple[FloatArray, FloatArray]:
        """Draw heading angles ``(B,)`` [rad] and drift velocities ``(B, 2)`` [units/time].

        Nothing is drawn when a level is zero, so noise-free runs consume no randomness.
        """
        heading = rng.normal(0.0, self.heading_std, size=batch) if self.heading_std > 0 else np.zeros(batch)
        drift = (
            rng.normal(0.0, math.sqrt(self.diffusion / dt), size=(batch, 2))
            if self.diffusion > 0
            else np.zeros((batch, 2))
        )
        return heading, drift


@dataclass(frozen=True)
class StepResult:
    """Outcome of integrating one environment step for ``B`` elements.

    Attributes:
        positions: Final positions ``(B, 2)`` [units].
        collided: ``(B,)`` True where the element hit an obstacle edge (it stops just before it).
        hit_actuator: ``(B,)`` True where the element entered an actuator's radius.
        exited: ``(B,)`` True where the element reached the workspace bounds (it stops on them).
        substeps: ``(B,)`` number of Euler substeps taken.
        truncated: ``(B,)`` True where ``max_substeps`` ran out before ``dt`` was integrated.
    """

    positions: FloatArray
    collided: BoolArray
    hit_actuator: BoolArray
    exited: BoolArray
    substeps: IntArray
    truncated: BoolArray


def integrate(
    positions: FloatArray,
    actuators: FloatArray,
    amplitudes: FloatArray,
    params: DynamicsParams,
    bounds: FloatArray,
    edge_start: FloatArray,
    edge_end: FloatArray,
    edge_mask: BoolArray | None = None,
    heading: FloatArray | None = None,
    drift: FloatArray | None = None,
    duration: float | None = None,
    active: BoolArray | None = None,
) -> StepResult:
    """Integrate ``duration`` (default ``params.dt``) of the element's motion for ``B`` elements.

    Args:
        positions: ``(B, 2)`` start positions [units].
        actuators: ``(B, n, 2)`` actuator positions [units], one layout per element.
        amplitudes: ``(B, n)`` amplitudes held over the step.
        params: Dynamics constants.
        bounds: ``(B, 4)`` workspace ``(xmin, ymin, xmax, ymax)`` per element.
        edge_start, edge_end: ``(B, E, 2)`` obstacle edges per element (padding masked out).
        edge_mask: ``(B, E)`` False for padding edges, or ``None``.
        heading: ``(B,)`` heading-noise angles [rad]; zeros when ``None``.
        drift: ``(B, 2)`` diffusion drift velocities [units/time]; zeros when ``None``.
        duration: Time to integrate [time]; ``params.dt`` when ``None``.
        active: ``(B,)`` rows to integrate (others keep their position, zero substeps); all when ``None``.
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    batch = pos.shape[0]
    edges = edge_start.shape[1]
    moved, flags, substeps = kernel.integrate_batch(
        pos,
        np.ascontiguousarray(actuators, dtype=np.float64),
        np.ascontiguousarray(amplitudes, dtype=np.float64),
        np.ascontiguousarray(bounds, dtype=np.float64),
        np.ascontiguousarray(edge_start, dtype=np.float64),
        np.ascontiguousarray(edge_end, dtype=np.float64),
        np.ones((batch, edges), dtype=bool) if edge_mask is None else edge_mask,
        np.zeros(batch) if heading is None else heading,
        np.zeros((batch, 2)) if drift is None else drift,
        np.ones(batch, dtype=bool) if active is None else active,
        *params.kernel_constants(duration),
    )
    return StepResult(moved, flags[:, 0], flags[:, 1], flags[:, 2], substeps, flags[:, 3])
