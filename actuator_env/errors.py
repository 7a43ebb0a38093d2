"""Exception types raised on bad input.

Every error ActuatorNet raises for something a user passed in (a scenario, a configuration value, an
action) is an :class:`ActuatorNetError`, whose message names the offending field and its value. All are
subclasses of :class:`ValueError`, so code that already catches ``ValueError`` keeps working.
"""

from __future__ import annotations


class ActuatorNetError(ValueError):
    """Base class of every input error raised by ActuatorNet."""


class ScenarioError(ActuatorNetError):
    """A scenario (actuators, obstacles, start, goal, bounds) or a scenario file is invalid."""


class ConfigError(ActuatorNetError):
    """A configuration value (environment argument, parameter dataclass field) is invalid."""


class ActionError(ActuatorNetError):
    """An action passed to ``step`` has the wrong shape, dtype or a non-finite value."""


class ModelFileError(ActuatorNetError):
    """A saved agent (SB3 model file) is missing, unreadable or was trained for another environment."""
