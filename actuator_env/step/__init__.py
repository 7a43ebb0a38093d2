"""The step's definition: parameters, actions, rewards, observation, the padded layouts of a batch and
the batched rows that one call of the compiled transition (:mod:`actuator_env.physics.kernel`) advances
(:mod:`~actuator_env.step.transition`), with their noise streams (:mod:`~actuator_env.step.noise_streams`)
and the choice and calling of the kernel's builds (:mod:`~actuator_env.step.builds`).
"""
