"""A roadmap of static fields for an unmonitored element (Schiff, Kulkarni, Bazo, Duindam, Alterovitz,
Song, Goldberg, "Actuator Networks for Navigating an Unmonitored Mobile Robot", CASE 2008).

Every static field with a stable minimum is a node: here the stiffest minimum the actuators can hold
at a point (the holdability LP over all actuators, :func:`baselines.pcs.fields.stiffest_squeeze`), at
points of a grid over the actuators' hull and at the goal. Switching from node ``i``'s field to node
``j``'s is an edge, weighted by the probability that an element at rest in ``i``'s basin is within
``arrival_radius`` of ``j``'s minimum after holding ``j``'s field for the edge's duration. The
probabilities are estimated by noisy rollouts with the environment's own integrator and noise model
(:func:`actuator_env.physics.dynamics.integrate`, :meth:`NoiseParams.sample`), all edges of a layout in
one batch per step. The plan is the path of maximum probability product from the start to the goal
node, a shortest path on ``-log p`` (Dijkstra).

Samples: every candidate edge is screened with ``screen_samples`` rollouts (32: a 95% Wilson
interval of about +-0.1 at p = 0.9, enough to rank edges); the edges of the chosen path are then
re-estimated with ``path_samples`` (256: +-0.04) and the path re-planned until it is stable, so the
probability a plan reports rests on the larger samples. Each edge keeps its Wilson interval.

:class:`RoadmapPolicy` runs a plan on the policy boundary: open loop in the blind setting (it never
reads the element's position), or closed loop, re-planning from the observed position at the end of
every leg.
"""

from baselines.roadmap.build import Rollouts, build_roadmap, estimate_edges
from baselines.roadmap.graph import Edge, Roadmap, RoadmapPlan, RoadmapSettings
from baselines.roadmap.planning import best_path, plan_roadmap
from baselines.roadmap.policy import RoadmapPolicy

__all__ = [
    "Edge",
    "Roadmap",
    "RoadmapPlan",
    "RoadmapPolicy",
    "RoadmapSettings",
    "Rollouts",
    "best_path",
    "build_roadmap",
    "estimate_edges",
    "plan_roadmap",
]
