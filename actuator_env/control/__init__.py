"""The policy boundary: what a scripted policy may read of an environment, and the one rollout runner."""
