"""Training: stable-baselines3 (single-agent, residual, multi-agent), RLlib and Ray Tune sweeps."""
