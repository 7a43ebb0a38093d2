"""Strict construction of frozen parameter dataclasses from user values.

Parameters are frozen dataclasses; users may pass an instance, a mapping of field names to values, or
``None`` for the defaults. A mapping with an unknown key is an error, never silently ignored.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from typing import Any, TypeVar

from actuator_env.errors import ConfigError

T = TypeVar("T")


def build_params(cls: type[T], value: T | Mapping[str, Any] | None, argument: str) -> T:
    """Return an instance of the dataclass ``cls`` from ``value``.

    Args:
        cls: A dataclass type whose constructor validates its fields.
        value: An instance of ``cls`` (returned as is), a mapping of field overrides, or ``None``.
        argument: The argument's name, used in error messages.

    Raises:
        ConfigError: ``value`` has an unknown key or the wrong type.
    """
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(value) - names)
        if unknown:
            raise ConfigError(f"{argument}: unknown key(s) {unknown}; valid keys are {sorted(names)}")
        return cls(**value)
    raise ConfigError(f"{argument}: expected a {cls.__name__}, a mapping or None, got {type(value).__name__} {value!r}")


def require_finite(name: str, value: object, *, positive: bool = False, nonneg: bool = False) -> float:
    """Return ``value`` as a float after checking it is a finite real number.

    Raises:
        ConfigError: naming ``name`` and ``value`` when the check fails.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    if positive and number <= 0.0:
        raise ConfigError(f"{name} must be > 0, got {value!r}")
    if nonneg and number < 0.0:
        raise ConfigError(f"{name} must be >= 0, got {value!r}")
    return number


def require_int(name: str, value: object, *, minimum: int) -> int:
    """Return ``value`` after checking it is an integer >= ``minimum``.

    Raises:
        ConfigError: naming ``name`` and ``value`` when the check fails.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if value < minimum:
        raise ConfigError(f"{name} must be >= {minimum}, got {value!r}")
    return int(value)


def check_fields(
    obj: object,
    prefix: str,
    *,
    positive: tuple[str, ...] = (),
    nonneg: tuple[str, ...] = (),
    integers: Mapping[str, int] | None = None,
) -> None:
    """Validate numeric fields of a frozen dataclass and store them as ``float`` / ``int``.

    Args:
        obj: The dataclass instance (called from its ``__post_init__``).
        prefix: Name used in messages, e.g. ``"dynamics"`` gives ``dynamics.dt``.
        positive: Fields that must be finite and > 0.
        nonneg: Fields that must be finite and >= 0.
        integers: Integer fields and their minimum.
    """
    for name in positive:
        object.__setattr__(obj, name, require_finite(f"{prefix}.{name}", getattr(obj, name), positive=True))
    for name in nonneg:
        object.__setattr__(obj, name, require_finite(f"{prefix}.{name}", getattr(obj, name), nonneg=True))
    for name, minimum in (integers or {}).items():
        object.__setattr__(obj, name, require_int(f"{prefix}.{name}", getattr(obj, name), minimum=minimum))
