"""Physics: the compiled kernel (field, integrator, geometry, the batched transition) and its typed wrappers.

Imports nothing from the rest of :mod:`actuator_env` but :mod:`actuator_env.config` and
:mod:`actuator_env.errors`.
"""
