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
    transition's map (``a = (action + 1) / 2`` when repulsive, ``a = action`` when mixed)."""
    action = 2.0 * amplitudes - 1.0 if mode == "repulsive" else amplitudes
    return np.asarray(action, dtype=np.float32)
