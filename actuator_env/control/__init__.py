"""The policy boundary (:mod:`~actuator_env.control.interface`: what a scripted policy may read of an
environment), the look-ahead planners run from any state (:mod:`~actuator_env.control.simulate`:
noise-free steps and chains of held fields; :mod:`~actuator_env.control.lookahead`: candidate
sequences under their own noise draws) and the one rollout runner (:mod:`~actuator_env.control.rollout`).
"""
