"""Physics: the compiled kernel (field, integrator, geometry, the batched transition) and its typed wrappers.

Imports nothing from the rest of :mod:`actuator_env` but :mod:`actuator_env.config`,
:mod:`actuator_env.errors` and the :class:`~actuator_env.scenarios.scenario.Scenario` data type (the
shortest-path structure is built from one); never an environment.
"""
