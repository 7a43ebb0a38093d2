"""Where SB3 model files saved before the subpackages find the set policies' classes.

Their pickles name ``training.set_policy.SetActorCriticPolicy`` and its heads; the classes live in
:mod:`training.networks.set_policy`, and this module hands every name of it on (the same objects), so
``PPO.load`` of an older file, every zip in ``agents/`` among them, still works.
"""

from typing import Any

from training.networks import set_policy as _implementation


def __getattr__(name: str) -> Any:
    """Any name of :mod:`training.networks.set_policy`."""
    return getattr(_implementation, name)


def __dir__() -> list[str]:
    """The names of :mod:`training.networks.set_policy`."""
    return dir(_implementation)
