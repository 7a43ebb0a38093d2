"""Training scripts and the benchmark harness (Stable-Baselines3 agents against PCS)."""
