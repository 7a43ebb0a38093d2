"""Environments: the single, vector and goal-conditioned envs, and the SB3 VecEnv adapter.

All of them are thin shells over :func:`actuator_env.step.transition.transition`; none computes a reward,
a termination or an info entry of its own.
"""
