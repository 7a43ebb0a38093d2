"""Physics: the whole compiled step of ActuatorNet and its typed wrappers.

- :mod:`~actuator_env.physics.kernel`: everything numba compiles, in one file (numba's disk cache is
  keyed by the file of each compiled function alone): amplitudes, the rows' noise streams (Philox),
  the field, the geometry, the integrator, the path distance (Dijkstra and its queries), the
  observation encoders, the transition (success rule, reward terms, termination) and the planners'
  look-ahead. Its docstring is the map of its sections, in the order of a step.
- :mod:`~actuator_env.physics.dynamics`, :mod:`~actuator_env.physics.field`,
  :mod:`~actuator_env.physics.geometry`: typed, validated Python faces of the kernel's batch functions.
- :mod:`~actuator_env.physics.holdability`: the LP for the stiffest minimum at a point (scipy, not
  compiled).

What a step *is* (its parameters, actions, reward weights, observation layout and batched rows) is
declared in :mod:`actuator_env.step`; the arithmetic is here, on the lowest floor, because the scenarios
validate with the kernel's geometry. Imports nothing from the rest of :mod:`actuator_env` but
:mod:`actuator_env.config`, :mod:`actuator_env.errors` and the
:class:`~actuator_env.scenarios.scenario.Scenario` data type (the shortest-path structure is built
from one); never an environment.
"""
