"""First-order gradient-flow dynamics of the moving element, integrated with an embedded Runge-Kutta pair.

The element obeys ``dx/dt = R(theta) (-grad U(x)) + w`` (paper Eq. 3), where ``R(theta)`` rotates the
steepest-descent direction by the heading noise ``theta`` and ``w`` is a diffusion drift; both are
drawn once per environment step and held over it, so a step is an ordinary ODE that the integrator
solves deterministically. The integrator is the Bogacki-Shampine 3(2) pair with error control
(:func:`actuator_env.physics.kernel.integrate_row`): substeps grow where the field is smooth and
shrink next to an actuator, where ``|grad U|`` grows like ``1/d^3``. Every accepted substep's chord is
tested exactly against the obstacle edges, the actuator disks and the bounds, and the path's bulge
away from its chord is bounded, so the element cannot tunnel through a wall or jump over an
actuator.

All functions are batched over ``B`` elements and shared by the single and the vector environment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from actuator_env.config import check_fields, require_finite
from actuator_env.physics import kernel

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

# k such that an amplitude-1 actuator moves the element at 1 unit/time at distance 30: 2k/30^3 = 1.
PAPER_STRENGTH = 30.0**3 / 2.0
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
        max_substep_displacement: Longest chord of one substep [units].
        tolerance: Local error allowed per substep [units] (the pair's error estimate).
        chord_tolerance: Largest estimated distance [units] between a substep's path and the chord
            that the obstacle and actuator tests check.
        max_substeps: Substep attempts per environment step after which integration stops and says so.
    """

    strength: float = PAPER_STRENGTH
    dt: float = 5.0
    actuator_radius: float = 1.0
    max_speed: float | None = None
    max_substep_displacement: float = 10.0
    tolerance: float = 0.1
    chord_tolerance: float = 0.25
    max_substeps: int = 100_000

    def __post_init__(self) -> None:
        check_fields(
            self,
            "dynamics",
            positive=(
                "strength",
                "dt",
                "actuator_radius",
                "max_substep_displacement",
                "tolerance",
                "chord_tolerance",
            ),
            integers={"max_substeps": 1},
        )
        if self.max_speed is not None:
            object.__setattr__(self, "max_speed", require_finite("dynamics.max_speed", self.max_speed, positive=True))

    def kernel(self, duration: float | None = None) -> kernel.Dynamics:
        """The integrator's constants for the compiled kernel; ``duration`` defaults to ``dt``."""
        return kernel.Dynamics(
            duration=float(self.dt if duration is None else duration),
            strength=self.strength,
            max_displacement=self.max_substep_displacement,
            tolerance=self.tolerance,
            chord_tolerance=self.chord_tolerance,
            actuator_radius=self.actuator_radius,
            max_speed=math.inf if self.max_speed is None else self.max_speed,
            max_substeps=self.max_substeps,
            backoff=COLLISION_BACKOFF,
        )


@dataclass(frozen=True)
class NoiseParams:
    """Deviation from steepest descent.

    The paper models trajectory error as a *cone*: the element's heading deviates from steepest
    descent, so its uncertainty grows with the distance travelled (``heading_std``). The additive
    *diffusion* is this project's addition, not the paper's: it moves an element even where the field
    is flat or balanced, which is what makes holding a weak minimum hard. :meth:`paper` is the
    paper's model alone (the comparison's ``paper-cone`` family runs the paper preset under it).

    Both noises take one value per environment step, held for that step; the environments draw them
    inside the transition from a counter-based stream per episode (Philox4x32-10, keyed from the
    env's ``np_random`` at every reset: :class:`actuator_env.step.noise_streams.NoiseStreams`).

    Attributes:
        heading_std: Standard deviation of the angle [rad] by which the descent direction is rotated.
        diffusion: Variance rate [units^2/time] of an additive drift: over one step of length ``dt`` the
            displacement it adds has per-axis variance ``diffusion * dt``.
    """

    heading_std: float = 0.15
    diffusion: float = 0.01

    def __post_init__(self) -> None:
        check_fields(self, "noise", nonneg=("heading_std", "diffusion"))

    @classmethod
    def paper(cls, level: float = 1.0) -> NoiseParams:
        """The paper's noise model at ``level``: the heading cone alone (no diffusion)."""
        return cls(diffusion=0.0).scaled(level)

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
        hit_actuator: ``(B,)`` True where the element entered an actuator's radius (it stops on it).
        exited: ``(B,)`` True where the element reached the workspace bounds (it stops on them).
        evaluations: ``(B,)`` field evaluations the integration took.
        truncated: ``(B,)`` True where ``max_substeps`` ran out before the duration was integrated.
    """

    positions: FloatArray
    collided: BoolArray
    hit_actuator: BoolArray
    exited: BoolArray
    evaluations: IntArray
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
        edge_start: ``(B, E, 2)`` first vertices of the obstacle edges per element (padding masked out).
        edge_end: ``(B, E, 2)`` second vertices of the same edges.
        edge_mask: ``(B, E)`` False for padding edges, or ``None``.
        heading: ``(B,)`` heading-noise angles [rad]; zeros when ``None``.
        drift: ``(B, 2)`` diffusion drift velocities [units/time]; zeros when ``None``.
        duration: Time to integrate [time]; ``params.dt`` when ``None``.
        active: ``(B,)`` rows to integrate (others keep their position, no evaluations); all when ``None``.
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    batch = pos.shape[0]
    edges = edge_start.shape[1]
    noise = kernel.Noise(
        np.zeros(batch) if heading is None else np.ascontiguousarray(heading, dtype=np.float64),
        np.zeros((batch, 2)) if drift is None else np.ascontiguousarray(drift, dtype=np.float64),
    )
    moved, events, evaluations = kernel.integrate_batch(
        pos,
        np.ascontiguousarray(actuators, dtype=np.float64),
        np.ascontiguousarray(amplitudes, dtype=np.float64),
        np.ascontiguousarray(bounds, dtype=np.float64),
        np.ascontiguousarray(edge_start, dtype=np.float64),
        np.ascontiguousarray(edge_end, dtype=np.float64),
        np.ones((batch, edges), dtype=bool) if edge_mask is None else np.ascontiguousarray(edge_mask),
        noise,
        np.ones(batch, dtype=bool) if active is None else active,
        params.kernel(duration),
    )
    return StepResult(
        moved,
        events[:, kernel.EVENT_COLLIDED],
        events[:, kernel.EVENT_HIT],
        events[:, kernel.EVENT_EXITED],
        evaluations,
        events[:, kernel.EVENT_TRUNCATED],
    )
