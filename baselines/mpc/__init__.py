"""Sampling-based model-predictive control (MPC) on the environment's own transition.

:class:`MPCPolicy` plans at every decision near the goal: candidate amplitude sequences rolled out by
:class:`actuator_env.control.lookahead.Lookahead` under the planner's own noise draws, scored by the
task's rule, around a base policy (PCS by default) that acts elsewhere. Tuning: :class:`MPCSettings`.
"""

from baselines.mpc.policy import MPCPolicy, choose, score
from baselines.mpc.settings import MPCSettings

__all__ = ["MPCPolicy", "MPCSettings", "choose", "score"]
