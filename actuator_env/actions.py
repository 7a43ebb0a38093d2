"""Validation of actions and their conversion to actuator amplitudes."""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from actuator_env.errors import ActionError, ConfigError

AmplitudeMode = Literal["repulsive", "mixed"]
AMPLITUDE_MODES: tuple[AmplitudeMode, ...] = ("repulsive", "mixed")


def check_amplitude_mode(mode: object) -> AmplitudeMode:
    """Return ``mode`` if it is a known amplitude mode.

    Raises:
        ConfigError: naming the bad value and the valid ones.
    """
    if mode not in AMPLITUDE_MODES:
        raise ConfigError(f"amplitude_mode must be one of {list(AMPLITUDE_MODES)}, got {mode!r}")
    return mode


def validate_actions(
    action: object, shape: tuple[int, ...], name: str = "action"
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Check an action array and clip it to [-1, 1].

    Args:
        action: One action ``(n,)`` or a batch ``(B, n)``; any real numeric dtype.
        shape: The expected shape.
        name: What the error messages call the array.

    Returns:
        The clipped action as float64 and, per leading row (or a scalar for one action), whether any
        component was outside [-1, 1] and was clipped.

    Raises:
        ActionError: wrong shape, a non-numeric dtype, or a NaN or infinite component.
    """
    if isinstance(action, np.ndarray) and action.dtype.kind == "f" and action.shape == shape:
        # The common case (a float array of the right shape), checked with cheap ndarray methods.
        values = action.astype(np.float64)
        if np.isfinite(values).all():
            clipped = np.minimum(np.maximum(values, -1.0), 1.0)
            return clipped, np.asarray((clipped != values).any(axis=-1))
    arr = np.asarray(action)
    if arr.dtype == np.bool_ or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ActionError(f"{name} must hold real numbers, got dtype {arr.dtype}: {action!r}")
    if arr.shape != shape:
        raise ActionError(f"{name} must have shape {shape}, got shape {arr.shape}")
    values = arr.astype(np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ActionError(f"{name}{list(index)} must be finite, got {float(values[index])}")
    clipped = np.clip(values, -1.0, 1.0)
    out_of_range = np.any(clipped != values, axis=-1)
    return clipped, np.asarray(out_of_range)


def to_amplitudes(action: NDArray[np.float64], mode: AmplitudeMode) -> NDArray[np.float64]:
    """Amplitudes from clipped actions: ``(a + 1) / 2`` in [0, 1] when repulsive, ``a`` when mixed."""
    return (action + 1.0) / 2.0 if mode == "repulsive" else action.copy()


def to_actions(amplitudes: NDArray[np.float64], mode: AmplitudeMode) -> NDArray[np.float32]:
    """Inverse of :func:`to_amplitudes`, for scripted policies that think in amplitudes."""
    action = 2.0 * amplitudes - 1.0 if mode == "repulsive" else amplitudes
    return np.asarray(action, dtype=np.float32)
