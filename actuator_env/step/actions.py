"""Validation of actions and their conversion to actuator amplitudes.

Three maps from an action ``x`` in [-1, 1] to an amplitude (``amplitude_mode``): ``"repulsive"``,
``a = (x + 1) / 2`` in [0, 1] (the paper's model); ``"mixed"``, ``a = x`` in [-1, 1] (negative is
attractive); ``"log"``, ``a = (10^(D (x + 1) / 2) - 1) / (10^D - 1)`` in [0, 1] with ``D =``
:data:`LOG_DECADES` (``x = -1`` is exactly off, ``x = 1`` full). Under ``"log"`` a Gaussian
exploration noise on ``x`` changes an amplitude by a factor, not by an amount: a small amplitude stays
small and an actuator that is off stays nearly off, where in ``"repulsive"`` the same noise turns
every off actuator on half the time (a DAgger hold policy keeps 70% success under 0.2 decades of
relative noise and drops from 72% to 14% under an additive 0.05; docs/lab/2026-12-17-log-amplitude.md).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.errors import ActionError, ConfigError

AmplitudeMode = Literal["repulsive", "mixed", "log"]
# In the order of the kernel's maps (REPULSIVE_MAP, MIXED_MAP, LOG_MAP).
AMPLITUDE_MODES: tuple[AmplitudeMode, ...] = ("repulsive", "mixed", "log")
# Decades D of the "log" map a = (10^(D (x + 1) / 2) - 1) / (10^D - 1): x = 0 gives ~10^(-D/2). Three
# span what a step needs (an actuator's push falls with the cube of its distance; holding takes about
# a hundredth of a push), the range of training.networks.set_policy's exponential head, whose z is this x.
LOG_DECADES = 3.0


def check_amplitude_mode(mode: object) -> AmplitudeMode:
    """Return ``mode`` if it is a known amplitude mode.

    Raises:
        ConfigError: naming the bad value and the valid ones.
    """
    if mode not in AMPLITUDE_MODES:
        raise ConfigError(f"amplitude_mode must be one of {list(AMPLITUDE_MODES)}, got {mode!r}")
    return mode


def validate_actions(action: object, shape: tuple[int, ...], name: str = "action") -> NDArray[np.float64]:
    """Check an action array's type and shape; return it as C-contiguous float64 of ``shape``.

    Components outside [-1, 1] are not an error: the transition clips them and reports it in
    ``info["action_clipped"]``. NaN and infinite components are rejected here for non-float input
    and by the transition for float arrays (both raise :class:`ActionError` naming the component).

    Args:
        action: One action ``(n,)`` or a batch ``(B, n)``; any real numeric dtype.
        shape: The expected shape.
        name: What the error messages call the array.

    Raises:
        ActionError: wrong shape, a non-numeric dtype, or a NaN or infinite component.
    """
    if isinstance(action, np.ndarray) and action.dtype.kind == "f" and action.shape == shape:
        # The common case (a float array of the right shape): the transition itself rejects NaN and
        # infinity (it raises before any state changes), so no second pass over the array here.
        return _writable(np.ascontiguousarray(action, dtype=np.float64))
    arr = np.asarray(action)
    if arr.dtype == np.bool_ or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ActionError(f"{name} must hold real numbers, got dtype {arr.dtype}: {action!r}")
    if arr.shape != shape:
        raise ActionError(f"{name} must have shape {shape}, got shape {arr.shape}")
    values = _writable(np.ascontiguousarray(arr, dtype=np.float64))
    bad = ~np.isfinite(values)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ActionError(f"{name}{list(index)} must be finite, got {float(values[index])}")
    return values


def _writable(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """``values``, copied if read-only: the compiled transition is called with one fixed array type."""
    return values if values.flags.writeable else values.copy()


def to_actions(amplitudes: NDArray[np.float64], mode: AmplitudeMode) -> NDArray[np.float32]:
    """Actions for amplitudes, for scripted policies that think in amplitudes: the inverse of the
    transition's map for ``mode`` (module docstring); ``"log"`` takes amplitudes in [0, 1]."""
    if mode == "repulsive":
        action = 2.0 * amplitudes - 1.0
    elif mode == "log":
        scale = 10.0**LOG_DECADES - 1.0
        action = 2.0 * np.log10(1.0 + np.clip(amplitudes, 0.0, 1.0) * scale) / LOG_DECADES - 1.0
    else:
        action = amplitudes
    return np.asarray(action, dtype=np.float32)


def amplitudes_of(actions: NDArray[np.floating], mode: AmplitudeMode) -> NDArray[np.float64]:
    """The amplitudes the transition applies for ``actions`` (clipped to [-1, 1]) under ``mode``, for
    analysis code (the transition computes its own, :func:`actuator_env.physics.kernel.amplitude_of`)."""
    x = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
    if mode == "repulsive":
        return (x + 1.0) / 2.0
    if mode == "log":
        amplitudes: NDArray[np.float64] = (10.0 ** (LOG_DECADES * (x + 1.0) / 2.0) - 1.0) / (10.0**LOG_DECADES - 1.0)
        return amplitudes
    return x


def amplitude_floor(mode: AmplitudeMode) -> float:
    """The smallest amplitude of ``mode``: 0 (repulsive, log) or -1 (mixed)."""
    return -1.0 if mode == "mixed" else 0.0


def in_mode(actions: NDArray[np.floating], source: AmplitudeMode, target: AmplitudeMode) -> NDArray[np.float32]:
    """Actions of amplitude mode ``source`` as ``target``'s actions for the same amplitudes (unchanged
    when the modes agree), for a policy trained in one mode acting in an env of another."""
    if source == target:
        return np.asarray(actions, dtype=np.float32)
    return to_actions(amplitudes_of(actions, source), target)
