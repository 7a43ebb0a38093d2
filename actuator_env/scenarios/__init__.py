"""Scenarios: the frozen :class:`~actuator_env.scenarios.scenario.Scenario`, its generators and JSON files,
and :class:`~actuator_env.step.batch.ScenarioBatch` (B scenarios as padded arrays for the kernel).

May import :mod:`actuator_env.physics`; never the environments.
"""
