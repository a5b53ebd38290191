"""Training: stable-baselines3 single-agent runs (multi-agent and residual to come)."""
