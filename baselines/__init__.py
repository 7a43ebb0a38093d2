"""Push-Cage-Squeeze planner and heuristic baselines for ActuatorNet."""
