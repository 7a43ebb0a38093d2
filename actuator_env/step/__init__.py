"""The step's definition: parameters, actions, rewards, observation, the padded layouts of a batch and
the batched rows that one call of the compiled transition (:mod:`actuator_env.physics.kernel`) advances.
"""
