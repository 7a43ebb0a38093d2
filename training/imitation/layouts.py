"""The layouts imitation trains and validates on: :func:`generator` of a run's task, actuator count
and ``--scenario``."""

from __future__ import annotations

from dataclasses import replace

from actuator_env.scenarios.generators import RandomScenarioGenerator, ScenarioGenerator, family, resolve_scenario
from actuator_env.step.params import TASK_SPECS


def generator(task: str, num_actuators: int, scenario: str = "random") -> ScenarioGenerator:
    """The layouts of ``scenario`` (hold: holdable goals only): the family ``random`` (the suite's)
    with ``num_actuators`` actuators instead of its 8, or any other family or mixture as the
    environments resolve it."""
    rate = TASK_SPECS[task].goal_rate  # type: ignore[index]
    if scenario != "random":
        return resolve_scenario(scenario, rate)
    source = family("random", rate)
    assert isinstance(source, RandomScenarioGenerator)  # the family's row says so
    return replace(source, num_actuators=num_actuators)
