"""Environment specs that survive ``EnvSpec.to_json``: objects among the arguments stored as data.

``gymnasium.make(id, scenario=Scenario(...))`` records the ``Scenario`` object in ``env.spec.kwargs``,
and ``env.spec.to_json()`` then fails (JSON has no Scenario). The envs here store such arguments in
the forms they also accept, so the spec is JSON and ``gymnasium.make(EnvSpec.from_json(text))``
builds the same environment: a ``Scenario`` as its JSON text, a parameter dataclass
(``NoiseParams``, ``DynamicsParams``, ``RewardParams``) as the mapping of its fields.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from gymnasium.envs.registration import EnvSpec

from actuator_env.scenarios.scenario import Scenario


def portable_kwargs(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``kwargs`` with every ``Scenario`` as JSON text and every parameter dataclass as a mapping."""
    portable: dict[str, Any] = {}
    for name, value in kwargs.items():
        if isinstance(value, Scenario):
            value = value.to_json()
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            value = dataclasses.asdict(value)
        portable[name] = value
    return portable


class PortableSpec:
    """Mixin for an env class: ``spec`` is stored with :func:`portable_kwargs` applied."""

    _spec: EnvSpec | None = None

    @property
    def spec(self) -> EnvSpec | None:
        """The environment's spec, its arguments in JSON-able forms (set by ``gymnasium.make``)."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self._spec = None if value is None else dataclasses.replace(value, kwargs=portable_kwargs(value.kwargs))
